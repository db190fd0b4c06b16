"""Grasp planning: variable grasp pose with commitment (the paper's Section II-C) and its baselines.

Every method is a pure function of (scene, target, options, seed) and returns a `PlanResult`
(docs/results.md) whose `details` carry the chosen grasp, the number of TrajOpt runs and one
record per TrajOpt run. `plan` is the entry point; docs/grasps.md explains the algorithm.
"""

import functools
import itertools
import math
import queue
import threading
import time
from collections import Counter, deque
from concurrent.futures import Future
from dataclasses import dataclass, field, replace

import numpy as np

from . import _core
from ._fields import brief, checked_fields, fits_type
from .errors import InvalidInputError, invalid
from .grasps import Grasp, GraspOptions, GraspSampler, scene_gripper
from .scene import Scene, SceneObject
from .solvers import PlanResult, resample

METHODS = ("ours", "rrt_connect", "fixed_goal", "vg_single", "vg_multi")
# TrajOpt statuses that reject a grasp pose before any optimisation: the gripper would hit an
# obstacle there, IK cannot reach it, or (asked for where a redraw is possible) every IK solution
# collides. The sampler draws again instead (PlannerOptions.grasp_draws).
REJECTED_GRASP = ("invalid_goal", "unreachable_goal", "goal_in_collision")
INITIALISATIONS = ("straight", "rrt_connect")
# What a grasp rejected for RRT-Connect's goals (_ik_goals) says, as TrajOpt would.
IK_REJECTIONS = {
    "goal_in_collision": "each IK solution found for the grasp pose is in collision",
    "unreachable_goal": "no IK solution for the grasp pose",
}


@dataclass(frozen=True)
class PlannerOptions:
    """Parameters of the grasp planners (the paper's Table I and its baselines)."""

    mu_max: float = 1e-3  # Final constraint tolerance: no answer violates a constraint (past its own tolerance) more.
    mu0_factor: float = 100.0  # mu0 = mu0_factor * mu_max: the relaxed tolerance of the first iterations.
    mu_decay: float = 0.1  # mu is multiplied by this at each commitment step, down to mu_max.
    max_iterations: int = 15  # MaxIters: outer iterations, each a grasp drawn until TrajOpt optimises towards one.
    waypoints: int = 25  # N0: waypoints over the whole horizon.
    commit_fraction: float = 0.2  # Share of the current horizon's waypoints committed per commitment step.
    max_committed: float = 0.4  # Upper bound on committed waypoints, as a share of N0.
    multi_grasps: int = 5  # Variable Goal multi-iteration: grasps tried.
    time_limit: float = 30.0  # Wall-clock budget of the whole query (s).
    safety_distance: float = 0.01  # d_safe of TrajOpt against obstacles and the robot itself (m).
    rrt_time_limit: float = 5.0  # RRT-Connect (baseline, initialisation): time cap per call (s), within time_limit.
    rrt_max_samples: int = 60000  # RRT-Connect's budget (1 to 1e8 samples; 1.8 s on Box Shelf here): it repeats.
    rrt_dynamic_domain: bool = True  # RRT-Connect initialisations: vgc's dynamic-domain variant (baseline: OMPL's).
    rrt_searches: int = 1  # RRT-Connect initialisations: searches raced on their own threads; fewest draws wins.
    grasp: GraspOptions = field(default_factory=GraspOptions)  # How grasps are sampled.
    trajopt_iterations: int = 40  # SQP iterations per TrajOpt run: a run still far off by then rarely succeeds.
    trajopt_refine_after_stall: bool = False  # TrajOpt runs try denser samples also where penalties left a collision.
    relaxed_stop: bool = False  # Runs at mu > mu_max stop once within mu: faster, but commit costlier waypoints.
    batch: int = 1  # At least this many grasps per commitment check, side by side (1: the paper's algorithm).
    workers: int = 1  # Threads for TrajOpt runs side by side (independent outer runs, refinements); same answer.
    grasp_draws: int = 100  # Draws per sampled grasp: one TrajOpt rejects before optimising is redrawn (1: the paper).
    initialisation: str = "straight"  # TrajOpt's start towards a grasp: "straight" (to IK; the paper) or "rrt_connect".
    refine_from_start: bool = True  # Refine each grasp also afresh from the start (False: the paper's way).
    refine_both: int = 4  # Ours: after this many grasps refined both ways, only the way with the cheapest candidate.
    refine_cheapest: int = 3  # Ours, once the way is decided: only outer runs among this many cheapest (0: all).
    rrt_fallback: int = 5  # Ours: after this many failed outer runs in a row, start from RRT-Connect (0: never).
    refine_loose: bool = True  # Ours: with no candidate after MaxIters, refine the successes found at mu > mu_max.
    stop_final_runs_early: bool = True  # Ours: once nothing more can be committed, outer runs stop within mu_max.

    def validate(self) -> "PlannerOptions":
        """These options in Python numbers; raises InvalidInputError naming the first field of the
        wrong type or out of range."""
        options = checked_fields(self, "PlannerOptions")
        options = replace(options, grasp=options.grasp.validate())
        checks = {
            "mu_max": 0 < options.mu_max <= 1,
            "mu0_factor": 1 <= options.mu0_factor <= 1e6,
            "mu_decay": 0 < options.mu_decay < 1,
            "max_iterations": 1 <= options.max_iterations <= 10**6,
            "waypoints": 4 <= options.waypoints <= _core.kMaxTrajOptWaypoints,
            "commit_fraction": 0 < options.commit_fraction < 1,
            "max_committed": 0 <= options.max_committed < 1,
            "multi_grasps": 1 <= options.multi_grasps <= 10**6,
            "time_limit": 0 < options.time_limit <= 1e6,
            "safety_distance": 0 <= options.safety_distance <= 1,
            "rrt_time_limit": 0 < options.rrt_time_limit <= 1e6,
            "rrt_max_samples": 1 <= options.rrt_max_samples <= 10**8,
            "rrt_searches": 1 <= options.rrt_searches <= _core.kMaxRrtSearches,
            "trajopt_iterations": 1 <= options.trajopt_iterations <= 10**6,
            "batch": 1 <= options.batch <= 10**6,
            "workers": 1 <= options.workers <= 64,
            "grasp_draws": 1 <= options.grasp_draws <= 1000,
            "initialisation": options.initialisation in INITIALISATIONS,
            "rrt_fallback": 0 <= options.rrt_fallback <= 10**6,
            "refine_both": 1 <= options.refine_both <= 10**6,
            "refine_cheapest": 0 <= options.refine_cheapest <= 10**6,
        }
        for name, ok in checks.items():
            if not ok:
                raise invalid("PlannerOptions", name, f"out of range: {getattr(options, name)!r}")
        return options


@dataclass(frozen=True)
class _Run:
    """One TrajOpt run to a grasp pose: from `start_group`, over `waypoints`, at `tolerance`."""

    start_group: np.ndarray
    pose: np.ndarray
    initial: np.ndarray | None
    tolerance: float
    waypoints: int
    rrt_seed: int | None = None  # Without `initial`: start from an RRT-Connect path seeded so (None: straight)
    redrawable: bool = False  # a grasp the sampler can replace: rejected when every IK solution collides
    polish: bool = True  # False: stop once every violation is within the tolerance


@dataclass(frozen=True)
class _Outcome:
    """What a TrajOpt run found, as plain data."""

    success: bool
    status: str
    trajectory: np.ndarray
    cost: float
    iterations: int
    solve_time: float
    constraint_violation: float
    initial: str = "straight"  # what TrajOpt started from: "straight", "rrt_connect" or "given"
    message: str = ""  # why it failed (TrajOpt's message)


@dataclass(frozen=True)
class _Solver:
    """Everything a TrajOpt run needs besides the run itself; the worker threads share it."""

    scene: Scene
    joints: list
    link: int
    target_index: int
    clearance: float
    options: PlannerOptions

    def run(self, run: _Run, deadline: float) -> _Outcome:
        """One TrajOpt run (after its RRT-Connect initialisation, if any), stopped at `deadline`
        (time.time()); none at all once it has passed. Its time counts both."""
        started = time.perf_counter()
        if deadline - time.time() <= 0:
            return _Outcome(False, "time_limit", np.zeros((0, len(self.joints))), 0.0, 0, 0.0, 0.0)
        start = self.scene.start.copy()
        start[self.joints] = run.start_group
        options = _core.TrajOptOptions()
        options.safety_distance = self.options.safety_distance
        options.object_safety_distance = {self.target_index: 0.5 * self.clearance}
        options.max_iterations = self.options.trajopt_iterations
        options.refine_after_stall = self.options.trajopt_refine_after_stall
        relaxed = run.tolerance > self.options.mu_max * (1 + 1e-9) and self.options.relaxed_stop
        options.stop_at_tolerance = relaxed or not run.polish
        options.require_free_ik = run.redrawable
        goal = _core.TrajOptGoal.poseGoal(self.link, run.pose)
        initial = run.initial
        # A grasp whose gripper hits an obstacle is rejected by TrajOpt in microseconds: not after an
        # IK search and an RRT-Connect search (on MotionBenchMaker's bookshelves, most draws).
        model = self.scene.collision_model
        if (
            initial is None
            and run.rrt_seed is not None
            and not _core.poseGoalClash(model, start, goal, run.tolerance, options)
        ):
            initial, rejection = self.rrt_path(start, run, deadline)
            if rejection is not None and run.redrawable:  # TrajOpt's own IK would only find it again
                empty = np.zeros((0, len(self.joints)))
                why = IK_REJECTIONS[rejection]
                return _Outcome(False, rejection, empty, 0.0, 0, time.perf_counter() - started, 0.0, message=why)
        source = "given" if run.initial is not None else "straight" if initial is None else "rrt_connect"
        options.time_limit = max(deadline - time.time(), 1e-3)
        initial = np.zeros((0, 0)) if initial is None else initial
        result = _core.solveTrajOpt(model, self.joints, start, goal, initial, run.tolerance, run.waypoints, options)
        return _Outcome(
            bool(result.success),
            result.status,
            np.asarray(result.trajectory),
            float(result.cost),
            int(result.iterations),
            time.perf_counter() - started,
            float(result.constraint_violation),
            source,
            result.message,
        )

    def rrt_path(self, start: np.ndarray, run: _Run, deadline: float) -> tuple[np.ndarray | None, str | None]:
        """An RRT-Connect path from `start` to a collision-free IK solution of the run's pose,
        resampled to its waypoints, or None where there is none (TrajOpt then starts from the
        straight line); and without a collision-free IK solution, why the grasp is to be rejected
        (_ik_goals)."""
        goals, rejection = _ik_goals(
            self.scene, self.joints, self.link, run.pose, start, run.rrt_seed, deadline - time.time()
        )
        if not goals:
            return None, rejection
        budget = min(self.options.rrt_time_limit, deadline - time.time())
        path = _core.planRrtConnect(
            self.scene.collision_model,
            self.joints,
            start,
            goals,
            _rrt_options(
                run.rrt_seed,
                budget,
                run.waypoints,
                self.options.rrt_max_samples,
                self.options.rrt_dynamic_domain,
                self.options.rrt_searches,
            ),
        )
        return (resample(np.asarray(path.trajectory), run.waypoints) if path.success else None), None


def collision_free_ik(
    scene: Scene, joints: list, link: int, pose: np.ndarray, start: np.ndarray, seed: int, time_limit: float
) -> list[np.ndarray]:
    """Group configurations that put `link` at `pose` without any collision (IK seeded with
    `seed`, at most 0.5 s or `time_limit`), continuous joints in [-pi, pi]: RRT-Connect's goals."""
    return _ik_goals(scene, joints, link, pose, start, seed, time_limit)[0]


def _ik_goals(
    scene: Scene, joints: list, link: int, pose: np.ndarray, start: np.ndarray, seed: int, time_limit: float
) -> tuple[list[np.ndarray], str | None]:
    """collision_free_ik's goals and, when there are none, TrajOpt's status for such a pose goal:
    unreachable_goal when IK gave up without a solution (or the pose is beyond reach),
    goal_in_collision when every solution collides; None when IK ran out of time first."""
    ik = _core.IkOptions()
    ik.seed = seed
    ik.time_limit = min(0.5, max(time_limit, 1e-3))
    found = _core.solveIk(scene.robot, joints, link, pose, start, ik)
    solutions = found.solutions
    model = scene.collision_model
    goals = [np.asarray(q)[joints] for q in solutions if not model.inCollision(q)]
    # IK gives a continuous joint the angle nearest its start. RRT-Connect's space does not wrap: it
    # samples such a joint in [-pi, pi], and a goal outside widens the box it samples (on Box Shelf,
    # 41 of 50 RRT-Connect baseline queries solved instead of 46), so its goals take the angle there.
    continuous = [k for k, j in enumerate(joints) if scene.robot.joints[j].type == _core.JointType.Continuous]
    for goal in goals:
        goal[continuous] = [math.remainder(angle, 2 * math.pi) for angle in goal[continuous]]
    if goals:
        return goals, None
    if solutions:
        return goals, "goal_in_collision"
    return goals, None if found.timed_out else "unreachable_goal"


def _rrt_options(
    seed: int, time_limit: float, waypoints: int, max_samples: int, dynamic_domain: bool, searches: int = 1
) -> _core.RrtConnectOptions:
    options = _core.RrtConnectOptions()
    options.seed = seed
    options.searches = searches
    options.time_limit = max(time_limit, 1e-3)
    options.max_samples = max_samples
    options.dynamic_domain = dynamic_domain
    options.waypoints = waypoints
    return options


class _PriorityPool:
    """Worker threads that take the most urgent task first: outer runs, the chain every later
    iteration waits for, before refinements, on which only the final choice depends."""

    def __init__(self, workers: int):
        self._tasks = queue.PriorityQueue()
        self._order = itertools.count()  # first come, first served within a priority
        self._threads = [threading.Thread(target=self._work, daemon=True) for _ in range(workers)]
        for thread in self._threads:
            thread.start()

    def submit(self, priority: int, task, *args) -> Future:
        future = Future()
        self._tasks.put((priority, next(self._order), future, task, args))
        return future

    def _work(self) -> None:
        while True:
            _, _, future, task, args = self._tasks.get()
            if task is None:
                return
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(task(*args))
            except BaseException as error:  # handed to whoever waits for the result
                future.set_exception(error)

    def __enter__(self) -> "_PriorityPool":
        return self

    def __exit__(self, *exc) -> None:
        # Whatever is still queued (a query that raised) can serve nothing: drop it, then stop.
        while True:
            try:
                future = self._tasks.get_nowait()[2]
            except queue.Empty:
                break
            future.cancel()
        for _ in self._threads:
            self._tasks.put((math.inf, next(self._order), None, None, ()))
        for thread in self._threads:
            thread.join()


class _Deferred:
    """A task run where its result is first asked for: without workers, a speculative outer run
    that is cancelled costs nothing."""

    def __init__(self, task, *args):
        self._task, self._args, self._result = task, args, None

    def result(self):
        if self._task is not None:
            self._result, self._task = self._task(*self._args), None
        return self._result

    def cancel(self) -> bool:
        self._task = None
        return True


# Runs submitted ahead of the one taken: enough to keep the workers busy, few enough that an
# iteration limit of millions queues no more than these.
LOOKAHEAD = 64


class _Window:
    """The runs of consecutive iterations, each submitted (`submit(k)`) at most LOOKAHEAD ahead of
    the one taken; none are taken once the query's time has run out."""

    def __init__(self, submit, iterations: range):
        self._submit, self._iterations = submit, iterations
        self._runs = deque()
        self._submitted = 0
        self._fill()

    def _fill(self) -> None:
        while self._submitted < len(self._iterations) and len(self._runs) < LOOKAHEAD:
            self._runs.append(self._submit(self._iterations[self._submitted]))
            self._submitted += 1

    def take(self) -> "_Draws | None":
        """The next iteration's draws, or None where it would have started after the deadline (the
        rest are cancelled)."""
        draws = self._runs.popleft().result()
        if draws is None:
            self.cancel()
        else:
            self._fill()
        return draws

    def resubmit(self) -> None:
        """Submits the runs not yet taken again, reading how they start anew."""
        waiting = self._iterations[self._submitted - len(self._runs) : self._submitted]
        for run in self._runs:
            run.cancel()
        self._runs = deque(self._submit(k) for k in waiting)

    def cancel(self) -> None:
        for run in self._runs:
            run.cancel()
        self._runs.clear()
        self._submitted = len(self._iterations)


@dataclass(frozen=True)
class _Draws:
    """An outer iteration's draws: the grasps TrajOpt rejected before optimising, then the grasp
    it optimised towards and what it found."""

    rejected: list  # (grasp, outcome)
    grasp: Grasp
    outcome: _Outcome
    refine_seed: int  # seeds the RRT-Connect start of this grasp's refinement from the start, if it takes one


@dataclass
class _Query:
    """What every method shares: the scene, its target, the sampler, the clock and the run log."""

    scene: Scene
    target: str
    options: PlannerOptions
    seed: int
    rng: np.random.Generator
    sampler: GraspSampler
    started: float
    solver: _Solver
    recording: object = None
    pool: _PriorityPool | None = None
    runs: list = field(default_factory=list)

    @property
    def joints(self) -> list:
        return self.solver.joints

    @property
    def link(self) -> int:
        return self.solver.link

    def remaining(self) -> float:
        return self.options.time_limit - (time.perf_counter() - self.started)

    def deadline(self) -> float:
        """The query's deadline on time.time()'s clock, which the solvers read."""
        return time.time() + self.remaining()

    def iteration_rng(self, iteration: int) -> np.random.Generator:
        """The generator of one outer iteration's draws (the iteration-th child of the query's seed):
        what an iteration draws depends on no other iteration, so independent ones can run in any
        order, or side by side."""
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(iteration,)))

    def submit(self, run: _Run) -> Future:
        """A refinement in the background on a worker thread (or now, without workers), within the
        query's time budget."""
        if self.pool is not None:
            return self.pool.submit(1, self.solver.run, run, self.deadline())
        done = Future()
        done.set_result(self.solver.run(run, self.deadline()))
        return done

    def submit_draws(self, iteration: int, *args) -> Future | _Deferred:
        """An outer iteration's draws and run (`_draws`) ahead of any refinement on the worker threads;
        without workers, deferred until its result is asked for."""
        if self.pool is not None:
            return self.pool.submit(0, _draws, self, iteration, *args, self.deadline())
        return _Deferred(lambda: _draws(self, iteration, *args, self.deadline()))

    def reserve(self) -> int:
        """A place in the iteration log for a result that comes later (log(..., at=place))."""
        self.runs.append(None)
        return len(self.runs) - 1

    @functools.cached_property
    def start_orientation(self) -> np.ndarray:
        """The gripper's orientation (base frame) at the query's start."""
        return _core.linkPose(self.scene.robot, self.scene.start, self.link)[:3, :3]

    def facing(self, grasp: Grasp) -> Grasp:
        """Of the grasp and its symmetric twin (the pads swapped), the one nearer the gripper's
        orientation at the query's start: the wrist then turns least over the whole motion. Not at a
        committed end: there the arm is mid-turn, and the twin nearer it is often the costlier one
        from the start (Box Table, docs/grasps.md), which refinements afresh and later commitments
        then inherit."""
        twin = grasp.flipped()
        turn = [np.trace(self.start_orientation.T @ g.pose[:3, :3]) for g in (grasp, twin)]
        return grasp if turn[0] >= turn[1] else twin

    def log(self, iteration: int, kind: str, grasp: Grasp, result, at: int | None = None, **state) -> None:
        entry = {
            "iteration": iteration,
            "kind": kind,
            "grasp": grasp.parameters,
            "success": bool(result.success),
            "cost": float(result.cost),
            "status": result.status,
            "waypoints": int(len(result.trajectory)),
            "sqp_iterations": result.iterations,
            "solve_time_s": result.solve_time,
            "constraint_violation": result.constraint_violation,
            "initial": result.initial,
            "message": result.message,
            **state,
        }
        if at is None:
            self.runs.append(entry)
        else:
            self.runs[at] = entry
        if self.recording is not None and kind != "rejected":  # a rejected grasp has no trajectory
            afresh = kind == "refinement" and result.initial != "given"  # see refine_from_start
            self.recording.log_attempt(
                iteration,
                "refinement_afresh" if afresh else kind,
                result.trajectory,
                result.success,
                result.cost,
                None if afresh else state.get("committed"),  # ours' runs from committed waypoints
            )


def plan(
    scene: Scene,
    target: str | None = None,
    method: str = "ours",
    seed: int = 0,
    options: PlannerOptions | None = None,
    recording=None,
) -> PlanResult:
    """Plans a trajectory from the scene's start to a grasp of `target` (default: the scene's target).

    `recording` (a vgc.recording.Recording) receives every grasp, TrajOpt run and commitment step.
    """
    if not isinstance(scene, Scene):
        raise invalid("plan", "scene", f"expected a vgc Scene (vgc.load_scene), got {type(scene).__name__}")
    scene = scene.snapshot()  # edited meanwhile or later, the caller's scene changes neither plan nor result
    if recording is not None:
        from .recording import Recording  # rerun loads only when a recording is asked for

        if not isinstance(recording, Recording):
            raise invalid("plan", "recording", f"expected a vgc.recording.Recording, got {brief(recording)}")
    if options is not None and not isinstance(options, PlannerOptions):
        raise invalid("plan", "options", f"expected PlannerOptions (planner_options), got {type(options).__name__}")
    options = (options or PlannerOptions()).validate()
    if method not in METHODS:
        raise invalid("plan", "method", f"unknown method '{method}' (one of {', '.join(METHODS)})")
    if not fits_type(seed, int) or not 0 <= seed < 2**32:
        raise invalid("plan", "seed", "must be an integer in [0, 2**32)")
    seed = int(seed)
    if target is not None and not isinstance(target, str):
        raise invalid("plan", "target", f"expected an object id (str), got {brief(target)}")
    target = scene.target if target is None else target
    if target is None:
        problem = "the scene names no target: pass one (plan's target, vgc plan --target)"
        raise invalid(scene.source or scene.name, "target", problem)
    started = time.perf_counter()
    sampler = GraspSampler(scene, target, scene_gripper(scene), options.grasp)
    joints = list(scene.robot.group(scene.group))
    link = scene.robot.linkIndex(sampler.gripper.link)
    solver = _Solver(scene, joints, link, scene.objects.index(sampler.object), sampler.options.clearance, options)
    query = _Query(scene, target, options, seed, np.random.default_rng(seed), sampler, started, solver, recording)
    if method == "fixed_goal":
        check_fixed_grasp(scene, target, sampler)
    if recording is not None:  # the input checked: the recording's file is made at its first entry, later
        recording.log_target(target)
    reason = scene.invalidity(scene.start)
    if reason:
        return _finish(query, method, seed, None, None, "invalid_start", f"the start configuration is {reason}")
    out_of_reach = _beyond_reach(scene, joints, link, sampler.object)
    if out_of_reach:
        return _finish(query, method, seed, None, None, "target_out_of_reach", out_of_reach)
    run = {
        "ours": _ours,
        "rrt_connect": _rrt_connect,
        "fixed_goal": _fixed_goal,
        "vg_single": lambda q: _variable_goal(q, 1),
        "vg_multi": lambda q: _variable_goal(q, options.multi_grasps),
    }[method]
    if options.workers > 1 and method in ("ours", "vg_multi"):
        # The solvers release the GIL, and Ipopt solves run concurrently with vgc's linear solver.
        with _PriorityPool(options.workers) as pool:
            query.pool = pool
            trajectory, grasp, status, message = run(query)
    else:
        trajectory, grasp, status, message = run(query)
    return _finish(query, method, seed, trajectory, grasp, status, message)


def _beyond_reach(scene: Scene, joints: list, link: int, target: SceneObject) -> str:
    """Why no grasp of `target` can be reached, or "": every grasp puts the gripper's centre point
    inside the target, and the group cannot take it farther than its reach ball (reachBall)."""
    ball = _core.reachBall(scene.robot, joints, link, scene.start)
    nearest = ball.centreDistance(target.position) - target.bounding_radius()
    if nearest <= ball.radius:
        return ""
    return (
        f"target '{target.id}' is out of reach: all of it is at least {nearest:.2f} m from the arm's first turning "
        f"joint, wherever the group can move that joint, and the gripper reaches {ball.radius:.2f} m from there"
    )


def _finish(query: _Query, method, seed, trajectory, grasp, status, message) -> PlanResult:
    success = trajectory is not None
    scene = query.scene
    if trajectory is None:
        trajectory = np.zeros((0, len(query.joints)))
    cost = float(_core.trajectoryCost(trajectory)) if success else 0.0
    if query.recording is not None:
        query.recording.log_result(trajectory, success, cost, grasp)
    details = {
        "target": query.target,
        "grasp": None if grasp is None else {**grasp.to_dict(), "parameters": grasp.parameters},
        **_run_counts(query.runs),
        "iterations": query.runs,
        "options": _options_dict(query.options),
    }
    return PlanResult(
        success, method, scene, trajectory, cost, time.perf_counter() - query.started, seed, status, message, details
    )


def _options_dict(options: PlannerOptions) -> dict:
    values = {k: v for k, v in vars(options).items() if k != "grasp"}
    values["grasp"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(options.grasp).items()}
    return values


def _sample(query: _Query, rng: np.random.Generator) -> Grasp:
    """A random grasp, turned to face the gripper at the query's start."""
    return query.facing(query.sampler.sample(rng))


def _draws(
    query: _Query,
    iteration: int,
    start_group: np.ndarray,
    tolerance: float,
    waypoints: int,
    rrt: bool,
    polish: bool,
    deadline: float,
) -> _Draws:
    """One outer iteration: TrajOpt from `start_group` to a random grasp (from an RRT-Connect path
    to it where `rrt`, else from the straight line), all drawn from the iteration's own generator. A
    grasp TrajOpt rejects before optimising is drawn again, up to grasp_draws draws, so an iteration
    mostly ends in a run that optimised. None where it starts after `deadline`: an iteration limit
    beyond what the budget allows costs nothing. Pure: the caller logs and records what it returns,
    in order."""
    if deadline - time.time() <= 0:
        return None
    rng = query.iteration_rng(iteration)
    rejected = []
    for draw in range(query.options.grasp_draws):
        grasp = _sample(query, rng)
        redrawable = draw + 1 < query.options.grasp_draws
        rrt_seed = int(rng.integers(2**31)) if rrt else None
        run = _Run(start_group, grasp.pose, None, tolerance, waypoints, rrt_seed, redrawable, polish)
        outcome = query.solver.run(run, deadline)
        if not (redrawable and outcome.status in REJECTED_GRASP):
            break
        rejected.append((grasp, outcome))
    return _Draws(rejected, grasp, outcome, int(rng.integers(2**31)))


def _take(query: _Query, iteration: int, draws: _Draws, state: dict) -> None:
    """Logs and records an iteration's draws: its rejected grasps, then its outer run, each with
    the commitment state."""
    for grasp, outcome in draws.rejected:
        if query.recording is not None:
            query.recording.log_grasp(iteration, grasp)
        query.log(iteration, "rejected", grasp, outcome, **state)
    if query.recording is not None:
        query.recording.log_grasp(iteration, draws.grasp)
    query.log(iteration, "outer", draws.grasp, draws.outcome, **state)


def _always_rrt(query: _Query) -> bool:
    return query.options.initialisation == "rrt_connect"


def _variable_goal(query: _Query, grasps: int):
    """Variable Goal baselines: TrajOpt at mu_max to `grasps` random grasps, side by side with
    workers; the cheapest success wins."""
    start = query.scene.start[query.joints]
    options = query.options
    rrt = _always_rrt(query)
    runs = _Window(lambda k: query.submit_draws(k, start, options.mu_max, options.waypoints, rrt, True), range(grasps))
    best = None
    for iteration in range(grasps):
        draws = runs.take()
        if draws is None:
            break
        _take(query, iteration, draws, {})
        if draws.outcome.success and (best is None or draws.outcome.cost < best[0].cost):
            best = (draws.outcome, draws.grasp)
    return _best_or_failure(query, best)


def check_fixed_grasp(scene: Scene, target: str, sampler: GraspSampler) -> None:
    """Raises unless Fixed Goal can plan: the scene has a hand-chosen grasp, of `target`, that
    `sampler` (with the plan's grasp options) could draw."""
    source = scene.source or scene.name
    spec = scene.fixed_grasp
    if spec is None:
        raise invalid(source, "fixed_grasp", "the scene has no hand-chosen grasp")
    if target != scene.target:
        raise invalid("plan", "target", f"Fixed Goal's hand-chosen grasp is of '{scene.target}', not '{target}'")
    try:
        sampler.check(spec["face"], spec["theta"], spec["s"], spec.get("alpha", 0.0), source, "fixed_grasp.")
    except InvalidInputError as error:  # the scene was read with the default grasp options
        problem = str(error)[len(f"{error.source}: {error.field}: ") :]
        raise invalid(source, error.field, f"{problem}, under these GraspOptions") from None


def _fixed_goal(query: _Query):
    """Fixed Goal baseline: TrajOpt once to the scene's hand-chosen grasp (check_fixed_grasp)."""
    spec = query.scene.fixed_grasp
    start = query.scene.start[query.joints]
    grasp = query.facing(query.sampler.grasp(spec["face"], spec["theta"], spec["s"], spec.get("alpha", 0.0)))
    if query.recording is not None:
        query.recording.log_grasp(0, grasp)
    seed = int(query.rng.integers(2**31)) if _always_rrt(query) else None
    run = _Run(start, grasp.pose, None, query.options.mu_max, query.options.waypoints, seed)
    result = query.solver.run(run, query.deadline())
    query.log(0, "outer", grasp, result)
    return _best_or_failure(query, (result, grasp) if result.success else None)


def _rrt_connect(query: _Query):
    """RRT-Connect baseline: one random grasp, its collision-free IK solutions as the goal set (a
    grasp without any is redrawn, up to grasp_draws draws)."""
    scene, model = query.scene, query.scene.collision_model
    for _ in range(query.options.grasp_draws):
        grasp = _sample(query, query.rng)
        if query.recording is not None:
            query.recording.log_grasp(0, grasp)
        seed = int(query.rng.integers(2**31))
        goals = collision_free_ik(scene, query.joints, query.link, grasp.pose, scene.start, seed, query.remaining())
        if goals or query.remaining() <= 0:
            break
        query.runs.append(
            {
                "iteration": 0,
                "kind": "rejected",
                "grasp": grasp.parameters,
                "success": False,
                "status": "grasp_unreachable",
            }
        )
    if not goals and query.remaining() <= 0:
        return None, None, "time_limit", "the time limit ran out before a grasp had a collision-free IK solution"
    if not goals:
        return None, None, "grasp_unreachable", "no collision-free IK solution for the sampled grasp"
    budget = min(query.options.rrt_time_limit, query.remaining())
    # The paper's baseline: OMPL's RRTConnect, whatever ours' initialisations use.
    options = _rrt_options(
        int(query.rng.integers(2**31)), budget, query.options.waypoints, query.options.rrt_max_samples, False
    )
    result = _core.planRrtConnect(model, query.joints, scene.start, goals, options)
    query.runs.append(
        {
            "iteration": 0,
            "kind": "rrt_connect",
            "grasp": grasp.parameters,
            "success": bool(result.success),
            "cost": float(result.cost),
            "status": result.status,
            "waypoints": int(len(result.trajectory)),
            "samples": int(result.samples),
            "solve_time_s": float(result.planning_time),
        }
    )
    if query.recording is not None:
        query.recording.log_attempt(0, "outer", result.trajectory, result.success, result.cost)
    if not result.success:
        return None, None, result.status, f"RRT-Connect: {result.status}"
    return np.asarray(result.trajectory), grasp, "solved", ""


def _ours(query: _Query):
    """Variable grasp pose with commitment (Section II-C).

    Each outer iteration samples a grasp and runs TrajOpt over the current horizon: N waypoints
    from the last committed waypoint, at tolerance mu. After s_thres successes the cheapest one's
    first waypoints are committed (N shrinks), mu tightens towards mu_max and s_thres grows by one.
    Whenever mu <= mu_max, a success is refined: committed + current waypoints re-optimised over the
    whole horizon, and a valid result becomes a candidate. The answer is the cheapest candidate.

    The loop is the paper's, run a window at a time: with s successes since the last commitment,
    none of the next s_thres - s iterations can change the horizon or mu the others start from (at
    most the last can complete the s_thres successes), and once nothing more can be committed at
    mu_max none of the remaining ones can. A window's runs go to the workers side by side, and their
    results are taken in order, so the answer does not depend on the number of workers.

    Beyond the paper: once `rrt_fallback` outer runs that optimised have failed in a row, every
    later run towards a sampled grasp starts from an RRT-Connect path instead of a straight line
    (the window's later runs start again so); with `refine_loose`, a query that ends without a
    candidate refines the successes it found at mu > mu_max; and with `stop_final_runs_early`, once
    nothing more can be committed, an outer run stops within mu_max and leaves the polish to its
    refinement.
    """
    options = query.options
    rrt = _always_rrt(query)
    failures = 0  # outer runs that optimised and failed, in a row
    mu = options.mu0_factor * options.mu_max
    committed = query.scene.start[query.joints][None, :].copy()  # row 0 is the start
    horizon, successes, threshold = options.waypoints, 0, 1
    limit = int(np.floor(options.max_committed * options.waypoints))
    pending, refinements = [], []
    loose = []  # successes at mu > mu_max, with the committed waypoints and the state they had
    ways = None  # the refinement ways of later grasps, once decided (_refinement_ways)
    outer_costs = []  # of the outer runs that succeeded at mu_max, in order (_ways)
    iteration = 0
    while iteration < options.max_iterations and query.remaining() > 0:
        at_mu_max = mu <= options.mu_max * (1 + 1e-9)
        room = min(limit - (len(committed) - 1), horizon - 3)  # waypoints a commitment may still take
        settled = at_mu_max and room <= 0  # commitments can change neither mu nor the horizon any more
        # After the last commitment an outer run's trajectory is only its refinement's start, and
        # the refinement polishes it: polishing it twice lengthens the chain of outer runs.
        polish = not (settled and options.stop_final_runs_early)
        width = options.max_iterations if settled else max(options.batch, threshold - successes)
        window = range(iteration, min(iteration + width, options.max_iterations))
        start = (committed[-1], mu, horizon)
        # `rrt` as it is when a run is submitted: the fallback below submits the later ones again.
        runs = _Window(lambda k, start=start, polish=polish: query.submit_draws(k, *start, rrt, polish), window)  # noqa: B023
        for position, k in enumerate(window):
            state = {"mu": mu, "horizon": horizon, "committed": len(committed) - 1, "s_thres": threshold}
            draws = runs.take()
            if draws is None:
                break
            result = draws.outcome
            successes += int(result.success)
            state["s"] = successes  # counted after this run, for its records and its refinements'
            if result.status not in REJECTED_GRASP:
                failures = 0 if result.success else failures + 1
            _take(query, k, draws, state)
            if result.success:
                entry = (k, draws.grasp, result, draws.refine_seed)
                pending.append(entry)
                if at_mu_max:  # nothing later depends on a refinement but the final choice
                    ways = ways or _refinement_ways(query, refinements)
                    outer_costs.append(result.cost)
                    refinements += _refine(query, [entry], committed, rrt, state, _ways(ways, outer_costs, options))
                else:
                    loose.append((entry, committed, state))
            # Straight lines that keep failing meet obstacles they cannot leave (a cage, a deep box):
            # the paper's scenes failed at most 4 in a row in 1,200 queries (docs/grasps.md).
            if not rrt and 0 < options.rrt_fallback <= failures:
                rrt = True
                runs.resubmit()  # the window's later runs started from straight lines
            if successes >= threshold and (settled or position + 1 == len(window)):
                best = min(pending, key=lambda entry: entry[2].cost)[2].trajectory
                count = min(int(np.ceil(options.commit_fraction * horizon)), room)
                if count > 0:
                    committed = np.vstack([committed, best[1 : count + 1]])
                    horizon -= count
                mu = max(mu * options.mu_decay, options.mu_max)
                threshold += 1
                successes, pending = 0, []
            if query.recording is not None:
                query.recording.log_state(k, mu, horizon, successes, threshold, committed)
        iteration = window.stop
    candidates = _candidates(query, refinements)
    if not candidates and options.refine_loose and query.remaining() > 0:
        # The iterations ran out before mu reached mu_max, or none succeeded there: the successes at a
        # looser tolerance, refined at mu_max, are the last chance (a cage's runs from RRT-Connect
        # paths, docs/grasps.md).
        late = []
        for entry, committed_then, state in loose:
            late += _refine(query, [entry], committed_then, rrt, state, BOTH_WAYS)
        candidates = _candidates(query, late)
    best = min(candidates, key=lambda entry: entry[0].cost) if candidates else None
    return _best_or_failure(query, best)


@dataclass(frozen=True)
class _Refinement:
    """A submitted refinement: the outer iteration and grasp it refines, the state logged with it,
    its place in the log, the way it starts (afresh, or from the committed waypoints), and its run."""

    iteration: int
    grasp: Grasp
    state: dict
    place: int
    afresh: bool
    future: Future


COMMITTED, AFRESH = False, True  # the ways to refine a grasp (_Refinement.afresh)
BOTH_WAYS = (COMMITTED, AFRESH)


def _refine(query: _Query, entries: list, committed: np.ndarray, rrt: bool, state: dict, ways: tuple) -> list:
    """Submits the refinements of successful outer runs (iteration, grasp, outcome, refine seed):
    the committed waypoints joined to each solution, optimised over the whole horizon at mu_max,
    and with refine_from_start (AFRESH in `ways`) the same grasp afresh from the start. Returns
    what _candidates collects."""
    options = query.options
    full = (options.mu_max, options.waypoints)
    fresh_run = options.refine_from_start and len(committed) > 1  # with nothing committed the outer run was that
    runs = []
    if COMMITTED in ways or not fresh_run:
        runs += [
            (
                entry,
                COMMITTED,
                _Run(committed[0], entry[1].pose, np.vstack([committed[:-1], entry[2].trajectory]), *full),
            )
            for entry in entries
        ]
    if fresh_run and AFRESH in ways:
        runs += [
            (entry, AFRESH, _Run(committed[0], entry[1].pose, None, *full, entry[3] if rrt else None))
            for entry in entries
        ]
    return [_Refinement(entry[0], entry[1], state, query.reserve(), way, query.submit(run)) for entry, way, run in runs]


def _refinement_ways(query: _Query, refinements: list) -> tuple | None:
    """The ways to refine later grasps, once `refine_both` grasps have been refined both ways: the
    one of the two that gave the cheapest candidate among them. None (both ways) before, or while
    neither has given one. In each of the paper's scenes one way gives nearly every answer (afresh
    on Box Shelf, from the committed waypoints on Box Table), and the other way's refinements are
    wasted time (docs/grasps.md).

    It waits for those refinements: the decision depends on no worker's timing."""
    by_iteration = {}
    for refinement in refinements:
        by_iteration.setdefault(refinement.iteration, []).append(refinement)
    pairs = [pair for pair in by_iteration.values() if len(pair) == 2]
    if len(pairs) < query.options.refine_both:
        return None
    cheapest = {}
    for refinement in (r for pair in pairs for r in pair):
        outcome = refinement.future.result()
        if outcome.success:
            cheapest[refinement.afresh] = min(cheapest.get(refinement.afresh, math.inf), outcome.cost)
    if not cheapest or len(set(cheapest.values())) < len(cheapest):
        return None
    return (min(cheapest, key=cheapest.get),)


def _ways(ways: tuple | None, outer_costs: list, options: PlannerOptions) -> tuple:
    """The ways to refine the latest success at mu_max (the last of `outer_costs`): both until the
    ways are decided; then the decided one, and only if the success's outer run is among the
    `refine_cheapest` cheapest so far (0: every one): its cost ranks the refinement's own either way
    (docs/grasps.md)."""
    if ways is None:
        return BOTH_WAYS
    if options.refine_cheapest > 0:
        cheaper = sum(cost < outer_costs[-1] for cost in outer_costs)
        return ways if cheaper < options.refine_cheapest else ()
    return ways


def _candidates(query: _Query, refinements: list) -> list:
    """The valid refinements (outcome, grasp), each logged at its place, in the order submitted; each
    cheaper than those before it recorded as the candidate."""
    candidates = []
    for refinement in refinements:
        refined = refinement.future.result()
        query.log(
            refinement.iteration, "refinement", refinement.grasp, refined, at=refinement.place, **refinement.state
        )
        if refined.success:
            cheapest = all(refined.cost < outcome.cost for outcome, _ in candidates)
            candidates.append((refined, refinement.grasp))
            if query.recording is not None and cheapest:
                query.recording.log_candidate(refinement.iteration, refined.trajectory, refined.cost)
    return candidates


def _best_or_failure(query: _Query, best):
    if best is not None:
        return np.asarray(best[0].trajectory), best[1], "solved", ""
    timed_out = query.remaining() <= 0
    status = "time_limit" if timed_out else "no_solution"
    reason = "the time limit ran out" if timed_out else "no TrajOpt run gave a valid trajectory"
    return None, None, status, f"{reason} ({_outcome_summary(query.runs)})"


def _run_counts(runs) -> dict:
    """The result's `trajopt_runs` (outer runs and refinements that optimised: not those rejected
    before optimising, nor those the time limit stopped before their first SQP iteration, or before
    they began) and `rejected_grasps` (grasps rejected before optimising: those drawn again, and an
    iteration's last draw)."""
    rejected = sum(r["kind"] == "rejected" or (r["kind"] == "outer" and r["status"] in REJECTED_GRASP) for r in runs)
    optimised = sum(
        r["kind"] in ("outer", "refinement")
        and r["status"] not in REJECTED_GRASP
        and not (r["status"] == "time_limit" and r["sqp_iterations"] == 0)
        for r in runs
    )
    return {"trajopt_runs": optimised, "rejected_grasps": rejected}


def _outcome_summary(runs) -> str:
    """What a query's runs came to, e.g. '0 TrajOpt run(s), 1500 grasp(s) rejected before
    optimising; unreachable_goal 1422, invalid_goal 78' (statuses most frequent first), then the
    last run's message that gives one: where every grasp is rejected, it names the obstacle in the
    gripper's way (a target too flat to grasp clear of its table)."""
    counts = _run_counts(runs)
    statuses = Counter(r["status"] for r in runs).most_common()
    listed = ", ".join(f"{status} {count}" for status, count in statuses)
    trajopt, rejected = counts["trajopt_runs"], counts["rejected_grasps"]
    summary = f"{trajopt} TrajOpt run(s), {rejected} grasp(s) rejected before optimising"
    summary = f"{summary}; {listed}" if listed else summary
    last = next((r["message"] for r in reversed(runs) if r.get("message")), "")
    return f"{summary}; the last: {last}" if last else summary


def planner_options_from(fields: dict) -> PlannerOptions:
    """planner_options from flat field names, "grasp.NAME" for a GraspOptions field (as `--option`
    names them)."""
    overrides = {}
    for name, value in fields.items():
        if name.startswith("grasp."):
            overrides.setdefault("grasp", {})[name[len("grasp.") :]] = value
        else:
            overrides[name] = value
    return planner_options(**overrides)


def planner_options(**overrides) -> PlannerOptions:
    """PlannerOptions with some fields replaced (grasp options by a GraspOptions, or a dict of some
    of its fields, under 'grasp')."""
    grasp = overrides.pop("grasp", None)
    if isinstance(grasp, GraspOptions):
        grasp = {name: getattr(grasp, name) for name in GraspOptions.__dataclass_fields__}
    if grasp is not None and not isinstance(grasp, dict):
        raise invalid(
            "PlannerOptions", "grasp", f"expected GraspOptions or a dict of its fields, got {type(grasp).__name__}"
        )
    for name in overrides:
        if name not in PlannerOptions.__dataclass_fields__:
            raise invalid("PlannerOptions", name, "no such option")
    for name in grasp or {}:
        if name not in GraspOptions.__dataclass_fields__:
            raise invalid("GraspOptions", name, "no such option")
    options = replace(PlannerOptions(), **overrides)
    if grasp is not None:
        options = replace(options, grasp=replace(options.grasp, **grasp))
    return options.validate()
