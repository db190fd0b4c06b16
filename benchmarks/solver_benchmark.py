"""RRT-Connect and TrajOpt on the MotionBenchMaker Fetch problems (joint goals, arm_with_torso).

For each scenario, the first --problems problems whose start and goal are collision-free for
vgc's model, each with --seeds seeds: OMPL's RRT-Connect and vgc's dynamic-domain variant; TrajOpt
from the straight line and from either one's path. Success means the dense check passed. Prints
one table; --out writes every run as JSON lines.

    python benchmarks/solver_benchmark.py [--problems 10] [--seeds 1] [--waypoints 25]
        [--scenarios table_pick_fetch,box_fetch] [--methods trajopt/rrt_connect,...] [--rrt-searches 1,2]

--scenarios and --methods (solver/initial, as in the table) run a part, e.g. for a profiler.
--rrt-searches runs each method that calls RRT-Connect once per count of searches raced (`x2` in
the table), side by side: the counts take turns problem by problem, in alternating order.
"""

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import vgc
from vgc.scene_io import load_request
from vgc.solvers import joint_goal, solve

SHARED = Path(__file__).resolve().parents[2] / "shared" / "mbm" / "fetch"
SCENARIOS = ("table_pick_fetch", "bookshelf_small_fetch", "box_fetch", "cage_fetch")
METHODS = (
    ("rrt_connect", "straight"),
    ("rrt_connect_dd", "straight"),
    ("trajopt", "straight"),
    ("trajopt", "rrt_connect"),
    ("trajopt", "rrt_connect_dd"),
)


def collision_free_problems(scenario: str, count: int):
    """The scenario's first `count` tasks whose joint goal is collision-free for vgc's model, as
    (task, scene, goal in group order)."""
    tasks = [t for t in json.loads((SHARED / "tasks.json").read_text()) if t["scenario"] == scenario]
    chosen = 0
    for task in tasks:
        if chosen == count:
            return
        scene = vgc.load_scene(SHARED / task["scene"], SHARED / task["request"])
        goal = joint_goal(scene, load_request(SHARED / task["request"], scene.robot).goal)
        full = scene.start.copy()
        full[list(scene.robot.group(scene.group))] = goal
        if scene.collision_model.inCollision(full):
            continue
        chosen += 1
        yield task, scene, goal


def problem_arguments(description: str, time_limit: float) -> argparse.ArgumentParser:
    """The command-line options every benchmark over these problems takes."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--problems", type=int, default=10)
    parser.add_argument("--waypoints", type=int, default=25)
    parser.add_argument("--time-limit", type=float, default=time_limit)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path)
    return parser


def chosen(text: str, allowed, option: str, parser: argparse.ArgumentParser) -> list:
    """The comma-separated names of `text`, each one of `allowed` (else a usage error naming `option`)."""
    names = [name for name in text.split(",") if name]
    unknown = [name for name in names if name not in allowed]
    if unknown or not names:
        parser.error(f"{option}: {', '.join(unknown) or 'none given'}; choose from {', '.join(allowed)}")
    return names


def label(solver: str, initial: str, searches: int) -> str:
    """A run's method, as its JSON line names it: solver/initial, then xN for N searches raced."""
    return f"{solver}/{initial}" + (f"/x{searches}" if searches > 1 else "")


def main():
    parser = problem_arguments(__doc__, time_limit=10.0)
    parser.add_argument("--seeds", type=int, default=1, help="seeds per problem, from --seed on")
    parser.add_argument(
        "--scenarios", default=",".join(SCENARIOS), help="comma-separated, from " + ", ".join(SCENARIOS)
    )
    methods = ",".join(f"{solver}/{initial}" for solver, initial in METHODS)
    parser.add_argument("--methods", default=methods, help="comma-separated, from " + methods)
    parser.add_argument("--rrt-searches", default="1", help="comma-separated counts of RRT-Connect searches raced")
    args = parser.parse_args()
    scenarios = chosen(args.scenarios, SCENARIOS, "--scenarios", parser)
    chosen_methods = [tuple(m.split("/")) for m in chosen(args.methods, methods.split(","), "--methods", parser)]
    try:
        counts = [int(count) for count in args.rrt_searches.split(",")]
    except ValueError:
        parser.error(f"--rrt-searches: expected comma-separated integers, got {args.rrt_searches!r}")
    variants = []
    for solver, initial in chosen_methods:
        uses_rrt = "rrt_connect" in solver or "rrt_connect" in initial
        variants += [(solver, initial, count) for count in (counts if uses_rrt else [1])]
    runs = []
    started = time.perf_counter()
    turn = 0
    for scenario in scenarios:
        for task, scene, goal in collision_free_problems(scenario, args.problems):
            for seed in range(args.seed, args.seed + args.seeds):
                turn += 1
                for solver, initial, count in variants if turn % 2 else variants[::-1]:
                    result = solve(
                        scene, goal, solver, seed, args.waypoints, args.time_limit, initial=initial, rrt_searches=count
                    )
                    runs.append(
                        {
                            "scenario": scenario,
                            "index": task["index"],
                            "seed": seed,
                            "method": label(solver, initial, count),
                            "success": result.success,
                            "time_s": result.planning_time_s,
                            "cost": result.cost,
                            "status": result.status,
                        }
                    )
    wall = time.perf_counter() - started
    if args.out:
        args.out.write_text("".join(json.dumps(r) + "\n" for r in runs))
    print(f"machine: {platform.machine()} {platform.system()} {platform.release()}; {wall:.0f} s in all")
    print("| scenario | method | success | median time (s) | median cost (successes) |")
    print("|---|---|---|---|---|")
    for scenario in scenarios:
        for solver, initial, count in variants:
            rows = [r for r in runs if r["scenario"] == scenario and r["method"] == label(solver, initial, count)]
            ok = [r for r in rows if r["success"]]
            cost = f"{np.median([r['cost'] for r in ok]):.2f}" if ok else "-"
            races = f" x{count}" if count > 1 else ""
            print(
                f"| {scenario} | {solver} from {initial}{races} | {len(ok)}/{len(rows)} | "
                f"{np.median([r['time_s'] for r in rows]):.3f} | {cost} |"
            )


if __name__ == "__main__":
    main()
