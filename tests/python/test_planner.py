"""The grasp planners on the paper's four scenes: validity (dense check, goal, reference meshes),
the commitment schedule of Table I, the baselines' metrics, seeds, budgets and bad input."""

import dataclasses
import json
import subprocess
import sys
import threading

import numpy as np
import pytest
import vgc
from reference import mesh_penetrations, reference_fk
from test_recording import read, series
from vgc import _core
from vgc.grasps import GraspOptions, GraspSampler, scene_gripper
from vgc.planner import (
    METHODS,
    REJECTED_GRASP,
    PlannerOptions,
    _PriorityPool,
    _run_counts,
    collision_free_ik,
    plan,
    planner_options,
)
from vgc.recording import Recording
from vgc.robot import FETCH_DIR
from vgc.scene import SceneObject
from vgc.scene_io import SCENES_DIR

SCENES = ("box_shelf", "box_table", "cylinder_1", "cylinder_2")


@pytest.fixture(scope="module")
def ours():
    """Our method once per built-in scene (seed 0)."""
    return {name: plan(vgc.load_scene(name), method="ours", seed=0) for name in SCENES}


def assert_valid(result, shared=None):
    """A success is collision-free (dense check), within the limits, starts at the start and ends
    at the reported grasp pose; with ../shared, no reference mesh vertex enters any obstacle."""
    scene = result.scene
    joints = list(scene.robot.group(scene.group))
    trajectory = np.asarray(result.trajectory)
    np.testing.assert_allclose(trajectory[0], scene.start[joints], atol=1e-9)
    full = np.repeat(scene.start[None, :], len(trajectory), axis=0)
    full[:, joints] = trajectory
    check = _core.checkTrajectory(scene.collision_model, full)
    assert check.valid, check.reason
    assert all(scene.robot.withinLimits(q, 1e-6) for q in full)
    assert result.cost == pytest.approx(_core.trajectoryCost(trajectory))
    grasp = result.details["grasp"]
    final = _core.linkPose(scene.robot, full[-1], scene.robot.linkIndex("gripper_link"))
    tolerance = result.details["options"]["mu_max"]
    np.testing.assert_allclose(final[:3, 3], grasp["pose"]["position"], atol=0.001 + tolerance)
    if shared is not None:
        assert mesh_penetrations(shared / "fetch", result.to_json()) == []


@pytest.mark.parametrize("name", SCENES)
def test_ours_finds_a_valid_grasp_trajectory(ours, shared, name):
    result = ours[name]
    assert result.success, result.message
    assert result.status == "solved"
    assert_valid(result, shared)
    assert result.details["grasp"]["target"] == result.scene.target


def test_the_mesh_check_sees_a_collision(shared, ours):
    # The independent check must be able to fail: the same answer with an obstacle on the gripper
    # (large enough to hold finger and palm vertices: the check tests mesh vertices).
    record = ours["cylinder_2"].to_json()
    gripper = json.loads(json.dumps(record["grasp"]["pose"]))
    record["obstacles"].append({"id": "on_gripper", "type": "sphere", "dimensions": [0.08], "pose": gripper})
    assert any("on_gripper" in line for line in mesh_penetrations(shared / "fetch", record))
    # The reference's head is a sphere, not a mesh: a pebble at its centre is seen too.
    values = {**record["fixed_joints"], **dict(zip(record["joint_names"], record["trajectory"][0], strict=True))}
    head = reference_fk(shared / "fetch" / "fetch.urdf", values)["head_pan_link"] @ np.array([0.02, 0.0, 0.1, 1.0])
    pebble = {"position": head[:3].tolist(), "quaternion_xyzw": [0.0, 0.0, 0.0, 1.0]}
    record["obstacles"] = [{"id": "pebble", "type": "sphere", "dimensions": [0.01], "pose": pebble}]
    assert any("head_pan_link's sphere inside pebble" in line for line in mesh_penetrations(shared / "fetch", record))


def assert_commits_when_due(outer, batch):
    """Each commitment (s_thres grows by one) comes once s has reached s_thres: in the paper's loop
    (batch 1) right after that run, with batch B within the B - 1 runs that complete its window, so
    that s never passes s_thres by more than B - 1."""
    waited = 0  # runs since s reached s_thres without a commitment
    for before, after in zip(outer, outer[1:], strict=False):
        assert before["s"] <= before["s_thres"] + batch - 1
        assert after["s_thres"] - before["s_thres"] in (0, 1)
        if after["s_thres"] != before["s_thres"]:
            assert before["s"] >= before["s_thres"]
            waited = 0
        elif before["s"] >= before["s_thres"]:
            waited += 1
            assert waited < batch, (before["iteration"], batch)


@pytest.mark.parametrize("name", SCENES)
def test_commitment_follows_the_papers_schedule(ours, name):
    """Table I: mu starts at 100 mu_max and tightens to mu_max; s_thres starts at 1 and grows by one
    per commitment, once s reaches it; committed plus horizon waypoints always make N0; refinement
    only at mu_max; the answer is the cheapest successful refinement."""
    result = ours[name]
    options = PlannerOptions()
    outer = [r for r in result.details["iterations"] if r["kind"] == "outer"]
    refinements = [r for r in result.details["iterations"] if r["kind"] == "refinement"]
    assert outer[0]["mu"] == pytest.approx(options.mu0_factor * options.mu_max)
    assert outer[0]["s_thres"] == 1 and outer[0]["committed"] == 0 and outer[0]["horizon"] == options.waypoints
    assert_commits_when_due(outer, options.batch)
    for before, after in zip(outer, outer[1:], strict=False):
        assert after["mu"] <= before["mu"] and after["mu"] >= options.mu_max * (1 - 1e-12)
        assert after["committed"] >= before["committed"]
    for run in outer:
        assert run["committed"] + run["horizon"] == options.waypoints
        assert run["committed"] <= options.max_committed * options.waypoints
    for run in refinements:
        assert run["mu"] <= options.mu_max * (1 + 1e-12)
        assert run["waypoints"] in (0, options.waypoints)
    for run in result.details["iterations"]:  # the state docs/results.md promises on each record
        assert {"mu", "horizon", "committed", "s", "s_thres"} <= set(run), run["kind"]
    assert len(outer) == options.max_iterations
    best = min((r["cost"] for r in refinements if r["success"]), default=None)
    assert result.cost == pytest.approx(best)
    # Only successes at mu_max are refined: every one whose outer run is among the refine_cheapest
    # cheapest so far, the others only until the way is decided. Each grasp is refined from the
    # committed waypoints and afresh, until refine_both grasps have been; then only the way that
    # gave the cheapest candidate among them.
    at_mu_max = [r for r in outer if r["success"] and r["mu"] <= options.mu_max * (1 + 1e-12)]
    refined = {r["iteration"] for r in refinements}
    assert refined <= {r["iteration"] for r in at_mu_max}
    for position, run in enumerate(at_mu_max):
        cheaper = sum(other["cost"] < run["cost"] for other in at_mu_max[:position])
        assert cheaper >= options.refine_cheapest or run["iteration"] in refined
    assert_refinement_ways(refinements, options.refine_both)


def assert_refinement_ways(refinements, refine_both):
    """Grasps are refined both ways (from the committed waypoints: initial "given"; afresh:
    otherwise) until `refine_both` of them have been and one way holds the cheapest candidate
    among those; every later grasp only that way."""
    ways = {}
    for run in refinements:
        ways.setdefault(run["iteration"], {})[run["initial"] == "given"] = run
    chosen, pairs = None, []
    for iteration, runs in sorted(ways.items()):
        if chosen is None and len(pairs) >= refine_both:
            costs = {}
            for pair in pairs:
                for committed, run in pair.items():
                    if run["success"]:
                        costs[committed] = min(costs.get(committed, np.inf), run["cost"])
            if costs and len(set(costs.values())) == len(costs):
                chosen = min(costs, key=costs.get)
        if chosen is None:
            assert set(runs) == {True, False}, f"iteration {iteration}: refined both ways"
            pairs.append(runs)
        else:
            assert set(runs) == {chosen}, f"iteration {iteration}: refined only the chosen way"
    return chosen


def test_run_counts_tell_runs_that_optimised_from_grasps_rejected_before():
    def record(kind, status, sqp_iterations=0):
        return {"kind": kind, "status": status, "sqp_iterations": sqp_iterations}

    records = [
        record("rejected", "invalid_goal"),  # drawn again
        record("outer", "unreachable_goal"),  # an iteration's last draw, rejected too
        record("outer", "converged", 9),
        record("outer", "max_iterations", 40),
        record("refinement", "converged", 12),
        record("refinement", "invalid_goal"),  # a refinement's goal clashes at mu_max: no grasp drawn
        record("refinement", "time_limit", 3),  # stopped by the time limit, having optimised
        record("refinement", "time_limit"),  # out of time before it began
        record("rrt_connect", "Exact solution"),
    ]
    assert _run_counts(records) == {"trajopt_runs": 4, "rejected_grasps": 2}


@pytest.mark.parametrize("name", SCENES)
def test_rejected_grasps_are_drawn_again(ours, name):
    """A grasp TrajOpt rejects before optimising is redrawn, at most grasp_draws - 1 times per
    iteration, so every one of the MaxIters outer iterations ends in one outer run."""
    options = PlannerOptions()
    records = ours[name].details["iterations"]
    rejected = [r for r in records if r["kind"] == "rejected"]
    assert all(r["status"] in REJECTED_GRASP and r["sqp_iterations"] == 0 for r in rejected)
    # An iteration's last draw, when rejected too, ends the iteration as its outer record.
    last_rejected = [r for r in records if r["kind"] == "outer" and r["status"] in REJECTED_GRASP]
    assert all(r["sqp_iterations"] == 0 for r in last_rejected)
    assert ours[name].details["rejected_grasps"] == len(rejected) + len(last_rejected)
    optimised = [r for r in records if r["kind"] in ("outer", "refinement") and r["status"] not in REJECTED_GRASP]
    assert ours[name].details["trajopt_runs"] == len(optimised)
    outer = [r for r in records if r["kind"] == "outer"]
    assert [r["iteration"] for r in outer] == list(range(options.max_iterations))
    for run in outer:
        redrawn = sum(1 for r in rejected if r["iteration"] == run["iteration"])
        assert redrawn < options.grasp_draws
        assert run["status"] not in REJECTED_GRASP or redrawn == options.grasp_draws - 1


@pytest.mark.parametrize("name", SCENES)
def test_every_grasp_is_the_twin_facing_the_start(ours, name):
    """Of a grasp and its twin (the pads swapped), every run of the query, outer or refinement,
    before or after a commitment, goes to the one whose orientation is nearer the gripper's at the
    start: at a committed end the arm is mid-turn, and the twin nearer it there made Box Table's
    costliest answers."""
    result = ours[name]
    scene = result.scene
    sampler = GraspSampler(scene, scene.target, scene_gripper(scene))
    start = _core.linkPose(scene.robot, scene.start, scene.robot.linkIndex("gripper_link"))[:3, :3]
    runs = [r for r in result.details["iterations"] if r["kind"] in ("outer", "refinement")]
    assert runs
    for run in runs:
        parameters = run["grasp"]
        grasp = sampler.grasp(parameters["face"], parameters["theta"], parameters["s"], parameters.get("alpha", 0.0))
        chosen, other = (grasp.flipped(), grasp) if parameters["flipped"] else (grasp, grasp.flipped())
        assert np.trace(start.T @ chosen.pose[:3, :3]) >= np.trace(start.T @ other.pose[:3, :3])


def test_one_draw_per_grasp_is_the_papers_loop():
    """With grasp_draws = 1 a rejected grasp uses up its iteration, as in the paper; on Box Table,
    whose target stands behind another box, some do."""
    options = planner_options(grasp_draws=1, max_iterations=8)
    result = plan(vgc.load_scene("box_table"), method="ours", seed=0, options=options)
    records = result.details["iterations"]
    assert not any(r["kind"] == "rejected" for r in records)
    assert [r["iteration"] for r in records if r["kind"] == "outer"] == list(range(8))
    assert any(r["status"] in REJECTED_GRASP for r in records)


@pytest.mark.parametrize("method", [m for m in METHODS if m != "ours"])
def test_every_baseline_reports_the_same_metrics(shared, method):
    scene = vgc.load_scene("cylinder_2")
    result = plan(scene, method=method, seed=3)
    record = result.to_json()
    for key in ("success", "cost", "planning_time_s", "trajopt_runs", "grasp", "iterations", "method", "seed"):
        assert key in record
    assert record["method"] == method and record["seed"] == 3
    assert result.joint_names == record["joint_names"] == scene.joint_names
    assert repr(result).startswith(f"PlanResult({method} on 'cylinder_2', seed=3, success={result.success}")
    expected_runs = {"rrt_connect": 0, "fixed_goal": 1, "vg_single": 1, "vg_multi": PlannerOptions().multi_grasps}
    assert record["trajopt_runs"] == expected_runs[method]
    if method == "fixed_goal":
        assert result.success, result.message  # the hand-chosen grasp is feasible by construction
        assert record["grasp"]["theta"] == pytest.approx(scene.fixed_grasp["theta"])
    if method == "vg_multi" and result.success:
        successes = [r["cost"] for r in record["iterations"] if r["success"]]
        assert result.cost == pytest.approx(min(successes))
    if result.success:
        assert_valid(result, shared)
    else:
        assert record["message"] and record["trajectory"] == []


def test_the_rrt_connect_baseline_spends_a_budget_in_samples():
    # The budget is counted in samples, not seconds, so a seeded query repeats whatever the load:
    # with one sample fewer than the search needed, it stops just short, every time.
    scene = vgc.load_scene("cylinder_2")
    found = plan(scene, method="rrt_connect", seed=3)
    assert found.success, found.message
    (search,) = [r for r in found.details["iterations"] if r["kind"] == "rrt_connect"]
    assert 2 <= search["samples"] <= PlannerOptions().rrt_max_samples
    assert search["waypoints"] == len(found.trajectory)
    short = plan(scene, method="rrt_connect", seed=3, options=planner_options(rrt_max_samples=search["samples"] - 1))
    (stopped,) = [r for r in short.details["iterations"] if r["kind"] == "rrt_connect"]
    assert not short.success and stopped["status"] == "sample_limit"
    assert stopped["samples"] == search["samples"] - 1 and stopped["grasp"] == search["grasp"]


def test_the_same_seed_gives_the_same_trajectory_in_a_fresh_process():
    scene = vgc.load_scene("cylinder_2")
    here = plan(scene, method="ours", seed=5)
    code = (
        "import json, vgc; from vgc.planner import plan; "
        "r = plan(vgc.load_scene('cylinder_2'), method='ours', seed=5); "
        "print(json.dumps(r.to_json()['trajectory']))"
    )
    output = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    fresh = np.array(json.loads(output.strip().splitlines()[-1]))
    assert here.success
    assert np.array_equal(np.asarray(here.trajectory), fresh)  # bit-identical
    other = plan(scene, method="ours", seed=6)
    assert not np.array_equal(np.asarray(here.trajectory), np.asarray(other.trajectory))
    # Planning leaves the scene as it was (vgc bench's workers reuse a scene for its trials).
    start, objects = scene.start.copy(), [o.to_dict() for o in scene.objects]
    again = plan(scene, method="ours", seed=5)
    assert np.array_equal(np.asarray(again.trajectory), np.asarray(here.trajectory))
    assert np.array_equal(scene.start, start) and [o.to_dict() for o in scene.objects] == objects


@pytest.mark.parametrize(
    "method, limits",
    [("ours", {}), ("ours", {"max_iterations": 10**6}), ("vg_multi", {"multi_grasps": 10**6})],
)
def test_the_time_limit_is_honoured(method, limits):
    # However many iterations the options allow: those past the budget are neither run nor queued.
    scene = vgc.load_scene("box_shelf")
    limit = 1.0
    result = plan(scene, method=method, seed=1, options=planner_options(time_limit=limit, **limits))
    assert result.planning_time_s <= limit + 0.5
    assert result.status in ("solved", "time_limit")
    if result.success:
        assert_valid(result)


def test_a_start_in_collision_fails_at_once():
    scene = vgc.load_scene("cylinder_1")
    table = scene.object("table")
    inside = dataclasses.replace(table, id="block", dimensions=(2.0, 2.0, 2.0), position=np.zeros(3))
    blocked = dataclasses.replace(scene, objects=[*scene.objects, inside])
    result = plan(blocked, method="ours")
    assert not result.success and result.status == "invalid_start"
    assert "collision" in result.message
    assert result.details["trajopt_runs"] == 0 and result.details["iterations"] == []  # nothing was tried
    assert "'block' overlap by" in result.message  # the 2 m block round the base is the deepest


def test_a_start_beyond_a_limit_names_the_joint():
    scene = vgc.load_scene("cylinder_1")
    shoulder = [joint.name for joint in scene.robot.joints].index("shoulder_lift_joint")
    start = scene.start.copy()
    start[shoulder] = scene.robot.joints[shoulder].upper + 0.1
    beyond = dataclasses.replace(scene, start=start)
    goal = scene.start[scene.robot.group(scene.group)]
    for result in (plan(beyond, method="ours"), vgc.solve(beyond, goal, "rrt_connect"), vgc.solve(beyond, goal)):
        assert not result.success and result.status == "invalid_start"
        assert "outside the joint limits (shoulder_lift_joint)" in result.message, result.message


@pytest.mark.parametrize(
    "kind, dimensions, quaternion",
    [
        ("cylinder", (0.12, 0.03), (0.0, np.sqrt(0.5), 0.0, np.sqrt(0.5))),  # lying, its axis at the robot
        ("sphere", (0.03,), (0.5, 0.5, 0.5, 0.5)),  # turned, which changes nothing
        ("box", (0.02, 0.02, 0.02), (0.0, 0.0, 0.0, 1.0)),  # thinner than the palm's depth
    ],
)
def test_turned_and_small_targets_are_grasped(shared, kind, dimensions, quaternion):
    # Held 8 cm above the table: a pad is taller than the 2 cm cube, and could not reach round it there.
    scene = vgc.load_scene("cylinder_2")
    table = scene.object("table")
    top = table.position[2] + table.dimensions[2] / 2
    target = SceneObject("target", kind, dimensions, np.array([0.7, 0.0, top + 0.08]), np.asarray(quaternion))
    scene = dataclasses.replace(scene, objects=[table, target], target="target", fixed_grasp=None)
    result = plan(scene, method="ours", seed=0, options=planner_options(workers=1))
    assert result.success, result.message
    assert_valid(result, shared)
    # The centre point between the pads ends inside the target.
    final = np.asarray(result.trajectory)[-1]
    full = scene.start.copy()
    full[list(scene.robot.group(scene.group))] = final
    centre = _core.linkPose(scene.robot, full, scene.robot.linkIndex("gripper_link"))[:3, 3]
    local = target.pose[:3, :3].T @ (centre - target.position)
    if kind == "box":
        assert np.all(np.abs(local) < np.asarray(dimensions) / 2)
    elif kind == "sphere":
        assert np.linalg.norm(local) < dimensions[0]
    else:
        assert np.linalg.norm(local[:2]) < dimensions[1] and abs(local[2]) < dimensions[0] / 2


def grasp_options(**changes) -> PlannerOptions:
    """PlannerOptions with GraspOptions fields changed, not validated (plan validates)."""
    defaults = PlannerOptions()
    return dataclasses.replace(defaults, grasp=dataclasses.replace(defaults.grasp, **changes))


def test_bad_input_is_named():
    scene = vgc.load_scene("cylinder_1")
    cases = [
        (dict(method="nope"), "method"),
        (dict(target="nothing"), "target"),
        (dict(seed=-1), "seed"),
        (dict(options=dataclasses.replace(PlannerOptions(), mu_max=float("nan"))), "mu_max"),
        (dict(options=dataclasses.replace(PlannerOptions(), waypoints=2)), "waypoints"),
        (dict(options=dataclasses.replace(PlannerOptions(), commit_fraction=1.5)), "commit_fraction"),
        (dict(options=dataclasses.replace(PlannerOptions(), initialisation="spline")), "initialisation"),
        (dict(options=dataclasses.replace(PlannerOptions(), grasp_draws=0)), "grasp_draws"),
        (dict(options=dataclasses.replace(PlannerOptions(), rrt_fallback=-1)), "rrt_fallback"),
        (dict(options=dataclasses.replace(PlannerOptions(), rrt_max_samples=0)), "rrt_max_samples"),
        (dict(options=dataclasses.replace(PlannerOptions(), rrt_max_samples=2.5)), "rrt_max_samples"),
        (dict(options=dataclasses.replace(PlannerOptions(), rrt_searches=0)), "rrt_searches"),
        # A bool is no number, a string no bool, and a field of the wrong type never reaches the core.
        (dict(options=dataclasses.replace(PlannerOptions(), max_iterations=True)), "max_iterations"),
        (dict(options=dataclasses.replace(PlannerOptions(), mu_max=True)), "mu_max"),
        (dict(options=dataclasses.replace(PlannerOptions(), refine_from_start="no")), "refine_from_start"),
        (dict(options=dataclasses.replace(PlannerOptions(), relaxed_stop=None)), "relaxed_stop"),
        (dict(options=dataclasses.replace(PlannerOptions(), time_limit="3")), "time_limit"),
        (dict(options=dataclasses.replace(PlannerOptions(), grasp=None)), "grasp"),
        (dict(options=dataclasses.replace(PlannerOptions(), safety_distance=5.0)), "safety_distance"),
        (dict(options=dataclasses.replace(PlannerOptions(), waypoints=10**7)), "waypoints"),
        (dict(options=dataclasses.replace(PlannerOptions(), time_limit=1e300)), "time_limit"),
        (dict(options=grasp_options(clearance=-0.5)), "clearance"),
        (dict(options=grasp_options(clearance=float("nan"))), "clearance"),
        (dict(options=grasp_options(depth=0.2)), "depth"),  # deeper than the palm allows
        (dict(options=grasp_options(theta_range=(0.0,))), "theta_range"),
        (dict(options={"time_limit": 3.0}), "options"),
    ]
    for kwargs, field in cases:
        with pytest.raises(vgc.InvalidInputError) as error:
            plan(scene, **kwargs)
        assert error.value.field == field, kwargs
    with pytest.raises(vgc.InvalidInputError, match="expected an object id") as error:
        plan(scene, target=scene.objects[0])  # the object, not its id
    assert error.value.field == "target"
    with pytest.raises(vgc.InvalidInputError) as error:
        plan("cylinder_1")
    assert error.value.field == "scene"
    with pytest.raises(vgc.InvalidInputError) as error:
        plan(dataclasses.replace(scene, target=None))
    assert error.value.field == "target"
    with pytest.raises(vgc.InvalidInputError) as error:
        plan(dataclasses.replace(scene, fixed_grasp=None), method="fixed_goal")
    assert error.value.field == "fixed_grasp"
    other = next(o.id for o in scene.objects if o.id != scene.target and o.type == "cylinder")
    with pytest.raises(vgc.InvalidInputError) as error:
        plan(scene, target=other, method="fixed_goal")  # the scene's grasp is of another object
    assert error.value.field == "target" and other in str(error.value)


def test_numpy_numbers_in_options_become_python_numbers():
    # A float32 time limit would count the deadline in 128 s steps, and no JSON takes numpy numbers.
    options = planner_options(
        time_limit=np.float32(2.5), waypoints=np.int64(20), grasp={"clearance": np.float64(0.005)}
    )
    assert type(options.time_limit) is float and options.time_limit == 2.5
    assert type(options.waypoints) is int and type(options.grasp.clearance) is float
    options = planner_options(grasp={"theta_range": (np.float32(0.25), np.float64(1.0))})
    assert [type(v) for v in options.grasp.theta_range] == [float, float]


def test_grasp_options_are_given_whole_or_in_part():
    whole = planner_options(grasp=GraspOptions(clearance=np.float64(0.004)))
    assert whole == planner_options(grasp={"clearance": 0.004}) and type(whole.grasp.clearance) is float
    with pytest.raises(vgc.InvalidInputError) as error:
        planner_options(grasp=GraspOptions(clearance=-1.0))
    assert (error.value.source, error.value.field) == ("GraspOptions", "clearance")
    with pytest.raises(vgc.InvalidInputError) as error:
        planner_options(grasp=[("clearance", 0.004)])
    assert error.value.field == "grasp"


def test_rrt_connect_initialisation_gives_valid_seeded_plans(shared):
    """With initialisation="rrt_connect" TrajOpt starts from an RRT-Connect path to an IK solution
    of each grasp; the answer is valid and the same for the same seed."""
    scene = vgc.load_scene("cylinder_2")
    options = planner_options(initialisation="rrt_connect")
    first = plan(scene, method="vg_multi", seed=1, options=options)
    assert first.success, first.message
    assert_valid(first, shared)
    outer = [r for r in first.details["iterations"] if r["kind"] == "outer"]
    assert "rrt_connect" in {r["initial"] for r in outer}  # straight where no path was found
    again = plan(scene, method="vg_multi", seed=1, options=options)
    assert np.array_equal(np.asarray(first.trajectory), np.asarray(again.trajectory))
    straight = plan(scene, method="vg_multi", seed=1)
    assert {r["initial"] for r in straight.details["iterations"] if r["kind"] == "outer"} == {"straight"}


def test_failed_straight_lines_in_a_row_switch_ours_to_rrt_connect(shared):
    """After `rrt_fallback` failed outer runs in a row, every later run towards a sampled grasp
    (outer, and refinement afresh) starts from an RRT-Connect path; before, from straight lines."""
    scene = vgc.load_scene("box_shelf")
    options = {"max_iterations": 6}  # enough for mu to reach mu_max (three successes) and refinements
    switched = plan(scene, method="ours", seed=3, options=planner_options(rrt_fallback=1, **options))
    assert switched.success, switched.message
    assert_valid(switched, shared)
    runs = [r for r in switched.details["iterations"] if r["kind"] != "rejected"]
    assert runs[0]["kind"] == "outer" and not runs[0]["success"] and runs[0]["initial"] == "straight"
    later = runs[1:]
    assert {r["initial"] for r in later if r["kind"] == "outer"} == {"rrt_connect"}
    assert {r["initial"] for r in later if r["kind"] == "refinement"} == {"given", "rrt_connect"}
    # This seed never fails 5 runs in a row: the default leaves it as with no fallback at all.
    default = plan(scene, method="ours", seed=3, options=planner_options(**options))
    never = plan(scene, method="ours", seed=3, options=planner_options(rrt_fallback=0, **options))
    assert np.array_equal(np.asarray(default.trajectory), np.asarray(never.trajectory))
    assert {r["initial"] for r in never.details["iterations"]} <= {"straight", "given"}


def test_a_grasp_whose_gripper_hits_an_obstacle_gets_no_rrt_connect_search(monkeypatch):
    """With RRT-Connect starts, a drawn grasp that TrajOpt rejects at once (invalid_goal: the gripper
    in an obstacle) is screened before the IK and RRT-Connect searches of its initial trajectory."""
    searched, outcomes = [], []
    run, rrt_path = vgc.planner._Solver.run, vgc.planner._Solver.rrt_path

    def record_run(self, task, deadline):
        outcome = run(self, task, deadline)
        outcomes.append((task.pose.tobytes(), outcome.status, task.initial is None and task.rrt_seed is not None))
        return outcome

    def record_search(self, start, task, deadline):
        searched.append(task.pose.tobytes())
        return rrt_path(self, start, task, deadline)

    monkeypatch.setattr(vgc.planner._Solver, "run", record_run)
    monkeypatch.setattr(vgc.planner._Solver, "rrt_path", record_search)
    options = planner_options(initialisation="rrt_connect", max_iterations=2)
    result = plan(vgc.load_scene("box_table"), method="ours", seed=0, options=options)
    clashing = [pose for pose, status, from_rrt in outcomes if status == "invalid_goal" and from_rrt]
    assert clashing and result.success
    assert not set(clashing) & set(searched)
    optimised = {pose for pose, status, from_rrt in outcomes if status not in REJECTED_GRASP and from_rrt}
    assert optimised and optimised <= set(searched)


@pytest.mark.parametrize("refine_after_stall", [False, True])
def test_trajopt_runs_try_denser_samples_after_a_stall_only_when_asked(monkeypatch, refine_after_stall):
    """The planner's option reaches every TrajOpt run (off by default: docs/grasps.md)."""
    asked, solve = [], _core.solveTrajOpt

    def record(*args):
        asked.append(args[-1].refine_after_stall)
        return solve(*args)

    monkeypatch.setattr(vgc.planner._core, "solveTrajOpt", record)
    options = planner_options(max_iterations=2, trajopt_refine_after_stall=refine_after_stall)
    plan(vgc.load_scene("box_table"), method="ours", seed=0, options=options)
    assert asked and set(asked) == {refine_after_stall}
    assert PlannerOptions().trajopt_refine_after_stall is False


def test_with_rrt_connect_starts_a_grasp_ik_rules_out_is_not_optimised(monkeypatch):
    """A drawn grasp whose RRT-Connect goals IK rules out (IK gives up without a solution, or every
    solution colliding) is rejected with TrajOpt's status for it, without TrajOpt, whose own IK
    would only search again; TrajOpt itself, given the same problem, agrees."""
    screened, optimised, rejected = {}, [], []
    screen, solve, run = _core.poseGoalClash, _core.solveTrajOpt, vgc.planner._Solver.run

    def record_screen(model, start, goal, tolerance, options):
        screened[goal.pose.tobytes()] = (start, goal, tolerance, options)
        return screen(model, start, goal, tolerance, options)

    def record_solve(model, joints, start, goal, *args):
        optimised.append(goal.pose.tobytes())
        return solve(model, joints, start, goal, *args)

    def record_run(self, task, deadline):
        outcome = run(self, task, deadline)
        if outcome.status in ("unreachable_goal", "goal_in_collision") and task.rrt_seed is not None:
            rejected.append((task.pose.tobytes(), outcome.status))
        return outcome

    monkeypatch.setattr(vgc.planner._core, "poseGoalClash", record_screen)
    monkeypatch.setattr(vgc.planner._core, "solveTrajOpt", record_solve)
    monkeypatch.setattr(vgc.planner._Solver, "run", record_run)
    scene = vgc.load_scene("box_table")
    plan(scene, method="ours", seed=0, options=planner_options(initialisation="rrt_connect", max_iterations=2))
    assert rejected
    joints = list(scene.robot.group(scene.group))
    for pose, status in rejected:
        assert pose not in optimised
        start, goal, tolerance, options = screened[pose]
        assert options.require_free_ik
        assert (
            solve(scene.collision_model, joints, start, goal, np.zeros((0, 0)), tolerance, 10, options).status == status
        )


def test_the_workers_take_outer_runs_first_and_drop_what_is_left():
    # Outer runs (priority 0) hold up every later iteration; refinements (1) only the final choice.
    taken = []
    with _PriorityPool(1) as pool:
        gate = threading.Event()
        pool.submit(0, gate.wait)  # keeps the one worker busy while the others queue
        later = [pool.submit(1, taken.append, "refinement"), pool.submit(0, taken.append, "outer")]
        gate.set()
        for future in later:
            future.result()
    assert taken == ["outer", "refinement"]
    # A query that ends with tasks still queued (it raised) cancels them instead of running them.
    with _PriorityPool(1) as pool:
        gate = threading.Event()
        pool.submit(0, gate.wait)
        queued = pool.submit(1, taken.append, "after the query")
        threading.Timer(0.2, gate.set).start()  # frees the worker once the pool has begun to close
    assert queued.cancelled() and taken == ["outer", "refinement"]


def test_a_window_restarted_by_the_fallback_gives_the_serial_answer():
    """Iterations 1 and 2 share a window (s_thres = 2): with workers both start at once from straight
    lines. Iteration 1 fails, which switches to RRT-Connect (rrt_fallback = 1), so iteration 2 starts
    again from an RRT-Connect path, as it does when the iterations run one after the other."""
    scene = vgc.load_scene("box_shelf")
    options = {"rrt_fallback": 1, "max_iterations": 3}
    serial = plan(scene, method="ours", seed=47, options=planner_options(**options))
    outer = [r for r in serial.details["iterations"] if r["kind"] == "outer"]
    assert [r["s_thres"] for r in outer[1:]] == [2, 2] and outer[1]["horizon"] == outer[2]["horizon"]
    assert not outer[1]["success"] and outer[1]["initial"] == "straight"
    assert outer[2]["initial"] == "rrt_connect"
    parallel = plan(scene, method="ours", seed=47, options=planner_options(**options, workers=2))
    assert np.array_equal(np.asarray(serial.trajectory), np.asarray(parallel.trajectory))
    strip = [{k: v for k, v in r.items() if k != "solve_time_s"} for r in serial.details["iterations"]]
    assert strip == [{k: v for k, v in r.items() if k != "solve_time_s"} for r in parallel.details["iterations"]]


def test_a_query_without_candidates_refines_its_loose_successes(shared):
    """Two iterations end before mu reaches mu_max, so the paper's loop refines nothing and fails;
    with `refine_loose` (the default) the successes at mu > mu_max are refined at mu_max instead."""
    scene = vgc.load_scene("cylinder_2")
    options = {"max_iterations": 2}
    paper = plan(scene, method="ours", seed=0, options=planner_options(refine_loose=False, **options))
    assert not paper.success and paper.status == "no_solution"
    assert [r["kind"] for r in paper.details["iterations"] if r["kind"] != "rejected"] == ["outer", "outer"]
    result = plan(scene, method="ours", seed=0, options=planner_options(**options))
    assert result.success, result.message
    assert_valid(result, shared)
    runs = result.details["iterations"]
    outer = [r for r in runs if r["kind"] == "outer"]
    assert [r["success"] for r in outer] == [True, True]
    assert all(r["mu"] > result.details["options"]["mu_max"] for r in outer)
    refined = [r for r in runs if r["kind"] == "refinement"]
    # Iteration 0 had nothing committed (its outer run was the refinement afresh); iteration 1 both.
    assert [(r["iteration"], r["initial"]) for r in refined] == [(0, "given"), (1, "given"), (1, "straight")]
    assert result.cost == pytest.approx(min(r["cost"] for r in refined if r["success"]))
    assert all(r["constraint_violation"] <= result.details["options"]["mu_max"] for r in refined if r["success"])


def test_outer_runs_after_the_last_commitment_stop_within_mu(shared):
    """Once the committed waypoints are at their bound and mu = mu_max, an outer run only seeds its
    refinement: by default it stops at the first SQP iteration within mu. Up to then the two loops
    are the same, and later they draw the same grasps (nothing committed changes), so each of those
    runs is a prefix of its polished twin."""
    scene = vgc.load_scene("cylinder_2")
    polished = plan(scene, method="ours", seed=1, options=planner_options(stop_final_runs_early=False))
    early = plan(scene, method="ours", seed=1)
    assert early.success and polished.success
    assert_valid(early, shared)
    options = early.details["options"]
    bound = int(np.floor(options["max_committed"] * options["waypoints"]))

    def outer(result):
        return [r for r in result.details["iterations"] if r["kind"] == "outer"]

    pairs = list(zip(outer(polished), outer(early), strict=True))
    assert all(p["grasp"] == e["grasp"] for p, e in pairs)
    final = [(p, e) for p, e in pairs if e["committed"] == bound and e["mu"] <= options["mu_max"] * (1 + 1e-9)]
    assert final and len(final) < len(pairs)
    for p, e in pairs:
        if (p, e) in final:
            assert e["sqp_iterations"] <= p["sqp_iterations"]
        else:
            assert e["sqp_iterations"] == p["sqp_iterations"] and e["cost"] == p["cost"]
    assert sum(e["sqp_iterations"] for _, e in final) < sum(p["sqp_iterations"] for p, _ in final)


def test_a_plan_is_recorded_step_by_step(tmp_path):
    # A scene that names no target (as a MoveIt scene) planned for the one given to plan().
    scene = vgc.load_scene("cylinder_2")
    untargeted = dataclasses.replace(scene, target=None)
    path = tmp_path / "plan.rrd"
    with Recording(path, untargeted) as recording:
        result = plan(untargeted, target=scene.target, method="ours", seed=2, recording=recording)
    assert result.success, result.message
    columns = read(path)
    runs = result.details["iterations"]
    attempts = {entity for entity in columns if entity.startswith("/attempts/")}
    assert len(attempts) == sum(1 for run in runs if run["kind"] != "rejected")  # rejections have no path
    grasps = {entity for entity in columns if entity.startswith("/grasps/")}
    assert len(grasps) == PlannerOptions().max_iterations
    assert "/motion/robot" in " ".join(columns) and "/result/path" in columns

    cylinders = [o.id for o in scene.objects if o.type == "cylinder"]
    colours = {i: columns[f"/world/objects/{i}"]["Cylinders3D:colors"][-1] for i in cylinders}
    others = {str(c) for i, c in colours.items() if i != scene.target}
    assert len(cylinders) == 3 and len(others) == 1 and str(colours[scene.target]) not in others
    # The committed waypoints after each iteration are those the next outer run started from.
    committed = dict(series(columns, "/state/committed"))
    for run in runs:
        if run["kind"] == "outer" and run["iteration"] > 0:
            assert committed[run["iteration"] - 1] == run["committed"]
    assert max(committed.values()) > 0
    lines = columns["/log"]["TextLog:text"]
    assert any(f"from {int(max(committed.values()))} committed waypoints" in str(line) for line in lines)
    # Each candidate is cheaper than the one before; the last is the answer.
    candidates = [value[0] for value in columns["/cost/candidate"]["Scalars:scalars"]]  # as logged
    assert candidates == sorted(candidates, reverse=True) and len(set(candidates)) == len(candidates)
    assert candidates[-1] == pytest.approx(result.cost)


def test_refinements_go_on_the_way_that_gave_the_cheapest_candidate():
    """After one grasp refined both ways, later grasps are refined only the way that gave its
    cheaper candidate; with refine_both beyond the iterations, every grasp both ways, and the
    answer is the cheapest of a superset of candidates."""
    scene = vgc.load_scene("box_shelf")
    options = {"max_iterations": 8}
    raced = plan(scene, method="ours", seed=1, options=planner_options(refine_both=1, **options))
    both = plan(scene, method="ours", seed=1, options=planner_options(refine_both=10**6, **options))
    refined = [[r for r in result.details["iterations"] if r["kind"] == "refinement"] for result in (raced, both)]
    assert assert_refinement_ways(refined[0], 1) is not None
    assert assert_refinement_ways(refined[1], 10**6) is None
    assert len(refined[1]) > len(refined[0])
    # The loops are the same up to the refinements: those both runs made are the same runs.
    raced_runs, all_runs = ([{k: v for k, v in r.items() if k != "solve_time_s"} for r in runs] for runs in refined)
    assert all(run in all_runs for run in raced_runs)
    assert raced.cost >= both.cost - 1e-12


@pytest.mark.parametrize(("scene_name", "seed", "way"), [("box_shelf", 1, "straight"), ("box_table", 0, "given")])
def test_once_the_way_is_decided_only_grasps_with_the_cheapest_outer_runs_are_refined(scene_name, seed, way):
    """Box Shelf, seed 1, decides to refine afresh alone, and Box Table, seed 0, from the committed
    waypoints alone. From then on, a success at mu_max is refined only if its outer run's cost is
    among the `refine_cheapest` cheapest of the successes at mu_max so far; with 0, every one is."""
    scene = vgc.load_scene(scene_name)
    unrefined = {}
    for cheapest in (0, 1, 3):
        result = plan(scene, method="ours", seed=seed, options=planner_options(refine_cheapest=cheapest))
        assert result.success, result.message
        runs = result.details["iterations"]
        ways = {}
        for r in runs:
            if r["kind"] == "refinement":
                ways.setdefault(r["iteration"], set()).add(r["initial"])
        decided = max(k for k, w in ways.items() if len(w) == 2)  # the last grasp refined both ways
        assert all(w == {way} for k, w in ways.items() if k > decided)
        mu_max = result.details["options"]["mu_max"]
        at_mu_max = [r for r in runs if r["kind"] == "outer" and r["success"] and r["mu"] <= mu_max * (1 + 1e-9)]
        unrefined[cheapest] = 0
        for position, r in enumerate(at_mu_max):
            if r["iteration"] <= decided:
                continue
            cheaper = sum(other["cost"] < r["cost"] for other in at_mu_max[:position])
            assert (r["iteration"] in ways) == (cheapest == 0 or cheaper < cheapest), (cheapest, r["iteration"])
            unrefined[cheapest] += r["iteration"] not in ways
    assert unrefined[0] == 0 and unrefined[1] > unrefined[3] > 0


@pytest.mark.parametrize("batch", [1, 2])
def test_worker_threads_give_the_serial_answer(batch):
    # Each iteration draws from its own generator, a window's results are processed in order, and
    # refinements (run in the background with workers) are taken in the order they were started, so
    # the worker threads change only the wall time, never the answer or the iteration log.
    scene = vgc.load_scene("cylinder_2")
    options = {"batch": batch, "max_iterations": 6}
    serial = plan(scene, method="ours", seed=4, options=planner_options(**options))
    parallel = plan(scene, method="ours", seed=4, options=planner_options(**options, workers=2))
    assert serial.success == parallel.success
    assert np.array_equal(np.asarray(serial.trajectory), np.asarray(parallel.trajectory))
    strip = [{k: v for k, v in r.items() if k != "solve_time_s"} for r in serial.details["iterations"]]
    assert strip == [{k: v for k, v in r.items() if k != "solve_time_s"} for r in parallel.details["iterations"]]
    assert sum(r["kind"] == "refinement" for r in strip) >= 2
    assert_commits_when_due([r for r in strip if r["kind"] == "outer"], batch)
    if batch == 1:  # each iteration's runs, its refinements included, in their place
        iterations = [r["iteration"] for r in strip]
        assert iterations == sorted(iterations)
    else:  # both grasps of a batch start from the same horizon
        outer = [r for r in serial.details["iterations"] if r["kind"] == "outer"]
        assert [r["horizon"] for r in outer[0::2]] == [r["horizon"] for r in outer[1::2]]


@pytest.mark.parametrize("method", METHODS)
def test_a_target_beyond_the_arms_reach_fails_at_once(method):
    """A target wholly outside the gripper's reach ball fails before any draw, naming the target;
    one that reaches 1 cm into the ball is left to the draws (analytic, for a sphere)."""
    scene = vgc.load_scene("cylinder_1")
    joints = list(scene.robot.group(scene.group))
    ball = _core.reachBall(scene.robot, joints, scene.robot.linkIndex("gripper_link"), scene.start)
    direction = np.array([1.0, 0.0, 0.0])
    radius = 0.04
    results = {}
    for beyond in (0.01, -0.01):  # the sphere's nearest point 1 cm beyond the ball's surface, 1 cm inside
        centre = np.asarray(ball.centre) + (ball.radius + radius + beyond) * direction
        target = SceneObject("far_ball", "sphere", (radius,), centre, (0, 0, 0, 1))
        far = dataclasses.replace(scene, objects=[*scene.objects, target], target="far_ball", fixed_grasp=None)
        if method == "fixed_goal":
            far = dataclasses.replace(far, fixed_grasp={"face": "round", "theta": 0.0, "s": 0.0, "alpha": 0.0})
        results[beyond] = plan(far, method=method, seed=0, options=planner_options(grasp_draws=2, max_iterations=1))
    outside = results[0.01]
    assert not outside.success and outside.status == "target_out_of_reach"
    assert "far_ball" in outside.message and outside.details["iterations"] == []
    assert not results[-0.01].success and results[-0.01].status != "target_out_of_reach"
    assert all(result.details["grasp"] is None for result in results.values())  # none was reached


@pytest.mark.parametrize("case", ["out of reach", "enclosed"])
def test_impossible_grasp_tasks_end_quickly_with_a_reason(case):
    scene = vgc.load_scene("cylinder_1")
    target = scene.object("cylinder_target")
    if case == "out of reach":  # within the reach ball (a bound), but above what the raised arm reaches
        moved = dataclasses.replace(target, position=np.array([0.0, 0.0, 2.2]))
        objects = [moved if o.id == target.id else o for o in scene.objects]
    else:  # a closed box around the target: every grasp pose puts the gripper inside its walls
        shell = dataclasses.replace(target, id="shell", type="box", dimensions=(0.3, 0.3, 0.3))
        objects = [*scene.objects, shell]
    result = plan(dataclasses.replace(scene, objects=objects), method="ours", seed=0)
    assert not result.success and result.status == "no_solution"
    # Every grasp is rejected before optimising (the quick checks), each iteration after its draws.
    assert all(r["sqp_iterations"] == 0 for r in result.details["iterations"])
    # None of them optimised: each of the MaxIters iterations rejected its every draw.
    options = PlannerOptions()
    assert result.details["rejected_grasps"] == options.max_iterations * options.grasp_draws
    assert result.details["trajopt_runs"] == 0
    statuses = {r["status"] for r in result.details["iterations"]}
    assert statuses == {"unreachable_goal" if case == "out of reach" else "invalid_goal"}
    # The message counts the two kinds of run apart and names what they came to.
    runs = len(result.details["iterations"])
    rejected = result.details["rejected_grasps"]
    assert f"{runs - rejected} TrajOpt run(s), {rejected} grasp(s) rejected" in result.message
    assert f"{statuses.pop()} {runs}" in result.message
    # ... and why the last was rejected: that the arm cannot reach it, or what is in the gripper's way.
    if case == "out of reach":
        assert "; the last: the goal pose is beyond the reach" in result.message
    else:
        assert "; the last: at the goal pose" in result.message and "from 'shell'" in result.message


def test_a_grasp_whose_every_ik_solution_collides_is_drawn_again_not_optimised():
    # On Box Shelf, with the arm starting inside the shelf, many grasps leave the arm in collision at
    # every IK solution: with redraws, each is rejected before optimising; in the paper's loop
    # (one draw per iteration) TrajOpt optimises every grasp it can reach.
    scene = vgc.load_scene("box_shelf")
    redrawn = plan(scene, method="ours", seed=1).details["iterations"]
    screened = [r for r in redrawn if r["status"] == "goal_in_collision"]
    assert screened and all(r["kind"] == "rejected" and r["sqp_iterations"] == 0 for r in screened)
    paper = plan(scene, method="ours", seed=1, options=planner_options(grasp_draws=1)).details["iterations"]
    assert all(r["status"] != "goal_in_collision" for r in paper)
    assert sum(r["kind"] == "outer" for r in paper) == PlannerOptions().max_iterations


def validity_sweep(shared, tmp_path, kinds_and_seeds):
    """Every method on generated scenes: every success must pass every check, failures say why."""
    from vgc.generate import generate_scenes

    checked = 0
    for kind, seed in kinds_and_seeds:
        (path,) = generate_scenes(kind, 1, seed, tmp_path)
        scene = vgc.load_scene(path)
        for method in METHODS:
            result = plan(scene, method=method, seed=seed)
            if result.success:
                assert_valid(result, shared)
                checked += 1
            else:
                assert result.message
    return checked


def test_no_method_reports_an_invalid_success_on_random_scenes(shared, tmp_path):
    assert validity_sweep(shared, tmp_path, [("table", 21), ("shelf", 22)]) >= 2


@pytest.mark.slow
def test_no_method_reports_an_invalid_success_on_many_random_scenes(shared, tmp_path):
    kinds_and_seeds = [(kind, seed) for seed in range(100, 110) for kind in ("table", "shelf")]
    assert validity_sweep(shared, tmp_path, kinds_and_seeds) >= 20


def test_the_package_plans_as_its_planner_module():
    """vgc.plan, vgc.planner_options and vgc.PlanResult are the planner's own, at the package's top."""
    scene = vgc.load_scene("cylinder_2")
    options = vgc.planner_options(max_iterations=3)
    ours, planners = vgc.plan(scene, seed=4, options=options), plan(scene, seed=4, options=options)
    assert isinstance(ours, vgc.PlanResult) and ours.success
    assert (ours.cost, ours.details["grasp"]) == (planners.cost, planners.details["grasp"])


def test_rrt_connect_goals_take_continuous_joints_in_its_sampling_box(tmp_path):
    """Box Shelf with a Fetch whose rolls turn without end (the physical robot; the shipped model
    keeps the reference's limits) starts with the forearm roll at 1.85: IK turns continuous joints
    the short way from there, and RRT-Connect's goals take the equivalent angles in [-pi, pi],
    where it samples."""
    urdf = (FETCH_DIR / "fetch.urdf").read_text()
    for roll in ("upperarm_roll_joint", "forearm_roll_joint", "wrist_roll_joint"):
        urdf = urdf.replace(f'<joint name="{roll}" type="revolute">', f'<joint name="{roll}" type="continuous">')
    (tmp_path / "fetch.urdf").write_text(urdf)
    text = (SCENES_DIR / "box_shelf.yaml").read_text()
    robot = f"robot: {{urdf: {tmp_path / 'fetch.urdf'}, srdf: {FETCH_DIR / 'fetch.srdf'}}}"
    (tmp_path / "box_shelf.yaml").write_text(text.replace("robot: fetch", robot, 1))
    scene = vgc.load_scene(tmp_path / "box_shelf.yaml")
    joints = list(scene.robot.group(scene.group))
    link = scene.robot.linkIndex("gripper_link")
    continuous = [k for k, j in enumerate(joints) if scene.robot.joints[j].type == _core.JointType.Continuous]
    assert len(continuous) == 3
    sampler = GraspSampler(scene, scene.target, scene_gripper(scene), GraspOptions())
    rng = np.random.default_rng(0)
    found = 0
    for _ in range(200):
        if found >= 10:
            break
        pose = sampler.sample(rng).pose
        for goal in collision_free_ik(scene, joints, link, pose, scene.start, 0, 1.0):
            assert np.all(np.abs(goal[continuous]) <= np.pi)
            full = scene.start.copy()
            full[joints] = goal
            np.testing.assert_allclose(_core.linkPose(scene.robot, full, link), pose, atol=2e-3)
            assert not scene.collision_model.inCollision(full)
            found += 1
    assert found >= 10
