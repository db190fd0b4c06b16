"""Benchmark sweeps: trials over scene sets x methods x seeds, one JSON line per finished trial
(resumable), run on local processes or on a Dask distributed cluster. docs/experiments.md."""

import contextlib
import functools
import json
import math
import multiprocessing
import os
import socket
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path

from ._fields import fits_type
from .errors import invalid
from .scene_io import builtin_scene_names

TRIALS_FILE = "trials.jsonl"
PAPER_SCENES = ("box_shelf", "box_table", "cylinder_1", "cylinder_2")


@dataclass(frozen=True)
class Trial:
    """One plan to run: a scene (built-in name or file), a method and a seed."""

    scene: str
    label: str  # how tables name the scene
    method: str
    trial: int
    seed: int
    time_limit: float
    request: str | None = None
    target: str | None = None
    options: tuple = ()  # (PlannerOptions field, value) pairs over the defaults; "grasp.<field>" for GraspOptions

    @property
    def key(self) -> tuple:
        return (self.label, self.method, self.trial)


def scene_set(spec: str) -> list[dict]:
    """Scenes named by `spec`: `paper` (the four built-in scenes of the paper), a built-in scene
    name, a scene file, a folder of scene files, or `mbm:FOLDER[:N]` (the first N grasp tasks per
    scenario of a MotionBenchMaker folder with tasks.json; tasks whose target is null are none)."""
    if spec == "paper":
        return [{"scene": name, "label": name} for name in PAPER_SCENES]
    if spec in builtin_scene_names():
        return [{"scene": spec, "label": spec}]
    if spec.startswith("mbm:"):
        folder, _, count = spec[4:].partition(":")
        if count and (not count.isdigit() or int(count) < 1):
            raise invalid("bench", "scenes", f"'{spec}': N in mbm:FOLDER:N must be a positive integer")
        return _mbm_tasks(Path(folder), int(count) if count else None)
    path = Path(spec)
    if path.is_dir():
        files = sorted(path.glob("*.yaml"))
        if not files:
            raise invalid(spec, "scenes", "the folder holds no .yaml scene files")
        return [{"scene": str(f), "label": f.stem} for f in files]
    if path.is_file():
        return [{"scene": str(path), "label": path.stem}]
    raise invalid("bench", "scenes", f"'{spec}' is no built-in scene, file, folder or mbm:FOLDER")


def _mbm_tasks(folder: Path, per_scenario: int | None) -> list[dict]:
    index = folder / "tasks.json"
    if not index.is_file():
        raise invalid(str(index), "file", "no such file")
    try:
        entries = json.loads(index.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise invalid(str(index), "file", f"not JSON ({error.__class__.__name__}: {error})") from None
    if not isinstance(entries, list):
        raise invalid(str(index), "tasks", f"expected a list of tasks, got {type(entries).__name__}")
    tasks, counts = [], {}
    for i, entry in enumerate(entries):
        if isinstance(entry, dict) and "target" in entry and entry["target"] is None:
            continue  # a problem with no object to grasp is no grasp task
        for key in TASK_KEYS:
            if not isinstance(entry, dict) or not isinstance(entry.get(key), str) or not entry[key]:
                raise invalid(str(index), f"[{i}].{key}", "missing or not a non-empty string")
        counts[entry["scenario"]] = counts.get(entry["scenario"], 0) + 1
        if per_scenario is None or counts[entry["scenario"]] <= per_scenario:
            tasks.append(
                {
                    "scene": str(folder / entry["scene"]),
                    "request": str(folder / entry["request"]),
                    "target": entry["target"],
                    "label": f"{entry['scenario']}/{entry['index']}",
                }
            )
    return tasks


TASK_KEYS = ("scenario", "index", "scene", "request", "target")


def make_trials(
    scenes: list[dict], methods: list[str], trials: int, time_limit: float, seed: int = 0, options: dict | None = None
) -> list[Trial]:
    """Every scene x method x trial; trial i runs with seed `seed + i`, whatever runs it. `options`
    override PlannerOptions fields (`grasp.<field>` for GraspOptions), checked here."""
    from .planner import METHODS

    overrides = tuple(sorted((options or {}).items()))
    if "time_limit" in dict(overrides):
        raise invalid("bench", "option", "time_limit is the sweep's own --time-limit, not an option")
    grasp_options = trial_options(overrides, time_limit).grasp
    for method in methods:
        if method not in METHODS:
            raise invalid("bench", "methods", f"unknown method '{method}' (one of {', '.join(METHODS)})")
    if len(set(methods)) < len(methods):
        raise invalid("bench", "methods", "a method is named twice")
    if trials < 1:
        raise invalid("bench", "trials", "must be at least 1")
    if not 0 <= seed <= 2**32 - trials:
        raise invalid("bench", "seed", f"seeds {seed} to {seed + trials - 1} must lie in [0, 2**32)")
    labels = {}
    for scene in scenes:  # tables and the resume tell trials apart by label
        if labels.setdefault(scene["label"], scene) is not scene:
            raise invalid(
                "bench",
                "scenes",
                f"two scenes are labelled '{scene['label']}' ({labels[scene['label']]['scene']}, {scene['scene']})",
            )
    # Fixed Goal has nothing to plan to without a hand-chosen grasp of the target (MotionBenchMaker's
    # scenes): it is left out there. One the sweep's grasp options exclude is an error, now.
    fixed_goal = [s for s in scenes if _has_fixed_grasp(s, grasp_options)] if "fixed_goal" in methods else []
    made = [
        Trial(s["scene"], s["label"], m, i, seed + i, time_limit, s.get("request"), s.get("target"), overrides)
        for s in scenes
        for m in methods
        if m != "fixed_goal" or s in fixed_goal
        for i in range(trials)
    ]
    if methods == ["fixed_goal"] and scenes and not fixed_goal:
        raise invalid("bench", "methods", "fixed_goal alone, and no scene has a hand-chosen grasp of its target")
    return made


def _has_fixed_grasp(scene: dict, grasp_options) -> bool:
    """Whether `scene` (a scene_set entry) has a hand-chosen grasp of its target; raises where the
    grasp options exclude it, as plan() would (the scene loaded, and so checked, here)."""
    from .grasps import GraspSampler, scene_gripper
    from .planner import check_fixed_grasp

    loaded = _scene(scene["scene"], scene.get("request"))
    target = scene.get("target") or loaded.target
    if loaded.fixed_grasp is None or loaded.target is None or target != loaded.target:
        return False
    check_fixed_grasp(loaded, target, GraspSampler(loaded, target, scene_gripper(loaded), grasp_options))
    return True


def trial_options(overrides: tuple, time_limit: float):
    """The PlannerOptions of a trial: the defaults, its time limit and its overrides."""
    from .planner import planner_options_from

    return planner_options_from({"time_limit": time_limit, **dict(overrides)})


@functools.lru_cache(maxsize=4)
def _scene(scene: str, request: str | None):
    """The scene of a trial. A worker runs a scene's trials one after another (make_trials orders
    them so) and plan() leaves its scene unchanged, so each worker reads a scene once."""
    from .scene_io import load_scene

    return load_scene(scene, request)


def run_trial(trial: Trial) -> dict:
    """Plans one trial; the record is the result contract plus the trial's identity and where it ran."""
    from . import __version__
    from .planner import plan

    scene = _scene(trial.scene, trial.request)
    result = plan(scene, trial.target, trial.method, trial.seed, trial_options(trial.options, trial.time_limit))
    return {
        **result.to_json(),
        "label": trial.label,
        "trial": trial.trial,
        "trial_spec": asdict(trial),
        "host": socket.gethostname(),
        "vgc_version": __version__,
    }


RECORD_FIELDS = {"label": str, "method": str, "trial": int, "success": bool, "cost": float, "planning_time_s": float}


def load_records(out: Path, repair: bool = False) -> list[dict]:
    """The finished trials in `out`. A last line without its newline was cut short by a crash: it
    is skipped, and with `repair` (a sweep about to append) removed from the file. Any other line
    that is not a trial record raises InvalidInputError naming the file and line; the file is then
    left as it is."""
    path = out / TRIALS_FILE
    if not path.is_file():
        return []
    data = path.read_bytes()
    lines = data.split(b"\n")
    torn = lines.pop()  # empty when the file ends with its newline
    records = [_record(line, path, number) for number, line in enumerate(lines, 1)]
    lines_of = {}
    for number, record in enumerate(records, 1):
        if lines_of.setdefault(record_key(record), number) != number:
            where = f"{path}:{number}"
            raise invalid(
                where, "record", f"trial {record_key(record)} is recorded on line {lines_of[record_key(record)]} too"
            )
    if torn and repair:
        with path.open("r+b") as handle:
            handle.truncate(len(data) - len(torn))
    return records


def _record(line: bytes, path: Path, number: int) -> dict:
    """One line of trials.jsonl, checked to hold what the report and the resume read."""
    where = f"{path}:{number}"
    try:
        record = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise invalid(where, "record", f"not JSON ({error.__class__.__name__}: {error})") from None
    if not isinstance(record, dict):
        raise invalid(where, "record", f"expected a JSON object, got {type(record).__name__}")
    for name, kind in RECORD_FIELDS.items():
        value = record.get(name)
        if not fits_type(value, kind):
            raise invalid(where, name, f"missing or not a {kind.__name__}: {value!r}")
    from .planner import METHODS

    if record["method"] not in METHODS:
        raise invalid(where, "method", f"unknown method {record['method']!r} (one of {', '.join(METHODS)})")
    for name in ("trial", "cost", "planning_time_s"):
        if not (math.isfinite(record[name]) and record[name] >= 0):
            raise invalid(where, name, f"must be finite and not negative, got {record[name]!r}")
    if record["planning_time_s"] > 1e6:  # the longest time limit a query takes
        raise invalid(where, "planning_time_s", f"must be at most 1e6 s, got {record['planning_time_s']!r}")
    return record


def record_key(record: dict) -> tuple:
    return (record["label"], record["method"], record["trial"])


def _same_spec(record: dict, trial: Trial) -> bool:
    """Whether a record's trial was this one: scene, request, target, seed, budget and options."""
    return record.get("trial_spec") == json.loads(json.dumps(asdict(trial)))


def run_sweep(trials: list[Trial], out: Path, workers: int = 0, scheduler=None, progress: bool = True) -> list[dict]:
    """Runs the trials not yet in `out` and returns every record. Each finished trial is appended
    (and flushed to disk) at once, so an interrupted sweep loses none. `scheduler` (a Dask
    scheduler address, or a dask.distributed Client) runs them on that cluster; otherwise
    `workers` local processes (0: one per core)."""
    if not fits_type(workers, int) or workers < 0:
        raise invalid("bench", "workers", f"must be 0 (one per core) or more, got {workers!r}")
    client = None if scheduler is None else _dask_client(scheduler)  # connected before anything is written
    try:
        return _sweep(trials, out, workers, client, progress)
    finally:
        if client is not None and client is not scheduler:
            client.close()


def _sweep(trials: list[Trial], out: Path, workers: int, client, progress: bool) -> list[dict]:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise invalid("bench", "out", f"cannot make {out} ({error.strerror})") from None
    records = load_records(out, repair=True)
    done = {record_key(r): r for r in records}
    for trial in trials:
        if trial.key in done and not _same_spec(done[trial.key], trial):
            raise invalid(
                str(out),
                "trials",
                f"{trial.key} was run as another trial (scene, seed, time limit or options): use another --out folder",
            )
    pending = [t for t in trials if t.key not in done]
    bar = _Progress(len(trials), len(trials) - len(pending), records, enabled=progress)
    with (out / TRIALS_FILE).open("a") as sink:

        def keep(record: dict) -> None:
            sink.write(json.dumps(record) + "\n")
            sink.flush()
            os.fsync(sink.fileno())
            records.append(record)
            bar.update(record)

        if pending and client is not None:
            _run_on_dask(pending, client, keep)
        elif pending:
            _run_locally(pending, workers or os.cpu_count() or 1, keep)
    bar.close()
    return records


def _run_locally(pending: list[Trial], workers: int, keep) -> None:
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["vgc.planner"])
    with ProcessPoolExecutor(workers, context) as pool:
        futures = {pool.submit(run_trial, trial) for trial in pending}
        try:
            while futures:
                finished, futures = wait(futures, return_when=FIRST_COMPLETED)
                for future in finished:
                    keep(future.result())
        except BaseException:  # Ctrl-C, or a trial that raised: the running trials serve nothing now
            _terminate_workers(pool)
            raise


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    """Drops the queued trials and stops the pool's processes at once: leaving its block (and the
    interpreter's exit) would wait for the trials they run."""
    if hasattr(pool, "terminate_workers"):  # Python 3.14
        pool.terminate_workers()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown() forgets them
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(ValueError, ProcessLookupError):  # closed, or gone already
            process.terminate()


def _dask_client(scheduler):
    """`scheduler` (a dask.distributed Client, or its scheduler's address) as a connected Client."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise invalid("bench", "executor", "Dask is not installed: pip install 'vgc[dask]'") from None
    try:
        return scheduler if isinstance(scheduler, Client) else Client(scheduler)
    except (ValueError, OSError) as error:  # a malformed address, or no scheduler there
        raise invalid("bench", "scheduler", f"cannot connect to {scheduler!r}: {error}") from None


def _run_on_dask(pending: list[Trial], client, keep) -> None:
    from dask.distributed import as_completed

    futures = client.map(run_trial, pending, pure=False)
    for future in as_completed(futures):
        keep(future.result())


class _Progress:
    """One line on stderr: trials done, success so far, time left at the current rate."""

    def __init__(self, total: int, done: int, records: list[dict], enabled: bool):
        self.total, self.done, self.enabled = total, done, enabled
        self.successes = sum(bool(r["success"]) for r in records)
        self.started, self.fresh = time.monotonic(), 0
        self._draw()

    def update(self, record: dict) -> None:
        self.done += 1
        self.fresh += 1
        self.successes += bool(record["success"])
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        width = 30
        filled = width * self.done // max(self.total, 1)
        rate = (time.monotonic() - self.started) / self.fresh if self.fresh else math.nan
        left = rate * (self.total - self.done)
        eta = "?" if math.isnan(left) else f"{int(left // 60)}m{int(left % 60):02d}s"
        share = f"{100 * self.successes / self.done:.0f}%" if self.done else "-"
        bar = "#" * filled + "." * (width - filled)
        print(f"\r[{bar}] {self.done}/{self.total} trials, success {share}, {eta} left", end="", file=sys.stderr)

    def close(self) -> None:
        if self.enabled:
            print(file=sys.stderr)
