"""Tests of examples/straight_pull_skill.py (the benchmark's reference open and close), without
the host.

Run: ``cd plugin-api/python && python3 -m unittest -v test_straight_pull_skill``
"""

import math
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "examples"))

import pick_skill as ps  # noqa: E402
import straight_pull_skill as sp  # noqa: E402
from test_pick_skill import Sim, request  # noqa: E402

HANDLE = (3.0, 4.0, 0.7)  # the closed drawer's handle; the drawer slides out along -y


def drawer_request(action, kind="prismatic", front=(0.0, -1.0)):
    """An Open or Close of a drawer (or, with ``kind``, a door) whose handle is at HANDLE."""
    req = request(HANDLE, None)
    req["action"] = action
    req["target"].update({"kind": "furniture", "name": "drawer", "joint": {
        "kind": kind, "anchor": [3.0, 4.2, 0.7], "axis": [0.0, -1.0, 0.0],
        "position": 0.0 if action == "Open" else 0.35, "lower": 0.0, "upper": 0.4,
        "open_threshold": 0.3, "closed_threshold": 0.05, "handle": list(HANDLE),
        "front": list(front) if front else None}})
    return req


class DrawerSim(Sim):
    """The pick test's stand-in host with a drawer: a gripper closing within the grasp radius of
    the handle takes it, and while it holds it the drawer follows the grasp point along its
    slide."""

    def __init__(self, req, base):
        super().__init__(req, base)
        self.position = req["target"]["joint"]["position"]
        self.handle_held = None

    def handle(self):
        return [HANDLE[0], HANDLE[1] - self.position, HANDLE[2]]

    def observation(self):
        obs = super().observation()
        obs["target"]["handle"] = self.handle()
        obs["target"]["joint_position"] = self.position
        obs["gripper"]["handle"] = self.handle_held
        return obs

    def apply(self, cmd):
        super().apply(cmd)
        g = self.grasp_point()
        if cmd["gripper"] == "open":
            self.handle_held = None
        elif cmd["gripper"] == "close" and self.handle_held is None:
            if ps.dist3(g, self.handle()) <= self.req["robot"]["grasp_radius"]:
                self.handle_held = self.req["target"]["id"]
        if self.handle_held is not None:
            self.position = ps.clamp(HANDLE[1] - g[1], 0.0, 0.4)


class StraightPull(unittest.TestCase):
    def test_pulls_a_drawer_open_and_pushes_it_closed_without_moving_the_base(self):
        for action, past in [("Open", lambda p: p >= 0.3), ("Close", lambda p: p <= 0.05)]:
            sim = DrawerSim(drawer_request(action), (3.0, 3.05, math.pi / 2))
            final, commands = sim.run(sp.StraightPull())
            self.assertEqual(final["status"]["status"], "done", (action, final))
            self.assertTrue(past(sim.position), (action, sim.position))
            self.assertEqual(commands[-2]["gripper"], "open", "lets go at the end")
            self.assertTrue(all(c["base"] == [0.0, 0.0] for c in commands), "the base never moves")

    def test_a_handle_out_of_reach_fails_with_a_reason(self):
        sim = DrawerSim(drawer_request("Open"), (3.0, 1.5, math.pi / 2))
        final, _ = sim.run(sp.StraightPull())
        self.assertEqual(final["status"]["status"], "failed")
        self.assertIn("out of reach", final["status"]["reason"])

    def test_a_door_is_pulled_along_its_arc_length(self):
        door = drawer_request("Open", kind="revolute")["target"]["joint"]
        # Anchor to handle 0.2 m: turning 0.3 rad past the threshold's margin moves it 0.2 x.
        self.assertAlmostEqual(sp.travel(door, 0.3), 0.2 * 0.3)
        self.assertAlmostEqual(sp.travel(dict(door, kind="prismatic"), 0.3), 0.3)

    def test_refuses_other_actions_and_joints_without_a_front(self):
        with self.assertRaises(ValueError):
            sp.StraightPull().begin(drawer_request("Pick"))
        with self.assertRaises(ValueError):
            sp.StraightPull().begin(drawer_request("Open", front=None))


if __name__ == "__main__":
    unittest.main()
