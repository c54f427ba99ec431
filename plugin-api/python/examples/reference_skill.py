"""What the benchmark's simple reference skills share (``centroid_pick_skill.py``,
``drop_put_skill.py``, ``straight_pull_skill.py``): the budget and observation checks of each
tick, and telling when joints sent straight to a goal have got there.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import command  # noqa: E402
from pick_skill import finite, joint_distance  # noqa: E402

ARRIVED = 0.02  # rad (or m for the torso): joints this close to their goal have arrived
SETTLED_TICKS = 10  # ticks without joint motion that also count as arrived
STILL = 1e-4  # joint distance between two ticks below which the arm has not moved


class JointWatch:
    """The arm's joints over one attempt of ``budget`` ticks."""

    def __init__(self, budget):
        self.budget, self.base, self.q = budget, None, None
        self.last, self.still = None, 0

    def observe(self, obs):
        """Takes the observation's base pose and joints (``self.base``, ``self.q``) and counts
        the ticks the joints have not moved; a failed command instead when the budget is spent
        or they are not finite numbers, else ``None``."""
        if obs["tick"] >= self.budget:
            return command(status="failed", reason="no result within the budget")
        self.base, self.q = tuple(obs["base"]), tuple(obs["arm"])
        if not (finite(*self.base) and finite(*self.q)):
            return command(status="failed", reason="invalid observation")
        moved = self.last is None or joint_distance(self.q, self.last) >= STILL
        self.still = 0 if moved else self.still + 1
        self.last = self.q
        return None

    def arrived(self, goal):
        """At the goal, or stopped short of it (a joint tracking error or a blocked arm)."""
        return joint_distance(self.q, goal) < ARRIVED or self.still >= SETTLED_TICKS

    def restart(self):
        """Counts the ticks without motion afresh (a new move begins)."""
        self.still = 0
