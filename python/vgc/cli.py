"""The `vgc` command line. Errors print one line naming the file and field, and exit with status 2."""

import argparse
import json
import sys
from pathlib import Path

from .errors import VgcError, invalid
from .scene_io import builtin_scene_names, load_request, load_scene
from .solvers import SOLVERS, joint_goal, solve


def _scene_info(args) -> int:
    scene = load_scene(args.scene, args.request)
    info = {**scene.to_dict(), **scene.start_report()}
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(
        f"scene {info['name']} ({info['source']}): robot {info['robot']}, "
        f"group {info['group']}, target {info['target']}"
    )
    for obj in info["objects"]:
        position = ", ".join(f"{v:.3f}" for v in obj["pose"]["position"])
        quaternion = ", ".join(f"{v:.3f}" for v in obj["pose"]["quaternion_xyzw"])
        dims = ", ".join(f"{v:.3f}" for v in obj["dimensions"])
        print(f"  {obj['id']:<16} {obj['type']:<8} [{dims}] at ({position}) quaternion_xyzw ({quaternion})")
    pair = " vs ".join(info["closest_pair"]) if info["closest_pair"] else "none within cutoff"
    print(f"start_valid: {info['start_valid']}  min clearance: {info['min_clearance']:.4f} m ({pair})")
    return 0


def _solve(args) -> int:
    scene = load_scene(args.scene, args.request)
    request = load_request(args.request, scene.robot)
    if request.goal is None:
        raise invalid(args.request, "goal_constraints", "the request has no joint goal")
    goal = joint_goal(scene, request.goal, args.request)
    result = solve(scene, goal, args.solver, args.seed, args.waypoints, args.time_limit, initial=args.initial)
    record = result.to_json()
    if args.out:
        Path(args.out).write_text(json.dumps(record, indent=2))
    state = "success" if result.success else f"failure ({result.status}: {result.message})"
    print(f"{args.solver} on {scene.name}: {state}, cost {result.cost:.4f}, {result.planning_time_s * 1000:.1f} ms")
    return 0 if result.success else 1


def _scenes(args) -> int:
    for name in builtin_scene_names():
        print(name)
    return 0


def parser() -> argparse.ArgumentParser:
    root = argparse.ArgumentParser(prog="vgc", description="Grasp-aware trajectory optimisation.")
    commands = root.add_subparsers(dest="command", required=True)
    scene = commands.add_parser("scene", help="inspect scenes").add_subparsers(dest="scene_command", required=True)
    info = scene.add_parser("info", help="print a scene as loaded and the start's clearance")
    info.add_argument("scene", help="a vgc scene file, a MoveIt PlanningScene YAML or a built-in scene name")
    info.add_argument("--request", help="a MotionPlanRequest YAML giving the start state")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(run=_scene_info)
    solve_command = commands.add_parser("solve", help="solve a request's joint goal with TrajOpt or RRT-Connect")
    solve_command.add_argument("--scene", required=True, help="a vgc scene or a MoveIt PlanningScene YAML")
    solve_command.add_argument("--request", required=True, help="a MotionPlanRequest YAML (start state, joint goal)")
    solve_command.add_argument("--solver", choices=SOLVERS, default="trajopt")
    solve_command.add_argument("--seed", type=int, default=0)
    solve_command.add_argument("--waypoints", type=int, default=30)
    solve_command.add_argument("--time-limit", type=float, default=10.0, help="seconds")
    solve_command.add_argument(
        "--initial", choices=("straight", "rrt_connect"), default="straight", help="TrajOpt's initial trajectory"
    )
    solve_command.add_argument("--out", help="write the result JSON here (docs/results.md)")
    solve_command.set_defaults(run=_solve)
    scenes = commands.add_parser("scenes", help="list the built-in scenes")
    scenes.set_defaults(run=_scenes)
    return root


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except VgcError as error:
        print(f"vgc: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
