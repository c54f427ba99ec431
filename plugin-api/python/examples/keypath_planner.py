"""A privileged planner following the task's first annotated keypath (the Rust oracle, in Python).

Each round it counts the keypath nodes the history has completed (successful entries matching
the nodes in order, greedily) and issues the next node, so a failed subtask is issued again.
After the last node, or when the task has no keypath, it answers ``[End]``. Its ``Model:`` line
names the first offered model performing the subtask's action (for End, or when none does, the
first model offered). See ``planners/src/oracle.rs``.

Run: ``python3 keypath_planner.py [--framing lines|length]`` (homie starts it for you).
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import ARITY, answer, parse_action, run_planner  # noqa: E402


def parse_bracket(text):
    """Parses ``[Go to, fridge]``-style text into a ``Subtask`` dict, or ``None`` if invalid."""
    start = text.find("[")
    stop = text.find("]", start + 1) if start >= 0 else -1
    if stop < 0:
        return None
    parts = [p.strip().strip("\"'`").strip() for p in text[start + 1:stop].split(",")]
    parts = [p for p in parts if p]
    action = parse_action(parts[0]) if parts else None
    if action is None or len(parts) - 1 != ARITY[action]:
        return None
    subtask = {"action": action}
    subtask.update(zip(("target", "place"), parts[1:]))
    return subtask


def same_name(a, b):
    """Whether two optional names are equal, ignoring case and surrounding space."""
    if a is None or b is None:
        return a is None and b is None
    return a.strip().lower() == b.strip().lower()


def completes(entry, node):
    """Whether history ``entry`` is a successful execution of keypath ``node``."""
    if not entry.get("success"):
        return False
    done = entry.get("subtask") or parse_bracket("[" + entry.get("text", "") + "]")
    return (done is not None and done["action"] == node["action"]
            and same_name(done.get("target"), node.get("target"))
            and same_name(done.get("place"), node.get("place")))


def model_for(models, action):
    """The first model performing ``action``, else the first model, else ``"None"``."""
    for model in models:
        if action in model["actions"]:
            return model["name"]
    return models[0]["name"] if models else "None"


class KeypathPlanner:
    """Follows the first keypath of each trial."""

    def __init__(self):
        self.keypath, self.models = [], []

    def begin_trial(self, start):
        """Takes the trial's first keypath and offered models."""
        self.keypath = start["keypaths"][0] if start.get("keypaths") else []
        self.models = start.get("models") or []

    def progress(self, history):
        """How many keypath nodes ``history`` has completed, matched greedily in order."""
        done = 0
        for entry in history:
            if done >= len(self.keypath):
                break
            if completes(entry, self.keypath[done]):
                done += 1
        return done

    def plan(self, request):
        """The answer for one round."""
        history = request["history"]
        done, total = self.progress(history), len(self.keypath)
        subtask = self.keypath[done] if done < total else {"action": "End"}
        if total == 0:
            analysis = "No keypath is annotated for this task, so I end it."
        elif done >= total:
            analysis = "Every subtask of the annotated keypath is done, so the task is finished."
        elif history and not history[-1]["success"]:
            analysis = ("The last subtask failed; I try subtask %d of %d of the annotated "
                        "keypath again." % (done + 1, total))
        else:
            analysis = "Following the annotated keypath: subtask %d of %d." % (done + 1, total)
        model = model_for(self.models or request.get("models") or [], subtask["action"])
        return answer(subtask, model, analysis)


if __name__ == "__main__":
    planner = KeypathPlanner()
    run_planner(planner.plan, name="py-keypath", privileged=True, begin_trial=planner.begin_trial)
