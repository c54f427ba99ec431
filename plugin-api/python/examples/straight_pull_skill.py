"""A deliberately simple reference ``Open`` and ``Close``: move the handle in a straight line.

No stance choice, no following of a door's arc, no base motion: from wherever the base stands it
moves the joints straight to the handle (the gripper level), closes the gripper on it, and then
drags the grasp point along the front's direction (``JointInfo.front``: out to open, in to
close) at ``SPEED``, solving the arm's inverse kinematics each tick, until the joint is past its
threshold by ``MARGIN`` (or the line is twice the handle's travel long); then it lets go. A drawer slides that way; a door's handle
leaves the line at once. It is the floor a real policy has to clear: ``homie skills bench``
compares them (docs/skills.md). The kinematics come from ``pick_skill.py`` beside it.

Run: ``python3 straight_pull_skill.py [--framing lines|length]`` (homie starts it for you).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import command, run_skill  # noqa: E402
from pick_skill import Arm, arm_cmd, dist2, finite, solve, solve_near, world_to_base  # noqa: E402
from reference_skill import JointWatch  # noqa: E402

SPEED = 0.15  # m/s of the grasp point along the line
MARGIN = {"prismatic": 0.03, "revolute": 0.08}  # m or rad past the threshold before letting go
CLOSE_TICKS = 10  # ticks the gripper gets to close on the handle (the magic grasp)
RELEASE_TICKS = 5  # ticks the gripper gets to open at the end
DT = 1.0 / 30.0


def close_ticks(request):
    """Ticks the gripper gets to close on the handle: ``CLOSE_TICKS``, or with the physical
    grasp as long as the fingers take to close from wide open, and a little more."""
    if request.get("grasp") != "physical":
        return CLOSE_TICKS
    gripper = request["robot"].get("gripper") or {"max_opening": 0.16, "speed": 0.2}
    return math.ceil(gripper["max_opening"] / 2.0 / gripper["speed"] / DT) + 6


def travel(joint, goal):
    """How far the handle moves from the joint's position to ``goal``: along the slide for a
    drawer, along the handle's circle for a door."""
    turn = abs(goal - joint["position"])
    if joint["kind"] == "prismatic":
        return turn
    radius = dist2(joint["anchor"][:2], joint["handle"][:2])
    return radius * turn


class StraightPull:
    """Phases: ``reach`` the handle, ``grasp``, ``drag``, ``release``."""

    def begin(self, request):
        """Starts an attempt on the requested door or drawer."""
        action = request.get("action")
        if action not in ("Open", "Close"):
            raise ValueError("straight-pull only opens and closes")
        joint = request["target"].get("joint")
        front = joint and joint.get("front")
        if not front or not finite(*front, *joint["handle"], joint["position"]):
            raise ValueError("straight-pull needs a joint with a front (API 0.6)")
        sign = 1.0 if action == "Open" else -1.0
        margin = MARGIN.get(joint["kind"], 0.0)
        threshold = joint["open_threshold"] if action == "Open" else joint["closed_threshold"]
        # Past the threshold when sign * (position - goal) >= 0.
        self.sign, self.goal_position = sign, threshold + sign * margin
        self.direction = (sign * front[0], sign * front[1])
        self.distance = 2.0 * travel(joint, self.goal_position)
        self.arm = Arm(request["robot"]["arm"])
        self.joints = JointWatch(request["budget_ticks"])
        self.close_ticks = close_ticks(request)
        self.phase, self.goal, self.ticks, self.start = "reach", None, 0, None

    def end(self):
        """Ends the attempt."""
        self.phase = None

    def step(self, obs):
        """One tick of the current phase."""
        failure = self.joints.observe(obs)
        if failure:
            return failure
        base, q = self.joints.base, self.joints.q
        handle = obs["target"].get("handle")
        if handle is None or not finite(*handle):
            return command(status="failed", reason="invalid observation")
        if self.phase == "reach":
            return self._reach(base, handle)
        if self.phase == "grasp":
            self.ticks += 1
            if self.ticks >= self.close_ticks:
                if not obs["gripper"].get("handle"):
                    return command(status="failed", reason="the gripper missed the handle")
                self.phase, self.ticks, self.start = "drag", 0, tuple(obs["grasp_point"])
            return arm_cmd(self.goal, gripper="close")
        if self.phase == "drag":
            position = obs["target"].get("joint_position")
            if position is not None and self.sign * (position - self.goal_position) >= 0.0:
                self.phase, self.ticks = "release", 0
                return arm_cmd(q, gripper="open")
            return self._drag(base, q)
        self.ticks += 1
        if self.ticks >= RELEASE_TICKS:
            return command(status="done")
        return arm_cmd(q, gripper="open")

    def _reach(self, base, handle):
        """Joints straight to the handle, then the grasp."""
        if self.goal is None:
            self.goal = solve(self.arm, world_to_base(base, tuple(handle)), 0.0)
            if self.goal is None:
                return command(status="failed", reason="the handle is out of reach")
        if self.joints.arrived(self.goal):
            self.phase, self.ticks = "grasp", 0
        return arm_cmd(self.goal, gripper="open")

    def _drag(self, base, q):
        """The grasp point along the line, a tick's worth further each tick."""
        self.ticks += 1
        s = min(SPEED * DT * self.ticks, self.distance)
        point = (self.start[0] + self.direction[0] * s, self.start[1] + self.direction[1] * s,
                 self.start[2])
        goal = solve_near(self.arm, world_to_base(base, point), 0.0, q[0], q)
        if goal is None:
            return command(status="failed", reason="the line leaves the arm's reach")
        if s >= self.distance and self.joints.arrived(goal):
            return command(status="failed", reason="the end of the line, the joint short of it")
        return arm_cmd(goal, gripper="close")


if __name__ == "__main__":
    run_skill(StraightPull(), name="straight-pull", actions=["Open", "Close"])
