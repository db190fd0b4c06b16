"""Checks every successful trajectory of a sweep against the reference Fetch meshes.

For each success in a `vgc bench` trials.jsonl: no collision-mesh vertex of any link of the
reference description (../shared/fetch) lies inside any obstacle, and none of its collision
spheres (the head's and the torso's) reaches into one, at any waypoint or at --steps-between
points inside each segment, with forward kinematics from the URDF text
(tests/python/reference.py, independent of vgc). Mesh faces between vertices are not tested.
Prints one line per scene and method.

    python benchmarks/mesh_audit.py runs/paper50/trials.jsonl [--steps-between 4]
"""

import argparse
import collections
import functools
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
import reference  # noqa: E402

FETCH = ROOT.parent / "shared" / "fetch"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("trials", type=Path)
    parser.add_argument("--steps-between", type=int, default=4)
    args = parser.parse_args()
    if not FETCH.is_dir():
        sys.exit(f"the reference description is not at {FETCH}")
    # reference_fk parses the URDF on every call: parse it once.
    reference.ET.parse = functools.lru_cache(maxsize=None)(ET.parse)
    checked, penetrating, first = collections.Counter(), collections.Counter(), {}
    with args.trials.open() as lines:
        for line in lines:
            trial = json.loads(line)
            if not trial["success"]:
                continue
            key = (trial["label"], trial["method"])
            checked[key] += 1
            problems = reference.mesh_penetrations(FETCH, trial, args.steps_between)
            if problems:
                penetrating[key] += 1
                first.setdefault(key, f"trial {trial['trial']}: {problems[0]}")
    for key in sorted(checked):
        found = f"{penetrating[key]} of {checked[key]} successes"
        print(f"{key[0]} {key[1]}: {found} with a vertex or a collision sphere inside an obstacle")
        if key in first:
            print(f"  first: {first[key]}")
    print(f"in all: {sum(penetrating.values())} of {sum(checked.values())}")


if __name__ == "__main__":
    main()
