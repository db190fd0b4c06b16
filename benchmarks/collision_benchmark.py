"""Collision-query cost per configuration for the Fetch arm in MotionBenchMaker table scenes.

For each table_pick problem: the configurations along the straight joint-space line from the
tucked start to the grasp goal (what a planner evaluates). Times come from the batch calls
(one C++ loop per batch, so Python overhead is spread over the batch), repeated; the figure
is the median over repeats of time per configuration.

    python benchmarks/collision_benchmark.py [--problems 20] [--repeats 15]
"""

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import vgc
from vgc.scene_io import load_request

SHARED = Path(__file__).resolve().parents[2] / "shared" / "mbm" / "fetch"


def per_configuration(function, batch, repeats):
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function(batch)
        samples.append((time.perf_counter() - start) / len(batch))
    return statistics.median(samples)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--problems", type=int, default=20)
    parser.add_argument("--waypoints", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    tasks = [t for t in json.loads((SHARED / "tasks.json").read_text()) if t["scenario"] == "table_pick_fetch"]
    rows = []
    for task in tasks[: args.problems]:
        scene = vgc.load_scene(SHARED / task["scene"], SHARED / task["request"])
        request = load_request(SHARED / task["request"], scene.robot)
        goal = scene.start.copy()
        for name, value in request.goal.items():
            goal[scene.robot.jointIndex(name)] = value
        batch = np.linspace(scene.start, goal, args.waypoints)
        model = scene.collision_model
        boolean = per_configuration(model.inCollisionBatch, batch, args.repeats)
        distances = per_configuration(lambda b, m=model: m.signedDistancesBatch(b, 0.05, True), batch, args.repeats)
        pairs = np.mean([len(d) for d in model.signedDistancesBatch(batch, 0.05, True)])
        rows.append((boolean, distances, pairs))
    boolean, distances, pairs = (np.array(column) for column in zip(*rows, strict=True))
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()} {platform.release()}")
    print(f"{len(rows)} table_pick problems x {args.waypoints} configurations, {args.repeats} repeats")
    print(f"boolean check:                    median {np.median(boolean) * 1e6:6.2f} us per configuration")
    print(
        f"signed distances (5 cm) + grads:  median {np.median(distances) * 1e6:6.2f} us per configuration "
        f"({np.mean(pairs):.1f} pairs within the cutoff on average)"
    )


if __name__ == "__main__":
    main()
