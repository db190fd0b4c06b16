"""The `vgc` command line. Errors print one line naming the file and field, and exit with status 2;
Ctrl-C prints one line and exits with status 130."""

import argparse
import dataclasses
import inspect
import json
import os
import re
import sys
from pathlib import Path

import yaml

from ._fields import brief, unwritable
from .errors import VgcError, invalid
from .grasps import GraspOptions
from .planner import METHODS, PlannerOptions, plan, planner_options_from
from .scene_io import builtin_scene_names, load_request, load_scene, parse_yaml
from .solvers import RRT_SOLVERS, SOLVERS, joint_goal, solve


def _output_file(path: str | None, flag: str) -> Path | None:
    """`path` as a file to write: checked before any planning, by writing there (in the nearest
    folder that exists, when its own is still to be made, as it is when the file is written), so a
    bad path fails at once with exit status 2 instead of after the work, and leaves nothing."""
    if path is None:
        return None
    if not path:
        raise invalid(flag, "''", "empty path")
    target = Path(path)
    if target.is_dir():
        raise invalid(flag, path, "is a folder, not a file")
    _check_writable_within(target, flag, path)
    return target


def _check_writable_within(target: Path, flag: str, path: str) -> None:
    problem = unwritable(target)
    if problem:
        raise invalid(flag, path, problem)


def _keep_inputs(outputs: dict, inputs: dict) -> None:
    """Refuses an output file (flag -> Path or None) that is one of the input files (flag -> path or
    None): writing it would destroy that input."""
    for flag, output in outputs.items():
        if output is None or not output.exists():
            continue
        for input_flag, path in inputs.items():
            if path and Path(path).exists() and os.path.samefile(output, path):
                raise invalid(flag, str(output), f"is the {input_flag} file: give the output a file of its own")


def _write(path: Path, text: str, flag: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError as error:
        raise invalid(flag, str(path), f"cannot write ({error.strerror})") from None


def _output_folder(path: str, flag: str) -> Path:
    """`path` as a folder to write into, checked before any work; made (by what writes there) only
    once the input is checked too, so bad input leaves no folder."""
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise invalid(flag, path, "is a file, not a folder")
    _check_writable_within(target, flag, path)
    return target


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
    width = max((len(obj["id"]) for obj in info["objects"]), default=0)
    for obj in info["objects"]:
        position = ", ".join(f"{v:.3f}" for v in obj["pose"]["position"])
        quaternion = ", ".join(f"{v:.3f}" for v in obj["pose"]["quaternion_xyzw"])
        dims = ", ".join(f"{v:.3f}" for v in obj["dimensions"])
        print(f"  {obj['id']:<{width}} {obj['type']:<8} [{dims}] at ({position}) quaternion_xyzw ({quaternion})")
    pair = " vs ".join(info["closest_pair"]) if info["closest_pair"] else "none within cutoff"
    print(f"start_valid: {info['start_valid']}  min clearance: {info['min_clearance']:.4f} m ({pair})")
    return 0


def _solve(args) -> int:
    out = _output_file(args.out, "--out")
    _keep_inputs({"--out": out}, {"--scene": args.scene, "--request": args.request})
    scene = load_scene(args.scene, args.request)
    request = load_request(args.request, scene.robot)
    if request.goal is None:
        raise invalid(args.request, "goal_constraints", "the request has no joint goal")
    goal = joint_goal(scene, request.goal, args.request)
    result = solve(
        scene,
        goal,
        args.solver,
        args.seed,
        args.waypoints,
        args.time_limit,
        initial=args.initial,
        rrt_searches=args.rrt_searches,
    )
    record = result.to_json()
    if out:
        _write(out, json.dumps(record, indent=2), "--out")
    state = "success" if result.success else f"failure ({result.status}: {result.message})"
    print(f"{args.solver} on {scene.name}: {state}, cost {result.cost:.4f}, {result.planning_time_s * 1000:.1f} ms")
    return 0 if result.success else 1


def _plan(args) -> int:
    out, record_path = _output_file(args.out, "--out"), _output_file(args.record, "--record")
    if out is not None and record_path is not None and out.resolve() == record_path.resolve():
        raise invalid("--record", args.record, "is the --out file too: give each its own")
    _keep_inputs({"--out": out, "--record": record_path}, {"--scene": args.scene, "--request": args.request})
    scene = load_scene(args.scene, args.request)
    workers = args.workers or min(os.cpu_count() or 1, 64)
    overrides = _option_values(args.option, "plan")
    for name, flag in PLAN_FLAGS.items():
        if name in overrides:
            raise invalid("plan", f"option {name}", f"give it as {flag}")
    fields = {"time_limit": args.time_limit, "batch": args.batch, "workers": workers}
    options = planner_options_from({**fields, **overrides})
    recording = None
    if args.record:
        from .recording import Recording  # rerun loads only when a recording is asked for

        recording = Recording(record_path, scene)
    try:  # plan() checks its input before the recording's first entry: bad input writes no file
        result = plan(scene, args.target, args.method, args.seed, options, recording)
    finally:
        if recording is not None:
            recording.close()
    record = result.to_json()
    if out:
        _write(out, json.dumps(record, indent=2), "--out")
    runs = result.details["trajopt_runs"]
    if result.success:
        grasp = result.details["grasp"]
        angles = f"theta {grasp['theta']:.3f} rad, s {grasp['s']:+.3f} m" + (
            f", alpha {grasp['alpha']:+.3f} rad" if grasp["face"] == "round" else ""
        )
        position = ", ".join(f"{v:.3f}" for v in grasp["pose"]["position"])
        print(
            f"{args.method} on {scene.name}: success, cost {result.cost:.4f}, {result.planning_time_s:.2f} s, "
            f"{runs} TrajOpt runs; grasp of '{grasp['target']}': {grasp['face']}, {angles}, gripper at ({position})"
        )
    else:
        print(
            f"{args.method} on {scene.name}: failure ({result.status}: {result.message}), "
            f"{result.planning_time_s:.2f} s, {runs} TrajOpt runs"
        )
    if args.record:
        print(f"recording: {args.record} (open it with: rerun {args.record})")
    return 0 if result.success else 1


def _bench(args) -> int:
    from .bench import make_trials, run_sweep, scene_set

    if args.executor == "dask" and not args.scheduler:
        raise invalid("bench", "scheduler", "--executor dask needs --scheduler ADDRESS")
    out = _output_folder(args.out, "--out")
    scenes = [scene for spec in args.scenes for scene in scene_set(spec)]
    overrides = _option_values(args.option, "bench")
    trials = make_trials(scenes, args.methods, args.trials, args.time_limit, args.seed, overrides)
    left_out = len(scenes) - len({t.label for t in trials if t.method == "fixed_goal"})
    if "fixed_goal" in args.methods and left_out:
        print(f"fixed_goal left out on {left_out} of {len(scenes)} scenes: no hand-chosen grasp of their target")
    scheduler = args.scheduler if args.executor == "dask" else None
    records = run_sweep(trials, out, args.workers, scheduler, progress=not args.quiet)
    keys = {t.key for t in trials}
    finished = [r for r in records if (r["label"], r["method"], r["trial"]) in keys]
    successes = sum(bool(r["success"]) for r in finished)
    print(f"{len(finished)} trials in {args.out}, {successes} successes; summary: vgc report {args.out}")
    return 0


def _option_values(pairs: list[str], command: str) -> dict:
    """NAME=VALUE pairs, each VALUE read as a YAML scalar (10, 0.5, true, [0, 1.2])."""
    values = {}
    for pair in pairs:
        name, equals, text = pair.partition("=")
        if not equals or not name:
            raise invalid(command, "option", f"'{pair}' is not NAME=VALUE")
        if name in values:
            raise invalid(command, f"option {name}", "given twice")
        try:
            values[name] = parse_yaml(text)
        except yaml.YAMLError as error:
            problem = getattr(error, "problem", None) or "not a YAML value"
            raise invalid(command, f"option {name}", f"unreadable value {brief(text)}: {problem}") from None
        except RecursionError as error:
            raise invalid(command, f"option {name}", f"unreadable value: {error}") from None
    return values


def _report(args) -> int:
    from .report import write_report

    path = write_report(Path(args.folder))
    print(path.read_text())
    return 0


def _generate(args) -> int:
    from .generate import generate_scenes

    for path in generate_scenes(args.kind, args.count, args.seed, _output_folder(args.out, "--out")):
        print(path)
    return 0


def _scenes(args) -> int:
    for name in builtin_scene_names():
        print(name)
    return 0


# PlannerOptions fields a command sets by flags of their own, not by --option.
PLAN_FLAGS = {"time_limit": "--time-limit", "batch": "--batch", "workers": "--workers"}
BENCH_FLAGS = {"time_limit": "--time-limit"}


def _options_epilog(flags: dict) -> str:
    """The fields --option sets (not those of `flags`), each with its default and its one-line doc
    (the comment beside it in the source, which the help then cannot contradict)."""
    lines = ["--option fields (PlannerOptions; grasp.NAME for GraspOptions), with their defaults in YAML:"]
    for prefix, options in (("", PlannerOptions()), ("grasp.", GraspOptions())):
        try:
            source = inspect.getsource(type(options))
        except OSError:  # installed without its sources
            source = ""
        docs = dict(re.findall(r"^\s+(\w+): [^\n]*?  # ([^\n]*)$", source, re.MULTILINE))
        for field in dataclasses.fields(options):
            if field.name != "grasp" and field.name not in flags:
                value = json.dumps(getattr(options, field.name))  # JSON is YAML, as --option reads it
                lines.append(f"  {prefix}{field.name}={value}  {docs.get(field.name, '')}".rstrip())
    return "\n".join(lines)


class _DefaultsFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that names each option's default, where it has one worth naming; descriptions and
    epilogs as written."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        unnamed = default is None or default is False or default is argparse.SUPPRESS
        if unnamed or (isinstance(default, list) and not default) or "%(default)" in text:
            return text
        shown = " ".join(map(str, default)) if isinstance(default, list) else "%(default)s"
        return f"{text} (default: {shown})" if text else f"default: {shown}"


class _Parser(argparse.ArgumentParser):
    """No abbreviated options (`--see 3` is not `--seed 3`), and each default in the help, in every
    subcommand: their parsers are of the class of the one they hang from."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*args, allow_abbrev=False, **kwargs)


def parser() -> argparse.ArgumentParser:
    root = _Parser(prog="vgc", description="Grasp-aware trajectory optimisation.")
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
    solve_command.add_argument("--solver", choices=SOLVERS, default="trajopt", help="the planner")
    solve_command.add_argument("--seed", type=int, default=0, help="RRT-Connect's seed (TrajOpt is deterministic)")
    solve_command.add_argument(
        "--waypoints",
        type=int,
        default=30,
        help="N: waypoints of the trajectory (RRT-Connect: at least N, every vertex of its path kept)",
    )
    solve_command.add_argument("--time-limit", type=float, default=10.0, help="seconds")
    solve_command.add_argument(
        "--initial", choices=("straight", *RRT_SOLVERS), default="straight", help="TrajOpt's initial trajectory"
    )
    solve_command.add_argument(
        "--rrt-searches",
        type=int,
        default=1,
        help="RRT-Connect searches raced on their own threads (a seed still repeats)",
    )
    solve_command.add_argument("--out", help="write the result JSON here (docs/results.md)")
    solve_command.set_defaults(run=_solve)
    plan_command = commands.add_parser(
        "plan", help="plan a grasp of a target and the trajectory to it", epilog=_options_epilog(PLAN_FLAGS)
    )
    plan_command.add_argument("--scene", required=True, help="a built-in scene, a vgc scene or a MoveIt PlanningScene")
    plan_command.add_argument("--request", help="a MotionPlanRequest YAML giving the start state")
    plan_command.add_argument("--target", help="the object to grasp (default: the scene's target)")
    plan_command.add_argument("--method", choices=METHODS, default="ours", help="ours or a baseline")
    plan_command.add_argument("--seed", type=int, default=0, help="every random choice follows from it")
    plan_command.add_argument("--time-limit", type=float, default=PlannerOptions.time_limit, help="seconds")
    plan_command.add_argument(
        "--batch",
        type=int,
        default=PlannerOptions.batch,
        help="at least this many grasps per commitment check (1: the paper's loop)",
    )
    plan_command.add_argument(
        "--workers",
        type=int,
        default=0,
        help="threads for TrajOpt runs side by side: the outer iterations that cannot affect each other, "
        "then refinements (0: one per core; the answer is the same for any number)",
    )
    plan_command.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a PlannerOptions field (grasp.NAME for GraspOptions) over its default; repeatable "
        "(time_limit, batch and workers are the flags above)",
    )
    plan_command.add_argument("--out", help="write the result JSON here (docs/results.md)")
    plan_command.add_argument("--record", help="write a rerun recording (.rrd) of the whole plan here")
    plan_command.set_defaults(run=_plan)
    scenes = commands.add_parser("scenes", help="list the built-in scenes, or generate random ones")
    scenes.set_defaults(run=_scenes)
    generate = scenes.add_subparsers(dest="scenes_command").add_parser(
        "generate", help="randomised scenes, each checked to have a valid start and a plannable grasp"
    )
    generate.add_argument("--kind", choices=("table", "shelf"), required=True)
    generate.add_argument("--count", type=int, default=10, help="scenes to write")
    generate.add_argument("--seed", type=int, default=0, help="scene i is generated from seed SEED + i")
    generate.add_argument("--out", required=True, help="folder for the scene files")
    generate.set_defaults(run=_generate)
    bench = commands.add_parser(
        "bench",
        help="trials over scenes x methods x seeds, resumable (docs/experiments.md)",
        epilog=_options_epilog(BENCH_FLAGS),
    )
    bench.add_argument("--scenes", nargs="+", default=["paper"], help="paper, scene names, files, folders, mbm:DIR[:N]")
    bench.add_argument("--methods", nargs="+", default=list(METHODS), help="methods to run")
    bench.add_argument("--trials", type=int, default=300, help="seeded trials per scene and method")
    bench.add_argument("--seed", type=int, default=0, help="trial i runs with seed SEED + i")
    bench.add_argument("--time-limit", type=float, default=PlannerOptions.time_limit, help="seconds per trial")
    bench.add_argument("--workers", type=int, default=0, help="local processes (0: one per core)")
    bench.add_argument("--executor", choices=("local", "dask"), default="local", help="where the trials run")
    bench.add_argument("--scheduler", help="Dask scheduler address (with --executor dask)")
    bench.add_argument("--out", required=True, help="folder for trials.jsonl (rerun to resume)")
    bench.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a PlannerOptions field (grasp.NAME for GraspOptions) over its default; repeatable "
        "(time_limit is --time-limit)",
    )
    bench.add_argument("--quiet", action="store_true", help="no progress bar")
    bench.set_defaults(run=_bench)
    report = commands.add_parser("report", help="tables and plots from a bench folder")
    report.add_argument("folder")
    report.set_defaults(run=_report)
    return root


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        code = args.run(args)
        sys.stdout.flush()  # a reader that has gone (`| head`) shows here, not as a traceback at exit
        return code
    except BrokenPipeError:  # quietly, with the shell's status for SIGPIPE
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except VgcError as error:
        print(f"vgc: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: one line and the shell's status for SIGINT, not a traceback
        print("vgc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
