"""The two trajectory solvers behind one call: TrajOpt (Ipopt) and RRT-Connect (OMPL).

Every planner in vgc reports a `PlanResult`, whose JSON form is the contract in docs/results.md.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._fields import Fields, fits_type, is_number, real_vector
from .errors import invalid
from .scene import Scene
from .scene_io import joint_values, onto_limits

SOLVERS = ("trajopt", "rrt_connect", "rrt_connect_dd")
"""`rrt_connect` is OMPL's RRTConnect; `rrt_connect_dd` vgc's RRT-Connect with dynamic domains, balanced
trees and half steps (on OMPL's classes), for goals in pockets such as between shelf boards."""
RRT_SOLVERS = ("rrt_connect", "rrt_connect_dd")


@dataclass
class PlanResult:
    """A planner's answer: the trajectory (waypoints x group joints, row 0 = start) and its metrics."""

    success: bool
    method: str
    scene: Scene
    trajectory: np.ndarray
    cost: float
    planning_time_s: float
    seed: int
    status: str
    message: str = ""
    details: dict = field(default_factory=dict)

    @property
    def joint_names(self) -> list[str]:
        """The columns of `trajectory`: the scene's planning-group joints."""
        return self.scene.joint_names

    def __repr__(self) -> str:
        outcome = f"cost={self.cost:.4g}" if self.success else f"status={self.status!r}"
        return (
            f"PlanResult({self.method} on {self.scene.name!r}, seed={self.seed}, success={self.success}, {outcome}, "
            f"{len(self.trajectory)} waypoints, {self.planning_time_s:.3g} s)"
        )

    def to_json(self) -> dict:
        scene = self.scene
        return {
            "success": bool(self.success),
            "method": self.method,
            "seed": int(self.seed),
            "scene": scene.name,
            "scene_source": scene.source,
            "cost": float(self.cost),
            "planning_time_s": float(self.planning_time_s),
            "status": self.status,
            "message": self.message,
            "joint_names": self.joint_names,
            "trajectory": np.asarray(self.trajectory, dtype=float).tolist(),
            "waypoints": int(len(self.trajectory)),
            "fixed_joints": scene.fixed_joints,
            "obstacles": [o.to_dict() for o in scene.objects],
            **self.details,
        }


def joint_goal(scene: Scene, goal: dict[str, float], source: str = "goal") -> np.ndarray:
    """A goal given as {joint: value}, in the scene's group order; every group joint is required,
    within its limits. A joint outside the group stays as it starts, so a goal may name one only
    at its start value."""
    if not isinstance(scene, Scene):
        raise invalid(source, "scene", f"expected a vgc Scene (vgc.load_scene), got {type(scene).__name__}")
    if not isinstance(goal, dict):
        raise invalid(source, "goal", f"expected a mapping of joint names to values, got {type(goal).__name__}")
    missing = [name for name in scene.joint_names if name not in goal]
    if missing:
        raise invalid(source, "goal", f"no value for group joint(s) {', '.join(missing)}")
    movable = {joint.name: i for i, joint in enumerate(scene.robot.joints)}
    for name, value in goal.items():
        if not fits_type(value, float):
            raise invalid(source, f"goal.{name}", f"must be a finite number, got {value!r}")
        if name not in scene.joint_names and (name not in movable or abs(value - scene.start[movable[name]]) > 1e-9):
            held = f"starts at {scene.start[movable[name]]}" if name in movable else "is not movable"
            raise invalid(
                source, f"goal.{name}", f"not in planning group '{scene.group}', which is planned alone; it {held}"
            )
    full = joint_values(scene.robot, goal, scene.start, Fields(source), "goal")  # names a joint beyond its limits
    return full[list(scene.robot.group(scene.group))]


def solve(
    scene: Scene,
    goal: np.ndarray,
    solver: str = "trajopt",
    seed: int = 0,
    waypoints: int = 30,
    time_limit: float = 10.0,
    tolerance: float = 1e-3,
    initial: str = "straight",
    rrt_searches: int = 1,
) -> PlanResult:
    """Plans from the scene's start to a joint goal (group order).

    `initial` (TrajOpt only): "straight" for the joint-space line, or "rrt_connect" (or
    "rrt_connect_dd") to start from that solver's path resampled to `waypoints` (seeded with
    `seed`). RRT-Connect here is bounded by `time_limit` alone, as `vgc solve --time-limit` asks: a
    seed repeats unless the limit cuts the search (the grasp planner bounds it by samples instead,
    `rrt_max_samples`). `rrt_searches` RRT-Connect searches race on their own threads, each seeded
    from `seed`; the one that drew the fewest samples wins, so a seed still repeats.
    """
    if solver not in SOLVERS:
        raise invalid("solve", "solver", f"unknown solver '{solver}' (one of {', '.join(SOLVERS)})")
    if initial not in ("straight", *RRT_SOLVERS):
        raise invalid("solve", "initial", f"unknown initial trajectory '{initial}'")
    if not fits_type(waypoints, int) or waypoints < 3:
        raise invalid("solve", "waypoints", "must be an integer of at least 3")
    if not isinstance(scene, Scene):
        raise invalid("solve", "scene", f"expected a vgc Scene (vgc.load_scene), got {type(scene).__name__}")
    scene = scene.snapshot()  # the result's scene: one changed later leaves it as planned
    for name, value in (("time_limit", time_limit), ("tolerance", tolerance)):
        if not is_number(value) or not 0 < value <= 1e6:
            raise invalid("solve", name, f"must be a positive number (at most 1e6), got {value!r}")
    if not fits_type(seed, int) or not 0 <= seed < 2**32:
        raise invalid("solve", "seed", "must be an integer in [0, 2**32)")
    most = _core.kMaxRrtSearches
    if not fits_type(rrt_searches, int) or not 1 <= rrt_searches <= most:
        raise invalid("solve", "rrt_searches", f"must be an integer from 1 to {most}, got {rrt_searches!r}")
    rrt_solver = solver if solver in RRT_SOLVERS else initial if initial in RRT_SOLVERS else None
    if solver in RRT_SOLVERS and initial != "straight":
        raise invalid("solve", "initial", f"is TrajOpt's initial trajectory: {solver} takes none, got '{initial}'")
    if rrt_solver is None and rrt_searches != 1:
        raise invalid("solve", "rrt_searches", "RRT-Connect searches need an RRT-Connect solver or initial trajectory")
    waypoints, seed, rrt_searches = int(waypoints), int(seed), int(rrt_searches)
    goal = real_vector(goal, len(scene.joint_names), "solve", "goal")  # one per group joint
    joints = list(scene.robot.group(scene.group))
    # Beyond a limit, a goal is bad input for every solver (RRT-Connect alone would drop it and fail).
    full = scene.start.copy()
    full[joints] = goal
    goal = onto_limits(scene.robot, full, joints, Fields("solve"), "goal")[joints]
    model = scene.collision_model
    started = time.perf_counter()
    if rrt_solver is not None:
        options = _core.RrtConnectOptions()
        options.seed, options.time_limit, options.waypoints = seed, time_limit, waypoints
        options.dynamic_domain = rrt_solver == "rrt_connect_dd"
        options.searches = rrt_searches
        rrt = _core.planRrtConnect(model, joints, scene.start, [goal], options)
        failure = "" if rrt.success else _rrt_failure(scene, joints, goal, rrt.status)
        if solver in RRT_SOLVERS:
            message = f"RRT-Connect: {failure}" if failure else ""
            return PlanResult(
                rrt.success,
                solver,
                scene,
                rrt.trajectory,
                rrt.cost,
                time.perf_counter() - started,
                seed,
                rrt.status,
                message,
            )
        if not rrt.success:
            return PlanResult(
                False,
                solver,
                scene,
                np.zeros((0, len(joints))),
                0.0,
                time.perf_counter() - started,
                seed,
                rrt.status,
                f"no RRT-Connect seed: {failure}",
            )
        # Resample the seed to exactly `waypoints` rows by arc length (TrajOpt then repairs any corner cut).
        initial_trajectory = resample(rrt.trajectory, waypoints)
    else:
        initial_trajectory = np.zeros((0, 0))
    options = _core.TrajOptOptions()
    options.time_limit = max(time_limit - (time.perf_counter() - started), 1e-3)
    result = _core.solveTrajOpt(
        model, joints, scene.start, _core.TrajOptGoal.jointGoal(goal), initial_trajectory, tolerance, waypoints, options
    )
    details = {
        "iterations": result.iterations,
        "solves": result.solves,
        "constraint_violation": result.constraint_violation,
        "initial": initial,
    }
    return PlanResult(
        result.success,
        solver,
        scene,
        result.trajectory,
        result.cost,
        time.perf_counter() - started,
        seed,
        result.status,
        result.message,
        details,
    )


def _rrt_failure(scene: Scene, joints: list, goal: np.ndarray, status: str) -> str:
    """RRT-Connect's status and, where an end is invalid, what makes it so."""
    if status not in ("invalid_start", "invalid_goal"):
        return status
    q = scene.start.copy()
    if status == "invalid_goal":
        q[joints] = goal
    why = scene.invalidity(q)
    return f"{status} (the {status.removeprefix('invalid_')} configuration is {why})" if why else status


def resample(trajectory: np.ndarray, count: int) -> np.ndarray:
    """`count` waypoints spread evenly by joint-space arc length along a polyline (ends kept)."""
    steps = np.linalg.norm(np.diff(trajectory, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    if arc[-1] <= 0:
        return np.repeat(trajectory[:1], count, axis=0)
    targets = np.linspace(0.0, arc[-1], count)
    return np.column_stack([np.interp(targets, arc, trajectory[:, j]) for j in range(trajectory.shape[1])])
