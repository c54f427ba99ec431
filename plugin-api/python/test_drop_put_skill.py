"""Tests of examples/drop_put_skill.py (the benchmark's reference put), without the host.

Run: ``cd plugin-api/python && python3 -m unittest -v test_drop_put_skill``
"""

import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "examples"))

import drop_put_skill as dp  # noqa: E402
from test_pick_skill import TABLE, Sim, request  # noqa: E402


def put_request(place_surfaces):
    """A Put of the small block held in the hand onto a table whose surfaces are given."""
    req = request((3.0, 3.9, 1.0), None)
    req["action"] = "Put"
    req["place"] = {"id": 9, "name": "table", "kind": "furniture", "position": [3.0, 4.3, 0.4],
                    "yaw": 0.0, "half_extents": [0.5, 0.3, 0.4], "joint": None,
                    "surfaces": place_surfaces, "support": None}
    return req


def holding(sim):
    """The simulation with the block in the closed hand, just below the grasp point."""
    g = sim.grasp_point()
    sim.closed, sim.holding = True, sim.req["target"]["id"]
    sim.offset = [0.0, 0.0, -0.03]
    sim.obj = [g[0], g[1], g[2] - 0.03]
    return sim


class DropPut(unittest.TestCase):
    def test_lets_go_above_the_middle_of_the_surface_without_moving_the_base(self):
        sim = holding(Sim(put_request([TABLE]), (3.0, 3.55, 1.5708)))
        final, commands = sim.run(dp.DropPut())
        self.assertEqual(final["status"]["status"], "done", final)
        self.assertIsNone(sim.holding, "released")
        g = sim.grasp_point()
        self.assertAlmostEqual(g[0], 3.0, delta=0.02)
        self.assertAlmostEqual(g[1], 4.3, delta=0.02)
        self.assertAlmostEqual(g[2], 0.75 + 0.06 + dp.DROP, delta=0.02)
        self.assertIn("open", [c["gripper"] for c in commands])
        self.assertTrue(all(c["base"] == [0.0, 0.0] for c in commands), "the base never moves")

    def test_a_surface_out_of_reach_fails_with_a_reason(self):
        sim = holding(Sim(put_request([TABLE]), (3.0, 2.0, 1.5708)))
        final, _ = sim.run(dp.DropPut())
        self.assertEqual(final["status"]["status"], "failed")
        self.assertIn("within reach", final["status"]["reason"])

    def test_only_puts_onto_a_place_with_surfaces(self):
        with self.assertRaises(ValueError):
            dp.DropPut().begin(request((3.0, 4.3, 0.78), TABLE))
        with self.assertRaises(ValueError):
            dp.DropPut().begin(put_request([]))


if __name__ == "__main__":
    unittest.main()
