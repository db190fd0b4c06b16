"""Planning time of our method on the paper's four scenes, one query at a time on this machine.

For each scene and seed, the query runs once per configuration, the configurations interleaved so
that they share the machine's state: the paper's loop with one TrajOpt thread (the defaults), the
same loop with --workers threads (the same answers: the outer iterations that cannot affect each
other run side by side, and the refinements behind them), and at least --workers grasps per
commitment check (`batch`, beyond the paper: other answers). Prints one table of success, mean
cost and median time per configuration, and each configuration's median time against the defaults'.

    python benchmarks/planner_benchmark.py [--seeds 20] [--workers 2]
"""

import argparse
import platform
import statistics
import time

import numpy as np
import vgc
from vgc.planner import PlannerOptions, plan

SCENES = ("box_shelf", "box_table", "cylinder_1", "cylinder_2")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    configurations = {
        "paper loop, 1 thread": PlannerOptions(),
        f"paper loop, {args.workers} threads": PlannerOptions(workers=args.workers),
        f"batches of {args.workers}, {args.workers} threads": PlannerOptions(batch=args.workers, workers=args.workers),
    }
    started = time.perf_counter()
    print(f"{platform.node()} {platform.processor() or platform.machine()}, vgc {vgc.__version__}, {args.seeds} seeds")
    print("| scene | configuration | success | mean cost | median time (s) | median time / 1 thread's |")
    print("|---|---|---|---|---|---|")
    for name in SCENES:
        scene = vgc.load_scene(name)
        results = {label: [] for label in configurations}
        for seed in range(args.seeds):
            for label, options in configurations.items():
                results[label].append(plan(scene, method="ours", seed=seed, options=options))
        baseline = statistics.median(r.planning_time_s for r in results["paper loop, 1 thread"])
        for label, runs in results.items():
            successes = [r for r in runs if r.success]
            cost = np.mean([r.cost for r in successes]) if successes else float("nan")
            median = statistics.median(r.planning_time_s for r in runs)
            ratio = median / baseline
            print(f"| {name} | {label} | {len(successes)}/{len(runs)} | {cost:.3f} | {median:.2f} | {ratio:.2f} |")
    print(f"total {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
