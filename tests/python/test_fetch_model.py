"""The shipped Fetch model against the reference description, parsed here independently."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from reference import origin_matrix, read_stl_vertices, reference_fk
from vgc import _core


def test_forward_kinematics_matches_reference_urdf(shared, fetch):
    rng = np.random.default_rng(0)
    names = [j.name for j in fetch.joints]
    lower = np.where(np.isfinite(fetch.lowerLimits()), fetch.lowerLimits(), -np.pi)
    upper = np.where(np.isfinite(fetch.upperLimits()), fetch.upperLimits(), np.pi)
    for _ in range(50):
        q = rng.uniform(lower, upper)
        reference = reference_fk(shared / "fetch" / "fetch.urdf", dict(zip(names, q, strict=True)))
        ours = _core.linkPoses(fetch, q)
        assert {link.name for link in fetch.links} == set(reference)
        for link, pose in zip(fetch.links, ours, strict=True):
            np.testing.assert_allclose(pose, reference[link.name], atol=1e-9, err_msg=link.name)


def test_reach_ball_holds_the_reference_gripper_positions(shared, fetch):
    # The reference URDF's gripper positions over random arm and torso postures, the rest tucked.
    rng = np.random.default_rng(1)
    names = [j.name for j in fetch.joints]
    joints = list(fetch.group("arm_with_torso"))
    tuck = fetch.namedConfiguration("tuck")
    ball = _core.reachBall(fetch, joints, fetch.linkIndex("gripper_link"), tuck)
    lower = np.where(np.isfinite(fetch.lowerLimits()), fetch.lowerLimits(), -np.pi)
    upper = np.where(np.isfinite(fetch.upperLimits()), fetch.upperLimits(), np.pi)
    distances = []
    for _ in range(300):
        q = tuck.copy()
        q[joints] = rng.uniform(lower[joints], upper[joints])
        reference = reference_fk(shared / "fetch" / "fetch.urdf", dict(zip(names, q, strict=True)))
        distances.append(ball.centreDistance(reference["gripper_link"][:3, 3]))
    assert max(distances) <= ball.radius
    # IK does not try a target just beyond the ball, and says so.
    target = np.eye(4)
    target[:3, 3] = ball.centre + np.array([0.0, ball.radius + 0.01, 0.0])
    result = _core.solveIk(fetch, joints, fetch.linkIndex("gripper_link"), target, tuck)
    assert result.beyond_reach and result.attempts == 0 and not result.success


def outside_distance(primitive, points):
    """Distance from each point (link frame) to the primitive, 0 inside."""
    pose = primitive.pose
    local = (points - pose[:3, 3]) @ pose[:3, :3]
    shape = primitive.shape
    if shape.type == _core.ShapeType.Box:
        return np.linalg.norm(np.maximum(np.abs(local) - np.asarray(shape.box_size) / 2, 0), axis=1)
    if shape.type == _core.ShapeType.Sphere:
        return np.maximum(np.linalg.norm(local, axis=1) - shape.radius, 0)
    radial = np.linalg.norm(local[:, :2], axis=1)
    half = shape.length / 2
    if shape.type == _core.ShapeType.Cylinder:
        return np.hypot(np.maximum(radial - shape.radius, 0), np.maximum(np.abs(local[:, 2]) - half, 0))
    axial = np.clip(local[:, 2], -half, half)
    return np.maximum(np.hypot(radial, local[:, 2] - axial) - shape.radius, 0)


def test_primitives_enclose_every_reference_mesh_vertex(shared, fetch):
    root = ET.parse(shared / "fetch" / "fetch.urdf").getroot()
    checked = 0
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            mesh = collision.find("geometry/mesh")
            if mesh is None:
                continue
            vertices = read_stl_vertices(shared / "fetch" / mesh.get("filename").removeprefix("package://"))
            offset = origin_matrix(collision)
            points = vertices @ offset[:3, :3].T + offset[:3, 3]
            primitives = fetch.links[fetch.linkIndex(link.get("name"))].collision
            assert primitives, link.get("name")
            outside = np.min([outside_distance(p, points) for p in primitives], axis=0)
            # Enclosed: clear in the model is clear for the reference robot (1e-6: the file's digits).
            assert outside.max() <= 1e-6, f"{link.get('name')}: a vertex lies {outside.max() * 1000:.3f} mm outside"
            checked += len(points)
    assert checked > 1000


def test_joint_types_and_limits_are_the_reference_urdfs(shared, fetch):
    """Every movable joint keeps the reference's type and limits: the roll joints too, which the
    reference (MotionBenchMaker's Fetch) bounds at +-3.14159, so no answer turns them further."""
    root = ET.parse(shared / "fetch" / "fetch.urdf").getroot()
    reference = {j.get("name"): j for j in root.findall("joint") if j.get("type") != "fixed"}
    for index, joint in enumerate(fetch.joints):
        expected = reference[joint.name]
        assert joint.type.name.lower() == expected.get("type"), joint.name
        limit = expected.find("limit")
        assert fetch.lowerLimits()[index] == float(limit.get("lower")), joint.name
        assert fetch.upperLimits()[index] == float(limit.get("upper")), joint.name


def test_groups_and_named_configurations(fetch):
    assert len(fetch.group("arm")) == 7
    assert len(fetch.group("arm_with_torso")) == 8
    tuck = fetch.namedConfiguration("tuck")
    expected = {
        "torso_lift_joint": 0.1,
        "shoulder_pan_joint": 1.32,
        "shoulder_lift_joint": 1.4,
        "upperarm_roll_joint": -0.2,
        "elbow_flex_joint": 1.72,
        "forearm_roll_joint": 0.0,
        "wrist_flex_joint": 1.66,
        "wrist_roll_joint": 0.0,
    }
    for name, value in expected.items():
        assert tuck[fetch.jointIndex(name)] == pytest.approx(value)


def test_named_configurations_are_collision_free(fetch):
    model = _core.CollisionModel(fetch, [])
    for name in fetch.namedConfigurationNames():
        assert not model.inCollision(fetch.namedConfiguration(name)), name


def test_jacobian_matches_finite_differences(fetch):
    rng = np.random.default_rng(1)
    link = fetch.linkIndex("gripper_link")
    point = np.array([0.02, 0.01, -0.03])
    q = rng.uniform(-1, 1, fetch.dof) * 0.5
    q[0] = 0.2
    jac = _core.jacobian(fetch, q, link, point)
    h = 1e-6
    for j in range(fetch.dof):
        dq = np.zeros(fetch.dof)
        dq[j] = h
        plus, minus = _core.linkPose(fetch, q + dq, link), _core.linkPose(fetch, q - dq, link)
        numeric = ((plus[:3, :3] @ point + plus[:3, 3]) - (minus[:3, :3] @ point + minus[:3, 3])) / (2 * h)
        np.testing.assert_allclose(jac[:3, j], numeric, atol=1e-7)
