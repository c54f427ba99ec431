"""A deliberately simple reference ``Go to`` under the perception observation: find the target
in the head camera and drive at it (no map, no exploration).

It declares ``perception`` and asks for a 160 × 120 camera frame every 3 ticks, and uses only what
that observation gives: the images, the detector's box, the lidar and odometry (never a target
pose, which perception zeroes anyway). It is the benchmark's reference perception navigation:
the floor a real perception policy has to clear.

- Search: with no box in sight it turns in place (``SEARCH_TURN`` rad/s, counter-clockwise at
  first) and fails once it has turned a full 2π since the last box.
- Approach: each box is back-projected through the camera model: the bearing of its centre, and
  its distance, the horizontal distance from the base of the median depth over the box's bottom
  quarter (central half of its columns), the target's nearest visible part. Both become a point
  in the odometry frame, so the ticks between frames (and a few frames the detector misses) steer
  at it too. It turns the box centre towards the image centre and drives forward, up to
  ``MAX_SPEED`` and slower as the distance shrinks, only while roughly facing it (and, within
  ``REACHED``, only turns). Lost for ``LOST_TICKS`` ticks, it searches again, turning the way the
  target was last.
- Done, for an object or furniture: on ``CONFIRM_FRAMES`` frames in a row the distance is at most
  ``REACHED`` m and the box centre within ``CENTRED`` of the image width of the image centre (the
  host wants the base within 1 m of the footprint, facing it). A room's box is its floor, whose
  middle never comes that close to a camera looking down at 15° from 1.25 m: once the room's floor
  is the nearest ground in view straight ahead (its box spans the image centre column and reaches
  the bottom row), it drives straight on, by odometry, that ground's distance plus
  ``ROOM_ENTER`` m, and reports done (the host wants the base inside the room).
- Obstacles: forward motion stops while the lidar sees something nearer than the base radius plus
  ``CLEARANCE`` within ``AHEAD`` rad of the heading; it turns away (towards the side with more
  room) instead, and fails once blocked for ``BLOCKED_TICKS`` ticks (3 s) without driving forward
  in between.
- It also fails when the attempt's ``budget_ticks`` are used up. The host clamps commands and
  judges success itself.

Run: ``python3 perception_go_to_skill.py [--framing lines|length]`` (homie starts it for you).
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import (  # noqa: E402
    InvalidRequest, back_project, command, decode_depth, detection_center, run_skill,
)

CAMERA = {"width": 160, "height": 120, "every_ticks": 3}
CONTROL_HZ = 30  # control ticks a second
SEARCH_TURN = 0.8  # rad/s while searching
MAX_SPEED = 0.5  # m/s
MIN_SPEED = 0.1  # m/s while approaching at all
SLOW_GAIN = 0.5  # m/s per m of distance still to go
TURN_GAIN = 1.5  # rad/s per rad of bearing error
MAX_TURN = 1.0  # rad/s
FACING = 0.35  # rad: drive forward only with a bearing error below this
REACHED = 0.8  # m: horizontal distance from the base at which an object or furniture is reached
CENTRED = 0.08  # of the image width: how far off the image centre the box centre may be when done
CONFIRM_FRAMES = 2  # frames in a row that must agree the target is reached (false boxes happen)
LOST_TICKS = 45  # ticks after the last box that the remembered point still guides the approach
ROOM_ENTER = 0.8  # m driven past a room's nearest visible floor
BOTTOM_ROWS = 2  # a box ending this near the image's bottom edge reaches it
CLEARANCE = 0.1  # m beyond the base radius the lidar must see free ahead
AHEAD = 0.4  # rad each side of the heading the lidar guard looks
BLOCKED_TICKS = 3 * CONTROL_HZ  # ticks blocked, with no forward drive between, before giving up


def clamp(value, limit):
    """``value`` limited to ``[-limit, limit]``."""
    return max(-limit, min(limit, value))


def wrap(angle):
    """``angle`` wrapped to ``[-pi, pi]``."""
    return math.atan2(math.sin(angle), math.cos(angle))


def median(values):
    """The median of a non-empty list."""
    values = sorted(values)
    middle = len(values) // 2
    return values[middle] if len(values) % 2 else (values[middle - 1] + values[middle]) / 2.0


def box_depth(depth, width, bbox):
    """``(depth, row)``: the median non-zero depth over the central half of the box's columns in
    its bottom quarter of rows, and the pixel row (``v``) of that band's middle; over the whole
    box when that band sees nothing; ``(None, None)`` when the box sees nothing at all."""
    x0, y0, x1, y1 = bbox
    w, h = x1 - x0 + 1, y1 - y0 + 1
    band = max(1, h // 4)
    for cols, rows in ((range(x0 + w // 4, x1 - w // 4 + 1), range(y1 - band + 1, y1 + 1)),
                       (range(x0, x1 + 1), range(y0, y1 + 1))):
        values = [depth[y * width + x] for y in rows for x in cols]
        values = [d for d in values if d > 0.0 and math.isfinite(d)]
        if values:
            return median(values), (rows.start + rows.stop) / 2.0
    return None, None


def lidar_guard(lidar, radius):
    """``(blocked, turn)``: whether something is within ``radius`` of the base centre within
    ``AHEAD`` of the heading, and the turning direction with more room (+1 left, -1 right)."""
    blocked, left, right = False, math.inf, math.inf
    for i, r in enumerate(lidar.get("ranges") or []):
        if r is None or not math.isfinite(r) or r < 0.0:
            continue
        angle = wrap(lidar["angle_min"] + i * lidar["angle_increment"])
        if abs(angle) <= AHEAD and r < radius:
            blocked = True
        if 0.0 < angle <= math.pi / 2:
            left = min(left, r)
        elif -math.pi / 2 <= angle < 0.0:
            right = min(right, r)
    return blocked, (1.0 if left >= right else -1.0)


class PerceptionGoTo:
    """Phases: ``search`` (turn until a box), ``approach`` (steer at it), ``enter`` (a room:
    straight on by odometry)."""

    def begin(self, request):
        """Starts an attempt; needs the granted camera model."""
        if request.get("action") != "Go to":
            raise InvalidRequest("perception-go-to only goes to targets")
        self.camera = request.get("camera")
        if not self.camera:
            raise InvalidRequest("perception-go-to needs the head camera (a host of API 0.4)")
        robot = request["robot"]
        self.max_v = min(MAX_SPEED, robot.get("max_linear_velocity", MAX_SPEED))
        self.max_w = min(MAX_TURN, robot.get("max_angular_velocity", MAX_TURN))
        self.radius = robot.get("base_radius", 0.3) + CLEARANCE
        self.room = request["target"].get("kind") == "room"
        self.budget = request["budget_ticks"]
        self.phase = "search"
        self.turned, self.last_yaw = 0.0, None  # searching: rad turned since the last box
        self.goal, self.seen_tick = None, None  # odometry-frame point of the last box, its tick
        self.search_turn = 1.0  # +1: search counter-clockwise, -1: clockwise
        self.close_frames = 0  # frames in a row that found the target reached
        self.blocked = 0  # ticks blocked by the lidar guard since it last drove forward
        self.enter = None  # room: (start x, start y, distance to its floor, distance to drive)

    def end(self):
        """Ends the attempt."""
        self.phase = None

    def step(self, obs):
        """One tick: a (v, omega) command, ``done`` or ``failed``."""
        if obs["tick"] >= self.budget:
            return command(status="failed", reason="target not reached within the time budget")
        x, y, yaw = obs["base"]
        if self.last_yaw is not None and self.phase == "search":
            self.turned += abs(wrap(yaw - self.last_yaw))
        self.last_yaw = yaw
        if self.phase == "enter":
            return self._enter(obs)
        if obs.get("camera") is not None:
            finished = self._look(obs)
            if finished is not None:
                return finished
        if self.goal is not None and obs["tick"] - self.seen_tick > LOST_TICKS:
            self.goal, self.phase, self.turned = None, "search", 0.0
        if self.goal is None:
            if self.turned >= 2 * math.pi:
                return command(status="failed",
                               reason="turned a full circle without detecting the target")
            return command(base=(0.0, self.search_turn * SEARCH_TURN))
        gx, gy = self.goal
        distance = math.hypot(gx - x, gy - y)
        error = wrap(math.atan2(gy - y, gx - x) - yaw)
        self.search_turn = 1.0 if error >= 0.0 else -1.0  # lost: search where it was going
        w = clamp(TURN_GAIN * error, self.max_w)
        v = 0.0
        if abs(error) < FACING and (self.room or distance > REACHED):  # near: only turn
            v = min(self.max_v, max(MIN_SPEED, SLOW_GAIN * (distance - REACHED)))
        return self._guarded(obs, v, w)

    def _look(self, obs):
        """Takes in a frame and its box: remembers the box's point in the odometry frame; a
        finishing command when the target is reached (or a room's entry starts), else ``None``."""
        detection = obs.get("detection")
        if not detection:
            self.close_frames = 0
            return None
        frame, camera = obs["camera"], self.camera
        width, height = int(frame["width"]), int(frame["height"])
        depth = decode_depth(frame)
        bbox = [int(c) for c in detection["bbox"]]
        u, _ = detection_center(detection)
        near, row = box_depth(depth, width, bbox)
        if near is None:  # the box sees nothing within range: somewhere beyond max_depth
            near, row = camera.get("max_depth", 8.0), camera["cy"]
        px, py, _ = back_project(camera, u, row, near)  # base frame
        distance = math.hypot(px, py)
        x, y, yaw = obs["base"]
        c, s = math.cos(yaw), math.sin(yaw)
        self.goal = (x + c * px - s * py, y + s * px + c * py)
        self.seen_tick, self.phase, self.turned = obs["tick"], "approach", 0.0
        if self.room:
            reached = (bbox[0] <= camera["cx"] <= bbox[2] + 1
                       and bbox[3] >= height - BOTTOM_ROWS)
        else:
            reached = distance <= REACHED and abs(u - camera["cx"]) <= CENTRED * width
        self.close_frames = self.close_frames + 1 if reached else 0
        if self.close_frames < CONFIRM_FRAMES:
            return None
        if not self.room:
            return command(status="done")
        ground = self._nearest_ground(depth, width, height)
        self.phase, self.blocked = "enter", 0
        self.enter = (x, y, ground, ground + ROOM_ENTER)
        return self._enter(obs)

    def _nearest_ground(self, depth, width, height):
        """Horizontal distance from the base of what the bottom row shows at the image centre
        (the nearest ground in view straight ahead), m."""
        camera = self.camera
        u = int(camera["cx"])
        seen = [depth[(height - 1) * width + c] for c in range(max(0, u - 2), min(width, u + 3))]
        seen = [d for d in seen if d > 0.0 and math.isfinite(d)]
        if not seen:
            return 1.0
        px, py, _ = back_project(camera, u + 0.5, height - 0.5, median(seen))
        return math.hypot(px, py)

    def _enter(self, obs):
        """A room: straight on until the planned distance is driven (or, blocked, once on the
        floor it saw), then done."""
        sx, sy, ground, distance = self.enter
        x, y, _ = obs["base"]
        driven = math.hypot(x - sx, y - sy)
        if driven >= distance:
            return command(status="done")
        blocked, _ = lidar_guard(obs["lidar"], self.radius)
        if blocked:
            if driven >= ground:  # on the room's floor already: as far in as it goes
                return command(status="done")
            self.blocked += 1
            if self.blocked >= BLOCKED_TICKS:
                return command(status="failed", reason="blocked for 3 s while entering the room")
            return command(base=(0.0, 0.0))
        self.blocked = 0
        return command(base=(self.max_v, 0.0))

    def _guarded(self, obs, v, w):
        """``(v, w)`` unless the lidar sees something close ahead: then turn away, and fail once
        blocked for ``BLOCKED_TICKS`` ticks without driving forward in between."""
        blocked, away = lidar_guard(obs["lidar"], self.radius)
        if not blocked or v <= 0.0:
            if v > 0.0:
                self.blocked = 0
            return command(base=(v, w))
        self.blocked += 1  # wanted to drive but may not
        if self.blocked >= BLOCKED_TICKS:
            return command(status="failed", reason="blocked by an obstacle ahead for 3 s")
        return command(base=(0.0, away * self.max_w))


if __name__ == "__main__":
    run_skill(PerceptionGoTo(), name="perception-go-to", actions=["Go to"], perception=True,
              camera=CAMERA)
