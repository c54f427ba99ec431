"""A deliberately simple reference ``Put``: let go of the object above the place's middle.

No free-spot search, no look at what already stands there, no base motion, no lowering onto the
surface: from wherever the base stands it solves the arm's inverse kinematics for a grasp point
``DROP`` m plus the object's height above the middle of the first of the place's surfaces it can
reach (the gripper pointing down, else level), moves the joints straight there (the host holds
them to their speed limits), opens the gripper and waits for the object to come down. It is the
floor a real put policy has to clear: ``homie skills bench`` compares them (docs/skills.md). The
kinematics come from ``pick_skill.py`` beside it.

Run: ``python3 drop_put_skill.py [--framing lines|length]`` (homie starts it for you).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import command, run_skill  # noqa: E402
from pick_skill import Arm, arm_cmd, finite, solve, world_to_base  # noqa: E402
from reference_skill import JointWatch  # noqa: E402

DROP = 0.10  # m between the surface and the grasp point, over the object's height
RELEASE_TICKS = 30  # ticks the open gripper waits for the object to fall and settle
PITCHES = (-math.pi / 2.0, 0.0)  # gripper pointing down, else level


class DropPut:
    """Phases: ``reach`` the release pose, ``release``."""

    def begin(self, request):
        """Starts an attempt on the requested object and place."""
        if request.get("action") != "Put":
            raise ValueError("drop-put only puts")
        place = request.get("place") or {}
        self.surfaces = [s["center"] for s in place.get("surfaces") or []]
        if not self.surfaces or not all(finite(*c) for c in self.surfaces):
            raise ValueError("drop-put needs a place with finite surfaces")
        self.arm = Arm(request["robot"]["arm"])
        self.height = 2.0 * request["target"]["half_extents"][2]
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
        if self.goal is None:
            self.goal = self._release_pose(self.joints.base)
            if self.goal is None:
                return command(status="failed", reason="no surface of the place is within reach")
        if self.phase == "reach":
            if self.joints.arrived(self.goal):
                self.phase = "release"
            return arm_cmd(self.goal)
        self.ticks += 1
        if self.ticks >= RELEASE_TICKS:
            return command(status="done")
        return arm_cmd(self.goal, gripper="open")

    def _release_pose(self, base):
        """Joints for the grasp point above the first surface's middle the arm reaches."""
        for centre in self.surfaces:
            above = (centre[0], centre[1], centre[2] + self.height + DROP)
            local = world_to_base(base, above)
            for pitch in PITCHES:
                q = solve(self.arm, local, pitch)
                if q is not None:
                    return q
        return None


if __name__ == "__main__":
    run_skill(DropPut(), name="drop-put", actions=["Put"])
