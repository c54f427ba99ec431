"""Fails when the dev-dependencies change how a crate that non-dev builds use is built.

`cargo doc --workspace` resolves no dev-dependencies, clippy and the tests do; wherever the two
resolve a crate differently, cargo builds it twice and rebuilds everything above it. Two ways
that happens:

- a dev-dependency turns on more features of a shared crate;
- a dev-dependency uses as an ordinary dependency a crate with a build script that the other
  builds use only inside proc macros or build scripts: its build script's run is then built
  with the target's debug setting in one and with the build scripts' own in the other.

The `homie-workspace-hack` package turns those features on, and depends on those crates, for
every build; this check lists what it misses (add those there).
"""

import collections
import json
import re
import subprocess
import sys


def cargo(*args):
    """The standard output of a cargo command."""
    return subprocess.run(["cargo", *args], check=True, capture_output=True, text=True).stdout


def tree(edges, fmt):
    """The lines of `cargo tree` over the workspace, for these edge kinds and format."""
    return cargo("tree", "--workspace", "--locked", "--target", "all", "-e", edges,
                 "-f", fmt, "--prefix", "none").splitlines()


def features(edges):
    """Every (package, version) -> the feature sets it is built with, for these edge kinds."""
    sets = collections.defaultdict(set)
    for line in tree(edges, "{p} [{f}]"):
        match = re.match(r"(\S+) (v\S+)(?: \([^)]*\))? \[(.*)\]", line.strip())
        if match and not match.group(1).startswith("homie"):
            sets[match.group(1), match.group(2)].add(match.group(3))
    return sets


def packages(edges):
    """Every (package, version) reached along these edge kinds."""
    found = set()
    for line in tree(edges, "{p}"):
        match = re.match(r"(\S+) (v\S+)", line.strip())
        if match:
            found.add((match.group(1), match.group(2)))
    return found


normal = features("normal,build")
dev = features("normal,build,dev")
problems = [f"{name} {version}: features {sorted(normal[name, version])} without "
            f"dev-dependencies, {sorted(dev[name, version])} with them"
            for name, version in sorted(normal)
            if not normal[name, version] <= dev[name, version]]

metadata = json.loads(cargo("metadata", "--locked", "--format-version", "1"))
scripted = {(p["name"], "v" + p["version"]) for p in metadata["packages"]
            if any("custom-build" in t["kind"] for t in p["targets"])}
ordinary = packages("normal,no-proc-macro")
ordinary_dev = packages("normal,dev,no-proc-macro")
problems += [f"{name} {version}: an ordinary dependency only with dev-dependencies, and it has "
             f"a build script"
             for name, version in sorted((ordinary_dev - ordinary) & scripted & set(normal))]

for problem in problems:
    print(problem)
sys.exit(1 if problems else 0)
