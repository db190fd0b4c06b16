"""vgc solve: both solvers on MotionBenchMaker problems, the result contract, seeds and bad input."""

import _thread
import json
import signal
import threading
import time

import numpy as np
import pytest
import vgc
import yaml
from vgc import _core
from vgc.cli import main
from vgc.scene_io import load_request
from vgc.solvers import SOLVERS, joint_goal, resample, solve


def problem(shared, scenario="table_pick_fetch", index="0002"):
    folder = shared / "mbm" / "fetch" / scenario
    scene = vgc.load_scene(folder / f"scene{index}.yaml", folder / f"request{index}.yaml")
    goal = joint_goal(scene, load_request(folder / f"request{index}.yaml", scene.robot).goal)
    return scene, goal, folder


def full_trajectory(scene, trajectory):
    full = np.tile(scene.start, (len(trajectory), 1))
    full[:, list(scene.robot.group(scene.group))] = trajectory
    return full


@pytest.mark.parametrize("solver", ["rrt_connect", "rrt_connect_dd", "trajopt"])
def test_solvers_reach_the_goal_with_a_valid_trajectory(shared, solver):
    scene, goal, _ = problem(shared, index="0006")  # one that TrajOpt solves from the straight line
    result = solve(scene, goal, solver, seed=3, waypoints=25)
    assert result.success, result.message
    np.testing.assert_allclose(result.trajectory[0], scene.start[list(scene.robot.group(scene.group))])
    np.testing.assert_allclose(result.trajectory[-1], goal, atol=1e-9)
    # Independent of the solver's own claim: the dense check and the cost recomputed here.
    assert _core.checkTrajectory(scene.collision_model, full_trajectory(scene, result.trajectory)).valid
    differences = [np.diff(result.trajectory, k, axis=0) for k in (1, 2, 3)]
    assert result.cost == pytest.approx(sum(float(np.sum(d**2)) for d in differences))


@pytest.mark.parametrize("solver", ["rrt_connect", "rrt_connect_dd"])
def test_same_seed_same_result(shared, solver):
    scene, goal, _ = problem(shared)
    a = solve(scene, goal, solver, seed=11, waypoints=20)
    b = solve(scene, goal, solver, seed=11, waypoints=20)
    np.testing.assert_array_equal(a.trajectory, b.trajectory)


def test_a_race_of_searches_repeats_and_returns_the_search_that_drew_fewest_samples(shared):
    """Two searches side by side give, whatever the threads' timing, the one of the two that drew
    fewer samples when run alone (seeded seed and seed + 0x9E3779B9)."""
    scene, goal, _ = problem(shared, "cage_fetch", "0002")
    joints = list(scene.robot.group(scene.group))

    def run(seed, searches):
        options = _core.RrtConnectOptions()
        options.seed, options.searches, options.dynamic_domain = seed, searches, True
        options.max_samples, options.time_limit = 100_000, 120.0  # the samples decide, not the clock
        return _core.planRrtConnect(scene.collision_model, joints, scene.start, [goal], options)

    alone = [run((21 + i * 0x9E3779B9) % 2**32, 1) for i in range(2)]
    assert all(result.success for result in alone) and alone[0].draws != alone[1].draws
    winner = alone[int(alone[1].draws < alone[0].draws)]
    for _ in range(2):
        race = run(21, 2)
        assert race.success and race.draws == winner.draws
        np.testing.assert_array_equal(race.trajectory, winner.trajectory)
    with pytest.raises(vgc.InvalidInputError, match="rrt_searches"):
        solve(scene, goal, "rrt_connect_dd", rrt_searches=0)


def test_the_dynamic_domain_variant_leaves_goal_pockets_ompls_rrt_connect_does_not(shared):
    """Two bookshelf goals between shelf boards (benchmarks/README.md): within one sample budget the
    dynamic-domain variant finds certified paths out of both, and OMPL's RRTConnect of neither."""
    for index in ("0005", "0007"):
        scene, goal, _ = problem(shared, "bookshelf_small_fetch", index)
        joints = list(scene.robot.group(scene.group))
        found = {}
        for dynamic_domain in (True, False):
            options = _core.RrtConnectOptions()
            options.dynamic_domain, options.max_samples, options.time_limit = dynamic_domain, 100_000, 120.0
            found[dynamic_domain] = _core.planRrtConnect(scene.collision_model, joints, scene.start, [goal], options)
        assert found[True].success, (index, found[True].status)
        assert _core.checkTrajectory(scene.collision_model, full_trajectory(scene, found[True].trajectory)).valid
        assert (found[False].success, found[False].status) == (False, "sample_limit"), index


def test_goal_in_collision_fails_before_any_search_with_a_reason(shared):
    scene, goal, _ = problem(shared, index="0001")  # the upper arm in the torso, for the primitive model
    full = scene.start.copy()
    full[list(scene.robot.group(scene.group))] = goal
    deepest = min(scene.collision_model.signedDistances(full, 0.0, False), key=lambda d: d.distance)
    links = scene.robot.links
    other = f"'{scene.objects[deepest.object].id}'" if deepest.object >= 0 else links[deepest.other_link].name
    overlap = f"{links[deepest.link].name} and {other} overlap by {-1e3 * deepest.distance:.1f} mm"
    for solver in ("trajopt", "rrt_connect", "rrt_connect_dd"):
        result = solve(scene, goal, solver)
        assert not result.success
        assert result.status == "invalid_goal"
        assert result.message.endswith(
            f"the goal configuration is in collision: {overlap}" + ")" * (solver != "trajopt")
        )
        if solver == "trajopt":
            assert result.details["iterations"] == 0  # refused before optimising


def test_cli_writes_the_result_contract(shared, tmp_path, capsys):
    scene, goal, folder = problem(shared)
    out = tmp_path / "result.json"
    arguments = ["solve", "--scene", str(folder / "scene0002.yaml"), "--request", str(folder / "request0002.yaml")]
    arguments += ["--solver", "rrt_connect", "--seed", "5", "--waypoints", "20"]
    code = main([*arguments, "--out", str(out)])
    assert code == 0
    record = json.loads(out.read_text())
    for key in (
        "success",
        "cost",
        "planning_time_s",
        "method",
        "seed",
        "scene",
        "joint_names",
        "trajectory",
        "fixed_joints",
        "obstacles",
        "status",
        "message",
    ):
        assert key in record, key
    assert record["seed"] == 5 and record["method"] == "rrt_connect"
    assert record["waypoints"] == len(record["trajectory"]) > 0
    assert len(record["trajectory"][0]) == len(record["joint_names"]) == 8
    assert set(record["fixed_joints"]) == set()  # arm_with_torso moves every joint of the model
    obstacle = record["obstacles"][0]
    assert set(obstacle) == {"id", "type", "dimensions", "pose"}
    raced = tmp_path / "raced.json"
    assert main([*arguments, "--rrt-searches", "2", "--out", str(raced)]) == 0
    expected = solve(scene, goal, "rrt_connect", seed=5, waypoints=20, rrt_searches=2)
    np.testing.assert_array_equal(json.loads(raced.read_text())["trajectory"], expected.trajectory)


def test_bad_solver_arguments(shared):
    scene, goal, _ = problem(shared)
    with pytest.raises(vgc.InvalidInputError, match="solver"):
        solve(scene, goal, "chomp")
    with pytest.raises(vgc.InvalidInputError, match="goal"):
        solve(scene, goal[:3])
    with pytest.raises(vgc.InvalidInputError, match="waypoints"):
        solve(scene, goal, waypoints=2)
    with pytest.raises(vgc.InvalidInputError, match="goal"):
        joint_goal(scene, {"torso_lift_joint": 0.1})
    with pytest.raises(vgc.InvalidInputError) as caught:
        joint_goal(scene, None)
    assert caught.value.field == "goal"
    with pytest.raises(vgc.InvalidInputError) as caught:
        joint_goal("table_pick", {})
    assert caught.value.field == "scene"
    # Beyond a limit a goal is refused by every solver, not only by TrajOpt (RRT-Connect would fail).
    beyond = goal.copy()
    beyond[1] = 10.0
    for solver in SOLVERS:
        with pytest.raises(vgc.InvalidInputError) as caught:
            solve(scene, beyond, solver)
        assert caught.value.field == f"goal.{scene.joint_names[1]}"
    # A complex goal is refused, not cut to its real part.
    with pytest.raises(vgc.InvalidInputError, match="real numbers"):
        solve(scene, goal + 1j)
    with pytest.raises(vgc.InvalidInputError, match="goal"):
        solve(scene, ["a"] * len(goal))
    # Options of a solver that does not run are refused, not ignored (nor given to another solver).
    with pytest.raises(vgc.InvalidInputError) as caught:
        solve(scene, goal, "rrt_connect", initial="rrt_connect_dd")
    assert caught.value.field == "initial"
    with pytest.raises(vgc.InvalidInputError) as caught:
        solve(scene, goal, "trajopt", initial="straight", rrt_searches=2)
    assert caught.value.field == "rrt_searches"
    # numpy integers count as integers.
    result = solve(scene, goal, "rrt_connect", seed=np.int64(3), waypoints=np.int64(12), time_limit=np.float32(5.0))
    assert result.success and result.seed == 3 and type(result.seed) is int and len(result.trajectory) >= 12


def test_a_goal_in_collision_fails_before_any_waypoint(shared):
    scene, goal, _ = problem(shared)
    joints = list(scene.robot.group(scene.group))
    limits = np.array([(j.lower, j.upper) for j in scene.robot.joints])[joints].clip(-np.pi, np.pi)
    rng = np.random.default_rng(0)
    full = scene.start.copy()
    while True:
        full[joints] = rng.uniform(limits[:, 0], limits[:, 1])
        if scene.collision_model.inCollision(full):
            break
    result = solve(scene, full[joints], "trajopt", waypoints=12)
    assert not result.success and result.status == "invalid_goal" and "collision" in result.message
    record = result.to_json()
    assert record["trajectory"] == [] and record["waypoints"] == 0


def test_a_goal_the_group_cannot_reach_names_its_joint(shared, tmp_path):
    """The group `arm` leaves the torso where it starts: a goal elsewhere for it is refused, not
    dropped (it would be reported reached); a group joint's goal must lie within its limits."""
    _, _, folder = problem(shared)
    request = yaml.safe_load((folder / "request0002.yaml").read_text())
    request["group_name"] = "arm"
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(request))
    scene = vgc.load_scene(folder / "scene0002.yaml", path)
    goal = load_request(path, scene.robot).goal
    torso = scene.start[[j.name for j in scene.robot.joints].index("torso_lift_joint")]
    assert goal["torso_lift_joint"] != torso
    with pytest.raises(vgc.InvalidInputError) as caught:
        joint_goal(scene, goal, str(path))
    assert caught.value.field == "goal.torso_lift_joint" and "arm" in str(caught.value)
    assert len(joint_goal(scene, {**goal, "torso_lift_joint": torso})) == 7
    with pytest.raises(vgc.InvalidInputError) as caught:
        joint_goal(scene, {**goal, "torso_lift_joint": torso, "elbow_flex_joint": 3.0})
    assert caught.value.field == "goal.elbow_flex_joint" and "limits" in str(caught.value)
    request["goal_constraints"] *= 2
    path.write_text(yaml.safe_dump(request))
    with pytest.raises(vgc.InvalidInputError) as caught:
        load_request(path, scene.robot)
    assert caught.value.field == "goal_constraints"


SLIDER = """<robot name="slider"><link name="base"/>
  <link name="ball"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="ball"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize("searches", [1, 2])
def test_ctrl_c_stops_rrt_connect_at_once(searches):
    """SIGINT during a search that cannot succeed (a wall across the slider's only way) raises
    KeyboardInterrupt long before the time limit, as between Python statements."""
    robot = _core.RobotModel.fromUrdf(SLIDER)
    model = _core.CollisionModel(robot, [_core.WorldObject("wall", _core.Shape.box(0.2, 1.0, 1.0), np.eye(4))])
    options = _core.RrtConnectOptions()
    options.time_limit, options.searches = 120.0, searches
    # Python's own SIGINT handler, even where the test runner was started with SIGINT ignored.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            _core.planRrtConnect(model, [0], np.array([-1.5]), [np.array([1.5])], options)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.perf_counter() - started < 30.0  # a quarter of the limit
    # From another thread, where Python takes no signals, the search is not polled and runs on.
    options.time_limit = 0.2
    result = []
    worker = threading.Thread(
        target=lambda: result.append(_core.planRrtConnect(model, [0], np.array([-1.5]), [np.array([1.5])], options))
    )
    worker.start()
    worker.join()
    assert not result[0].success and result[0].status == "Approximate solution"  # OMPL's, at the time limit


def test_resample_keeps_the_ends_and_spacing():
    polyline = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    out = resample(polyline, 5)
    np.testing.assert_allclose(out[0], polyline[0])
    np.testing.assert_allclose(out[-1], polyline[-1])
    np.testing.assert_allclose(np.linalg.norm(np.diff(out, axis=0), axis=1), 0.5)


@pytest.mark.parametrize(
    "safety_distance, activation_margin, interpolation_steps, waypoints",
    [(1.0, 1.0, 10, 25), (0.01, 0.05, 2, 1000)],
)
def test_trajopt_keeps_its_time_limit_at_extreme_options(
    safety_distance, activation_margin, interpolation_steps, waypoints
):
    # Every pair within 2 m at 275 samples (tens of thousands of rows), or 1000 waypoints: one QP
    # must stay small enough (kMaxQpRows) and Ipopt must stop within the budget.
    scene = vgc.load_scene("cylinder_2")
    joints = list(scene.robot.group(scene.group))
    goal = _core.TrajOptGoal.jointGoal(scene.robot.namedConfiguration("tuck")[joints])
    options = _core.TrajOptOptions()
    options.time_limit = 2.0
    options.safety_distance, options.activation_margin = safety_distance, activation_margin
    options.interpolation_steps = interpolation_steps
    started = time.perf_counter()
    result = _core.solveTrajOpt(
        scene.collision_model, joints, scene.start, goal, np.zeros((0, 0)), 1e-3, waypoints, options
    )
    assert time.perf_counter() - started <= options.time_limit + 1.0, result.status
    assert result.success == (result.constraint_violation <= 1e-3 and result.dense_check_passed)
