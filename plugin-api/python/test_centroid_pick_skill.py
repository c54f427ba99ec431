"""Tests of examples/centroid_pick_skill.py (the benchmark's reference pick), without the host.

Run: ``cd plugin-api/python && python3 -m unittest -v test_centroid_pick_skill``
"""

import base64
import math
import os
import struct
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "examples"))

import centroid_pick_skill as cp  # noqa: E402
from homie_plugin import back_project  # noqa: E402
from test_pick_skill import TABLE, Sim, request  # noqa: E402

W, H = cp.CAMERA["width"], cp.CAMERA["height"]
#: The host's head camera at 160 × 120 (render/camera.rs: 90° across, 15° down, 8 m).
CAMERA = {"width": W, "height": H, "every_ticks": 3, "fx": W / 2, "fy": W / 2, "cx": W / 2,
          "cy": H / 2, "mount": [0.05, 0.0, 1.25], "pitch_down": math.radians(15),
          "max_depth": 8.0}
BOX = [74, 70, 85, 81]  # the detector's box: centred on pixel (80, 76)
DEPTH = 0.9  # m along the optical axis, everywhere in the frame


class SeeingSim(Sim):
    """The stand-in host under perception: no target pose, a frame every 3 ticks, the object
    boxed in every frame from the 7th tick on."""

    def observation(self):
        obs = super().observation()
        obs["target"]["position"] = [0.0, 0.0, 0.0]
        if self.tick % 3 == 0:
            depths = [DEPTH] * (W * H)
            obs["camera"] = {"width": W, "height": H,
                             "rgb": base64.b64encode(bytes(W * H * 3)).decode(),
                             "depth": base64.b64encode(struct.pack("<%df" % len(depths),
                                                                   *depths)).decode()}
            if self.tick >= 6:
                obs["detection"] = {"bbox": BOX, "score": 0.9}
        return obs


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

    def test_under_perception_grasps_the_point_seen_at_the_box_centre(self):
        base = (3.0, 3.5, 1.5708)
        face = back_project(CAMERA, 80.0, 76.0, DEPTH)  # base frame
        ray = [face[k] - CAMERA["mount"][k] for k in range(3)]
        norm = math.sqrt(sum(c * c for c in ray))
        seen = [face[k] + ray[k] / norm * cp.BEHIND_FACE for k in range(3)]
        c, s = math.cos(base[2]), math.sin(base[2])
        world = (base[0] + c * seen[0] - s * seen[1], base[1] + s * seen[0] + c * seen[1],
                 seen[2])
        req = request(world, None)
        req["target"].update(position=[0, 0, 0], half_extents=[0, 0, 0])
        req.update(observation="perception", camera=CAMERA)
        sim = SeeingSim(req, base)
        sim.obj = list(world)
        sim.req = dict(req, target=dict(req["target"], half_extents=[0.03, 0.03, 0.03]))
        skill = cp.CentroidPick()
        final, commands = sim.run(skill)
        self.assertEqual(final["status"]["status"], "done", final)
        self.assertEqual(sim.holding, 6)
        # The centroid: 3 cm behind the face seen at the box's centre.
        sim.tick = 6
        centre = skill.centre(sim.observation())
        for k in range(3):
            self.assertAlmostEqual(centre[k], seen[k], places=5)
        # It held still until the first box, then reached.
        self.assertTrue(all(c["arm"] == "hold" for c in commands[:6]), commands[:7])
        self.assertNotEqual(commands[6]["arm"], "hold")

    def test_only_picks(self):
        req = request((3.0, 4.3, 0.78), TABLE)
        req["action"] = "Put"
        with self.assertRaises(ValueError):
            cp.CentroidPick().begin(req)


if __name__ == "__main__":
    unittest.main()
