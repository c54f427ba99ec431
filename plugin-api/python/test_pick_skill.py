"""Tests of examples/pick_skill.py (the Python port of the built-in pick skill), without the host.

Run: ``cd plugin-api/python && python3 -m unittest -v test_pick_skill``
"""

import json
import math
import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "examples"))

import pick_skill as ps  # noqa: E402

SCRIPT = os.path.join(HERE, "examples", "pick_skill.py")


def robot_spec():
    """The default Fetch-like robot (``RobotSpec::default()``) in its JSON form."""
    lim = lambda lo, hi, v: {"lower": lo, "upper": hi, "max_velocity": v}  # noqa: E731
    return {
        "base_radius": 0.3, "base_height": 1.1, "max_linear_velocity": 1.0,
        "max_angular_velocity": 1.5, "head_camera": [0.05, 0.0, 1.25], "grasp_radius": 0.15,
        "arm": {"shoulder": [0.12, 0.0, 0.72], "links": [0.45, 0.4, 0.18],
                "limits": [lim(0.0, 0.4, 0.15), lim(-1.7, 1.7, 1.5), lim(-1.6, 1.6, 1.5),
                           lim(-2.6, 2.6, 1.5), lim(-2.2, 2.2, 2.0)],
                "rest": [0.4, 0.0, 1.55, -2.6, -0.3]},
    }


def request(position, support, half=(0.03, 0.03, 0.03), name="block"):
    """A Pick ``SkillRequest`` for a small box at ``position`` on ``support`` in an empty
    6 m x 5 m room."""
    return {
        "action": "Pick", "attempt": 1, "budget_ticks": 900, "seed": 7, "place": None,
        "robot": robot_spec(),
        "map": {"origin": [0.0, 0.0], "resolution": 0.05, "width": 120, "height": 100,
                "cells": [0] * 12000},
        "target": {"id": 6, "name": name, "kind": "object", "position": list(position),
                   "yaw": 0.0, "half_extents": list(half), "joint": None, "surfaces": [],
                   "support": support},
    }


TABLE = {"center": [3.0, 4.3, 0.75], "yaw": 0.0, "half_size": [0.475, 0.275], "inside": False,
         "clearance": 1.0, "occupied": []}
SHELF = {"center": [3.0, 4.45, 0.91], "yaw": 0.0, "half_size": [0.36, 0.31], "inside": True,
         "clearance": 0.2, "occupied": []}


class Sim:
    """A tiny stand-in for the host: position commands move each joint at up to its speed,
    base commands integrate a unicycle, and a closing gripper grasps the target when the grasp
    point is within the grasp radius of its surface (then the object follows the gripper)."""

    def __init__(self, req, base):
        self.req, self.arm = req, ps.Arm(req["robot"]["arm"])
        self.base, self.q = list(base), list(self.arm.rest)
        self.obj = list(req["target"]["position"])
        self.closed, self.holding, self.offset, self.tick = False, None, None, 0

    def grasp_point(self):
        return ps.base_to_world(self.base, self.arm.forward(self.q))

    def observation(self):
        return {"tick": self.tick, "base": list(self.base), "base_velocity": [0.0, 0.0],
                "arm": list(self.q), "grasp_point": list(self.grasp_point()),
                "gripper": {"closed": self.closed, "holding": self.holding, "handle": None},
                "target": {"position": list(self.obj), "yaw": 0.0, "joint_position": None,
                           "handle": None},
                "place": None,
                "lidar": {"angle_min": -math.pi, "angle_increment": math.pi / 36,
                          "max_range": 6.0, "ranges": [6.0] * 72}}

    def apply(self, cmd):
        dt = 1.0 / 30.0
        v, w = cmd["base"]
        self.base = [self.base[0] + v * dt * math.cos(self.base[2]),
                     self.base[1] + v * dt * math.sin(self.base[2]), self.base[2] + w * dt]
        if isinstance(cmd["arm"], dict):
            target = cmd["arm"]["position"]
            for i in range(5):
                step = self.arm.max_velocity[i] * dt
                self.q[i] = ps.clamp(ps.move_toward(self.q[i], target[i], step),
                                     self.arm.lower[i], self.arm.upper[i])
        g = self.grasp_point()
        if cmd["gripper"] == "open":
            self.closed, self.holding = False, None
        elif cmd["gripper"] == "close" and not self.closed:
            self.closed = True
            half = self.req["target"]["half_extents"]
            surface = max(abs(g[i] - self.obj[i]) - half[i] for i in range(3))
            if surface <= self.req["robot"]["grasp_radius"]:
                self.holding = self.req["target"]["id"]
                self.offset = [self.obj[i] - g[i] for i in range(3)]
        if self.holding is not None:
            self.obj = [g[i] + self.offset[i] for i in range(3)]
        self.tick += 1

    def run(self, skill, ticks=900):
        """Steps ``skill`` until it stops running; returns the final command and all commands."""
        skill.begin(self.req)
        commands = []
        for _ in range(ticks):
            cmd = skill.step(self.observation())
            commands.append(cmd)
            if cmd["status"]["status"] != "running":
                return cmd, commands
            self.apply(cmd)
        return cmd, commands


class InverseKinematics(unittest.TestCase):
    def setUp(self):
        self.arm = ps.Arm(robot_spec()["arm"])

    def test_round_trip_reaches_the_point(self):
        for p, pitch in [((0.75, 0.1, 0.85), -math.pi / 2), ((0.8, -0.2, 1.05), 0.0),
                         ((0.6, 0.3, 0.7), -1.0), ((0.5, -0.4, 1.2), 0.25)]:
            q = ps.solve(self.arm, p, pitch)
            self.assertIsNotNone(q, p)
            self.assertLess(ps.dist3(self.arm.forward(q), p), 1e-9)
            self.assertAlmostEqual(q[2] + q[3] + q[4], pitch, places=9)
            for v, lo, hi in zip(q, self.arm.lower, self.arm.upper):
                self.assertTrue(lo - 1e-9 <= v <= hi + 1e-9)

    def test_matches_the_rust_choices(self):
        # Elbow-up first (ik.rs: top_down_grasp_on_a_table) and the natural lift putting the
        # shoulder at the wrist height (horizontal_grasp_inside_a_shelf_uses_the_lift).
        self.assertLessEqual(ps.solve(self.arm, (0.75, 0.1, 0.85), -math.pi / 2)[3], 0.0)
        self.assertAlmostEqual(ps.solve(self.arm, (0.8, -0.2, 1.05), 0.0)[0], 0.33, places=9)

    def test_round_trip_over_sampled_joints(self):
        for i in range(200):
            q = [0.4 * ((i * 37) % 100) / 100.0, -1.6 + 3.2 * ((i * 53) % 100) / 100.0,
                 -1.5 + 3.0 * ((i * 71) % 100) / 100.0, -2.5 + 5.0 * ((i * 13) % 100) / 100.0,
                 -2.1 + 4.2 * ((i * 29) % 100) / 100.0]
            p = self.arm.forward(q)
            if math.hypot(p[0] - self.arm.shoulder[0], p[1] - self.arm.shoulder[1]) < 1e-3:
                continue
            s = ps.solve(self.arm, p, q[2] + q[3] + q[4])
            self.assertIsNotNone(s, q)
            self.assertLess(ps.dist3(self.arm.forward(s), p), 1e-7)

    def test_unreachable_points_have_no_solution(self):
        self.assertIsNone(ps.solve(self.arm, (1.4, 0.0, 0.9), 0.0))    # too far
        self.assertIsNone(ps.solve(self.arm, (-0.5, 0.0, 0.9), 0.0))   # behind, beyond yaw limits
        self.assertIsNone(ps.solve(self.arm, (0.3, 0.0, 2.3), 0.0))    # far above
        self.assertIsNone(ps.solve(self.arm, (float("nan"), 0.0, 0.9), 0.0))
        self.assertIsNone(ps.solve(self.arm, (1.05, 0.0, 0.95), -math.pi / 2))
        self.assertEqual(ps.solve_at_lift(self.arm, (0.7, 0.3, 0.8), -1.0, 0.9), [])


class GraspPlanning(unittest.TestCase):
    def test_approach_follows_the_support_clearance(self):
        arm = ps.Arm(robot_spec()["arm"])
        table = request((3.0, 4.3, 0.78), TABLE)["target"]
        shelf = request((3.0, 4.3, 0.94), SHELF)["target"]
        self.assertEqual(ps.approach_tiers(arm, table), [["top"], ["side"]])
        self.assertEqual(ps.approach_tiers(arm, shelf), [["side"]])
        plan = ps.plan_grasp_with(arm, shelf, shelf["position"], (3.0, 3.45, math.pi / 2), ["side"])
        self.assertEqual(plan["approach"], "side")
        self.assertEqual(len(plan["lift"]), 3, "up, back out, up from inside a container")


class SkillCommands(unittest.TestCase):
    def test_first_commands_on_a_canned_request(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        sim = Sim(req, (3.0, 3.45, math.pi / 2))
        skill = ps.PickSkill()
        skill.begin(req)
        start = sim.grasp_point()
        first = skill.step(sim.observation())
        self.assertEqual(first["status"], {"status": "running"})
        self.assertEqual(first["base"], [0.0, 0.0])
        self.assertEqual(first["gripper"], "keep")
        self.assertEqual(skill.state["plan"]["approach"], "top")
        self.assertEqual(skill.state["plan"]["pitch"], -math.pi / 2)
        q = first["arm"]["position"]
        # The reference moves 1 cm (0.3 m/s for one tick) from the grasp point towards the
        # pre-grasp height (above the object's top).
        reached = ps.base_to_world(sim.base, ps.Arm(req["robot"]["arm"]).forward(q))
        self.assertAlmostEqual(ps.dist3(reached, start), 0.01, places=6)
        json.dumps(first, allow_nan=False)

    def test_top_down_pick_from_a_table(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        sim = Sim(req, (3.0, 3.45, math.pi / 2))
        final, commands = sim.run(ps.PickSkill())
        self.assertEqual(final["status"], {"status": "done"}, final)
        self.assertEqual(sim.holding, 6)
        self.assertGreater(sim.obj[2], 0.78 + 0.1)
        self.assertIn("close", [c["gripper"] for c in commands])

    def test_side_pick_from_a_shelf(self):
        req = request((3.0, 4.3, 0.94), SHELF)
        sim = Sim(req, (3.0, 3.55, math.pi / 2))
        skill = ps.PickSkill()
        final, _ = sim.run(skill)
        self.assertEqual(final["status"], {"status": "done"}, final)
        self.assertEqual(skill.state["plan"]["approach"], "side")
        self.assertEqual(sim.holding, 6)

    def test_base_moves_when_out_of_reach(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        sim = Sim(req, (3.0, 3.2, math.pi / 2))   # 1.1 m away: too far for the arm
        skill = ps.PickSkill()
        final, commands = sim.run(skill)
        self.assertNotEqual(commands[0]["base"], [0.0, 0.0])
        self.assertEqual(final["status"], {"status": "done"}, final)
        self.assertGreater(sim.base[1], 3.2)

    def test_unreachable_object_fails_cleanly(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        sim = Sim(req, (3.0, 2.0, math.pi / 2))   # 2.3 m away: beyond a 0.6 m shift
        final, commands = sim.run(ps.PickSkill())
        self.assertEqual(len(commands), 1)
        self.assertEqual(final["status"]["status"], "failed")
        self.assertIn("out of reach", final["status"]["reason"])

    def test_grasp_that_does_not_take_fails_after_one_regrasp(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        sim = Sim(req, (3.0, 3.45, math.pi / 2))
        req["robot"]["grasp_radius"] = -1.0   # the simulated gripper never grasps
        final, commands = sim.run(ps.PickSkill())
        self.assertEqual(final["status"]["status"], "failed")
        self.assertIn("did not take", final["status"]["reason"])
        self.assertEqual([c["gripper"] for c in commands].count("close"), 2)

    def test_non_finite_observation_fails_and_latches(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        sim = Sim(req, (3.0, 3.45, math.pi / 2))
        skill = ps.PickSkill()
        skill.begin(req)
        obs = sim.observation()
        obs["base"][0] = None                 # NaN arrives as JSON null
        cmd = skill.step(obs)
        self.assertEqual(cmd["status"]["status"], "failed")
        again = skill.step(sim.observation())
        self.assertEqual(again["status"], cmd["status"])

    def test_step_before_begin_and_wrong_action_raise(self):
        skill = ps.PickSkill()
        with self.assertRaises(RuntimeError):
            skill.step({})
        req = request((3.0, 4.3, 0.78), TABLE)
        req["action"] = "Put"
        with self.assertRaises(ValueError):
            skill.begin(req)


class OverPipes(unittest.TestCase):
    def test_protocol_round_trip(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        obs = Sim(req, (3.0, 3.45, math.pi / 2)).observation()
        lines = [{"id": 1, "method": "hello", "params": {}},
                 {"id": 2, "method": "begin", "params": req},
                 {"id": 3, "method": "step", "params": obs},
                 {"id": 4, "method": "end", "params": None}]
        out = subprocess.run([sys.executable, SCRIPT],
                             input="".join(json.dumps(m) + "\n" for m in lines),
                             capture_output=True, text=True, timeout=30, check=True).stdout
        answers = [json.loads(line) for line in out.splitlines()]
        self.assertEqual(answers[0]["result"]["info"]["name"], "py-pick")
        self.assertEqual(answers[0]["result"]["info"]["actions"], ["Pick"])
        self.assertEqual(answers[1], {"id": 2, "result": None})
        self.assertEqual(answers[2]["result"]["status"], {"status": "running"})
        self.assertIn("position", answers[2]["result"]["arm"])


if __name__ == "__main__":
    unittest.main()
