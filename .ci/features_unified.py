"""Fails when a dev-dependency changes the features of a crate that non-dev builds use.

`cargo doc --workspace` resolves no dev-dependencies, clippy and the tests do; wherever their
feature sets differ, cargo builds a crate twice and rebuilds everything above it. The
`homie-workspace-hack` package turns those features on for every build; this check lists what
it misses (add those features there).
"""

import collections
import re
import subprocess
import sys


def features(edges):
    """Every (package, version) -> the feature sets it is built with, for these edge kinds."""
    out = subprocess.run(
        ["cargo", "tree", "--workspace", "--locked", "--target", "all", "-e", edges,
         "-f", "{p} [{f}]", "--prefix", "none"],
        check=True, capture_output=True, text=True).stdout
    sets = collections.defaultdict(set)
    for line in out.splitlines():
        match = re.match(r"(\S+) (v\S+)(?: \([^)]*\))? \[(.*)\]", line.strip())
        if match and not match.group(1).startswith("homie"):
            sets[match.group(1), match.group(2)].add(match.group(3))
    return sets


normal = features("normal,build")
dev = features("normal,build,dev")
missing = [(package, sorted(normal[package]), sorted(dev[package]))
           for package in sorted(normal) if not normal[package] <= dev[package]]
for (name, version), without, with_dev in missing:
    print(f"{name} {version}: features {without} without dev-dependencies, {with_dev} with them")
sys.exit(1 if missing else 0)
