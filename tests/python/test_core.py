"""vgc.core: the public face of the bindings holds all of them, under their C++ names."""

import numpy as np
from vgc import _core, core


def test_the_facade_holds_every_binding_as_it_is():
    bound = sorted(name for name in dir(_core) if not name.startswith("_"))
    assert sorted(core.__all__) == bound
    for name in bound:
        assert getattr(core, name) is getattr(_core, name), name


def test_a_goal_tells_its_kind():
    joints = core.TrajOptGoal.jointGoal(np.zeros(3))
    pose = core.TrajOptGoal.poseGoal(2, np.eye(4))
    assert (joints.kind, pose.kind) == (core.TrajOptGoal.Kind.Joints, core.TrajOptGoal.Kind.Pose)
    assert pose.link == 2 and np.array_equal(pose.pose, np.eye(4))


def test_a_configuration_beyond_reason_is_named_by_function_argument_and_joint():
    import vgc

    scene = vgc.load_scene("box_table")
    robot, model = scene.robot, scene.collision_model
    group, link = list(robot.group(scene.group)), robot.linkIndex("gripper_link")
    bad = scene.start.copy()
    bad[group[2]] = 2e4
    joint = robot.joints[group[2]].name
    goal = core.TrajOptGoal.poseGoal(link, core.linkPose(robot, scene.start, link))
    trajectory = np.vstack([scene.start, bad])
    calls = {
        "inCollision": (lambda: model.inCollision(bad), "q"),
        "signedDistances": (lambda: model.signedDistances(bad, 0.1, False), "q"),
        "pairDistances": (lambda: model.pairDistances(bad, [0], 0.1), "q"),
        "describeCollision": (lambda: core.describeCollision(model, bad), "q"),
        "linkPose": (lambda: core.linkPose(robot, bad, link), "q"),
        "linkPoses": (lambda: core.linkPoses(robot, bad), "q"),
        "jacobian": (lambda: core.jacobian(robot, bad, link, np.zeros(3)), "q"),
        "reachBall": (lambda: core.reachBall(robot, group, link, bad), "configuration"),
        "solveIk": (lambda: core.solveIk(robot, group, link, np.eye(4), bad, core.IkOptions()), "seed_configuration"),
        "poseGoalClash": (lambda: core.poseGoalClash(model, bad, goal, 1e-3, core.TrajOptOptions()), "start"),
        "solveTrajOpt": (
            lambda: core.solveTrajOpt(model, group, bad, goal, np.zeros((0, 0)), 1e-3, 10, core.TrajOptOptions()),
            "start",
        ),
        "planRrtConnect": (
            lambda: core.planRrtConnect(model, group, bad, [scene.start[group]], core.RrtConnectOptions()),
            "start",
        ),
        "checkTrajectory": (
            lambda: core.checkTrajectory(model, trajectory, core.TrajectoryCheckOptions()),
            "trajectory[1]",
        ),
        "inCollisionBatch": (lambda: model.inCollisionBatch(trajectory), "trajectory[1]"),
        "signedDistancesBatch": (lambda: model.signedDistancesBatch(trajectory, 0.1, False), "trajectory[1]"),
        "minimumDistance": (lambda: model.minimumDistance(bad, 0.1), "q"),
    }
    for function, (call, argument) in calls.items():
        try:
            call()
        except vgc.InvalidInputError as error:
            assert (error.source, error.field) == (function, f"{argument}.{joint}"), error
            assert "beyond" in str(error)
        else:
            raise AssertionError(f"{function} took {joint} = 2e4")
