"""Grasp sampling against geometry computed here: pads, palm and object as placed primitives."""

import dataclasses

import numpy as np
import pytest
import vgc
from reference import mesh_points, reference_fk
from vgc import _core
from vgc.grasps import FETCH_GRIPPER_LINKS, GraspOptions, GraspSampler, Gripper, scene_gripper
from vgc.robot import FETCH_DIR
from vgc.scene import Scene, SceneObject, quaternion_from_rotation


def rotation_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def scene_with(fetch, kind, dimensions, position=(0.8, 0.1, 0.8), yaw=0.0):
    quaternion = quaternion_from_rotation(rotation_z(yaw))
    target = SceneObject("target", kind, tuple(dimensions), np.asarray(position, float), quaternion)
    return Scene("test", fetch, "fetch", fetch.namedConfiguration("tuck"), "arm_with_torso", [target], "target")


@pytest.fixture(scope="module")
def gripper(fetch):
    return Gripper.from_robot(fetch, *FETCH_GRIPPER_LINKS)


def gripper_primitives(fetch, grasp_pose):
    """The gripper link's and the fingers' primitives, placed so that the gripper frame is `grasp_pose`."""
    poses = _core.linkPoses(fetch, fetch.defaultConfiguration())
    to_grasp = grasp_pose @ np.linalg.inv(poses[fetch.linkIndex("gripper_link")])
    placed = {}
    for name in ("gripper_link", *FETCH_GRIPPER_LINKS[1]):
        link = fetch.linkIndex(name)
        placed[name] = [_core.Primitive(p.shape, to_grasp @ poses[link] @ p.pose) for p in fetch.links[link].collision]
    return placed


def inside(obj, point):
    local = obj.pose[:3, :3].T @ (point - obj.pose[:3, 3])
    if obj.type == "box":
        return bool(np.all(np.abs(local) < np.asarray(obj.dimensions) / 2))
    if obj.type == "sphere":
        return bool(np.linalg.norm(local) < obj.dimensions[0])
    return bool(np.linalg.norm(local[:2]) < obj.dimensions[1] and abs(local[2]) < obj.dimensions[0] / 2)


def test_gripper_is_measured_conservatively_from_the_reference_meshes(shared, fetch, gripper):
    # The reference finger and palm meshes, in the gripper frame: the model's opening must not be
    # wider, nor its palm further back, than the real gripper's (the model's pads stand 1 mm proud of
    # the meshes on each side), and neither by more than 3 mm.
    poses = reference_fk(shared / "fetch" / "fetch.urdf", {})
    meshes = mesh_points(shared / "fetch")
    to_gripper = np.linalg.inv(poses["gripper_link"])

    def in_gripper(link):
        transform = to_gripper @ poses[link]
        return meshes[link] @ transform[:3, :3].T + transform[:3, 3]

    opening = in_gripper("r_gripper_finger_link")[:, 1].min() - in_gripper("l_gripper_finger_link")[:, 1].max()
    palm_depth = -in_gripper("gripper_link")[:, 0].max()
    assert opening - 0.003 <= gripper.opening <= opening
    assert palm_depth - 0.003 <= gripper.palm_depth <= palm_depth


def assert_straddles(fetch, sampler, grasp):
    """The grasp's frame is a rotation, its centre point lies inside the object (so the pads overlap
    it), and pads and palm keep the sampler's clearance from it."""
    obj = sampler.object
    pose = grasp.pose
    np.testing.assert_allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-12)
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)
    assert inside(obj, pose[:3, 3]), grasp.parameters
    body = _core.Primitive(obj.shape(), obj.pose)
    for name, primitives in gripper_primitives(fetch, pose).items():
        for primitive in primitives:
            distance = _core.primitiveSignedDistance(primitive, body)[0]
            assert distance >= sampler.options.clearance - 1e-6, (name, grasp.parameters, distance)


@pytest.mark.parametrize(
    "kind, dimensions, yaw",
    [
        ("box", (0.15, 0.06, 0.15), 0.0),
        ("box", (0.07, 0.07, 0.07), 0.7),
        ("cylinder", (0.12, 0.03), 0.0),
        ("sphere", (0.035,), 0.0),
        ("box", (0.25, 0.08, 0.25), -1.2),
        ("box", (0.02, 0.02, 0.02), 0.3),  # thinner than the palm allows the centre point to go deep
        ("sphere", (0.012,), 0.0),
    ],
)
def test_sampled_grasps_straddle_the_object_without_touching_it(fetch, gripper, kind, dimensions, yaw):
    scene = scene_with(fetch, kind, dimensions, yaw=yaw)
    sampler = GraspSampler(scene, "target", gripper)
    rng = np.random.default_rng(1)
    up = np.array([0.0, 0.0, 1.0])
    for _ in range(200):
        grasp = sampler.sample(rng)
        assert_straddles(fetch, sampler, grasp)
        # The approach (gripper x) descends at theta from horizontal; the fingers close horizontally.
        assert np.arcsin(np.clip(-grasp.pose[:3, 0] @ up, -1, 1)) == pytest.approx(grasp.theta, abs=1e-9)
        assert abs(grasp.pose[:3, 1] @ up) < 1e-9


@pytest.mark.parametrize(
    "kind, dimensions, quaternion",
    [
        ("sphere", (0.035,), (0.5, 0.5, 0.5, 0.5)),  # a sphere's orientation changes nothing
        ("cylinder", (0.12, 0.03), (0.0, np.sqrt(0.5), 0.0, np.sqrt(0.5))),  # lying, axis pointing at the robot
        ("cylinder", (0.12, 0.03), (np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))),  # lying across the robot's view
        ("cylinder", (0.12, 0.03), (0.2, 0.3, 0.1, np.sqrt(0.86))),  # tilted
        ("box", (0.15, 0.06, 0.15), (0.2, 0.3, 0.1, np.sqrt(0.86))),
    ],
)
def test_turned_objects_are_straddled_too(fetch, gripper, kind, dimensions, quaternion):
    target = SceneObject("target", kind, dimensions, np.array([0.8, 0.0, 0.8]), np.asarray(quaternion))
    scene = Scene("test", fetch, "fetch", fetch.namedConfiguration("tuck"), "arm_with_torso", [target], "target")
    sampler = GraspSampler(scene, "target", gripper)
    rng = np.random.default_rng(2)
    for _ in range(200):
        assert_straddles(fetch, sampler, sampler.sample(rng))
    if kind == "sphere":  # the same grasps as the unturned sphere's
        upright = SceneObject("target", kind, dimensions, target.position, np.array([0.0, 0.0, 0.0, 1.0]))
        plain = Scene("test", fetch, "fetch", scene.start, "arm_with_torso", [upright], "target")
        expected = GraspSampler(plain, "target", gripper).grasp("round", 0.4, 0.0, 0.3).pose
        np.testing.assert_allclose(sampler.grasp("round", 0.4, 0.0, 0.3).pose, expected)


HALF_TURN = (0.7071067811865475, 0.7071067811865476)  # sin and cos of pi / 4, as numpy rounds them


@pytest.mark.parametrize(
    ("quaternion", "turned"),
    [
        # A cylinder lying with its axis at the robot, and the same cylinder turned end over end.
        ((0.0, HALF_TURN[0], 0.0, HALF_TURN[1]), (0.0, -HALF_TURN[0], 0.0, HALF_TURN[1])),
        # Lying across the robot's view, end over end.
        ((HALF_TURN[0], 0.0, 0.0, HALF_TURN[1]), (-HALF_TURN[0], 0.0, 0.0, HALF_TURN[1])),
    ],
)
def test_a_lying_cylinder_has_the_same_grasps_however_its_pose_is_written(fetch, gripper, quaternion, turned):
    # Its axis has no up: the sampler must not take one from the rounding left in the rotation's z row.
    def sampler(xyzw):
        can = SceneObject("target", "cylinder", (0.12, 0.03), np.array([0.8, 0.0, 0.8]), np.array(xyzw))
        scene = Scene("test", fetch, "fetch", fetch.namedConfiguration("tuck"), "arm_with_torso", [can], "target")
        return GraspSampler(scene, "target", gripper)

    a, b = sampler(quaternion), sampler(turned)
    for seed in range(20):
        np.testing.assert_allclose(
            a.sample(np.random.default_rng(seed)).pose, b.sample(np.random.default_rng(seed)).pose, atol=1e-12
        )


def test_faces_are_seen_from_the_robot_and_wide_ones_are_never_sampled(fetch, gripper):
    # 25 cm deep, 8 cm wide, 25 cm tall: only the front face fits between the pads.
    scene = scene_with(fetch, "box", (0.25, 0.08, 0.25), position=(0.9, 0.0, 0.9))
    assert GraspSampler(scene, "target", gripper).faces == ["front"]
    # A 6 cm cube turned 90 degrees: all three faces fit; front faces the robot, left is to its left.
    scene = scene_with(fetch, "box", (0.06, 0.06, 0.06), position=(0.9, 0.0, 0.9), yaw=np.pi / 2)
    sampler = GraspSampler(scene, "target", gripper)
    assert sampler.faces == ["front", "left", "right"]
    towards = {face: -sampler.grasp(face, 0.0, 0.0).pose[:3, 0] for face in sampler.faces}  # outward normals
    np.testing.assert_allclose(towards["front"], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(towards["left"], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(towards["right"], [0, -1, 0], atol=1e-12)
    # Nothing fits: a clear error naming the target.
    scene = scene_with(fetch, "box", (0.2, 0.2, 0.2))
    with pytest.raises(vgc.InvalidInputError, match="does not fit between the fingers") as error:
        GraspSampler(scene, "target", gripper)
    assert error.value.field == "target"


def test_the_arc_of_s_shrinks_towards_the_corner(fetch, gripper):
    scene = scene_with(fetch, "box", (0.06, 0.06, 0.06))
    sampler = GraspSampler(scene, "target", gripper)
    lengths = [np.subtract(*sampler.s_range("front", theta)[::-1]) for theta in (0.0, np.pi / 4, np.pi / 2)]
    assert lengths[1] < lengths[0] and lengths[1] < lengths[2]
    # At theta = 0 the chord is the face's height, less half a pad at each end.
    assert lengths[0] == pytest.approx(0.06 - gripper.pad_height)


def test_round_objects_vary_the_approach_azimuth(fetch, gripper):
    scene = scene_with(fetch, "cylinder", (0.12, 0.03), position=(0.8, 0.0, 0.8))
    sampler = GraspSampler(scene, "target", gripper, GraspOptions(alpha_range=np.pi / 3))
    rng = np.random.default_rng(4)
    alphas = [sampler.sample(rng).alpha for _ in range(300)]
    assert -np.pi / 3 <= min(alphas) < -0.9 and 0.9 < max(alphas) <= np.pi / 3
    facing = sampler.grasp("round", 0.0, 0.0, 0.0).pose[:3, 0]
    np.testing.assert_allclose(facing, [1, 0, 0], atol=1e-12)  # alpha = 0 approaches from the robot's side


def test_the_gripper_is_the_robots_own_whatever_its_name(fetch, gripper, tmp_path):
    # A Fetch read from a file of another name grasps as the built-in one; a robot without the
    # gripper's links is refused, naming the link.
    (tmp_path / "my_arm.urdf").write_text((FETCH_DIR / "fetch.urdf").read_text())
    renamed = vgc.load_robot(tmp_path / "my_arm.urdf", FETCH_DIR / "fetch.srdf")
    scene = scene_with(renamed, "box", (0.06, 0.06, 0.06))
    assert scene_gripper(dataclasses.replace(scene, robot_name="my_arm")) == gripper
    (tmp_path / "arm.urdf").write_text(
        '<robot name="fetch"><link name="base"/><link name="gripper_link"/>'
        '<joint name="j" type="revolute"><parent link="base"/><child link="gripper_link"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    arm = vgc.load_robot(tmp_path / "arm.urdf")
    other = Scene("test", arm, "fetch", np.zeros(1), "all", [], None)
    with pytest.raises(vgc.InvalidInputError, match="no link 'l_gripper_finger_link'") as error:
        scene_gripper(other)
    assert error.value.field == "robot"


def test_sampling_is_seeded(fetch, gripper):
    sampler = GraspSampler(scene_with(fetch, "cylinder", (0.12, 0.03)), "target", gripper)
    first = [sampler.sample(np.random.default_rng(7)).pose for _ in range(3)]
    again = [sampler.sample(np.random.default_rng(7)).pose for _ in range(3)]
    other = sampler.sample(np.random.default_rng(8)).pose
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[0], other)


def test_bad_grasp_parameters_are_named(fetch, gripper):
    sampler = GraspSampler(scene_with(fetch, "box", (0.06, 0.06, 0.06)), "target", gripper)
    with pytest.raises(vgc.InvalidInputError) as error:
        sampler.grasp("back", 0.0, 0.0)
    assert error.value.field == "face"
    with pytest.raises(vgc.InvalidInputError) as error:
        sampler.grasp("front", 2.0, 0.0)
    assert error.value.field == "theta"
    with pytest.raises(vgc.InvalidInputError) as error:
        sampler.grasp("front", float("nan"), 0.0)
    assert error.value.field == "theta"
    low, high = sampler.s_range("front", 0.3)
    for s in (low - 1e-3, high + 1e-3):
        with pytest.raises(vgc.InvalidInputError) as error:
            sampler.grasp("front", 0.3, s)
        assert error.value.field == "s"
    with pytest.raises(vgc.InvalidInputError) as error:
        sampler.grasp("front", 0.3, 0.0, 0.1)
    assert error.value.field == "alpha"
    with pytest.raises(vgc.InvalidInputError) as error:
        GraspSampler(scene_with(fetch, "box", (0.06, 0.06, 0.06)), "missing", gripper)
    assert error.value.field == "target"
    # A clearance the palm's depth cannot leave is blamed on the clearance.
    with pytest.raises(vgc.InvalidInputError) as error:
        GraspSampler(scene_with(fetch, "box", (0.06, 0.06, 0.06)), "target", gripper, GraspOptions(clearance=0.9))
    assert error.value.field == "clearance"
