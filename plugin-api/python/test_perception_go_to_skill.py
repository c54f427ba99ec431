"""Tests of examples/perception_go_to_skill.py (the benchmark's reference perception Go to),
without the host: synthetic frames, boxes, lidar scans and odometry.

Run: ``cd plugin-api/python && python3 -m unittest -v test_perception_go_to_skill``
"""

import base64
import math
import os
import struct
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "examples"))

import perception_go_to_skill as pg  # noqa: E402

W, H = pg.CAMERA["width"], pg.CAMERA["height"]
#: The host's head camera at 160 × 120 (render/camera.rs: 90° across, 15° down, 8 m).
CAMERA = {"width": W, "height": H, "every_ticks": 3, "fx": W / 2, "fy": W / 2, "cx": W / 2,
          "cy": H / 2, "mount": [0.05, 0.0, 1.25], "pitch_down": math.radians(15),
          "max_depth": 8.0}
ROBOT = {"base_radius": 0.3, "base_height": 1.1, "max_linear_velocity": 1.0,
         "max_angular_velocity": 1.5, "head_camera": [0.05, 0.0, 1.25], "grasp_radius": 0.15}
CENTRE_BOX = [70, 40, 89, 79]  # centred horizontally
LEFT_BOX = [10, 40, 29, 79]  # well left of the centre


def request(kind="furniture", budget=1000, camera=CAMERA):
    """A Go to request as perception tells it: name and kind only, no map."""
    target = {"id": 3, "name": "fridge", "kind": kind, "position": [0, 0, 0], "yaw": 0,
              "half_extents": [0, 0, 0], "joint": None, "surfaces": [], "support": None}
    return {"action": "Go to", "target": target, "place": None, "robot": ROBOT,
            "map": {"origin": [0, 0], "resolution": 0.1, "width": 0, "height": 0, "cells": []},
            "budget_ticks": budget, "attempt": 1, "seed": 1, "observation": "perception",
            "camera": camera}


def frame(depth_of):
    """A camera frame whose pixel ``(x, y)`` has depth ``depth_of(x, y)`` (grey colour)."""
    depths = [depth_of(x, y) for y in range(H) for x in range(W)]
    return {"width": W, "height": H, "rgb": base64.b64encode(bytes([128]) * (W * H * 3)).decode(),
            "depth": base64.b64encode(struct.pack("<%df" % len(depths), *depths)).decode()}


def boxed(bbox, depth, background=0.0):
    """A frame showing something at ``depth`` inside ``bbox`` and ``background`` elsewhere."""
    x0, y0, x1, y1 = bbox
    return frame(lambda x, y: depth if x0 <= x <= x1 and y0 <= y <= y1 else background)


def scan(ahead=None):
    """A lidar scan of 72 beams around the base: free (5 m) but ``ahead`` m within ±0.1 rad."""
    increment = 2 * math.pi / 72
    ranges = [5.0] * 72
    for i in range(72):
        angle = math.atan2(math.sin(-math.pi + i * increment), math.cos(-math.pi + i * increment))
        if ahead is not None and abs(angle) <= 0.1:
            ranges[i] = ahead
    return {"angle_min": -math.pi, "angle_increment": increment, "max_range": 5.0,
            "ranges": ranges}


def observation(tick, base=(0.0, 0.0, 0.0), camera=None, bbox=None, lidar=None):
    """A perception observation: zero target state, a frame and a box when given."""
    obs = {"tick": tick, "base": list(base), "base_velocity": [0, 0], "arm": [0] * 5,
           "grasp_point": [0, 0, 0], "gripper": {"closed": False, "holding": None, "handle": None},
           "target": {"position": [0, 0, 0], "yaw": 0, "joint_position": None, "handle": None},
           "place": None, "lidar": lidar or scan()}
    if camera is not None:
        obs["camera"] = camera
    if bbox is not None:
        obs["detection"] = {"bbox": list(bbox), "score": 0.8}
    return obs


def started(**kwargs):
    skill = pg.PerceptionGoTo()
    skill.begin(request(**kwargs))
    return skill


class PerceptionGoTo(unittest.TestCase):
    def test_a_far_box_at_the_centre_drives_forward(self):
        skill = started()
        c = skill.step(observation(0, camera=boxed(CENTRE_BOX, 3.0), bbox=CENTRE_BOX))
        self.assertEqual(c["status"], {"status": "running"})
        self.assertGreater(c["base"][0], 0.0)
        self.assertLessEqual(c["base"][0], pg.MAX_SPEED)
        self.assertLess(abs(c["base"][1]), 0.1)
        # Between frames the remembered point keeps it going.
        c = skill.step(observation(1, base=(0.02, 0.0, 0.0)))
        self.assertGreater(c["base"][0], 0.0)

    def test_it_slows_as_the_box_comes_closer(self):
        far = started().step(observation(0, camera=boxed(CENTRE_BOX, 3.0), bbox=CENTRE_BOX))
        near = started().step(observation(0, camera=boxed(CENTRE_BOX, 1.5), bbox=CENTRE_BOX))
        self.assertLess(near["base"][0], far["base"][0])

    def test_a_near_centred_box_is_done_on_the_second_frame(self):
        skill = started()
        camera = boxed(CENTRE_BOX, 0.7)
        first = skill.step(observation(0, camera=camera, bbox=CENTRE_BOX))
        self.assertEqual(first["status"], {"status": "running"})
        self.assertEqual(first["base"][0], 0.0, "within reach it only turns")
        for tick in (1, 2):
            self.assertEqual(skill.step(observation(tick))["status"], {"status": "running"})
        done = skill.step(observation(3, camera=camera, bbox=CENTRE_BOX))
        self.assertEqual(done["status"], {"status": "done"})
        self.assertEqual(done["base"], [0.0, 0.0])

    def test_a_near_box_off_centre_is_not_done(self):
        skill = started()
        camera = boxed(LEFT_BOX, 0.7)
        for tick in (0, 3, 6):
            c = skill.step(observation(tick, camera=camera, bbox=LEFT_BOX))
            self.assertEqual(c["status"], {"status": "running"})
            self.assertGreater(c["base"][1], 0.0)

    def test_a_box_on_the_left_turns_left(self):
        skill = started()
        c = skill.step(observation(0, camera=boxed(LEFT_BOX, 3.0), bbox=LEFT_BOX))
        self.assertGreater(c["base"][1], 0.0)
        self.assertEqual(c["base"][0], 0.0, "too far off to drive yet")
        right = [W - 1 - LEFT_BOX[2], LEFT_BOX[1], W - 1 - LEFT_BOX[0], LEFT_BOX[3]]
        c = started().step(observation(0, camera=boxed(right, 3.0), bbox=right))
        self.assertLess(c["base"][1], 0.0)

    def test_it_fails_after_a_full_turn_without_a_box(self):
        skill = started()
        yaw, empty = 0.0, frame(lambda x, y: 4.0)
        for tick in range(400):
            camera = empty if tick % 3 == 0 else None
            c = skill.step(observation(tick, base=(0, 0, yaw), camera=camera))
            if c["status"]["status"] != "running":
                break
            self.assertEqual(c["base"], [0.0, pg.SEARCH_TURN])
            yaw = math.atan2(math.sin(yaw + c["base"][1] / 30), math.cos(yaw + c["base"][1] / 30))
        self.assertEqual(c["status"]["status"], "failed")
        self.assertIn("full circle", c["status"]["reason"])
        self.assertAlmostEqual(tick, 2 * math.pi / (pg.SEARCH_TURN / 30), delta=3)

    def test_a_box_restarts_the_turn_count(self):
        skill = started()
        yaw = 0.0
        for tick in range(200):  # most of a turn
            skill.step(observation(tick, base=(0, 0, yaw)))
            yaw += pg.SEARCH_TURN / 30
        c = skill.step(observation(201, base=(0, 0, yaw), camera=boxed(CENTRE_BOX, 3.0),
                                   bbox=CENTRE_BOX))
        self.assertGreater(c["base"][0], 0.0)
        # Lost again: it searches afresh, a full turn before failing.
        for tick in range(202, 202 + pg.LOST_TICKS + 150):
            c = skill.step(observation(tick, base=(0, 0, yaw)))
            self.assertEqual(c["status"], {"status": "running"})
            yaw += c["base"][1] / 30

    def test_an_obstacle_ahead_stops_forward_motion(self):
        skill = started()
        lidar = scan(ahead=0.35)
        c = skill.step(observation(0, camera=boxed(CENTRE_BOX, 3.0), bbox=CENTRE_BOX, lidar=lidar))
        self.assertEqual(c["base"][0], 0.0)
        self.assertNotEqual(c["base"][1], 0.0, "it turns away")
        self.assertEqual(c["status"], {"status": "running"})
        # Something farther than base radius + 0.1 m does not stop it.
        c = started().step(observation(0, camera=boxed(CENTRE_BOX, 3.0), bbox=CENTRE_BOX,
                                       lidar=scan(ahead=0.6)))
        self.assertGreater(c["base"][0], 0.0)

    def test_blocked_for_three_seconds_fails(self):
        skill = started()
        lidar, camera = scan(ahead=0.35), boxed(CENTRE_BOX, 3.0)
        for tick in range(pg.BLOCKED_TICKS + 5):
            c = skill.step(observation(tick, camera=camera if tick % 3 == 0 else None,
                                       bbox=CENTRE_BOX if tick % 3 == 0 else None, lidar=lidar))
            if c["status"]["status"] != "running":
                break
            self.assertEqual(c["base"][0], 0.0)
        self.assertEqual(c["status"]["status"], "failed")
        self.assertIn("blocked", c["status"]["reason"])
        self.assertEqual(tick, pg.BLOCKED_TICKS - 1)

    def test_a_room_is_entered_once_its_floor_is_underfoot_ahead(self):
        skill = started(kind="room")
        far = [40, 70, 119, 100]  # a floor patch beyond a doorway
        c = skill.step(observation(0, camera=boxed(far, 4.0, background=2.0), bbox=far))
        self.assertGreater(c["base"][0], 0.0)
        floor = frame(lambda x, y: 1.25 / (math.sin(CAMERA["pitch_down"])
                                           + (y + 0.5 - CAMERA["cy"]) / CAMERA["fy"]
                                           * math.cos(CAMERA["pitch_down"]))
                      if y >= 65 else 3.0)
        below = [20, 65, 139, H - 1]  # the room's floor reaches the bottom row
        x = 0.0
        for tick in (3, 6):
            c = skill.step(observation(tick, base=(x, 0, 0), camera=floor, bbox=below))
            x += 0.01
        self.assertEqual(skill.phase, "enter")
        ground, distance = skill.enter[2], skill.enter[3]
        self.assertAlmostEqual(ground, 1.04, delta=0.05)  # the bottom row shows ~1 m ahead
        self.assertAlmostEqual(distance, ground + pg.ROOM_ENTER)
        ticks = 0
        while c["status"] == {"status": "running"}:
            self.assertEqual(c["base"], [pg.MAX_SPEED, 0.0])
            x += c["base"][0] / 30
            ticks += 1
            c = skill.step(observation(6 + ticks, base=(x, 0, 0)))
        self.assertEqual(c["status"], {"status": "done"})
        self.assertGreaterEqual(x - 0.01, distance)

    def test_it_needs_the_camera(self):
        from homie_plugin import InvalidRequest
        with self.assertRaises(InvalidRequest):
            pg.PerceptionGoTo().begin(request(camera=None))
        other = request()
        other["action"] = "Pick"
        with self.assertRaises(InvalidRequest):
            pg.PerceptionGoTo().begin(other)

    def test_it_fails_at_the_end_of_the_budget(self):
        c = started(budget=10).step(observation(10))
        self.assertEqual(c["status"]["status"], "failed")


if __name__ == "__main__":
    unittest.main()
