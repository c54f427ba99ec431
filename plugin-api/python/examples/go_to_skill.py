"""A minimal ``Go to`` skill: turn toward the target, then drive at it (no obstacle avoidance).

Each tick it computes the bearing of the target's centre from the base pose and answers a
proportional command: turn in place while the heading error is large, drive forward once roughly
facing it. It reports ``done`` within ``REACHED`` m of the target's position and ``failed`` once
the attempt's ``budget_ticks`` are used up. The host clamps commands and judges success itself.

Run: ``python3 go_to_skill.py [--framing lines|length]`` (homie starts it for you).
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import command, run_skill  # noqa: E402

REACHED = 1.0  # m from the target's centre
TURN_GAIN = 2.0  # rad/s per rad of heading error
DRIVE_GAIN = 0.8  # m/s per m of distance
FACING = 0.3  # rad: drive only when the heading error is below this


def clamp(value, limit):
    """``value`` limited to ``[-limit, limit]``."""
    return max(-limit, min(limit, value))


class GoToSkill:
    """Proportional go-to controller."""

    def begin(self, request):
        """Remembers the robot's speed limits and the tick budget of this attempt."""
        robot = request["robot"]
        self.max_v, self.max_w = robot["max_linear_velocity"], robot["max_angular_velocity"]
        self.budget = request["budget_ticks"]

    def step(self, observation):
        """One tick: done, failed, or a (v, omega) command toward the target."""
        x, y, yaw = observation["base"]
        tx, ty, _ = observation["target"]["position"]
        distance = math.hypot(tx - x, ty - y)
        if distance <= REACHED:
            return command(status="done")
        if observation["tick"] >= self.budget:
            return command(status="failed", reason="target not reached within the time budget")
        error = math.atan2(ty - y, tx - x) - yaw
        error = math.atan2(math.sin(error), math.cos(error))  # wrap to [-pi, pi]
        w = clamp(TURN_GAIN * error, self.max_w)
        v = clamp(DRIVE_GAIN * (distance - REACHED) + 0.1, self.max_v) if abs(error) < FACING else 0.0
        return command(base=(v, w))


if __name__ == "__main__":
    run_skill(GoToSkill(), name="py-go-to", actions=["Go to"])
