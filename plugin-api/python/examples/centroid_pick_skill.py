"""A deliberately simple reference ``Pick``: grasp the object at its centroid.

No grasp planning, no approach direction, no base motion: from wherever the base stands it solves
the arm's inverse kinematics for the object's centre with the gripper level, moves the joints
straight there (the host holds them to their speed limits), closes the gripper and lifts the
grasp point 0.15 m. It is the floor a real pick policy has to clear: ``homie skills bench``
compares them (docs/skills.md). The kinematics come from ``pick_skill.py`` beside it.

Run: ``python3 centroid_pick_skill.py [--framing lines|length]`` (homie starts it for you).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import command, run_skill  # noqa: E402
from pick_skill import Arm, arm_cmd, solve, world_to_base  # noqa: E402
from reference_skill import JointWatch  # noqa: E402

LIFT = 0.15  # m the grasp point rises after closing
CLOSE_TICKS = 15  # ticks the gripper gets to close


class CentroidPick:
    """Phases: ``reach`` the centroid, ``close``, ``lift``."""

    def begin(self, request):
        """Starts an attempt on the requested object."""
        if request.get("action") != "Pick":
            raise ValueError("centroid-pick only picks")
        self.arm = Arm(request["robot"]["arm"])
        self.joints = JointWatch(request["budget_ticks"])
        self.phase, self.goal, self.ticks = "reach", None, 0

    def end(self):
        """Ends the attempt."""
        self.phase = None

    def step(self, obs):
        """One tick of the current phase."""
        failure = self.joints.observe(obs)
        if failure:
            return failure
        base = self.joints.base
        if self.goal is None:
            centre = world_to_base(base, tuple(obs["target"]["position"]))
            self.goal = solve(self.arm, centre, 0.0)
            lifted = (centre[0], centre[1], centre[2] + LIFT)
            self.lifted = solve(self.arm, lifted, 0.0) if self.goal else None
            if self.goal is None or self.lifted is None:
                return command(status="failed", reason="the centroid is out of reach")
        if self.phase == "reach":
            if self.joints.arrived(self.goal):
                self.phase = "close"
                self.joints.restart()
            return arm_cmd(self.goal, gripper="open")
        if self.phase == "close":
            self.ticks += 1
            if self.ticks >= CLOSE_TICKS:
                self.phase = "lift"
                self.joints.restart()
            return arm_cmd(self.goal, gripper="close")
        if self.joints.arrived(self.lifted):
            return command(status="done")
        return arm_cmd(self.lifted)


if __name__ == "__main__":
    run_skill(CentroidPick(), name="centroid-pick", actions=["Pick"])
