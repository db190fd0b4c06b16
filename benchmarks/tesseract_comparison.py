"""vgc's TrajOpt beside TrajOpt from PyPI's tesseract-robotics on the MotionBenchMaker Fetch problems.

The problems of solver_benchmark.py for table_pick and box: the first --problems of each whose joint
goal is collision-free for vgc's model; arm_with_torso, tucked start, --waypoints waypoints. Both
solvers start from the same initial trajectories: the straight joint-space line, and vgc's
RRT-Connect path (seed --seed) resampled to the waypoints. Only the solver calls are timed. For both,
a success is a run the solver reports as solved whose trajectory starts at the start, ends within
1e-3 of the goal (every joint), passes vgc's dense check (limits and collision between waypoints)
and took at most --time-limit seconds. Prints one Markdown table; --out writes every run as JSON lines.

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
    /tmp/tessenv/bin/python benchmarks/tesseract_comparison.py [--problems 10] [--time-limit 5]
"""

import argparse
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
from solver_benchmark import collision_free_problems
from tesseract_robotics.tesseract_command_language import (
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
from vgc.solvers import resample

FETCH = Path(__file__).resolve().parents[2] / "shared" / "fetch"
SCENARIOS = ("table_pick_fetch", "box_fetch")
INITIALS = ("straight", "rrt_connect")
SOLVERS = ("vgc", "tesseract")
GROUP, BASE_LINK, TIP_LINK = "arm_with_torso", "base_link", "gripper_link"
ENDPOINT_TOLERANCE = 1e-3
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

    def solve(self, initial: np.ndarray) -> tuple[bool, np.ndarray, float, str]:
        """TrajOpt from `initial` (waypoints x group joints; the first and last rows are held fixed,
        the others are the seed): (reported success, trajectory, seconds in the solver call, message)."""
        program = CompositeInstruction(PROFILE)
        program.setManipulatorInfo(self.manipulator)
        kept_alive = []
        for k, q in enumerate(initial):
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


def solve_vgc(scene, initial: np.ndarray, time_limit: float) -> tuple[bool, np.ndarray, float, str]:
    """vgc's TrajOpt from `initial` to its last row, as solver_benchmark.py runs it."""
    options = _core.TrajOptOptions()
    options.time_limit = time_limit
    joints = list(scene.robot.group(scene.group))
    goal = _core.TrajOptGoal.jointGoal(initial[-1])
    started = time.perf_counter()
    result = _core.solveTrajOpt(
        scene.collision_model, joints, scene.start, goal, initial, ENDPOINT_TOLERANCE, len(initial), options
    )
    return result.success, result.trajectory, time.perf_counter() - started, result.status


def rejection(scene, goal: np.ndarray, trajectory: np.ndarray) -> str:
    """Why a trajectory is not a valid answer ("" if it is): start, goal or vgc's dense check."""
    joints = list(scene.robot.group(scene.group))
    if len(trajectory) < 2:
        return "no trajectory"
    if np.max(np.abs(trajectory[0] - scene.start[joints])) > ENDPOINT_TOLERANCE:
        return "does not start at the start"
    if np.max(np.abs(trajectory[-1] - goal)) > ENDPOINT_TOLERANCE:
        return "misses the goal"
    full = np.repeat(scene.start[None, :], len(trajectory), axis=0)
    full[:, joints] = trajectory
    check = _core.checkTrajectory(scene.collision_model, full)
    return "" if check.valid else check.reason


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


def print_table(runs: list[dict]) -> None:
    print(
        "| scenario | initial trajectory | problems | vgc success | tesseract success | vgc median time (s) | "
        "tesseract median time (s) | time ratio (tesseract / vgc) | vgc median cost | tesseract median cost |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scenario in SCENARIOS:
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
            print(f"- {r['scenario']} {r['index']} from {r['initial']}: {r['rejection']}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--problems", type=int, default=10)
    parser.add_argument("--waypoints", type=int, default=25)
    parser.add_argument("--time-limit", type=float, default=5.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    runs = []
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vgc_tesseract_") as directory:
        urdf_path, srdf_path = write_robot_description(Path(directory))
        for scenario in SCENARIOS:
            for task, scene, goal in collision_free_problems(scenario, args.problems):
                tesseract = TesseractTrajOpt(scene, urdf_path, srdf_path)
                initials = initial_trajectories(scene, goal, args.waypoints, args.seed, args.time_limit)
                for initial, trajectory in initials.items():
                    for solver in SOLVERS:
                        if solver == "vgc":
                            reported, result, seconds, status = solve_vgc(scene, trajectory, args.time_limit)
                        else:
                            reported, result, seconds, status = tesseract.solve(trajectory)
                        why = rejection(scene, goal, result)
                        runs.append(
                            {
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
                        )
    wall = time.perf_counter() - started
    if args.out:
        args.out.write_text("".join(json.dumps(r) + "\n" for r in runs))
    print(f"machine: {platform.machine()} {platform.system()} {platform.release()}; {wall:.0f} s in all")
    print_table(runs)


if __name__ == "__main__":
    main()
