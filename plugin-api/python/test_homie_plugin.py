"""Tests of homie_plugin, its examples and the host's fault fixtures, without the Rust host.

Each test spawns a plugin with subprocess and plays the host's side of the protocol (framing
written here independently of homie_plugin). Run:
``cd plugin-api/python && python3 -m unittest -v test_homie_plugin``.
"""

import base64
import json
import math
import os
import queue
import re
import struct
import subprocess
import sys
import tempfile
import textwrap
import threading
import unittest

import homie_plugin

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLES = os.path.join(HERE, "examples")
FIXTURES = os.path.join(HERE, "..", "..", "tests", "fixtures", "plugins")
HELLO = {"protocol": "homie-plugin", "version": "0.1.0", "features": []}
#: What a host of protocol 0.2 says.
HELLO_0_2 = {"protocol": "homie-plugin", "version": "0.2.0", "features": []}
MODELS = [
    {"name": "NoMaD", "actions": ["Go to"]},
    {"name": "RT-1-X", "actions": ["Pick", "Put", "Open", "Close"]},
    {"name": "Grasp", "actions": ["Pick"]},
]
KEYPATH = [
    {"action": "Go to", "target": "fridge"},
    {"action": "Open", "target": "fridge"},
    {"action": "Pick", "target": "apple"},
    {"action": "End"},
]


class Plugin:
    """A plugin process driven from the host's side."""

    def __init__(self, script, framing="lines", args=(), env_framing=True):
        env = dict(os.environ)
        env.pop("HOMIE_FRAMING", None)
        if env_framing:
            env["HOMIE_FRAMING"] = framing
        self.framing, self.next_id = framing, 0
        self.stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen([sys.executable, script, *args], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.stderr, env=env)
        self.messages = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        """Reader thread: queues each raw message, then ``None`` at end of output."""
        out = self.proc.stdout
        while True:
            if self.framing == "lines":
                message = out.readline() or None
            else:
                prefix = out.read(4)
                message = out.read(struct.unpack("<I", prefix)[0]) if len(prefix) == 4 else None
            self.messages.put(message)
            if message is None:
                return

    def send(self, method, params=None):
        """Writes one request; returns its id."""
        self.next_id += 1
        data = json.dumps({"id": self.next_id, "method": method, "params": params}).encode()
        self.send_raw(data)
        return self.next_id

    def send_raw(self, data):
        """Writes one framed message of raw bytes."""
        framed = data + b"\n" if self.framing == "lines" else struct.pack("<I", len(data)) + data
        self.proc.stdin.write(framed)
        self.proc.stdin.flush()

    def receive(self, timeout=10):
        """The next raw message (``None`` at end of output); ``queue.Empty`` on timeout."""
        return self.messages.get(timeout=timeout)

    def call(self, method, params=None, timeout=10):
        """Sends a request and returns the decoded response, checking its id."""
        rid = self.send(method, params)
        raw = self.receive(timeout)
        assert raw is not None, "plugin closed its output"
        response = json.loads(raw)
        assert response["id"] == rid, response
        return response

    def result(self, method, params=None):
        """The ``result`` of a call that must succeed."""
        response = self.call(method, params)
        assert "result" in response, response
        return response["result"]

    def close(self, timeout=10):
        """Closes stdin and returns the exit status."""
        try:
            self.proc.stdin.close()
        except BrokenPipeError:
            pass
        return self.proc.wait(timeout)

    def kill(self):
        """Kills the process if it still runs and closes its stdin."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        try:
            self.proc.stdin.close()
        except BrokenPipeError:
            pass

    def stderr_text(self):
        """Everything the plugin wrote to stderr so far."""
        self.stderr.seek(0)
        return self.stderr.read().decode(errors="replace")


class PluginTest(unittest.TestCase):
    """Base: spawns plugins and kills leftovers."""

    def spawn(self, script, **kwargs):
        plugin = Plugin(script, **kwargs)
        self.addCleanup(plugin.stderr.close)
        self.addCleanup(plugin.proc.stdout.close)
        self.addCleanup(plugin.kill)
        return plugin

    def write_script(self, body):
        """A temporary plugin script importing homie_plugin from this directory."""
        directory = tempfile.TemporaryDirectory()
        self.addCleanup(directory.cleanup)
        path = os.path.join(directory.name, "plugin.py")
        with open(path, "w") as f:
            f.write("import sys\nsys.path.insert(0, %r)\n" % HERE + textwrap.dedent(body))
        return path


def trial_start(keypaths):
    return {"task_id": "1", "instruction": "Get the apple", "trial": 0, "seed": 7,
            "models": MODELS, "keypaths": keypaths}


def plan_request(history):
    return {"round": len(history) + 1, "reask": 0, "task": "Get the apple", "inventory": [],
            "history": history, "feedback": None,
            "observation": {"room": None, "views": [], "inventory": []},
            "models": MODELS, "prompt": {"system": "", "user": ""}}


def record(history, text, success):
    """Appends the answer's subtask to ``history`` as the host would."""
    inner = re.search(r"Subtask: \[(.*)\]", text).group(1)
    parts = [p.strip() for p in inner.split(",")]
    subtask = dict(zip(("action", "target", "place"), parts))
    history.append({"round": len(history) + 1, "text": inner, "subtask": subtask, "success": success})


class HelperTest(unittest.TestCase):
    def test_api_version_matches_rust(self):
        with open(os.path.join(HERE, "..", "src", "lib.rs")) as f:
            found = re.search(r"API_VERSION: ApiVersion = ApiVersion \{ major: (\d+), minor: (\d+) \}",
                              f.read())
        self.assertEqual(homie_plugin.API_VERSION, {"major": int(found[1]), "minor": int(found[2])})

    def test_command_forms(self):
        self.assertEqual(homie_plugin.command(),
                         {"base": [0.0, 0.0], "arm": "hold", "gripper": "keep",
                          "status": {"status": "running"}})
        c = homie_plugin.command(base=(0.5, -1), arm={"velocity": [1, 2, 3, 4, 5]},
                                 gripper="close", status="failed", reason="stuck")
        self.assertEqual(c["arm"], {"velocity": [1.0, 2.0, 3.0, 4.0, 5.0]})
        self.assertEqual(c["status"], {"status": "failed", "reason": "stuck"})
        self.assertEqual(homie_plugin.command(status="done")["status"], {"status": "done"})
        for bad in ({"arm": "wave"}, {"arm": {"position": [0] * 4}}, {"gripper": "squeeze"},
                    {"status": "failed"}, {"status": "maybe"}):
            with self.assertRaises(ValueError):
                homie_plugin.command(**bad)

    def test_answer_and_actions(self):
        self.assertEqual(homie_plugin.answer("[Pick, apple]", "RT-1-X", "Grab it."),
                         "Analysis: Grab it.\nSubtask: [Pick, apple]\nModel: RT-1-X")
        self.assertEqual(homie_plugin.answer("End", "NoMaD"), "Analysis: \nSubtask: [End]\nModel: NoMaD")
        self.assertIn("Subtask: [Put, apple, table]",
                      homie_plugin.answer({"action": "Put", "target": "apple", "place": "table"}, "m"))
        self.assertEqual(homie_plugin.parse_action(" go_TO "), "Go to")
        self.assertIsNone(homie_plugin.parse_action("jump"))

    def test_camera_frames_decode(self):
        depths = [0.5, 1.0, 1.5, 2.0, 0.0, 8.25]  # 3 × 2 pixels, exact in f32
        rgb = bytes(range(18))
        frame = {"width": 3, "height": 2, "rgb": base64.b64encode(rgb).decode(),
                 "depth": base64.b64encode(struct.pack("<6f", *depths)).decode()}
        self.assertEqual(homie_plugin.decode_rgb(frame), rgb)
        self.assertEqual(list(homie_plugin.decode_depth(frame)), depths)
        for y in range(2):
            for x in range(3):
                self.assertEqual(homie_plugin.depth_at(frame, x, y), depths[y * 3 + x])
                at = 3 * (y * 3 + x)
                self.assertEqual(homie_plugin.rgb_at(frame, x, y), tuple(rgb[at:at + 3]))
        for x, y in ((3, 0), (0, 2), (-1, 0)):
            self.assertIsNone(homie_plugin.depth_at(frame, x, y))
            self.assertIsNone(homie_plugin.rgb_at(frame, x, y))
        # The Rust test's frame (perception.rs, raw_bytes_travel_as_base64).
        rust = {"width": 1, "height": 1, "rgb": "/wAH", "depth": "AADAPw=="}
        self.assertEqual(list(homie_plugin.decode_depth(rust)), [1.5])
        self.assertEqual(homie_plugin.depth_at(rust, 0, 0), 1.5)
        self.assertEqual(homie_plugin.rgb_at(rust, 0, 0), (255, 0, 7))

    def test_malformed_frames_raise(self):
        short = {"width": 2, "height": 1, "rgb": "/wAH", "depth": "AADAPw=="}
        for decode in (homie_plugin.decode_rgb, homie_plugin.decode_depth):
            with self.assertRaises(ValueError):
                decode(short)
            with self.assertRaises(ValueError):
                decode({"width": 1, "height": 1, "rgb": "not base64!", "depth": "not base64!"})
        with self.assertRaises(ValueError):
            homie_plugin.depth_at(short, 0, 0)

    def test_back_project_matches_the_rust_model(self):
        # perception.rs, a_pixel_back_projects_through_the_mounting.
        camera = {"width": 100, "height": 100, "every_ticks": 1, "fx": 50.0, "fy": 50.0,
                  "cx": 50.0, "cy": 50.0, "mount": [0.1, 0.0, 1.0], "pitch_down": 0.0,
                  "max_depth": 8.0}
        centre = homie_plugin.back_project(camera, 50.0, 50.0, 2.0)
        for got, want in zip(centre, [2.1, 0.0, 1.0]):
            self.assertAlmostEqual(got, want, places=12)
        self.assertAlmostEqual(homie_plugin.back_project(camera, 100.0, 50.0, 2.0)[1], -2.0,
                               places=12)
        self.assertAlmostEqual(homie_plugin.back_project(camera, 50.0, 100.0, 2.0)[2], -1.0,
                               places=12)
        floor = homie_plugin.back_project(dict(camera, pitch_down=math.pi / 2), 50.0, 50.0, 1.0)
        self.assertAlmostEqual(floor[0], 0.1, places=12)
        self.assertAlmostEqual(floor[2], 0.0, places=12)

    def test_detection_center(self):
        self.assertEqual(homie_plugin.detection_center({"bbox": [10, 20, 19, 39], "score": 0.9}),
                         [15.0, 30.0])
        self.assertEqual(homie_plugin.detection_center({"bbox": [4, 4, 4, 4], "score": 1.0}),
                         [4.5, 4.5])

    def test_run_skill_checks_its_camera(self):
        for camera in ({"width": 160}, [160, 120, 3]):
            with self.assertRaises(ValueError):
                homie_plugin.run_skill(object(), name="x", actions=["Go to"], camera=camera)

    def test_run_skill_checks_its_profiles(self):
        for profiles in ("realistic", ["emmoe", 3]):
            with self.assertRaises(ValueError):
                homie_plugin.run_skill(object(), name="x", actions=["Go to"], profiles=profiles)

    def test_framing_choice(self):
        choose = homie_plugin.framing_from_args
        self.assertEqual(choose([], {}), "lines")
        self.assertEqual(choose([], {"HOMIE_FRAMING": "length"}), "length")
        self.assertEqual(choose(["--framing", "length"], {}), "length")
        self.assertEqual(choose(["--framing=lines"], {"HOMIE_FRAMING": "length"}), "lines")
        with self.assertRaises(ValueError):
            choose(["--framing", "xml"], {})


class ProtocolTest(PluginTest):
    def test_planner_hello_in_both_framings(self):
        for framing, kwargs in [("lines", {}), ("length", {}),
                                ("length", {"args": ["--framing", "length"], "env_framing": False})]:
            with self.subTest(framing=framing, **kwargs):
                plugin = self.spawn(os.path.join(EXAMPLES, "keypath_planner.py"), framing=framing, **kwargs)
                self.assertEqual(plugin.result("hello", HELLO), {
                    "protocol": "homie-plugin", "version": "0.1.0", "features": [], "kind": "planner",
                    "info": {"name": "py-keypath", "version": "0.1.0",
                             "api_version": dict(homie_plugin.API_VERSION), "privileged": True,
                             "goal_informed": False}})
                self.assertEqual(plugin.close(), 0)

    def test_skill_hello(self):
        plugin = self.spawn(os.path.join(EXAMPLES, "go_to_skill.py"))
        hello = plugin.result("hello", HELLO)
        self.assertEqual(hello["kind"], "skill")
        self.assertEqual(hello["info"], {"name": "py-go-to", "version": "0.1.0",
                                         "api_version": homie_plugin.API_VERSION, "actions": ["Go to"]})
        self.assertEqual(plugin.close(), 0)

    def test_declared_profiles_reach_the_info(self):
        path = self.write_script("""
            from homie_plugin import run_skill
            class Still:
                def begin(self, request):
                    pass
                def step(self, observation):
                    return {"status": "running"}
            run_skill(Still(), name="still", actions=["Pick"], profiles=["emmoe", "realistic"])
        """)
        plugin = self.spawn(path)
        self.assertEqual(plugin.result("hello", HELLO)["info"]["profiles"], ["emmoe", "realistic"])
        self.assertEqual(plugin.close(), 0)

    def test_perception_skill_hello(self):
        plugin = self.spawn(os.path.join(EXAMPLES, "perception_go_to_skill.py"))
        self.assertEqual(plugin.result("hello", HELLO)["info"],
                         {"name": "perception-go-to", "version": "0.1.0",
                          "api_version": homie_plugin.API_VERSION, "actions": ["Go to"],
                          "perception": True,
                          "camera": {"width": 160, "height": 120, "every_ticks": 3}})
        self.assertEqual(plugin.close(), 0)

    def test_exceptions_become_errors_and_serving_goes_on(self):
        for framing in ("lines", "length"):
            with self.subTest(framing=framing):
                path = self.write_script("""
                    from homie_plugin import run_planner
                    def plan(request):
                        print("printed output goes to stderr")
                        if request["round"] == 1:
                            raise ValueError("boom")
                        if request["round"] == 2:
                            return 42
                        return "Analysis: ok\\nSubtask: [End]\\nModel: m"
                    run_planner(plan, name="flaky")
                    """)
                plugin = self.spawn(path, framing=framing)
                plugin.result("hello", HELLO)
                self.assertIsNone(plugin.result("begin_trial", trial_start([])))
                self.assertEqual(plugin.call("plan", {"round": 1})["error"], "ValueError: boom")
                self.assertTrue(plugin.call("plan", {"round": 2})["error"].startswith("TypeError: "))
                self.assertEqual(plugin.result("plan", {"round": 3}),
                                 {"text": "Analysis: ok\nSubtask: [End]\nModel: m"})
                self.assertIn("unknown method `step`", plugin.call("step", {})["error"])
                plugin.send_raw(b"not json")
                self.assertIn("invalid request", json.loads(plugin.receive())["error"])
                self.assertEqual(plugin.close(), 0)
                self.assertIn("printed output goes to stderr", plugin.stderr_text())
                self.assertIn("Traceback", plugin.stderr_text())

    def test_a_new_host_gets_errors_with_their_kind(self):
        path = self.write_script("""
            from homie_plugin import Exhausted, InvalidRequest, run_planner
            def plan(request):
                if request["round"] == 1:
                    raise Exhausted("no more answers")
                if request["round"] == 2:
                    raise InvalidRequest("round two is not for me")
                raise ValueError("boom")
            run_planner(plan, name="typed")
            """)
        for framing in ("lines", "length"):
            with self.subTest(framing=framing):
                plugin = self.spawn(path, framing=framing)
                self.assertEqual(plugin.result("hello", HELLO_0_2)["version"], "0.2.0")
                self.assertEqual(plugin.call("plan", {"round": 1})["error"],
                                 {"Exhausted": "no more answers"})
                self.assertEqual(plugin.call("plan", {"round": 2})["error"],
                                 {"InvalidRequest": "round two is not for me"})
                self.assertEqual(plugin.call("plan", {"round": 3})["error"],
                                 {"Internal": "ValueError: boom"})
                self.assertIn("unknown method `step`",
                              plugin.call("step", {})["error"]["InvalidRequest"])
                plugin.send_raw(b"not json")
                self.assertIn("invalid request",
                              json.loads(plugin.receive())["error"]["InvalidRequest"])
                self.assertEqual(plugin.close(), 0)

    def test_an_old_host_gets_errors_as_strings(self):
        path = self.write_script("""
            from homie_plugin import Exhausted, run_planner
            def plan(request):
                raise Exhausted("no more answers")
            run_planner(plan, name="typed")
            """)
        plugin = self.spawn(path)
        self.assertEqual(plugin.result("hello", HELLO)["version"], "0.1.0")
        self.assertEqual(plugin.call("plan", {"round": 1})["error"], "Exhausted: no more answers")
        self.assertEqual(plugin.close(), 0)

    def test_skill_exceptions_and_nan(self):
        path = self.write_script("""
            from homie_plugin import command, run_skill
            class Skill:
                def begin(self, request):
                    if request is None:
                        raise KeyError("target")
                def step(self, observation):
                    return command(base=(float("nan"), 0))
            run_skill(Skill(), name="bad", actions=["pick"])
            """)
        plugin = self.spawn(path, framing="length")
        self.assertEqual(plugin.result("hello", HELLO)["info"]["actions"], ["Pick"])
        self.assertEqual(plugin.call("begin", None)["error"], "KeyError: 'target'")
        self.assertIsNone(plugin.result("begin", {}))
        self.assertTrue(plugin.call("step", {})["error"].startswith("ValueError: "))
        self.assertIsNone(plugin.result("end"))  # no end() defined: still answered
        self.assertEqual(plugin.close(), 0)


class KeypathPlannerTest(PluginTest):
    def start(self, keypaths, framing="lines"):
        plugin = self.spawn(os.path.join(EXAMPLES, "keypath_planner.py"), framing=framing)
        plugin.result("hello", HELLO)
        self.assertIsNone(plugin.result("begin_trial", trial_start(keypaths)))
        return plugin

    def test_follows_the_first_keypath_reissues_failures_and_ends(self):
        for framing in ("lines", "length"):
            with self.subTest(framing=framing):
                plugin = self.start([KEYPATH, [{"action": "Go to", "target": "table"}, {"action": "End"}]],
                                    framing)
                history = []

                def ask():
                    return plugin.result("plan", plan_request(history))["text"]

                a = ask()
                self.assertEqual(a, "Analysis: Following the annotated keypath: subtask 1 of 4.\n"
                                    "Subtask: [Go to, fridge]\nModel: NoMaD")
                record(history, a, True)
                a = ask()
                self.assertIn("Subtask: [Open, fridge]\nModel: RT-1-X", a)
                record(history, a, False)
                a = ask()  # the failed subtask is issued again
                self.assertEqual(a, "Analysis: The last subtask failed; I try subtask 2 of 4 of the "
                                    "annotated keypath again.\nSubtask: [Open, fridge]\nModel: RT-1-X")
                record(history, a, True)
                a = ask()
                self.assertIn("Subtask: [Pick, apple]\nModel: RT-1-X", a)
                record(history, a, True)
                a = ask()
                self.assertIn("Subtask: [End]\nModel: NoMaD", a)
                record(history, a, True)
                a = ask()  # beyond the keypath it keeps ending
                self.assertEqual(a, "Analysis: Every subtask of the annotated keypath is done, so the "
                                    "task is finished.\nSubtask: [End]\nModel: NoMaD")
                self.assertEqual(plugin.close(), 0)

    def test_progress_reads_text_when_subtask_is_missing(self):
        plugin = self.start([KEYPATH])
        history = [{"round": i + 1, "text": text, "subtask": None, "success": ok}
                   for i, (text, ok) in enumerate([("Open, fridge", True), ("go to, Fridge", True),
                                                   ("Jump, sofa", True), ("Open, fridge", False)])]
        self.assertIn("Subtask: [Open, fridge]", plugin.result("plan", plan_request(history))["text"])

    def test_no_keypath_ends_and_new_trial_replaces_it(self):
        plugin = self.start([])
        self.assertEqual(plugin.result("plan", plan_request([]))["text"],
                         "Analysis: No keypath is annotated for this task, so I end it.\n"
                         "Subtask: [End]\nModel: NoMaD")
        put = [{"action": "Put", "target": "apple", "place": "table"}, {"action": "End"}]
        plugin.result("begin_trial", trial_start([put]))
        self.assertIn("Subtask: [Put, apple, table]\nModel: RT-1-X",
                      plugin.result("plan", plan_request([]))["text"])


def skill_request(target=(5.0, 0.0, 0.5), budget=100):
    robot = {"base_radius": 0.3, "base_height": 1.1, "max_linear_velocity": 1.0,
             "max_angular_velocity": 1.5, "head_camera": [0.05, 0.0, 1.25], "grasp_radius": 0.15,
             "arm": {"shoulder": [0.12, 0.0, 0.72], "links": [0.45, 0.4, 0.18],
                     "limits": [{"lower": -1, "upper": 1, "max_velocity": 1}] * 5,
                     "rest": [0.4, 0.0, 1.55, -2.6, -0.3]}}
    target_info = {"id": 3, "name": "fridge", "kind": "furniture", "position": list(target), "yaw": 0.0,
                   "half_extents": [0.4, 0.4, 0.9], "joint": None, "surfaces": [], "support": None}
    return {"action": "Go to", "target": target_info, "place": None, "robot": robot,
            "map": {"origin": [0, 0], "resolution": 0.1, "width": 0, "height": 0, "cells": []},
            "budget_ticks": budget, "attempt": 1, "seed": 1}


def skill_observation(tick, base, target=(5.0, 0.0, 0.5)):
    return {"tick": tick, "base": list(base), "base_velocity": [0, 0], "arm": [0] * 5,
            "grasp_point": [0, 0, 0], "gripper": {"closed": False, "holding": None, "handle": None},
            "target": {"position": list(target), "yaw": 0, "joint_position": None, "handle": None},
            "place": None, "lidar": {"angle_min": 0, "angle_increment": 0.1, "max_range": 5, "ranges": []}}


class WaitSkillTest(PluginTest):
    def test_turns_drives_and_reports(self):
        for framing in ("lines", "length"):
            with self.subTest(framing=framing):
                plugin = self.spawn(os.path.join(EXAMPLES, "go_to_skill.py"), framing=framing)
                plugin.result("hello", HELLO)
                self.assertIsNone(plugin.result("begin", skill_request(budget=10)))
                facing_away = plugin.result("step", skill_observation(0, (0, 0, 3.0)))
                self.assertEqual(facing_away["base"][0], 0.0)
                self.assertNotEqual(facing_away["base"][1], 0.0)
                self.assertEqual((facing_away["arm"], facing_away["gripper"], facing_away["status"]),
                                 ("hold", "keep", {"status": "running"}))
                facing = plugin.result("step", skill_observation(1, (0, 0, 0.0)))
                self.assertGreater(facing["base"][0], 0.0)
                self.assertLessEqual(facing["base"][0], 1.0)
                near = plugin.result("step", skill_observation(2, (4.2, 0.1, 0.0)))
                self.assertEqual(near["status"], {"status": "done"})
                late = plugin.result("step", skill_observation(10, (0, 0, 0.0)))
                self.assertEqual(late["status"]["status"], "failed")
                self.assertIsNone(plugin.result("end"))
                self.assertEqual(plugin.close(), 0)


class FixtureTest(PluginTest):
    def fixture(self, name, framing="lines"):
        return self.spawn(os.path.join(FIXTURES, name), framing=framing)

    def test_crash_planner_exits_3_inside_plan(self):
        plugin = self.fixture("crash_planner.py")
        self.assertEqual(plugin.result("hello", HELLO)["kind"], "planner")
        self.assertIsNone(plugin.result("begin_trial", trial_start([])))
        plugin.send("plan", plan_request([]))
        self.assertIsNone(plugin.receive())
        self.assertEqual(plugin.proc.wait(10), 3)

    def test_hang_planner_never_answers_plan(self):
        plugin = self.fixture("hang_planner.py")
        plugin.result("hello", HELLO)
        self.assertIsNone(plugin.result("begin_trial", trial_start([])))
        plugin.send("plan", plan_request([]))
        with self.assertRaises(queue.Empty):
            plugin.receive(timeout=1.0)
        self.assertIsNone(plugin.proc.poll())

    def test_garbage_planner_answers_non_json(self):
        for framing in ("lines", "length"):
            with self.subTest(framing=framing):
                plugin = self.fixture("garbage_planner.py", framing)
                self.assertEqual(plugin.result("hello", HELLO)["kind"], "planner")
                for method, params in [("begin_trial", trial_start([])), ("plan", plan_request([]))]:
                    plugin.send(method, params)
                    raw = plugin.receive()
                    self.assertIsNotNone(raw)
                    with self.assertRaises(ValueError):
                        json.loads(raw)
                self.assertEqual(plugin.close(), 0)

    def test_wrong_version_and_api(self):
        hello = self.fixture("wrong_version_planner.py").result("hello", HELLO)
        self.assertEqual(hello["version"], "9.0.0")
        self.assertEqual(hello["info"]["api_version"], homie_plugin.API_VERSION)
        hello = self.fixture("wrong_api_planner.py", "length").result("hello", HELLO)
        self.assertEqual(hello["version"], "0.1.0")
        self.assertEqual(hello["info"]["api_version"], {"major": 99, "minor": 0})

    def test_end_and_stderr_planners_end_at_once(self):
        for name in ("end_planner.py", "stderr_planner.py"):
            with self.subTest(name=name):
                plugin = self.fixture(name)
                self.assertFalse(plugin.result("hello", HELLO)["info"]["privileged"])
                self.assertIsNone(plugin.result("begin_trial", trial_start([KEYPATH])))
                for _ in range(2):
                    text = plugin.result("plan", plan_request([]))["text"]
                    self.assertRegex(text, r"^Analysis: .*\nSubtask: \[End\]\nModel: NoMaD$")
                self.assertEqual(plugin.close(), 0)
                logged = plugin.stderr_text()
                if name == "stderr_planner.py":
                    self.assertIn("begin_trial task 1", logged)
                    self.assertEqual(logged.count("plan round 1"), 2)
                else:
                    self.assertEqual(logged, "")

    def test_crash_skill_exits_on_third_step(self):
        plugin = self.fixture("crash_skill.py")
        self.assertEqual(plugin.result("hello", HELLO)["info"]["actions"], ["Go to"])
        self.assertIsNone(plugin.result("begin", skill_request()))
        for tick in range(2):
            self.assertEqual(plugin.result("step", skill_observation(tick, (0, 0, 0)))["status"],
                             {"status": "running"})
        plugin.send("step", skill_observation(2, (0, 0, 0)))
        self.assertIsNone(plugin.receive())
        self.assertEqual(plugin.proc.wait(10), 3)


if __name__ == "__main__":
    unittest.main()
