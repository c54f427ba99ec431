"""Tests of examples/centroid_pick_skill.py (the benchmark's reference pick), without the host.

Run: ``cd plugin-api/python && python3 -m unittest -v test_centroid_pick_skill``
"""

import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "examples"))

import centroid_pick_skill as cp  # noqa: E402
from test_pick_skill import TABLE, Sim, request  # noqa: E402


class CentroidPick(unittest.TestCase):
    def test_grasps_at_the_centroid_and_lifts(self):
        sim = Sim(request((3.0, 4.3, 0.78), TABLE), (3.0, 3.5, 1.5708))
        final, commands = sim.run(cp.CentroidPick())
        self.assertEqual(final["status"]["status"], "done", final)
        self.assertEqual(sim.holding, 6)
        self.assertGreater(sim.obj[2], 0.78 + 0.1)
        grippers = [c["gripper"] for c in commands]
        self.assertIn("close", grippers)
        self.assertTrue(all(c["base"] == [0.0, 0.0] for c in commands), "the base never moves")

    def test_an_object_out_of_reach_fails_with_a_reason(self):
        sim = Sim(request((3.0, 4.3, 0.78), TABLE), (3.0, 2.0, 1.5708))
        final, _ = sim.run(cp.CentroidPick())
        self.assertEqual(final["status"]["status"], "failed")
        self.assertIn("out of reach", final["status"]["reason"])

    def test_only_picks(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        req["action"] = "Put"
        with self.assertRaises(ValueError):
            cp.CentroidPick().begin(req)


if __name__ == "__main__":
    unittest.main()
