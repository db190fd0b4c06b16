"""Property-based fuzzing of every public entry point with malformed and hostile input.

Every input must give a result that passes the entry point's invariants, or a vgc.errors.VgcError
naming the source and the field: never a crash, a hang, a bare Python exception or a silently
accepted bad value. Scene, request, URDF and SRDF inputs are valid documents with one field
mutated, random documents and junk bytes; arrays come in every shape, dtype and memory layout;
options get out-of-range and wrong-typed values. Hypothesis runs derandomised (the same inputs on
every run); the count of inputs tried is printed (`pytest -s`) and written to the terminal summary.
"""

import collections
import copy
import dataclasses
import faulthandler
import functools
import math
import operator
import subprocess
import sys
import textwrap
import time
import warnings
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
import vgc
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from vgc import _core
from vgc.errors import InvalidInputError, VgcError
from vgc.scene import DIMENSION_COUNT, OBJECT_TYPES
from vgc.scene_io import SCENES_DIR

FUZZ = settings(
    deadline=None,
    derandomize=True,
    database=None,
    print_blob=False,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
)
MAX_EXTENT = _core.kMaxExtent  # the largest size, coordinate or joint value vgc accepts (m or rad)
FETCH = vgc.load_fetch()
BOX_TABLE = vgc.load_scene("box_table")
MODEL = BOX_TABLE.collision_model
GROUP = list(FETCH.group(BOX_TABLE.group))


def examples(count: int):
    return settings(FUZZ, max_examples=count)


# ---------------------------------------------------------------------------------------------
# One input: counted, under a watchdog, and a VgcError checked for naming the problem.

TRIED = collections.Counter()
SUMMARY: list[str] = []
WATCHDOG_S = 60  # an input running longer is a hang: faulthandler prints every stack and exits


def attempt(entry_point: str, call, *args):
    """call(*args): its result, or the VgcError it raised (any other exception fails the test)."""
    TRIED[entry_point] += 1
    faulthandler.dump_traceback_later(WATCHDOG_S, exit=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy casting NaN to an integer and the like
            return call(*args)
    except VgcError as error:
        if isinstance(error, InvalidInputError):
            assert error.source and error.field, f"{error!r} names no source or field"
        return error
    finally:
        faulthandler.cancel_dump_traceback_later()


def assert_rejected(outcome, field: str | None = None, source: str | None = None):
    """`outcome` is an InvalidInputError naming `field` (or an element of it) and `source`."""
    assert isinstance(outcome, InvalidInputError), f"accepted: {outcome!r}"
    if field is not None:
        assert outcome.field == field or outcome.field.startswith((f"{field}.", f"{field}[", f"{field} ")), (
            f"names {outcome.field!r}, not {field!r}: {outcome}"
        )
    if source is not None:
        assert outcome.source == source, outcome


class _SummaryPlugin:
    def pytest_terminal_summary(self, terminalreporter):
        for line in SUMMARY:
            terminalreporter.write_line(line)


@pytest.fixture(scope="module", autouse=True)
def report_inputs_tried(request):
    plugins = request.config.pluginmanager
    if not plugins.has_plugin("vgc-fuzz-summary"):
        plugins.register(_SummaryPlugin(), "vgc-fuzz-summary")
    started = time.perf_counter()
    yield
    counts = ", ".join(f"{name} {count}" for name, count in sorted(TRIED.items()))
    line = f"vgc fuzz: {sum(TRIED.values())} inputs tried in {time.perf_counter() - started:.0f} s ({counts})"
    SUMMARY.append(line)
    print(f"\n{line}")


# ---------------------------------------------------------------------------------------------
# Scenes and requests: one field of a valid document mutated, random documents, hostile text.

HOSTILE_SCALARS = [
    None, True, False, 0, -1, 1, 2**31, 2**64, 10**400, -(10**400), 0.0, -0.0, 5e-324, 1e5, 1e300, -1e300,
    math.nan, math.inf, -math.inf, "", "x", "nan", "1.0", "base_link", "arm_with_torso", "tuck", "box", "fetch",
    "\u2603\u0301", "a" * 300,
]  # fmt: skip
HOSTILE = st.one_of(
    st.sampled_from(HOSTILE_SCALARS),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.text(max_size=8),
    st.lists(st.sampled_from([*HOSTILE_SCALARS, 0.5, 1.0]), max_size=6),
    st.just([0, 0, 0, 0]),
    st.dictionaries(st.sampled_from(["position", "orientation", "id", "type", "x"]), st.sampled_from(HOSTILE_SCALARS)),
)
OPERATIONS = ("replace", "delete", "duplicate", "add_key")
# Wrong for any numeric field; FAR also for the geometry and the joint values (beyond 10 km).
BAD_NUMBERS = [math.nan, math.inf, -math.inf, 10**400, "x", "", None, True, [], {}]
FAR = [1e300, -1e300, 2e4]
GEOMETRY_AND_JOINTS = ("objects", "base_pose", "start", "world", "robot_state")


def node_paths(document) -> list[tuple]:
    """Every path (keys and indices) to a node of a parsed YAML document, the root first."""
    found = [()]

    def walk(node, path):
        children = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, child in children:
            found.append((*path, key))
            walk(child, (*path, key))

    walk(document, ())
    return found


def numeric_leaves(document) -> list[tuple]:
    return [
        p for p in node_paths(document)[1:] if type(functools.reduce(operator.getitem, p, document)) in (int, float)
    ]


def vgc_field(path: tuple) -> str:
    """The field name vgc gives a document path: ("objects", 2, "pose") -> "objects[2].pose"."""
    field = ""
    for key in path:
        field += f"[{key}]" if isinstance(key, int) else f".{key}" if field else str(key)
    return field


def mutated(document, path: tuple, operation: str, value):
    """A copy of `document` with the node at `path` replaced, deleted, duplicated (in a list) or
    given an unexpected key (a mapping)."""
    if not path:
        return value
    result = copy.deepcopy(document)
    parent = functools.reduce(operator.getitem, path[:-1], result)
    key = path[-1]
    if operation == "delete":
        del parent[key]
    elif operation == "duplicate" and isinstance(parent, list):
        parent.insert(key, copy.deepcopy(parent[key]))
    elif operation == "add_key" and isinstance(parent[key], dict):
        parent[key]["unexpected_key"] = value
    else:
        parent[key] = value
    return result


def mutation(document):
    """One mutation of `document`: (path, operation, value)."""
    return st.tuples(st.sampled_from(node_paths(document)), st.sampled_from(OPERATIONS), HOSTILE)


def write(directory: Path, data, name: str) -> Path:
    path = directory / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, allow_unicode=True))
    return path


ARM_JOINTS = ["torso_lift_joint", "shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint",
              "elbow_flex_joint", "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]  # fmt: skip
VGC_SCENE = yaml.safe_load((SCENES_DIR / "box_table.yaml").read_text())
VGC_SCENE_WITH_JOINT_START = {**VGC_SCENE, "start": {"torso_lift_joint": 0.1, "shoulder_pan_joint": 0.5}}
MOVEIT_SCENE = {
    "name": "inline",
    "robot_model_name": "fetch",
    "robot_state": {"joint_state": {"name": ["torso_lift_joint", "l_wheel_joint"], "position": [0.1, 0.0]}},
    "world": {"collision_objects": [
        {"id": "table", "header": {"frame_id": "base_link"},
         "pose": {"position": [0.1, 0.0, 0.0], "orientation": [0, 0, 0, 1]},
         "primitives": [{"type": "box", "dimensions": [0.5, 1.0, 0.7]}],
         "primitive_poses": [{"position": [1.0, 0.0, 0.35], "orientation": [0, 0, 0.2588190, 0.9659258]}]},
        {"id": "can", "header": {"frame_id": "base_link"},
         "primitives": [{"type": "cylinder", "dimensions": [0.12, 0.03]}, {"type": "sphere", "dimensions": [0.05]}],
         "primitive_poses": [{"position": [0.9, 0.3, 0.76], "orientation": [0, 0, 0, 1]},
                             {"position": [0.9, -0.3, 0.76], "orientation": [0, 0, 0, 1]}]},
    ]},
}  # fmt: skip
MOVEIT_REQUEST = {
    "group_name": "arm_with_torso",
    "start_state": {"joint_state": {"name": ["torso_lift_joint", "shoulder_pan_joint", "r_gripper_finger_joint"],
                                    "position": [0.1, 1.32, 0.05]}},
    "goal_constraints": [{"joint_constraints": [{"joint_name": name, "position": 0.2} for name in ARM_JOINTS]}],
}  # fmt: skip
SCENES = pytest.mark.parametrize(
    "document", [VGC_SCENE, VGC_SCENE_WITH_JOINT_START, MOVEIT_SCENE], ids=["vgc", "vgc_joint_start", "moveit"]
)


@pytest.fixture(scope="module")
def mbm_documents(shared):
    """A MotionBenchMaker scene and request (../shared; skipped where it is absent)."""
    folder = shared / "mbm" / "fetch" / "table_pick_fetch"
    return tuple(yaml.safe_load((folder / f"{kind}0001.yaml").read_text()) for kind in ("scene", "request"))


def check_scene(scene: vgc.Scene) -> None:
    """A loaded scene holds only valid values, and the collision queries accept it."""
    robot = scene.robot
    assert scene.start.shape == (robot.dof,) and robot.withinLimits(scene.start, 1e-9)
    assert scene.group in robot.groupNames() and isinstance(scene.name, str)
    ids = [o.id for o in scene.objects]
    assert len(set(ids)) == len(ids) and all(isinstance(i, str) and i for i in ids)
    assert scene.target is None or scene.target in ids
    for obj in scene.objects:
        assert obj.type in OBJECT_TYPES and len(obj.dimensions) == DIMENSION_COUNT[obj.type], obj
        assert all(0 < d <= MAX_EXTENT for d in obj.dimensions), obj
        assert obj.position.shape == (3,) and np.all(np.abs(obj.position) <= MAX_EXTENT), obj
        assert abs(np.linalg.norm(obj.quaternion_xyzw) - 1.0) < 1e-9, obj
    assert math.isfinite(scene.start_report()["min_clearance"])  # builds the collision model


def check_request(request: vgc.PlanRequest) -> None:
    for values in (request.start, request.goal or {}):
        assert all(FETCH.knowsJoint(name) and math.isfinite(value) for name, value in values.items()), values
    assert request.group is None or request.group in FETCH.groupNames()


def load_scene(path: Path, request: Path | None = None):
    outcome = attempt("load_scene", vgc.load_scene, path, request)
    if not isinstance(outcome, VgcError):
        check_scene(outcome)
    return outcome


def load_request(path: Path):
    outcome = attempt("load_request", vgc.load_request, path, FETCH)
    if not isinstance(outcome, VgcError):
        check_request(outcome)
    return outcome


@SCENES
@examples(400)
@given(change=st.data())
def test_scene_with_one_field_mutated(tmp_path, document, change):
    load_scene(write(tmp_path, mutated(document, *change.draw(mutation(document))), "scene.yaml"))


@examples(250)
@given(change=mutation(MOVEIT_REQUEST))
def test_request_with_one_field_mutated(tmp_path, change):
    request = write(tmp_path, mutated(MOVEIT_REQUEST, *change), "request.yaml")
    load_request(request)
    load_scene(write(tmp_path, MOVEIT_SCENE, "scene.yaml"), request)


@examples(150)
@given(change=st.data())
def test_motion_bench_maker_problem_with_one_field_mutated(tmp_path, mbm_documents, change):
    documents = list(mbm_documents)
    which = change.draw(st.sampled_from([0, 1]))
    documents[which] = mutated(documents[which], *change.draw(mutation(documents[which])))
    scene, request = write(tmp_path, documents[0], "scene.yaml"), write(tmp_path, documents[1], "request.yaml")
    load_request(request)
    load_scene(scene, request)


@SCENES
@examples(120)
@given(change=st.data())
def test_bad_number_names_its_field(tmp_path, document, change):
    leaf = change.draw(st.sampled_from(numeric_leaves(document)))
    bad = change.draw(st.sampled_from(BAD_NUMBERS + FAR if leaf[0] in GEOMETRY_AND_JOINTS else BAD_NUMBERS))
    path = write(tmp_path, mutated(document, leaf, "replace", bad), "scene.yaml")
    # The error names the number, or the vector or mapping holding it (norms, lengths, sizes).
    assert_rejected(load_scene(path), vgc_field(leaf[:-1]) or vgc_field(leaf), str(path))


BAD_SCENE_VALUES = [
    (("objects", 0, "id"), [None, "", 5, [], {}]),
    (("objects", 1, "type"), ["torus", "", 5, None, [], "BOX"]),
    (("objects", 2, "pose"), [None, [], "x", {"position": [0, 0, 0]}]),
    (("objects", 2, "pose", "quaternion_xyzw"), [[0, 0, 0, 0], [0, 0, 0], [0, 0, 0, 2], None]),
    (("objects", 3, "dimensions"), [[0.1, 0.1], [0.1, -0.1, 0.1], [0, 1, 1], [2e4, 1, 1], "big", None]),
    (("robot",), ["pr2", 5, [], "", {"urdf": 5}, {"srdf": "x.srdf"}, {"urdf": "x.urdf", "srdf": 3}]),
    (("group",), ["legs", 5, [], ""]),
    (("start",), ["nowhere", 5, [], {"no_such_joint": 0.0}, {"shoulder_lift_joint": 9.0}, {"torso_lift_joint": "up"}]),
    (("target",), ["nothing", 5, [], ""]),
    (("vgc_scene",), [2, "1", True, 1.0, [1]]),
    (("name",), [5, [], {}]),
    (("base_pose",), ["x", [], {"position": [0, 0, 0]}]),
    (("objects",), ["x", {}, 5, [None], [[]]]),
]


@pytest.mark.parametrize(("key", "values"), BAD_SCENE_VALUES, ids=[vgc_field(k) for k, _ in BAD_SCENE_VALUES])
def test_bad_scene_value_names_its_field(tmp_path, key, values):
    for value in values:
        assert_rejected(
            load_scene(write(tmp_path, mutated(VGC_SCENE, key, "replace", value), "s.yaml")), vgc_field(key)
        )


def test_duplicate_ids_unknown_names_and_far_objects(tmp_path):
    twice = mutated(VGC_SCENE, ("objects", 1, "id"), "replace", "table")
    assert_rejected(load_scene(write(tmp_path, twice, "s.yaml")), "objects[1].id")
    twice = mutated(MOVEIT_SCENE, ("world", "collision_objects", 0), "duplicate", None)
    assert_rejected(load_scene(write(tmp_path, twice, "s.yaml")), "world.collision_objects[1].id")
    unknown = mutated(MOVEIT_SCENE, ("robot_state", "joint_state", "name", 0), "replace", "elbow")
    assert_rejected(load_scene(write(tmp_path, unknown, "s.yaml")), "robot_state.joint_state")
    constraint = ("goal_constraints", 0, "joint_constraints", 1, "joint_name")
    for name in ("elbow", ARM_JOINTS[0]):  # unknown, and given twice
        request = write(tmp_path, mutated(MOVEIT_REQUEST, constraint, "replace", name), "r.yaml")
        assert_rejected(load_request(request), "goal_constraints[0].joint_constraints[1]")
    request = write(tmp_path, mutated(MOVEIT_REQUEST, ("group_name",), "replace", ["arm"]), "r.yaml")
    assert_rejected(load_request(request), "group_name")
    # Each pose within 10 km, but the base so far out that the table is not, in the base frame.
    base = {"position": [-9999.5, 0, 0], "quaternion_xyzw": [0, 0, 0, 1]}
    assert_rejected(load_scene(write(tmp_path, {**VGC_SCENE, "base_pose": base}, "s.yaml")), "objects[0]")


def test_missing_files(tmp_path):
    assert_rejected(load_scene(tmp_path / "missing.yaml"), "file", str(tmp_path / "missing.yaml"))
    assert_rejected(load_scene(tmp_path), "file", str(tmp_path))
    assert_rejected(load_request(tmp_path / "missing.yaml"), "file")
    scene = write(tmp_path, {**VGC_SCENE, "robot": {"urdf": "missing.urdf"}}, "scene.yaml")
    assert_rejected(load_scene(scene), "urdf", str(tmp_path / "missing.urdf"))


YAML_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=4),
    max_leaves=12,
)
KEYS = ["vgc_scene", "world", "robot_state", "objects", "robot", "start", "target", "group", "name", "base_pose",
        "collision_objects", "joint_state", "start_state", "goal_constraints", "group_name"]  # fmt: skip


@examples(400)
@given(document=st.dictionaries(st.sampled_from(KEYS), YAML_VALUES, max_size=6) | YAML_VALUES)
def test_random_documents(tmp_path, document):
    path = write(tmp_path, document, "random.yaml")
    load_scene(path)
    load_request(path)


@examples(200)
@given(data=st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_junk_bytes(tmp_path, data):
    path = write(tmp_path, data, "junk.yaml")
    load_scene(path)
    load_request(path)


def billion_laughs(levels: int = 9) -> str:
    """Nine levels of nine aliases: a 1 kB file whose value, printed, is 2.8 GB."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{n}: &a{n} [" + ", ".join([f"*a{n - 1}"] * 9) + "]" for n in range(1, levels)]
    return "\n".join(lines) + "\n"


LAUGHS = billion_laughs()
HOSTILE_TEXTS = [
    "", "   ", "---\n...\n", "~", "[]", "3", '"a string"', "- 1\n- 2", "objects: [1, 2\n  - : :", "{{{{", "a: b: c",
    "\t\tvgc_scene: 1", "vgc_scene: 1\nvgc_scene: 2", "%YAML 9.9\n---\na: 1", "!!python/object:os.system 1",
    "a: !!binary AAAA", "&a [*a]", "vgc_scene: &a [*a]", "vgc_scene: " + "9" * 5000, "vgc_scene: 0x" + "f" * 2000,
    "[" * 5000 + "]" * 5000, "{a: " * 2000 + "1" + "}" * 2000, "- " * 3000 + "x",
    LAUGHS + "vgc_scene: *a8", LAUGHS + "vgc_scene: 1\nname: *a8", LAUGHS + "vgc_scene: 1\ngroup: *a8",
    LAUGHS + "vgc_scene: 1\ntarget: *a8", LAUGHS + "vgc_scene: 1\nrobot: {urdf: x, srdf: *a8}",
    LAUGHS + "world: {}\nrobot_model_name: *a8", LAUGHS + "world: {}\nname: *a8", LAUGHS + "group_name: *a8",
    LAUGHS + "world: {collision_objects: [{id: a, header: {frame_id: *a8}}]}",
    LAUGHS + "vgc_scene: 1\nobjects: [{id: a, type: box, dimensions: *a8, pose: {}}]",
    LAUGHS + "vgc_scene: 1\nobjects: [{id: a, type: box, dimensions: [1, 1, 1], pose: {position: [*a8, 0, 0]}}]",
    "goal_constraints: [{joint_constraints: [{joint_name: torso_lift_joint, position: 0x" + "f" * 300 + "}]}]",
]  # fmt: skip


@pytest.mark.parametrize("text", HOSTILE_TEXTS, ids=range(len(HOSTILE_TEXTS)))
def test_hostile_text(tmp_path, text):
    path = write(tmp_path, text, "hostile.yaml")
    load_scene(path)
    load_request(path)


# ---------------------------------------------------------------------------------------------
# URDF and SRDF: one element or attribute of a valid description mutated, cut or spliced.

ARM_URDF = """<robot name="arm">
  <link name="base"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.1" length="0.2"/></geometry>
    </collision></link>
  <link name="upper"><collision><origin xyz="0.25 0 0" rpy="0 0.1 0"/><geometry><box size="0.5 0.05 0.05"/></geometry>
    </collision></link>
  <link name="slider"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="tool"/>
  <link name="tip"><collision><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="extend" type="prismatic"><parent link="upper"/><child link="slider"/><origin xyz="0.5 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="1" velocity="0.5"/></joint>
  <joint name="wrist" type="continuous"><parent link="slider"/><child link="tool"/><axis xyz="0 1 0"/></joint>
  <joint name="mount" type="fixed"><parent link="tool"/><child link="tip"/><origin xyz="0.05 0 0"/></joint>
</robot>"""
ARM_SRDF = """<robot name="arm">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group name="reach"><joint name="shoulder"/><joint name="extend"/><joint name="mount"/></group>
  <group_state name="home" group="arm">
    <joint name="shoulder" value="0.5"/><joint name="extend" value="0.1"/></group_state>
  <disable_collisions link1="base" link2="slider" reason="never"/>
  <passive_joint name="wrist"/>
</robot>"""
FETCH_URDF = (vgc.robot.FETCH_DIR / "fetch.urdf").read_text()
ATTRIBUTE_VALUES = ["nan 0 0", "0 0 0", "1e300 0 0", "inf", "-1", "0", "", "x y z", "1 2", "1 0 0 0", "5e-324",
                    "-inf", "3", "-3", "1e5", "base", "upper", "tool", "tip", "missing", "floating", "planar",
                    "revolute", "fixed", "2 -2", "0 0 1"]  # fmt: skip
ATTRIBUTES = ["name", "xyz", "rpy", "type", "link", "lower", "upper", "velocity", "size", "radius", "length", "value"]
TAGS = ["link", "joint", "collision", "visual", "geometry", "box", "mesh", "capsule", "torus", "origin", "limit"]
SPLICES = ["", "<", "&", "\x00", "<link name='x'>", "]]>", "\ufffe"]


@st.composite
def xml_mutations(draw, text: str):
    """`text` with one element or attribute changed, removed or added, or the text cut or spliced."""
    kind = draw(st.sampled_from(["attribute", "remove_attribute", "remove", "duplicate", "retag", "child", "text"]))
    if kind == "text":
        cut = draw(st.integers(0, len(text)))
        rest = text[cut + draw(st.integers(0, 20)) :] if draw(st.booleans()) else ""
        return text[:cut] + draw(st.sampled_from(SPLICES)) + rest
    root = ElementTree.fromstring(text)
    nodes = list(root.iter())
    node = draw(st.sampled_from(nodes))
    parent = next((p for p in nodes if node in list(p)), None)
    if kind == "attribute":
        node.set(draw(st.sampled_from(ATTRIBUTES)), draw(st.sampled_from(ATTRIBUTE_VALUES)))
    elif kind == "remove_attribute":
        node.attrib.pop(draw(st.sampled_from(ATTRIBUTES)), None)
    elif kind == "remove" and parent is not None:
        parent.remove(node)
    elif kind == "duplicate" and parent is not None:
        parent.append(copy.deepcopy(node))
    elif kind == "retag":
        node.tag = draw(st.sampled_from(TAGS))
    else:
        ElementTree.SubElement(node, draw(st.sampled_from(TAGS)), {"name": draw(st.sampled_from(ATTRIBUTE_VALUES))})
    return ElementTree.tostring(root, encoding="unicode")


def check_robot(robot: _core.RobotModel) -> None:
    """A robot the reader accepted: valid joints, shapes and groups, and usable by every query."""
    assert robot.dof == len(robot.joints) and 1 <= len(robot.links) <= _core.kMaxLinks
    for joint in robot.joints:
        assert joint.lower <= joint.upper and 0 <= joint.max_velocity < math.inf
        if joint.type != _core.JointType.Continuous:
            assert max(abs(joint.lower), abs(joint.upper)) <= MAX_EXTENT
    for i, link in enumerate(robot.links):
        assert link.parent < i
        for primitive in link.collision:
            primitive.shape.validate("robot", link.name)
            assert np.all(np.isfinite(primitive.pose))
    for name in robot.groupNames():
        joints = robot.group(name)
        assert joints and len(set(joints)) == len(joints) and all(0 <= j < robot.dof for j in joints)
    for name in robot.namedConfigurationNames():
        assert robot.withinLimits(robot.namedConfiguration(name), 1e-9)
    q = robot.defaultConfiguration()
    assert all(np.all(np.isfinite(pose)) for pose in _core.linkPoses(robot, q))
    model = _core.CollisionModel(robot, [_core.WorldObject("ball", _core.Shape.sphere(0.1), np.eye(4))])
    assert all(math.isfinite(d.distance) and np.all(np.isfinite(d.gradient)) for d in model.signedDistances(q, 1.0))
    assert np.all(np.isfinite(_core.jacobian(robot, q, len(robot.links) - 1)))


def from_urdf(urdf: str, srdf: str = ""):
    outcome = attempt("RobotModel.fromUrdf", _core.RobotModel.fromUrdf, urdf, srdf, "fuzz.urdf")
    if not isinstance(outcome, VgcError):
        check_robot(outcome)
    return outcome


def test_base_robot_is_valid():
    robot = from_urdf(ARM_URDF, ARM_SRDF)
    assert robot.dof == 3 and robot.group("reach") == [0, 1]


@examples(600)
@given(urdf=xml_mutations(ARM_URDF))
def test_urdf_with_one_element_mutated(urdf):
    from_urdf(urdf, ARM_SRDF)


@examples(300)
@given(srdf=xml_mutations(ARM_SRDF))
def test_srdf_with_one_element_mutated(srdf):
    from_urdf(ARM_URDF, srdf)


@examples(30)
@given(urdf=xml_mutations(FETCH_URDF))
def test_fetch_urdf_with_one_element_mutated(urdf):
    from_urdf(urdf)


def arm_with(old: str, new: str) -> str:
    assert old in ARM_URDF
    return ARM_URDF.replace(old, new)


def chain_urdf(links: int) -> str:
    joints = "".join(
        f"<joint name='j{i}' type='revolute'><parent link='l{i}'/><child link='l{i + 1}'/><axis xyz='0 0 1'/>"
        f"<limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
        for i in range(links - 1)
    )
    return "<robot name='chain'>" + "".join(f"<link name='l{i}'/>" for i in range(links)) + joints + "</robot>"


BAD_URDFS = [
    ("<robot name='r'><link name='a'>", "xml"),
    ("<robot name='r'></robot>", "link"),
    ("<notarobot/>", "robot"),
    ("<robot name='r'><link name='a'>" + "<x>" * 3000 + "</x>" * 3000 + "</link></robot>", "xml"),
    (arm_with('<child link="upper"/>', '<child link="nowhere"/>'), "joint shoulder child"),
    (arm_with('<parent link="upper"/>', '<parent link="nowhere"/>'), "joint extend parent"),
    (arm_with('<parent link="tool"/><child link="tip"/>', '<parent link="tool"/><child link="base"/>'), "link"),
    (arm_with('<parent link="tool"/><child link="tip"/>', '<parent link="tip"/><child link="tip"/>'), "link tip"),
    (arm_with('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'), "joint shoulder axis"),
    (arm_with('<axis xyz="0 0 1"/>', '<axis xyz="nan 0 1"/>'), "joint shoulder axis"),
    (arm_with('<origin xyz="0 0 0.2"/>', '<origin xyz="nan 0 0.2"/>'), "joint shoulder"),
    (arm_with('<origin xyz="0 0 0.2"/>', '<origin xyz="1e300 0 0.2"/>'), "joint shoulder origin"),
    (arm_with('<origin xyz="0.25 0 0" rpy="0 0.1 0"/>', '<origin xyz="0 0 0" rpy="0 inf 0"/>'), "link upper"),
    (arm_with('lower="-2" upper="2"', 'lower="2" upper="-2"'), "joint shoulder limit"),
    (arm_with('lower="-2" upper="2"', 'lower="-1e300" upper="2"'), "joint shoulder limit"),
    (arm_with('velocity="0.5"', 'velocity="nan"'), "joint extend"),
    (arm_with('<sphere radius="0.05"/>', '<mesh filename="x.stl"/>'), "link slider collision 0"),
    (arm_with('<sphere radius="0.05"/>', '<sphere radius="-0.05"/>'), "link slider collision 0"),
    (arm_with('<box size="0.5 0.05 0.05"/>', '<box size="0.5 0 0.05"/>'), "link upper collision 0"),
    (arm_with('<box size="0.5 0.05 0.05"/>', '<box size="2e4 1 1"/>'), "link upper collision 0"),
    (arm_with('type="continuous"', 'type="floating"'), "joint wrist"),
    (arm_with('<link name="tool"/>', '<link name="tool"/><link name="tool"/>'), "link tool"),
    (arm_with('<link name="tool"/>', '<link name="tool"/><link name="island"/>'), "link"),
    (chain_urdf(_core.kMaxLinks + 1), "link"),
]


@pytest.mark.parametrize(("urdf", "field"), BAD_URDFS, ids=[field for _, field in BAD_URDFS])
def test_bad_urdf_names_its_field(urdf, field):
    assert_rejected(from_urdf(urdf), field, "fuzz.urdf")


ARM_GROUP = "<group name='g'><joint name='shoulder'/></group>"
BAD_SRDFS = [
    ("<robot", "xml"),
    ("<group name='g'/>", "robot"),
    ("<robot><group name='g'><joint name='nope'/></group></robot>", "group g joint"),
    ("<robot><group name='g'><chain base_link='base' tip_link='nowhere'/></group></robot>", "group g chain tip_link"),
    (
        f"<robot>{ARM_GROUP}<group_state name='s' group='g'><joint name='shoulder' value='9'/></group_state></robot>",
        "group_state s joint",
    ),
    (
        f"<robot>{ARM_GROUP}<group_state name='s' group='g'><joint name='shoulder' value='nan'/></group_state></robot>",
        "group_state s joint",
    ),
    (
        f"<robot>{ARM_GROUP}<group_state name='s'><joint name='shoulder' value='0'/></group_state></robot>",
        "group_state s",
    ),
    ("<robot><disable_collisions link1='base' link2='nowhere'/></robot>", "disable_collisions link2"),
    ("<robot><passive_joint/></robot>", "passive_joint"),
]


@pytest.mark.parametrize(("srdf", "field"), BAD_SRDFS, ids=[field for _, field in BAD_SRDFS])
def test_bad_srdf_names_its_field(srdf, field):
    assert_rejected(from_urdf(ARM_URDF, srdf), field, "fuzz.urdf (srdf)")


def test_longest_chain_loads():
    assert from_urdf(chain_urdf(_core.kMaxLinks)).dof == _core.kMaxLinks - 1


# ---------------------------------------------------------------------------------------------
# Arrays into the _core functions, in every shape, dtype and layout. An array of integers or
# floats gives the same outcome as its contiguous float64 copy, and is valid or rejected by its
# shape and values; an array of any other dtype (or a list holding non-numbers) is rejected.

DTYPES = [np.float64, np.float32, np.int64, np.int8, np.uint16, np.bool_, np.complex128, object, np.str_, np.bytes_]
LAYOUTS = ["C", "F", "strided", "reversed", "list"]
SPECIAL = [math.nan, math.inf, -math.inf, 1e300, -1e300, 2e4, -0.0, 5e-324]


def laid_out(array: np.ndarray, layout: str, dtype):
    """`array` as `dtype`, in C or Fortran order, as a strided or reversed view, or as a list."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        converted = array.astype(dtype)
    if layout == "F":
        return np.asfortranarray(converted)
    if layout == "strided" and converted.ndim:
        return np.repeat(converted, 2, axis=-1)[..., ::2]
    if layout == "reversed" and converted.ndim:
        return np.ascontiguousarray(converted[..., ::-1])[..., ::-1]
    if layout == "list" and converted.ndim:  # a 0-d array's tolist() is a scalar, not a list
        return converted.tolist()
    return np.ascontiguousarray(converted)


@st.composite
def hostile_arrays(draw, shapes, low=-1.0, high=1.0, around=None):
    """An array of one of `shapes` with values in [low, high] (plus `around` along the last axis
    where it fits) and sometimes special ones, in any dtype and layout."""
    shape = draw(st.sampled_from(shapes))
    size = math.prod(shape)
    values = draw(st.lists(st.floats(low, high) | st.sampled_from(SPECIAL), min_size=size, max_size=size))
    if draw(st.integers(0, 3)):  # mostly ordinary values: the special ones test one thing at a time
        values = [v if low <= v <= high else (low + high) / 2 for v in values]
    array = np.array(values, dtype=np.float64).reshape(shape)
    if around is not None and array.ndim and array.shape[-1] == len(around):
        array = array + around
    dtype = draw(st.sampled_from(DTYPES)) if draw(st.integers(0, 2)) == 0 else np.float64
    return laid_out(array, draw(st.sampled_from(LAYOUTS)), dtype)


def float_copy(value):
    """The contiguous float64 array a binding must treat `value` as, or None when it must reject it."""
    array = np.asarray(value)
    return np.ascontiguousarray(array, dtype=np.float64) if array.dtype.kind in "iuf" else None


def comparable(result):
    """A binding's result as nested tuples, for equality."""
    if isinstance(result, VgcError):
        return type(result)  # a list and its array may be rejected for different reasons
    if isinstance(result, np.ndarray):
        return ("array", result.shape, tuple(np.nan_to_num(result, nan=7.7).ravel()))
    if isinstance(result, list | tuple):
        return tuple(comparable(r) for r in result)
    if isinstance(result, _core.SignedDistance):
        return (result.link, result.object, result.other_link, result.pair, result.distance,
                comparable(result.point), comparable(result.normal), comparable(result.gradient))  # fmt: skip
    if isinstance(result, _core.TrajectoryCheck):
        return (result.valid, result.reason, result.segment, result.min_clearance, result.queries)
    if isinstance(result, _core.IkResult):
        return comparable(result.solutions)
    return result


def same_as_float_copy(entry_point: str, call, value, *, valid: bool):
    """call(value): the outcome of call(float64 copy of value); a result when `valid`, else an error."""
    outcome = attempt(entry_point, call, value)
    reference = float_copy(value)
    if reference is None:
        assert_rejected(outcome)
        return outcome
    expected = outcome if reference is value else attempt(entry_point, call, reference)
    assert comparable(outcome) == comparable(expected), (value, outcome, expected)
    assert isinstance(outcome, VgcError) != valid, f"{entry_point}({value!r}): {outcome!r}"
    return outcome


def vector_of(value, size: int, bound: float | None = MAX_EXTENT) -> bool:
    """A numeric array pybind11 takes for a vector of `size` ((size,) or (size, 1)), finite and
    within `bound` (any values for None)."""
    array = float_copy(value)
    if array is None or array.shape not in ((size,), (size, 1)):
        return False
    return bound is None or bool(np.all(np.isfinite(array)) and np.all(np.abs(array) <= bound))


def matrix_of(value, columns: int | None, rows: int = 0) -> bool:
    """A numeric 2-D array (a 1-D one is a column) of `columns` columns, at least `rows` rows, within 10 km."""
    array = float_copy(value)
    if array is None or array.ndim not in (1, 2):
        return False
    shape = array.shape if array.ndim == 2 else (array.shape[0], 1)
    return shape[0] >= rows and columns in (None, shape[1]) and bool(np.all(np.abs(array) <= MAX_EXTENT))


def configurations():
    dof = FETCH.dof
    shapes = [(dof,), (dof,), (dof,), (dof, 1), (1, dof), (), (0,), (dof - 1,), (dof + 1,), (2, dof)]
    return hostile_arrays(shapes, -0.05, 0.05, around=BOX_TABLE.start)


LINKS = st.integers(-3, 20) | st.sampled_from([-(2**31), 2**31 - 1, 2**31, 2**63, -(2**64), 1.0, "0", None])
CUTOFFS = st.floats(-0.1, 0.5) | st.sampled_from([math.nan, math.inf, -math.inf, 0.0, 1e300, "0.1", None])


def is_link(link) -> bool:
    return type(link) is int and 0 <= link < len(FETCH.links)


@examples(300)
@given(q=configurations())
def test_link_poses_and_limits(q):
    dof = FETCH.dof
    same_as_float_copy("linkPoses", lambda v: _core.linkPoses(FETCH, v), q, valid=vector_of(q, dof))
    same_as_float_copy("checkConfiguration", lambda v: FETCH.checkConfiguration(v, "f"), q, valid=vector_of(q, dof))
    within = same_as_float_copy("withinLimits", FETCH.withinLimits, q, valid=vector_of(q, dof, None))
    if vector_of(q, dof, None) and not np.all(np.isfinite(float_copy(q))):
        assert within is False  # NaN and infinity lie outside every limit, a continuous joint's too


@examples(250)
@given(q=configurations(), link=LINKS, point=hostile_arrays([(3,), (3,), (3, 1), (2,), (4,), (1, 3)]))
def test_link_pose_jacobian_and_chain(q, link, point):
    valid_q = vector_of(q, FETCH.dof)
    same_as_float_copy("linkPose", lambda v: _core.linkPose(FETCH, v, link), q, valid=is_link(link) and valid_q)
    q_or_start = q if valid_q else BOX_TABLE.start
    valid_point = is_link(link) and vector_of(point, 3)
    same_as_float_copy("jacobian", lambda v: _core.jacobian(FETCH, q_or_start, link, v), point, valid=valid_point)
    if not is_link(link):
        assert_rejected(attempt("linkPose", _core.linkPose, FETCH, BOX_TABLE.start, link), "link")
        assert_rejected(attempt("chain", FETCH.chain, link), "link")
        assert_rejected(attempt("isCollisionAllowed", FETCH.isCollisionAllowed, 0, link), "link_b")


@examples(250)
@given(q=configurations(), cutoff=CUTOFFS, gradients=st.booleans())
def test_collision_queries(q, cutoff, gradients):
    # A cutoff is a distance: finite and not negative (a negative one would read as a penetration).
    valid_q, finite_cutoff = vector_of(q, FETCH.dof), type(cutoff) is float and math.isfinite(cutoff) and cutoff >= 0
    same_as_float_copy("inCollision", MODEL.inCollision, q, valid=valid_q)
    same_as_float_copy("describeCollision", lambda v: _core.describeCollision(MODEL, v), q, valid=valid_q)
    same_as_float_copy(
        "signedDistances", lambda v: MODEL.signedDistances(v, cutoff, gradients), q, valid=valid_q and finite_cutoff
    )
    same_as_float_copy(
        "minimumDistance", lambda v: MODEL.minimumDistance(v, cutoff), q, valid=valid_q and finite_cutoff
    )
    same_as_float_copy("motionBound", MODEL.motionBound, q, valid=vector_of(q, FETCH.dof, sys.float_info.max))
    same_as_float_copy("pairDistances", lambda v: MODEL.pairDistances(v, [0, MODEL.pairCount() - 1]), q, valid=valid_q)
    for pair in (-1, MODEL.pairCount()):
        assert_rejected(attempt("pairDistances", MODEL.pairDistances, BOX_TABLE.start, [pair]), "pairs")
    if not finite_cutoff:
        assert_rejected(attempt("signedDistances", MODEL.signedDistances, BOX_TABLE.start, cutoff), "cutoff")


@examples(150)
@given(
    trajectory=hostile_arrays(
        [(1, 8), (2, 8), (3, 8)] * 3 + [(0, 8), (2, 7), (8,), (2, 8, 1), (), (8, 2)], -0.02, 0.02, BOX_TABLE.start
    ),
    cutoff=st.floats(0.0, 0.2) | st.sampled_from([math.nan, math.inf]),
)
def test_batches_and_trajectory_check(trajectory, cutoff):
    valid = matrix_of(trajectory, FETCH.dof)
    same_as_float_copy("inCollisionBatch", MODEL.inCollisionBatch, trajectory, valid=valid)
    same_as_float_copy(
        "signedDistancesBatch",
        lambda v: MODEL.signedDistancesBatch(v, cutoff, False),
        trajectory,
        valid=valid and math.isfinite(cutoff),
    )
    same_as_float_copy(
        "checkTrajectory", lambda v: _core.checkTrajectory(MODEL, v), trajectory, valid=matrix_of(trajectory, 8, 1)
    )


@examples(150)
@given(
    trajectory=hostile_arrays([(5, 3), (1, 1), (0, 0), (4, 8), (6,), (2, 2, 2), ()], -3, 3),
    weight=st.floats(0.0, 10.0) | st.sampled_from([math.nan, math.inf, -1.0, -0.0, 1e6, 2e6, 1e300]),
)
def test_trajectory_cost(trajectory, weight):
    weights = _core.CostWeights()
    weights.velocity = weights.acceleration = weight
    outcome = same_as_float_copy(
        "trajectoryCost",
        lambda v: _core.trajectoryCost(v, weights),
        trajectory,
        valid=0 <= weight <= 1e6 and matrix_of(trajectory, None),
    )
    if not isinstance(outcome, VgcError):
        assert math.isfinite(outcome) and outcome >= 0.0


def test_trajectory_cost_of_a_long_trajectory():
    # 200,000 waypoints: the dense waypoints x waypoints cost matrix took 320 GB (std::bad_alloc).
    trajectory = np.linspace(0.0, 1.0, 200_000)[:, None]
    first, second = np.diff(trajectory, 1, axis=0), np.diff(trajectory, 2, axis=0)
    expected = float(np.sum(first**2) + np.sum(second**2))
    assert attempt("trajectoryCost", _core.trajectoryCost, trajectory) == pytest.approx(expected, rel=1e-6)


def pose_matrix(rotation, translation) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, translation
    return pose


QUARTER_TURN = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
HOSTILE_POSES = [
    np.eye(4), pose_matrix(QUARTER_TURN, [0.3, 0.1, 0.8]), pose_matrix(QUARTER_TURN + 1e-9, [0, 0, 0]),
    np.zeros((4, 4)), np.diag([2.0, 2.0, 2.0, 1.0]), np.diag([1.0, 1.0, -1.0, 1.0]), np.full((4, 4), np.nan),
    pose_matrix(np.eye(3), [1e300, 0, 0]), pose_matrix(np.eye(3), [2e4, 0, 0]), np.diag([1.0, 1.0, 1.0, 2.0]),
    np.vstack([np.eye(4)[:3], [1, 0, 0, 1]]), np.eye(3), np.eye(4)[:3], np.eye(4).ravel(), np.eye(5),
]  # fmt: skip
POSES = st.builds(
    laid_out,
    st.sampled_from(HOSTILE_POSES),
    st.sampled_from(LAYOUTS),
    st.sampled_from([np.float64, np.float64, np.float32, np.int64, np.bool_, np.complex128, object]),
)


def is_pose(value) -> bool:
    """A 4 x 4 rigid transform (rotation orthonormal to 1e-6, bottom row 0 0 0 1) within 10 km."""
    pose = float_copy(value)
    if pose is None or pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        return False
    rotation = pose[:3, :3]
    return bool(
        np.allclose(pose[3], [0, 0, 0, 1], atol=1e-9, rtol=0)
        and np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6, rtol=0)
        and np.linalg.det(rotation) > 0
        and np.all(np.abs(pose[:3, 3]) <= MAX_EXTENT)
    )


SIZES = st.floats(0.01, 2.0) | st.sampled_from([0.0, -0.1, math.nan, math.inf, 1e300, 2e4, 5e-324])
SHAPES = st.one_of(
    st.tuples(st.just("box"), SIZES, SIZES, SIZES),
    st.tuples(st.just("sphere"), SIZES),
    st.tuples(st.just("cylinder"), SIZES, SIZES),
    st.tuples(st.just("capsule"), SIZES, SIZES),
)


def is_shape(spec) -> bool:
    return all(0 < size <= MAX_EXTENT for size in spec[1:])


@examples(250)
@given(shape_a=SHAPES, shape_b=SHAPES, pose=POSES)
def test_primitives_and_world_objects(shape_a, shape_b, pose):
    a, b = (getattr(_core.Shape, spec[0])(*spec[1:]) for spec in (shape_a, shape_b))
    if not is_shape(shape_a):
        assert_rejected(attempt("Shape.validate", a.validate, "fuzz", "a"), "a", "fuzz")
    valid = is_shape(shape_a) and is_pose(pose)
    outcome = same_as_float_copy(
        "primitiveSignedDistance",
        lambda v: _core.primitiveSignedDistance(_core.Primitive(a, v), _core.Primitive(b, np.eye(4))),
        pose,
        valid=valid and is_shape(shape_b),
    )
    if not isinstance(outcome, VgcError):
        assert all(np.all(np.isfinite(v)) for v in outcome), outcome
    same_as_float_copy(
        "CollisionModel",
        lambda v: _core.CollisionModel(FETCH, [_core.WorldObject("a", a, v)]).signedDistances(BOX_TABLE.start, 0.1),
        pose,
        valid=valid,
    )


def test_world_object_ids_and_robot():
    sphere, identity = _core.Shape.sphere(0.1), np.eye(4)
    twice = [_core.WorldObject("a", sphere, identity), _core.WorldObject("a", sphere, identity)]
    assert_rejected(attempt("CollisionModel", _core.CollisionModel, FETCH, twice), "objects[1] 'a'")
    no_id = [_core.WorldObject("", sphere, identity)]
    assert_rejected(attempt("CollisionModel", _core.CollisionModel, FETCH, no_id), "objects[0] ''")
    assert_rejected(attempt("CollisionModel", _core.CollisionModel, FETCH, [None]), "objects")
    assert_rejected(attempt("CollisionModel", _core.CollisionModel, None, []), "robot")
    assert_rejected(attempt("objectIndex", MODEL.objectIndex, "nothing"), "object")


JOINT_LISTS = st.lists(st.integers(-2, 9) | st.sampled_from([2**31, True, 1.5, "x"]), max_size=5) | st.sampled_from(
    [[0, 1, 2], [1, 1], [], list(range(8)), "abc", None, np.arange(8), np.array([0.5, 1.5])]
)


def is_joint_list(joints) -> bool:
    """A non-empty list (or integer array) of distinct joint indices."""
    if isinstance(joints, np.ndarray):
        joints = joints.tolist() if joints.dtype.kind == "i" else None
    if not isinstance(joints, list) or not joints:
        return False
    return all(type(j) is int and 0 <= j < FETCH.dof for j in joints) and len(set(joints)) == len(joints)


@examples(120)
@given(joints=JOINT_LISTS, link=LINKS, target=POSES, seed=configurations())
def test_solve_ik(joints, link, target, seed):
    options = _core.IkOptions()
    options.max_attempts, options.max_iterations, options.time_limit = 2, 20, 60.0  # equal attempts, not a clock
    valid = is_joint_list(joints) and is_link(link) and is_pose(target) and vector_of(seed, FETCH.dof)
    outcome = same_as_float_copy(
        "solveIk", lambda v: _core.solveIk(FETCH, joints, link, target, v, options), seed, valid=valid
    )
    if not isinstance(outcome, VgcError):
        assert all(FETCH.withinLimits(s, 1e-9) for s in outcome.solutions)


def cheap_trajopt_options():
    options = _core.TrajOptOptions()
    options.time_limit, options.max_iterations = 0.3, 5
    return options


def cheap_rrt_options():
    options = _core.RrtConnectOptions()
    options.time_limit, options.waypoints = 0.05, 5
    return options


@examples(80)
@given(
    joints=JOINT_LISTS,
    start=configurations(),
    goal=hostile_arrays([(8,), (8,), (7,), (), (8, 1), (2, 8)], -0.02, 0.02, around=BOX_TABLE.start[GROUP]),
    as_goal=st.booleans(),
    waypoints=st.sampled_from([-1, 0, 2, 3, 4, 2**31 - 1, 10**6, 2**31, 4.0]),
    tolerance=st.sampled_from([1e-3, 0.0, -1.0, math.nan, math.inf, "1e-3"]),
)
def test_solvers_with_hostile_arguments(joints, start, goal, as_goal, waypoints, tolerance):
    good_joints, good_start = is_joint_list(joints), vector_of(start, FETCH.dof)
    joint_goal = attempt("TrajOptGoal.jointGoal", _core.TrajOptGoal.jointGoal, goal) if as_goal else goal
    trajopt = attempt(
        "solveTrajOpt", _core.solveTrajOpt, MODEL, joints, start, joint_goal, np.zeros((0, 0)), tolerance, waypoints,
        cheap_trajopt_options(),
    )  # fmt: skip
    good_numbers = type(waypoints) is int and 3 <= waypoints <= 1000 and tolerance == 1e-3
    if not (good_joints and good_start and good_numbers):
        assert_rejected(trajopt)
    elif not isinstance(trajopt, VgcError):
        assert trajopt.trajectory.shape in ((waypoints, len(joints)), (0, 0)) and np.all(
            np.isfinite(trajopt.trajectory)
        )
    rrt = attempt("planRrtConnect", _core.planRrtConnect, MODEL, joints, start, [goal], cheap_rrt_options())
    if not (good_joints and good_start and vector_of(goal, len(joints) if good_joints else -1)):
        assert_rejected(rrt)
    elif not isinstance(rrt, VgcError) and rrt.success:
        assert rrt.trajectory.shape[1] == len(joints) and np.all(np.isfinite(rrt.trajectory))


@examples(60)
@given(link=LINKS, pose=POSES, initial=hostile_arrays([(3, 8), (3, 8), (4, 8), (3, 7), (0, 0), (3,)], -0.01, 0.01))
def test_trajopt_pose_goal_and_initial_trajectory(link, pose, initial):
    goal = attempt("TrajOptGoal.poseGoal", _core.TrajOptGoal.poseGoal, link, pose)
    if isinstance(goal, VgcError):
        return
    rows = float_copy(initial)
    if rows is not None and rows.ndim == 2 and rows.shape[1] == len(GROUP):
        initial = rows + BOX_TABLE.start[GROUP]
    outcome = attempt(
        "solveTrajOpt",
        _core.solveTrajOpt,
        MODEL,
        GROUP,
        BOX_TABLE.start,
        goal,
        initial,
        1e-3,
        3,
        cheap_trajopt_options(),
    )
    if not (is_link(link) and is_pose(pose)):
        assert_rejected(outcome)
    clash = attempt("poseGoalClash", _core.poseGoalClash, MODEL, BOX_TABLE.start, goal, 1e-3, cheap_trajopt_options())
    if is_link(link) and is_pose(pose):
        assert isinstance(clash, str)
        if not isinstance(outcome, VgcError):  # a malformed initial trajectory fails solveTrajOpt alone
            assert (outcome.status == "invalid_goal") == bool(clash), (outcome.status, clash)
    else:
        assert_rejected(clash)


# ---------------------------------------------------------------------------------------------
# Options structs: one field set to an out-of-range or wrong-typed value. A value the field cannot
# hold (not a number, beyond the C++ integer) is rejected by the setter; an out-of-range one by the
# call that uses the options, naming the field; any other runs.

DOUBLES = [math.nan, math.inf, -math.inf, -1.0, -0.0, 0.0, 5e-324, 1e-5, 0.02, 0.5, 3.0, 2e4, 1e300]
INTS = [-(2**31), -1, 0, 1, 2, 3, 7, 20, 2**31 - 1]
NOT_NUMBERS = ["1.0", None, [1.0], np.array([1.0, 2.0]), {}, 2**64, -(2**64), 1j, True, np.True_]


def positive(value):
    return 0 < value < math.inf


def not_negative(value):
    return 0 <= value < math.inf


def between(low, high):
    return lambda value: low <= value <= high


def at_least(least):
    return lambda value: value >= least


# field: (its type, the values the call accepts, values to try besides the usual ones of the type)
IK_FIELDS = {
    "max_solutions": (int, at_least(1), ()),
    "max_attempts": (int, at_least(1), ()),
    "max_iterations": (int, at_least(1), ()),
    "position_tolerance": (float, positive, ()),
    "orientation_tolerance": (float, positive, ()),
    "distinct_tolerance": (float, not_negative, ()),
    "time_limit": (float, positive, ()),
}


def rrt_check_step() -> float:
    """RRT-Connect's motion-check step for test_rrt_connect_options's problem: the default resolution
    times the diagonal of the group's box (continuous joints sampled in [-pi, pi]; the start and
    goal lie inside it)."""
    joints = [FETCH.joints[i] for i in GROUP]
    widths = [j.upper - j.lower if math.isfinite(j.upper - j.lower) else 2 * math.pi for j in joints]
    return _core.RrtConnectOptions().resolution * math.hypot(*widths)


RRT_FIELDS = {
    "time_limit": (float, lambda v: 0 < v <= 1e6, (1e6, 1.1e6)),
    "max_samples": (int, not_negative, ()),
    "range": (float, lambda v: v == 0 or rrt_check_step() <= v < math.inf, ()),
    "resolution": (float, lambda v: 1e-4 <= v < 1.0, (1e-4, 0.9999, 1.0)),
    "waypoints": (int, between(2, 10_000), (10_000, 10_001)),
}
CHECK_FIELDS = {
    "min_clearance": (float, lambda v: 0 <= v < 0.1, ()),  # query_cutoff stays 0.1
    "query_cutoff": (float, lambda v: 1e-4 < v < math.inf, ()),  # min_clearance stays 1e-4
    "limit_tolerance": (float, not_negative, ()),
    "max_queries_per_segment": (int, at_least(1), ()),
}
TRAJOPT_FIELDS = {
    "safety_distance": (float, between(0.0, 1.0), (1.0, 1.5)),
    "activation_margin": (float, lambda v: 0 < v <= 1.0, (1.0, 1.5)),
    "interpolation_steps": (int, between(0, 10), (10, 11)),
    "position_tolerance": (float, positive, ()),
    "orientation_tolerance": (float, positive, ()),
    "penalty": (float, lambda v: 0 < v <= 1e6, (1e6, 2e6)),
    "penalty_growth": (float, lambda v: 1 < v <= 100, (1.0, 1.5, 100.0, 101.0)),
    "max_penalty_increases": (int, between(0, 10), (10, 11)),
    "trust_region": (float, lambda v: 0 < v <= 1e3, (1e3, 1.1e3)),
    "min_improvement": (float, between(0.0, 1.0), (1.0, 1.5)),
    "max_joint_step": (float, between(0.0, MAX_EXTENT), ()),
    "max_iterations": (int, at_least(1), ()),
    "max_refinements": (int, between(0, 5), (5, 6)),
    "time_limit": (float, positive, ()),
    "print_level": (int, between(0, 13), (13, 14)),
}


def option_changes(fields: dict):
    """(field, value): a usual value of the field's type, one of its extras, or one it cannot hold."""

    def values(name):
        kind, _, extras = fields[name]
        return [*(INTS if kind is int else DOUBLES), *extras, *NOT_NUMBERS]

    return st.sampled_from(sorted(fields)).flatmap(lambda name: st.tuples(st.just(name), st.sampled_from(values(name))))


def set_option(options, fields: dict, name: str, value) -> bool:
    """options.name = value; True when set. Exactly the values the field cannot hold are rejected."""
    holds = type(value) is int and -(2**31) <= value < 2**31 if fields[name][0] is int else type(value) in (float, int)
    outcome = attempt(f"{type(options).__name__} setter", setattr, options, name, value)
    if holds:
        assert not isinstance(outcome, VgcError), f"{name} = {value!r}: {outcome}"
    else:
        assert_rejected(outcome, name, type(options).__name__)
    return holds


def check_use(fields: dict, name: str, value, outcome) -> None:
    """The call accepted the options exactly when the field's value is in range; the error names
    the field (or, for a bound set by another field, that one, mentioning this one)."""
    if fields[name][1](value):
        assert not isinstance(outcome, VgcError), f"{name} = {value!r}: {outcome}"
    else:
        assert_rejected(outcome)
        assert outcome.field == name or (outcome.field in fields and name in str(outcome)), outcome


@examples(150)
@given(change=option_changes(IK_FIELDS))
def test_ik_options(change):
    options = _core.IkOptions()
    options.max_attempts, options.max_iterations, options.time_limit = 2, 30, 0.05
    if set_option(options, IK_FIELDS, *change):
        q, gripper = FETCH.namedConfiguration("tuck"), FETCH.linkIndex("gripper_link")
        target = _core.linkPose(FETCH, q, gripper)
        outcome = attempt("solveIk", _core.solveIk, FETCH, FETCH.group("arm"), gripper, target, q, options)
        check_use(IK_FIELDS, *change, outcome)


@examples(100)
@given(change=option_changes(RRT_FIELDS))
def test_rrt_connect_options(change):
    options = cheap_rrt_options()
    if set_option(options, RRT_FIELDS, *change):
        goal = BOX_TABLE.start[GROUP] + 0.01
        outcome = attempt("planRrtConnect", _core.planRrtConnect, MODEL, GROUP, BOX_TABLE.start, [goal], options)
        check_use(RRT_FIELDS, *change, outcome)


@examples(120)
@given(change=option_changes(CHECK_FIELDS))
def test_trajectory_check_options(change):
    options = _core.TrajectoryCheckOptions()
    if set_option(options, CHECK_FIELDS, *change):
        trajectory = np.vstack([BOX_TABLE.start, BOX_TABLE.start + 0.01])
        check_use(CHECK_FIELDS, *change, attempt("checkTrajectory", _core.checkTrajectory, MODEL, trajectory, options))


def small_trajopt(options):
    """TrajOpt over 4 waypoints to a goal near the start: quick for any options in range."""
    goal = _core.TrajOptGoal.jointGoal(BOX_TABLE.start[GROUP] + 0.01)
    return _core.solveTrajOpt(MODEL, GROUP, BOX_TABLE.start, goal, np.zeros((0, 0)), 1e-3, 4, options)


@examples(200)
@given(change=option_changes(TRAJOPT_FIELDS))
def test_trajopt_options(change):
    options = cheap_trajopt_options()
    if set_option(options, TRAJOPT_FIELDS, *change):
        check_use(TRAJOPT_FIELDS, *change, attempt("solveTrajOpt", small_trajopt, options))


def test_a_bool_is_no_number_for_the_core():
    """Python's bool is an int: pybind11 alone would read True as 1 (`max_iterations = True`, one
    iteration); every number parameter and field refuses Python's and numpy's bools."""
    tuck = FETCH.namedConfiguration("tuck")
    for value in (True, np.True_):
        for options, name in (
            (_core.TrajOptOptions(), "max_iterations"),
            (_core.TrajOptOptions(), "safety_distance"),
            (_core.RrtConnectOptions(), "seed"),
            (_core.IkOptions(), "max_solutions"),
            (_core.IkOptions(), "seed"),
        ):
            assert_rejected(attempt("setter", setattr, options, name, value), name, type(options).__name__)
        assert_rejected(attempt("linkPose", _core.linkPose, FETCH, tuck, value), "link")
        assert_rejected(attempt("Shape.box", _core.Shape.box, value, 1.0, 1.0))
    options = _core.TrajOptOptions()
    options.max_iterations, options.safety_distance = np.int64(7), np.float32(0.5)  # numpy numbers are numbers
    assert (options.max_iterations, options.safety_distance) == (7, 0.5)


def test_numpy_scalars_that_are_no_real_numbers_are_refused_inside_lists():
    """numpy converts np.bool_, complex64 (dropping the imaginary part) and times to floats: inside
    a list the core refuses them as it refuses Python's bools and complexes."""
    tuck = FETCH.namedConfiguration("tuck")
    for bad in (np.True_, np.complex64(0.3 + 5j), np.timedelta64(1, "s"), np.datetime64("2026-12-21")):
        q = [*tuck[:-1].tolist(), bad]
        assert_rejected(attempt("linkPose", _core.linkPose, FETCH, q, 0), "q")
    link_pose = _core.linkPose(FETCH, [*tuck[:-1].tolist(), np.float32(tuck[-1])], 0)  # numbers stay numbers
    assert np.allclose(link_pose, _core.linkPose(FETCH, tuck, 0))


def test_python_fields_refuse_bools_among_numbers_and_ints_too_large_for_a_float():
    for position in ([True, 0.0, 1.0], [np.True_, 0.0, 1.0]):
        outcome = attempt("SceneObject", vgc.SceneObject, "a", "box", (0.1, 0.1, 0.1), position, (0, 0, 0, 1))
        assert_rejected(outcome, "position")
    for overrides, field in (({"mu_max": 10**400}, "mu_max"), ({"grasp": {"clearance": 10**400}}, "clearance")):
        assert_rejected(attempt("planner_options", functools.partial(vgc.planner_options, **overrides)), field)


def test_a_scene_changed_after_construction_is_checked_when_planned(shared):
    scene = vgc.load_scene("cylinder_2")
    for name, value in (("start", [0.0] * 3), ("objects", [*scene.objects, "junk"]), ("name", 42)):
        changed = copy.copy(scene)
        setattr(changed, name, value)
        assert_rejected(attempt("plan", vgc.plan, changed), name)
        assert_rejected(attempt("solve", vgc.solve, changed, np.zeros(len(scene.joint_names))), name)
    assert_rejected(attempt("plan", functools.partial(vgc.plan, scene, recording="out.rrd")), "recording")


def test_a_result_keeps_the_scene_as_planned():
    scene = vgc.load_scene("cylinder_2")
    result = vgc.plan(scene, method="vg_single", seed=0)
    before = result.to_json()
    scene.objects.append(dataclasses.replace(scene.objects[0], id="added"))
    scene.start += 0.1  # in place: a shallow copy of the scene would see it
    scene.name = "renamed"
    assert result.to_json() == before
    assert np.array_equal(result.trajectory[0], result.scene.start[scene.robot.group(scene.group)])


@examples(60)
@given(
    weights=st.tuples(*[st.sampled_from([1.0, 0.0, 1e6, -1.0, math.nan, math.inf, 1e300])] * 3),
    object_safety=st.dictionaries(st.integers(-2, 6), st.sampled_from([0.02, 1.0, 1.5, -0.01, math.nan]), max_size=2),
)
def test_trajopt_weights_and_object_safety_distances(weights, object_safety):
    options = cheap_trajopt_options()
    options.weights.velocity, options.weights.acceleration, options.weights.jerk = weights
    options.object_safety_distance = object_safety
    outcome = attempt("solveTrajOpt", small_trajopt, options)
    if not all(0 <= w <= 1e6 for w in weights):
        assert_rejected(outcome, "weights")
    elif not all(0 <= k < len(BOX_TABLE.objects) and 0 <= d <= 1.0 for k, d in object_safety.items()):
        assert_rejected(outcome, "object_safety_distance")
    else:
        assert not isinstance(outcome, VgcError), outcome
    setter = attempt("TrajOptOptions setter", setattr, options, "object_safety_distance", {2**31: 0.1})
    assert_rejected(setter, "object_safety_distance", "TrajOptOptions")


# ---------------------------------------------------------------------------------------------
# The crashes this suite found, run in a subprocess: a regression fails this test instead of
# killing pytest.

CRASHES = {
    "chain out of range": "FETCH.chain(10**6)",
    "withinLimits of an empty array": "FETCH.withinLimits(np.zeros(0))",
    "a NaN pose": "_core.primitiveSignedDistance(_core.Primitive(_core.Shape.box(1, 1, 1), np.full((4, 4), np.nan)),"
    " _core.Primitive(_core.Shape.sphere(1), np.eye(4)))",
    "a chain of 5000 links": "_core.RobotModel.fromUrdf(chain_urdf(5000))",
    "a jerk weight of 1e300": "options = cheap_trajopt_options(); options.weights.jerk = 1e300; small_trajopt(options)",
    "100 interpolation steps": "options = cheap_trajopt_options(); options.interpolation_steps = 100;"
    " small_trajopt(options)",
}


def test_former_crashes_raise_vgc_errors():
    tests = Path(__file__).parent
    script = (
        f"import sys\nsys.path.insert(0, {str(tests)!r})\nfrom test_fuzz import *\nfrom vgc import _core\n"
        + "".join(
            textwrap.dedent(f"""
            try:
                {call}
                print("accepted: {name}")
            except InvalidInputError:
                print("rejected: {name}")
            """)
            for name, call in CRASHES.items()
        )
    )
    TRIED["former crashes"] += len(CRASHES)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"exit status {done.returncode} after:\n{done.stdout}\n{done.stderr[-3000:]}"
    assert [line for line in done.stdout.splitlines() if line.startswith(("accepted", "rejected"))] == [
        f"rejected: {name}" for name in CRASHES
    ], done.stdout
