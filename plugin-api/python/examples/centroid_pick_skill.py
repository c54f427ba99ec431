"""A deliberately simple reference ``Pick``: grasp the object at its centroid.

No grasp planning, no approach direction, no base motion: from wherever the base stands it solves
the arm's inverse kinematics for the object's centre with the gripper level, moves the joints
straight there (the host holds them to their speed limits), closes the gripper and lifts the
grasp point 0.15 m. It is the floor a real pick policy has to clear: ``homie skills bench``
compares them (docs/skills.md). The kinematics come from ``pick_skill.py`` beside it.

With ``--perception`` it also takes the perception observation (no target pose): it asks for the
head camera (160 × 120, a frame every 3 ticks), waits for the first frame in which the detector
boxes the target, and takes as the centroid the point seen at the box's centre, pushed 3 cm
further along the line of sight (into the object, whose front face is what the camera sees). It
neither turns to look for a target out of view nor checks that the box is the target's.

Run: ``python3 centroid_pick_skill.py [--perception] [--framing lines|length]`` (homie starts it
for you).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import back_project, command, depth_at, detection_center, run_skill  # noqa: E402
from pick_skill import Arm, arm_cmd, solve, world_to_base  # noqa: E402
from reference_skill import JointWatch  # noqa: E402

LIFT = 0.15  # m the grasp point rises after closing
CLOSE_TICKS = 15  # ticks the gripper gets to close
CAMERA = {"width": 160, "height": 120, "every_ticks": 3}  # asked for with --perception
BEHIND_FACE = 0.03  # m the centroid is taken behind the face seen at the box's centre


class CentroidPick:
    """Phases: ``reach`` the centroid, ``close``, ``lift``."""

    def begin(self, request):
        """Starts an attempt on the requested object."""
        if request.get("action") != "Pick":
            raise ValueError("centroid-pick only picks")
        self.arm = Arm(request["robot"]["arm"])
        self.joints = JointWatch(request["budget_ticks"])
        self.phase, self.goal, self.ticks = "reach", None, 0
        self.camera = request.get("camera")
        self.perceives = request.get("observation") == "perception"

    def end(self):
        """Ends the attempt."""
        self.phase = None

    def step(self, obs):
        """One tick of the current phase."""
        failure = self.joints.observe(obs)
        if failure:
            return failure
        if self.goal is None:
            centre = self.centre(obs)
            if centre is None:
                return command()  # no box yet: wait for the next frame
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

    def centre(self, obs):
        """The object's centre in the base frame: the privileged target's, or under perception
        the point seen at the centre of the detector's box, ``BEHIND_FACE`` further along the
        line of sight (``None`` until a frame has one)."""
        if not self.perceives:
            return world_to_base(self.joints.base, tuple(obs["target"]["position"]))
        frame, detection = obs.get("camera"), obs.get("detection")
        if frame is None or detection is None or self.camera is None:
            return None
        u, v = detection_center(detection)
        depth = depth_at(frame, int(u), int(v))
        if not depth:
            return None
        seen = back_project(self.camera, u, v, depth)
        eye = self.camera["mount"]
        ray = [seen[k] - eye[k] for k in range(3)]
        length = math.sqrt(sum(c * c for c in ray)) or 1.0
        return tuple(seen[k] + ray[k] / length * BEHIND_FACE for k in range(3))


if __name__ == "__main__":
    if "--perception" in sys.argv[1:]:
        run_skill(CentroidPick(), name="centroid-pick", actions=["Pick"], perception=True,
                  camera=CAMERA, profiles=["emmoe", "realistic", "perception"])
    else:
        run_skill(CentroidPick(), name="centroid-pick", actions=["Pick"])
