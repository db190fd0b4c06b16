"""vgc's TrajOpt beside TrajOpt from PyPI's tesseract-robotics on the MotionBenchMaker Fetch problems.

The problems of solver_benchmark.py for table_pick and box: the first --problems of each whose joint
goal is collision-free for vgc's model; arm_with_torso, tucked start, --waypoints waypoints. Both
solvers start from the same initial trajectories: the straight joint-space line, and vgc's
RRT-Connect path (seed --seed) resampled to the waypoints. Only the solver calls are timed. For both,
a success is a run the solver reports as solved whose trajectory starts at the start, ends within
1e-3 of the goal (every joint), passes vgc's dense check (limits and collision between waypoints)
and took at most --time-limit seconds.

Pose goals (--goals pose), in the open table scenes only (table_pick): the same problems, with the
goal the pose of gripper_link in the base frame at the problem's joint goal. vgc's IK (seeded with
--seed from the start) gives the collision-free solution nearest the start, which usually differs
from the joint goal; both initial trajectories run to it (the straight line, and RRT-Connect to that
configuration). vgc's TrajOpt gets a pose goal with its default tolerances (TrajOptOptions:
position 1e-3 m, orientation 1e-2 rad); tesseract's last waypoint is a Cartesian waypoint of
gripper_link in base_link, seeded with the initial trajectory's last row (without a seed tesseract
seeds it with the start). A success then ends within those tolerances of the goal pose, per axis as
vgc's own check measures it (position x, y, z; the rotation vector of goal^-1 * reached), in vgc's
kinematics, plus --pose-slack on both bounds; the rest is as for joint goals. vgc stops on the
boundary of its tolerances and reports success up to 1e-3 (its constraint tolerance) beyond them;
the default slack, 1e-3, holds both solvers to that rule (with --pose-slack 0 most of vgc's
successes miss by a few micrometres or microradians; tesseract's end within about 1e-6).
Problems without a collision-free IK solution are skipped.

A reported success that vgc's dense check rejects is also checked against the reference's own
collision meshes (vertices) and spheres for obstacle contact (tests/python/reference.py, as
mesh_audit.py), so that the list of rejections says where vgc's model, which encloses the meshes,
is the stricter judge. Self-collision is not checked there.

Prints one Markdown table per goal kind (joint goals first); --out writes every run as JSON lines.

tesseract loads the reference Fetch in ../shared/fetch through a resource locator for its package://
meshes, with files written at run time to a temporary directory: the URDF without its visual
elements (their meshes are not in ../shared/fetch), and an SRDF holding the reference's disabled
collision pairs, a kinematic chain base_link -> gripper_link for arm_with_torso and a Bullet
contact-manager plugin file. tesseract collides the convex hulls of the reference collision meshes;
vgc its own primitive model. Each scene's objects become fixed links on base_link. tesseract's
TrajOpt runs with the default plan and composite profiles. The Python API of tesseract-robotics 0.5
wraps no solver profile, so its solver keeps its own stopping rules (at most 50 SQP iterations, no
time limit); a call that outlasts --time-limit counts as a failure. Its warnings go to stderr.

tesseract-robotics is an optional, benchmark-only dependency (the `tesseract` extra in
pyproject.toml); keep it out of the main environment:

    python -m venv --system-site-packages /tmp/tessenv   # the system site packages provide vgc
    /tmp/tessenv/bin/pip install tesseract-robotics
    /tmp/tessenv/bin/python benchmarks/tesseract_comparison.py [--problems 10] [--time-limit 5] [--goals joint pose]
"""

import contextlib
import ctypes
import json
import os
import platform
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from solver_benchmark import collision_free_problems, problem_arguments
from tesseract_robotics.tesseract_command_language import (
    CartesianWaypoint,
    CartesianWaypointPoly_wrap_CartesianWaypoint,
    CompositeInstruction,
    InstructionPoly_as_MoveInstructionPoly,
    JointWaypoint,
    JointWaypointPoly_wrap_JointWaypoint,
    MoveInstruction,
    MoveInstructionPoly_wrap_MoveInstruction,
    MoveInstructionType_FREESPACE,
    ProfileDictionary,
    WaypointPoly_as_StateWaypointPoly,
)
from tesseract_robotics.tesseract_common import (
    FilesystemPath,
    Isometry3d,
    JointState,
    ManipulatorInfo,
    ResourceLocator,
    SimpleLocatedResource,
)
from tesseract_robotics.tesseract_environment import AddLinkCommand, Environment
from tesseract_robotics.tesseract_geometry import Box, Cylinder, Sphere
from tesseract_robotics.tesseract_motion_planners import PlannerRequest
from tesseract_robotics.tesseract_motion_planners_trajopt import (
    TrajOptDefaultCompositeProfile,
    TrajOptDefaultPlanProfile,
    TrajOptMotionPlanner,
)
from tesseract_robotics.tesseract_scene_graph import Collision, Joint, JointType_FIXED, Link
from vgc import _core
from vgc.planner import collision_free_ik
from vgc.solvers import resample

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import reference  # noqa: E402 (the independent reference-mesh check of the tests)

FETCH = Path(__file__).resolve().parents[2] / "shared" / "fetch"
SCENARIOS = ("table_pick_fetch", "box_fetch")
GOAL_SCENARIOS = {"joint": SCENARIOS, "pose": ("table_pick_fetch",)}  # pose goals in the open table scenes
INITIALS = ("straight", "rrt_connect")
SOLVERS = ("vgc", "tesseract")
GROUP, BASE_LINK, TIP_LINK = "arm_with_torso", "base_link", "gripper_link"
ENDPOINT_TOLERANCE = 1e-3
# vgc's default pose tolerances, the ones its pose goals get here; a reached pose must be within them
# (plus --pose-slack).
POSITION_TOLERANCE = _core.TrajOptOptions().position_tolerance
ORIENTATION_TOLERANCE = _core.TrajOptOptions().orientation_tolerance
PROFILE = "DEFAULT"
TRAJOPT_NAMESPACE = "TrajOptMotionPlannerTask"
LIBC = ctypes.CDLL(None)
CONTACT_MANAGER_PLUGINS = """\
contact_manager_plugins:
  search_libraries:
    - tesseract_collision_bullet_factories
  discrete_plugins:
    default: BulletDiscreteBVHManager
    plugins:
      BulletDiscreteBVHManager:
        class: BulletDiscreteBVHManagerFactory
  continuous_plugins:
    default: BulletCastBVHManager
    plugins:
      BulletCastBVHManager:
        class: BulletCastBVHManagerFactory
"""


@contextlib.contextmanager
def native_stdout_on_stderr():
    """Sends what native code prints to stdout (TrajOpt's warnings) to stderr, so stdout holds the table."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        LIBC.fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


class FetchResourceLocator(ResourceLocator):
    """package://PATH is FETCH/PATH (the reference URDF's meshes); any other URL is a file path."""

    def locateResource(self, url):  # noqa: N802 (tesseract's method name)
        path = FETCH / url.removeprefix("package://") if url.startswith("package://") else Path(url)
        return SimpleLocatedResource(url, str(path), self) if path.is_file() else None


def write_robot_description(directory: Path) -> tuple[Path, Path]:
    """The URDF and SRDF tesseract loads, generated from the reference ones into `directory`."""
    urdf = ET.parse(FETCH / "fetch.urdf")
    for link in urdf.getroot().iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    urdf_path = directory / "fetch.urdf"
    urdf.write(urdf_path)
    plugins_path = directory / "contact_manager_plugins.yaml"
    plugins_path.write_text(CONTACT_MANAGER_PLUGINS)
    links = {link.get("name") for link in urdf.getroot().iter("link")}
    srdf = ET.Element("robot", name=urdf.getroot().get("name"))
    group = ET.SubElement(srdf, "group", name=GROUP)
    ET.SubElement(group, "chain", base_link=BASE_LINK, tip_link=TIP_LINK)
    ET.SubElement(srdf, "contact_managers_plugin_config", filename=str(plugins_path))
    for pair in ET.parse(FETCH / "fetch.srdf").getroot().iter("disable_collisions"):
        if pair.get("link1") in links and pair.get("link2") in links:
            srdf.append(pair)
    srdf_path = directory / "fetch.srdf"
    ET.ElementTree(srdf).write(srdf_path)
    return urdf_path, srdf_path


def obstacle_geometry(obj):
    """tesseract's shape of a scene object (MoveIt dimensions: box x y z, cylinder height radius, sphere radius)."""
    d = obj.dimensions
    if obj.type == "box":
        return Box(*d)
    if obj.type == "cylinder":
        return Cylinder(d[1], d[0])
    return Sphere(d[0])


class TesseractTrajOpt:
    """tesseract's environment for one scene (the robot at the scene's start, its objects on the base
    link) and its TrajOpt. Every SWIG object handed to tesseract stays referenced (`self.kept_alive`,
    `kept_alive`, `results`): temporaries freed while tesseract still refers to them hang or crash it."""

    def __init__(self, scene, urdf_path: Path, srdf_path: Path):
        self.locator = FetchResourceLocator()
        self.environment = Environment()
        if not self.environment.init(FilesystemPath(str(urdf_path)), FilesystemPath(str(srdf_path)), self.locator):
            raise RuntimeError("tesseract could not load the Fetch description")
        self.kept_alive = []
        for obj in scene.objects:
            geometry = obstacle_geometry(obj)
            link = Link(f"obstacle_{obj.id}")
            collision = Collision()
            collision.geometry = geometry
            link.collision.push_back(collision)
            joint = Joint(f"obstacle_{obj.id}_joint")
            joint.parent_link_name = BASE_LINK
            joint.child_link_name = link.getName()
            joint.type = JointType_FIXED
            joint.parent_to_joint_origin_transform = Isometry3d(obj.pose)
            command = AddLinkCommand(link, joint)
            if not self.environment.applyCommand(command):
                raise RuntimeError(f"tesseract refused obstacle '{obj.id}'")
            self.kept_alive += [geometry, collision, link, joint, command]
        self.joint_names = scene.joint_names
        self.environment.setState(self.joint_names, scene.start[list(scene.robot.group(scene.group))])
        self.manipulator = ManipulatorInfo()
        self.manipulator.manipulator = GROUP
        self.manipulator.working_frame = BASE_LINK
        self.manipulator.tcp_frame = TIP_LINK
        self.plan_profile = TrajOptDefaultPlanProfile()
        self.composite_profile = TrajOptDefaultCompositeProfile()
        self.profiles = ProfileDictionary()
        self.profiles.addProfile(TRAJOPT_NAMESPACE, PROFILE, self.plan_profile)
        self.profiles.addProfile(TRAJOPT_NAMESPACE, PROFILE, self.composite_profile)

    def solve(self, initial: np.ndarray, pose: np.ndarray | None = None) -> tuple[bool, np.ndarray, float, str]:
        """TrajOpt from `initial` (waypoints x group joints; the first and last rows are held fixed,
        the others are the seed): (reported success, trajectory, seconds in the solver call, message).
        With `pose` (gripper_link in base_link, 4x4) the last waypoint is that Cartesian goal instead,
        seeded with the last row."""
        program = CompositeInstruction(PROFILE)
        program.setManipulatorInfo(self.manipulator)
        kept_alive = []
        for k, q in enumerate(initial):
            if pose is not None and k == len(initial) - 1:
                transform = Isometry3d(pose)
                waypoint = CartesianWaypoint(transform)
                seed = JointState(self.joint_names, q)
                waypoint.setSeed(seed)
                waypoint_poly = CartesianWaypointPoly_wrap_CartesianWaypoint(waypoint)
                kept_alive += [transform, seed]
            else:
                waypoint = JointWaypoint(self.joint_names, q)
                waypoint.setIsConstrained(k in (0, len(initial) - 1))
                waypoint_poly = JointWaypointPoly_wrap_JointWaypoint(waypoint)
            move = MoveInstruction(waypoint_poly, MoveInstructionType_FREESPACE, PROFILE)
            move_poly = MoveInstructionPoly_wrap_MoveInstruction(move)
            program.appendMoveInstruction(move_poly)
            kept_alive += [waypoint, waypoint_poly, move, move_poly]
        request = PlannerRequest()
        request.env = self.environment
        request.instructions = program
        request.profiles = self.profiles
        planner = TrajOptMotionPlanner(TRAJOPT_NAMESPACE)
        with native_stdout_on_stderr():
            started = time.perf_counter()
            response = planner.solve(request)
            seconds = time.perf_counter() - started
        results = response.results
        rows = []
        for instruction in results.flatten():
            solved_move = InstructionPoly_as_MoveInstructionPoly(instruction)
            solved_waypoint = solved_move.getWaypoint()
            if solved_waypoint.isStateWaypoint():
                rows.append(WaypointPoly_as_StateWaypointPoly(solved_waypoint).getPosition().flatten())
        trajectory = np.array(rows) if len(rows) == len(initial) else np.zeros((0, len(self.joint_names)))
        return bool(response.successful), trajectory, seconds, response.message


def solve_vgc(
    scene, initial: np.ndarray, time_limit: float, pose: np.ndarray | None = None
) -> tuple[bool, np.ndarray, float, str]:
    """vgc's TrajOpt from `initial` to its last row, as solver_benchmark.py runs it; with `pose`, to
    that pose of gripper_link instead (default tolerances)."""
    options = _core.TrajOptOptions()
    options.time_limit = time_limit
    joints = list(scene.robot.group(scene.group))
    if pose is None:
        goal = _core.TrajOptGoal.jointGoal(initial[-1])
    else:
        goal = _core.TrajOptGoal.poseGoal(scene.robot.linkIndex(TIP_LINK), pose)
    started = time.perf_counter()
    result = _core.solveTrajOpt(
        scene.collision_model, joints, scene.start, goal, initial, ENDPOINT_TOLERANCE, len(initial), options
    )
    return result.success, result.trajectory, time.perf_counter() - started, result.status


def full_configuration(scene, q: np.ndarray) -> np.ndarray:
    """The scene's start with the group's joints set to `q`."""
    full = scene.start.copy()
    full[list(scene.robot.group(scene.group))] = q
    return full


def gripper_pose(scene, q: np.ndarray) -> np.ndarray:
    """gripper_link's pose in the base frame (vgc's kinematics) at group configuration `q`."""
    return np.asarray(_core.linkPose(scene.robot, full_configuration(scene, q), scene.robot.linkIndex(TIP_LINK)))


def pose_error(scene, q: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """gripper_link's position error (m) and rotation vector of pose^-1 * reached (rad) at `q`, the
    errors vgc's pose goal bounds per axis."""
    reached = gripper_pose(scene, q)
    r = pose[:3, :3].T @ reached[:3, :3]
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])  # 2 sin(angle) * unit axis
    sine = np.linalg.norm(axis)
    angle = np.arctan2(sine / 2, (np.trace(r) - 1) / 2)
    # No rotation or half a turn leaves no axis; half a turn misses the goal along any axis.
    direction = axis / sine if sine > 1e-12 else np.array([1.0, 0.0, 0.0])
    return reached[:3, 3] - pose[:3, 3], angle * direction


def goal_ik(scene, pose: np.ndarray, seed: int) -> np.ndarray | None:
    """vgc's collision-free IK solution for gripper_link at `pose` nearest the start (None if none)."""
    joints = list(scene.robot.group(scene.group))
    link = scene.robot.linkIndex(TIP_LINK)
    solutions = collision_free_ik(scene, joints, link, pose, scene.start, seed, 0.5)
    start = scene.start[joints]
    return min(solutions, key=lambda q: np.linalg.norm(q - start)) if solutions else None


def rejection(scene, goal: np.ndarray, trajectory: np.ndarray, pose_slack: float = 0.0) -> str:
    """Why a trajectory is not a valid answer ("" if it is): start, goal (group joints, or a 4x4
    gripper_link pose, within the pose tolerances plus `pose_slack` per axis) or vgc's dense check."""
    joints = list(scene.robot.group(scene.group))
    if len(trajectory) < 2:
        return "no trajectory"
    if np.max(np.abs(trajectory[0] - scene.start[joints])) > ENDPOINT_TOLERANCE:
        return "does not start at the start"
    if goal.ndim == 1 and np.max(np.abs(trajectory[-1] - goal)) > ENDPOINT_TOLERANCE:
        return "misses the goal"
    if goal.ndim == 2:
        position, rotation = np.abs(pose_error(scene, trajectory[-1], goal))
        if position.max() > POSITION_TOLERANCE + pose_slack or rotation.max() > ORIENTATION_TOLERANCE + pose_slack:
            return f"misses the goal pose by {position.max():.3g} m, {rotation.max():.3g} rad (largest axis)"
    full = np.repeat(scene.start[None, :], len(trajectory), axis=0)
    full[:, joints] = trajectory
    check = _core.checkTrajectory(scene.collision_model, full)
    return "" if check.valid else check.reason


def reference_obstacle_hits(scene, trajectory: np.ndarray) -> list[str]:
    """Where the reference's collision meshes (vertices) and spheres enter an obstacle along the
    trajectory (tests/python/reference.py, independent of vgc's model; self-collision not tested)."""
    result = {
        "trajectory": trajectory,
        "joint_names": scene.joint_names,
        "fixed_joints": scene.fixed_joints,
        "obstacles": [o.to_dict() for o in scene.objects],
    }
    return reference.mesh_penetrations(FETCH, result)


def initial_trajectories(scene, goal: np.ndarray, waypoints: int, seed: int, time_limit: float) -> dict:
    """The straight line and the resampled RRT-Connect path (absent when RRT-Connect fails)."""
    joints = list(scene.robot.group(scene.group))
    start = scene.start[joints]
    initials = {"straight": np.linspace(start, goal, waypoints)}
    options = _core.RrtConnectOptions()
    options.seed, options.time_limit, options.waypoints = seed, time_limit, waypoints
    rrt = _core.planRrtConnect(scene.collision_model, joints, scene.start, [goal], options)
    if rrt.success:
        initials["rrt_connect"] = resample(rrt.trajectory, waypoints)
    return initials


def median(values, digits: int) -> str:
    return f"{np.median(values):.{digits}f}" if len(values) else "-"


def print_table(runs: list[dict], scenarios=SCENARIOS) -> None:
    print(
        "| scenario | initial trajectory | problems | vgc success | tesseract success | vgc median time (s) | "
        "tesseract median time (s) | time ratio (tesseract / vgc) | vgc median cost | tesseract median cost |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scenario in scenarios:
        for initial in INITIALS:
            rows = {
                s: [r for r in runs if (r["scenario"], r["initial"], r["solver"]) == (scenario, initial, s)]
                for s in SOLVERS
            }
            times = {s: [r["time_s"] for r in rows[s]] for s in SOLVERS}
            costs = {s: [r["cost"] for r in rows[s] if r["success"]] for s in SOLVERS}
            ratio = f"{np.median(times['tesseract']) / np.median(times['vgc']):.1f}" if rows["vgc"] else "-"
            successes = [f"{len(costs[s])}/{len(rows[s])}" for s in SOLVERS]
            print(
                f"| {scenario} | {initial} | {len(rows['vgc'])} | {successes[0]} | {successes[1]} | "
                f"{median(times['vgc'], 3)} | {median(times['tesseract'], 3)} | {ratio} | "
                f"{median(costs['vgc'], 2)} | {median(costs['tesseract'], 2)} |"
            )
    for solver in SOLVERS:
        rejected = [r for r in runs if r["solver"] == solver and r["reported_success"] and r["rejection"]]
        late = [r for r in runs if r["solver"] == solver and r["time_s"] > r["time_limit_s"]]
        print(f"\n{solver}: {len(rejected)} reported successes rejected, {len(late)} calls over the time limit")
        for r in rejected:
            hits = r["reference_hits"]
            reference_check = f"reference meshes: {hits[0]} ({len(hits)} in all)" if hits else "reference meshes clear"
            print(f"- {r['scenario']} {r['index']} from {r['initial']}: {r['rejection']}; {reference_check}")


def print_pose_table(runs: list[dict], unreachable: list[str], slack: float) -> None:
    """The pose-goal table, after a line saying what it holds."""
    offsets = [r["ik_offset"] for r in runs if r["solver"] == "vgc" and r["initial"] == "straight"]
    bounds = f"{POSITION_TOLERANCE + slack:g} m and {ORIENTATION_TOLERANCE + slack:g} rad per axis"
    print(
        f"\npose goals (gripper_link within {bounds}), "
        f"from the start to vgc's IK solution nearest it (median largest joint difference from the joint goal "
        f"{median(offsets, 2)}); {len(unreachable)} problems without a collision-free IK solution skipped"
        + (f": {', '.join(unreachable)}" if unreachable else "")
    )
    print_table(runs, GOAL_SCENARIOS["pose"])


def main():
    parser = problem_arguments(__doc__, time_limit=5.0)
    parser.add_argument("--goals", nargs="+", choices=tuple(GOAL_SCENARIOS), default=list(GOAL_SCENARIOS))
    # vgc ends its pose goals on the tolerance boundary, and calls them solved up to its constraint
    # tolerance (ENDPOINT_TOLERANCE) beyond it: by default both solvers are held to that rule.
    parser.add_argument(
        "--pose-slack", type=float, default=ENDPOINT_TOLERANCE, help="added to both pose bounds (m, rad)"
    )
    args = parser.parse_args()
    runs, unreachable = [], []
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vgc_tesseract_") as directory:
        urdf_path, srdf_path = write_robot_description(Path(directory))
        for scenario in SCENARIOS:
            kinds = [kind for kind in GOAL_SCENARIOS if kind in args.goals and scenario in GOAL_SCENARIOS[kind]]
            if not kinds:
                continue
            for task, scene, joint_goal in collision_free_problems(scenario, args.problems):
                tesseract = TesseractTrajOpt(scene, urdf_path, srdf_path)
                for kind in kinds:
                    # A joint goal is its own end configuration; a pose goal's is vgc's IK solution.
                    pose = gripper_pose(scene, joint_goal) if kind == "pose" else None
                    end = joint_goal if pose is None else goal_ik(scene, pose, args.seed)
                    if end is None:
                        unreachable.append(f"{scenario} {task['index']}")
                        continue
                    goal = joint_goal if pose is None else pose
                    initials = initial_trajectories(scene, end, args.waypoints, args.seed, args.time_limit)
                    for initial, trajectory in initials.items():
                        for solver in SOLVERS:
                            if solver == "vgc":
                                reported, result, seconds, status = solve_vgc(scene, trajectory, args.time_limit, pose)
                            else:
                                reported, result, seconds, status = tesseract.solve(trajectory, pose)
                            why = rejection(scene, goal, result, args.pose_slack)
                            run = {
                                "goal": kind,
                                "scenario": scenario,
                                "index": task["index"],
                                "initial": initial,
                                "solver": solver,
                                "success": reported and not why and seconds <= args.time_limit,
                                "reported_success": reported,
                                "rejection": why,
                                "status": status,
                                "time_s": seconds,
                                "time_limit_s": args.time_limit,
                                "cost": _core.trajectoryCost(result) if len(result) > 1 else None,
                            }
                            if reported and why:  # vgc's model rejects it: what the reference meshes say
                                run["reference_hits"] = reference_obstacle_hits(scene, result)
                            if pose is not None:
                                run["ik_offset"] = float(np.max(np.abs(end - joint_goal)))
                                run["pose_slack"] = args.pose_slack
                                if len(result) > 1:
                                    position, rotation = pose_error(scene, result[-1], pose)
                                    run["position_error_m"] = float(np.max(np.abs(position)))
                                    run["orientation_error_rad"] = float(np.max(np.abs(rotation)))
                            runs.append(run)
    wall = time.perf_counter() - started
    if args.out:
        args.out.write_text("".join(json.dumps(r) + "\n" for r in runs))
    print(f"machine: {platform.machine()} {platform.system()} {platform.release()}; {wall:.0f} s in all")
    if "joint" in args.goals:
        print_table([r for r in runs if r["goal"] == "joint"])
    if "pose" in args.goals:
        print_pose_table([r for r in runs if r["goal"] == "pose"], unreachable, args.pose_slack)


if __name__ == "__main__":
    main()
