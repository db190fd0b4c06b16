"""Scene files: vgc's own YAML format (docs/scenes.md) and MoveIt PlanningScene / MotionPlanRequest YAML."""

import re
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from ._fields import Fields, as_path, brief
from .errors import invalid
from .grasps import GraspSampler, scene_gripper
from .robot import RobotModel, load_robot, robot_by_name
from .scene import (
    DIMENSION_COUNT,
    OBJECT_TYPES,
    Scene,
    SceneObject,
    grasp_parameters,
    group_problem,
    pose_matrix,
    quaternion_from_rotation,
)

SCENES_DIR = Path(str(resources.files("vgc") / "data" / "scenes"))
FORMAT_VERSION = 1


@dataclass(frozen=True)
class PlanRequest:
    """A MotionPlanRequest as vgc uses it: start joint values, an optional joint goal and the group."""

    start: dict[str, float]
    goal: dict[str, float] | None
    group: str | None
    source: str = ""


def builtin_scene_names() -> list[str]:
    """Names of the scenes shipped with vgc."""
    return sorted(p.stem for p in SCENES_DIR.glob("*.yaml"))


class YamlLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """yaml.SafeLoader, parsed by libyaml where PyYAML has it (PyYAML's own parser took 4.1 s for a
    2,000-object PlanningScene, libyaml 0.6 s), that refuses a key given twice in one mapping
    (PyYAML keeps the last one: a second `target:` would silently win), and reads 1e-3 as a float,
    as YAML 1.2 does (YAML 1.1, PyYAML's, needs a dot: 1.0e-3)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # `<<:` merges may be overridden
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the constructor below names it
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark, f"duplicate key {key!r}", key_node.start_mark
                    )
        return super().construct_mapping(node, deep)


class YamlDumper(yaml.SafeDumper):
    """yaml.SafeDumper that quotes the strings YamlLoader would read as floats (an id '1e5')."""


# YAML 1.2's floats with an exponent and no decimal point, which YAML 1.1 leaves strings.
for _yaml_class in (YamlLoader, YamlDumper):
    _yaml_class.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"),
    )


# Deeper than any scene or request (MoveIt's nest 7 levels): libyaml's composer recurses on the C
# stack, where 30,000 levels of `{a: {a: ...}}` (60 kB) crash the process instead of raising. The
# events that measure the depth first cost about half a load (400 MotionBenchMaker scenes and
# requests: 4.8 s instead of 4.1).
MAX_YAML_DEPTH = 100


def parse_yaml(text: str) -> object:
    """YAML text read with YamlLoader, once its events (libyaml's parser keeps no C recursion)
    show it nested at most MAX_YAML_DEPTH deep; deeper raises RecursionError."""
    depth = 0
    for event in yaml.parse(text, Loader=YamlLoader):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_YAML_DEPTH:
                raise RecursionError(f"nested more than {MAX_YAML_DEPTH} levels deep")
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1
    return yaml.load(text, Loader=YamlLoader)


def read_yaml(path) -> object:
    path = Path(path)
    if path.is_dir():
        raise invalid(path, "file", "is a folder, not a YAML file")
    if not path.is_file():  # a device or a FIFO is no scene, and may never end
        raise invalid(path, "file", "not a regular file" if path.exists() else "no such file")
    try:
        return parse_yaml(path.read_text())
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "yaml"
        raise invalid(path, where, f"malformed YAML: {getattr(error, 'problem', error)}") from None
    except UnicodeDecodeError:
        raise invalid(path, "file", "not a text file") from None
    except RecursionError:
        raise invalid(path, "yaml", f"nested more than {MAX_YAML_DEPTH} levels deep") from None
    except ValueError as error:  # an integer beyond Python's limit on digits
        raise invalid(path, "yaml", str(error)) from None
    except OSError as error:
        raise invalid(path, "file", f"cannot read: {error.strerror}") from None


def load_scene(scene, request=None) -> Scene:
    """A scene from a vgc scene file, a MoveIt PlanningScene YAML or a built-in name; a request
    (MotionPlanRequest YAML) sets the start state and planning group."""
    path = as_path(scene, "load_scene", "scene")
    if request is not None:
        as_path(request, "load_scene", "request")
    if not path.is_file() and str(scene) in builtin_scene_names():
        path = SCENES_DIR / f"{scene}.yaml"
    if not path.exists() and path.suffix == "" and len(path.parts) == 1:  # a name, not a file
        raise invalid(path, "scene", f"no such file or built-in scene ({', '.join(builtin_scene_names())})")
    data = read_yaml(path)
    fields = Fields(path)
    data = fields.mapping(data, "document")
    if "vgc_scene" in data:
        result = _read_vgc_scene(data, fields, path)
    elif "world" in data or "robot_state" in data:
        result = _read_planning_scene(data, fields, path)
    else:
        raise invalid(
            path, "document", "neither a vgc scene (key 'vgc_scene') nor a MoveIt PlanningScene (key 'world')"
        )
    if request is not None:
        result = apply_request(result, load_request(request, result.robot))
    return result


def apply_request(scene: Scene, request: PlanRequest) -> Scene:
    """The scene with the request's start state (over the scene's) and planning group."""
    start = joint_values(scene.robot, request.start, scene.start, Fields(request.source), "start_state.joint_state")
    group = request.group or scene.group
    _check_group(scene.robot, group, Fields(request.source), "group_name")
    return replace(scene, start=start, group=group)


CONSTRAINT_KINDS = ("joint_constraints", "position_constraints", "orientation_constraints", "visibility_constraints")

# The fields of the ROS messages vgc reads (moveit_msgs, sensor_msgs, shape_msgs; ROS 1 and 2). Any
# other key is a misspelling whose value would be dropped unseen: `collision_object:` for
# `collision_objects:` would plan as if the scene were empty.
PLANNING_SCENE_KEYS = (
    "name",
    "robot_state",
    "robot_model_name",
    "fixed_frame_transforms",
    "allowed_collision_matrix",
    "link_padding",
    "link_scale",
    "object_colors",
    "world",
    "is_diff",
)
WORLD_KEYS = ("collision_objects", "octomap")
COLLISION_OBJECT_KEYS = (
    "header",
    "pose",
    "id",
    "type",
    "primitives",
    "primitive_poses",
    "meshes",
    "mesh_poses",
    "planes",
    "plane_poses",
    "subframe_names",
    "subframe_poses",
    "operation",
)
PRIMITIVE_KEYS = ("type", "dimensions", "polygon")
ROBOT_STATE_KEYS = ("joint_state", "multi_dof_joint_state", "attached_collision_objects", "is_diff")
JOINT_STATE_KEYS = ("header", "name", "position", "velocity", "effort")
REQUEST_KEYS = (
    "workspace_parameters",
    "start_state",
    "goal_constraints",
    "path_constraints",
    "trajectory_constraints",
    "reference_trajectories",
    "pipeline_id",
    "planner_id",
    "group_name",
    "num_planning_attempts",
    "allowed_planning_time",
    "max_velocity_scaling_factor",
    "max_acceleration_scaling_factor",
    "max_cartesian_speed",
    "cartesian_speed_limited_link",
    "cartesian_speed_end_effector_link",
)
CONSTRAINTS_KEYS = ("name", *CONSTRAINT_KINDS)
JOINT_CONSTRAINT_KEYS = ("joint_name", "position", "tolerance_above", "tolerance_below", "weight")


def load_request(path, robot: RobotModel) -> PlanRequest:
    """A MoveIt MotionPlanRequest YAML: start_state.joint_state, goal_constraints[0].joint_constraints, group_name."""
    as_path(path, "load_request", "path")
    if not isinstance(robot, RobotModel):
        raise invalid("load_request", "robot", f"expected a RobotModel, got {type(robot).__name__}")
    fields = Fields(path)
    data = fields.mapping(read_yaml(path), "document")
    scene_keys = sorted({"vgc_scene", "world", "robot_state"} & set(data))
    if scene_keys or not {"start_state", "goal_constraints", "group_name"} & set(data):
        found = f"has the scene key '{scene_keys[0]}'" if scene_keys else "has none of its keys"
        raise fields.error("document", f"not a MotionPlanRequest (start_state, goal_constraints, group_name): {found}")
    _known_keys(data, REQUEST_KEYS, fields, "")
    start: dict[str, float] = {}
    start_state = fields.get(data, "start_state", "", default={}, kind=dict)
    _known_keys(start_state, ROBOT_STATE_KEYS, fields, "start_state")
    _refuse_attached(start_state, fields, "start_state")
    path_constraints = fields.get(data, "path_constraints", "", default={}, kind=dict)
    for kind in CONSTRAINT_KINDS:
        if path_constraints.get(kind):
            raise fields.error(f"path_constraints.{kind}", "path constraints are not supported")
    trajectory_constraints = fields.get(data, "trajectory_constraints", "", default={}, kind=dict)
    if trajectory_constraints.get("constraints"):
        raise fields.error("trajectory_constraints.constraints", "trajectory constraints are not supported")
    joint_state = fields.get(start_state, "joint_state", "start_state", default={}, kind=dict)
    if joint_state:
        start = _joint_state(joint_state, fields, "start_state.joint_state")
    goal = None
    constraints = fields.get(data, "goal_constraints", "", default=[], kind=list)
    if len(constraints) > 1:
        raise fields.error("goal_constraints", f"{len(constraints)} goal constraint sets; vgc plans to exactly one")
    if constraints:
        first = fields.mapping(constraints[0], "goal_constraints[0]")
        _known_keys(first, CONSTRAINTS_KEYS, fields, "goal_constraints[0]")
        for kind in CONSTRAINT_KINDS[1:]:
            if first.get(kind):
                raise fields.error(f"goal_constraints[0].{kind}", "not supported: a goal is joint constraints")
        joints = fields.get(first, "joint_constraints", "goal_constraints[0]", default=[], kind=list)
        goal = {}
        for i, constraint in enumerate(joints):
            field = f"goal_constraints[0].joint_constraints[{i}]"
            constraint = fields.mapping(constraint, field)
            _known_keys(constraint, JOINT_CONSTRAINT_KEYS, fields, field)
            name = fields.get(constraint, "joint_name", field, kind=str)
            if name in goal:
                raise invalid(path, f"{field}.joint_name", f"duplicate joint '{name}'")
            goal[name] = fields.joint_value(fields.get(constraint, "position", field), f"{field}.position")
            for key in ("tolerance_above", "tolerance_below"):  # the goal is met exactly, within them
                if key in constraint and fields.number(constraint[key], f"{field}.{key}") < 0:
                    raise fields.error(f"{field}.{key}", f"must not be negative, got {constraint[key]}")
            if not robot.knowsJoint(name):
                raise invalid(path, f"{field}.joint_name", f"unknown joint '{name}'")
        goal = goal or None
    group = fields.get(data, "group_name", "", default=None, kind=str)
    if group is not None:
        _check_group(robot, group, fields, "group_name")
    for name in start:
        if not robot.knowsJoint(name):
            raise invalid(path, "start_state.joint_state.name", f"unknown joint '{name}'")
    return PlanRequest(start=start, goal=goal, group=group, source=str(path))


def _check_group(robot: RobotModel, group: str, fields: Fields, field: str) -> None:
    problem = group_problem(robot, group)
    if problem:
        raise fields.error(field, problem)


def _joint_state(joint_state: dict, fields: Fields, field: str) -> dict[str, float]:
    _known_keys(joint_state, JOINT_STATE_KEYS, fields, field)
    names = fields.get(joint_state, "name", field, default=[], kind=list)
    positions = fields.get(joint_state, "position", field, default=[], kind=list)
    if len(names) != len(positions):
        raise fields.error(f"{field}.position", f"{len(positions)} positions for {len(names)} names")
    values = {}
    for i, (name, position) in enumerate(zip(names, positions, strict=True)):
        if not isinstance(name, str) or not name:
            raise fields.error(f"{field}.name[{i}]", "expected a joint name")
        if name in values:
            raise fields.error(f"{field}.name[{i}]", f"duplicate joint '{name}'")
        values[name] = fields.joint_value(position, f"{field}.position[{i}]")
    return values


# How far (rad or m) a joint value read from a file may pass a limit, to be moved onto it:
# MotionBenchMaker writes +-pi for Fetch's rolls, whose limits are +-3.14159.
LIMIT_SLACK = 1e-5


def joint_values(robot: RobotModel, values: dict, base: np.ndarray, fields: Fields, field: str) -> np.ndarray:
    """`base` with `values` applied; joints fixed in the model or passive are ignored; limits checked
    (a value within LIMIT_SLACK beyond a limit is moved onto it)."""
    q = np.array(base, dtype=float)
    movable = {j.name: i for i, j in enumerate(robot.joints)}
    for name, value in values.items():
        if not robot.knowsJoint(name):
            raise fields.error(f"{field}.{name}", f"unknown joint '{name}'")
        if name in movable:
            q[movable[name]] = value
    return onto_limits(robot, q, range(len(robot.joints)), fields, field)


def onto_limits(robot: RobotModel, q: np.ndarray, joints, fields: Fields, field: str) -> np.ndarray:
    """`q` with each of `joints` (indices) within LIMIT_SLACK beyond a limit moved onto it; one
    farther is an error naming it (`field`.joint)."""
    q = np.array(q, dtype=float)
    for i in joints:
        joint = robot.joints[i]
        if not joint.lower - LIMIT_SLACK <= q[i] <= joint.upper + LIMIT_SLACK:
            raise fields.error(f"{field}.{joint.name}", f"{q[i]} is outside the limits [{joint.lower}, {joint.upper}]")
        q[i] = min(max(q[i], joint.lower), joint.upper)
    return q


def _read_pose(data: dict, fields: Fields, field: str, orientation_key: str) -> tuple[np.ndarray, np.ndarray]:
    """A pose's position and orientation, each a list or (as ROS messages are written) a mapping
    of x, y, z (and w)."""
    pose = fields.mapping(data, field)
    _known_keys(pose, ("position", orientation_key), fields, field)
    position = fields.get(pose, "position", field)
    orientation = fields.get(pose, orientation_key, field)
    position = fields.position(_components(position, "xyz", fields, f"{field}.position"), f"{field}.position")
    orientation_field = f"{field}.{orientation_key}"
    return position, fields.quaternion(_components(orientation, "xyzw", fields, orientation_field), orientation_field)


def _components(value, keys: str, fields: Fields, field: str):
    """`value` as given, or a mapping of exactly `keys` as a list in that order."""
    if not isinstance(value, dict):
        return value
    if set(value) != set(keys):
        raise fields.error(field, f"expected the keys {', '.join(keys)}, got {brief(sorted(map(str, value)))}")
    return [value[key] for key in keys]


def _make_object(object_id, kind, dimensions, position, quaternion, base_from_frame, fields, field) -> SceneObject:
    if kind not in OBJECT_TYPES:
        raise fields.error(f"{field}.type", f"unknown type '{kind}' (one of {', '.join(OBJECT_TYPES)})")
    dims = fields.positive_vector(dimensions, f"{field}.dimensions", DIMENSION_COUNT[kind])
    pose = base_from_frame @ pose_matrix(position, quaternion)
    fields.bounded(pose[:3, 3], field, "the robot base")
    return SceneObject(object_id, kind, tuple(dims), pose[:3, 3], quaternion_from_rotation(pose[:3, :3]))


VGC_SCENE_KEYS = ("vgc_scene", "name", "robot", "group", "base_pose", "start", "target", "fixed_grasp", "objects")
VGC_OBJECT_KEYS = ("id", "type", "dimensions", "pose")


def _known_keys(entry: dict, known: tuple[str, ...], fields: Fields, field: str) -> None:
    """A misspelt key would otherwise be ignored (and its value with it)."""
    for key in entry:
        if key not in known:
            name = f"{field}.{key}" if field else str(key)
            raise fields.error(name, f"unknown key (one of {', '.join(known)})")


def _read_vgc_scene(data: dict, fields: Fields, path: Path) -> Scene:
    _known_keys(data, VGC_SCENE_KEYS, fields, "")
    version = data["vgc_scene"]
    if type(version) is not int or version != FORMAT_VERSION:
        raise fields.error(
            "vgc_scene", f"unsupported format version {brief(version)} (this vgc reads {FORMAT_VERSION})"
        )
    robot_entry = fields.get(data, "robot", "", default="fetch")
    if isinstance(robot_entry, str):
        robot_name, robot = robot_entry, robot_by_name(robot_entry, str(path))
    else:
        robot_entry = fields.mapping(robot_entry, "robot")
        _known_keys(robot_entry, ("urdf", "srdf"), fields, "robot")
        urdf = path.parent / fields.get(robot_entry, "urdf", "robot", kind=str)
        srdf = fields.get(robot_entry, "srdf", "robot", default=None, kind=str)
        robot_name, robot = urdf.stem, load_robot(urdf, None if srdf is None else path.parent / srdf)
    world_from_base = np.eye(4)
    if "base_pose" in data:
        position, quaternion = _read_pose(data["base_pose"], fields, "base_pose", "quaternion_xyzw")
        world_from_base = pose_matrix(position, quaternion)
    base_from_world = np.linalg.inv(world_from_base)
    objects = []
    for i, entry in enumerate(fields.get(data, "objects", "", default=[], kind=list)):
        field = f"objects[{i}]"
        entry = fields.mapping(entry, field)
        _known_keys(entry, VGC_OBJECT_KEYS, fields, field)
        object_id = str(fields.get(entry, "id", field, kind=str))
        pose = fields.get(entry, "pose", field, kind=dict)
        position, quaternion = _read_pose(pose, fields, f"{field}.pose", "quaternion_xyzw")
        kind = fields.get(entry, "type", field, kind=str)
        dimensions = fields.get(entry, "dimensions", field)
        objects.append(_make_object(object_id, kind, dimensions, position, quaternion, base_from_world, fields, field))
    group = fields.get(
        data,
        "group",
        "",
        default="arm_with_torso" if "arm_with_torso" in robot.groupNames() else robot.groupNames()[0],
        kind=str,
    )
    _check_group(robot, group, fields, "group")
    start_entry = fields.get(data, "start", "", default=None)
    if start_entry is None:
        start = robot.defaultConfiguration()
    elif isinstance(start_entry, str):
        if start_entry not in robot.namedConfigurationNames():
            raise fields.error("start", f"unknown named configuration '{start_entry}'")
        start = robot.namedConfiguration(start_entry)
    else:
        values = {str(k): fields.joint_value(v, f"start.{k}") for k, v in fields.mapping(start_entry, "start").items()}
        start = joint_values(robot, values, robot.defaultConfiguration(), fields, "start")
    target = fields.get(data, "target", "", default=None, kind=str)
    fixed_grasp = None
    if data.get("fixed_grasp") is not None:  # null: none, as when the key is left out
        fixed_grasp = grasp_parameters(fields.get(data, "fixed_grasp", ""), fields.source)
    scene = Scene(
        name=fields.get(data, "name", "", default=path.stem, kind=str),
        robot=robot,
        robot_name=robot_name,
        start=np.asarray(start, dtype=float),
        group=group,
        objects=objects,
        target=target,
        source=str(path),
        base_pose=world_from_base,
        fixed_grasp=fixed_grasp,
    )
    if scene.target is not None and scene.target not in {o.id for o in objects}:
        raise fields.error("target", f"unknown object '{scene.target}'")
    if fixed_grasp is not None:
        _check_fixed_grasp(scene, fixed_grasp, fields)
    return scene


def _check_fixed_grasp(scene: Scene, grasp: dict, fields: Fields) -> None:
    """A hand-chosen grasp must be one the sampler (with default options) could draw on the target."""
    if scene.target is None:
        raise fields.error("fixed_grasp", "needs the scene's target")
    sampler = GraspSampler(scene, scene.target, scene_gripper(scene))
    sampler.check(grasp["face"], grasp["theta"], grasp["s"], grasp["alpha"], fields.source, "fixed_grasp.")


SOLID_PRIMITIVE_TYPES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone"}  # shape_msgs/SolidPrimitive


def _primitive_type(value, fields: Fields, field: str) -> str:
    """A SolidPrimitive's type, by name (any case) or by its number in shape_msgs."""
    if isinstance(value, int) and not isinstance(value, bool):
        if value not in SOLID_PRIMITIVE_TYPES:
            raise fields.error(field, f"unknown SolidPrimitive type {value} (1 box, 2 sphere, 3 cylinder)")
        return SOLID_PRIMITIVE_TYPES[value]
    if not isinstance(value, str) or not value:
        raise fields.error(field, f"expected a type name or SolidPrimitive number, got {brief(value)}")
    return value.lower()


def _refuse_attached(robot_state: dict, fields: Fields, field: str) -> None:
    """Objects attached to the robot would move with it: vgc plans without them, so it refuses them."""
    if robot_state.get("attached_collision_objects"):
        raise fields.error(f"{field}.attached_collision_objects", "attached objects are not supported")


def _refuse_resized_links(data: dict, fields: Fields) -> None:
    """MoveIt's link padding and scaling grow the robot's collision shapes: vgc plans with its model's
    own, so it refuses any padding but 0 and any scale but 1."""
    for key, field_name, unchanged in (("link_padding", "padding", 0.0), ("link_scale", "scale", 1.0)):
        for i, entry in enumerate(fields.get(data, key, "", default=[], kind=list)):
            entry = fields.mapping(entry, f"{key}[{i}]")
            _known_keys(entry, ("link_name", field_name), fields, f"{key}[{i}]")
            value = fields.number(fields.get(entry, field_name, f"{key}[{i}]"), f"{key}[{i}].{field_name}")
            if value != unchanged:
                problem = f"not supported: vgc plans with its model's own link shapes ({field_name} {unchanged:g})"
                raise fields.error(f"{key}[{i}].{field_name}", problem)


def _read_planning_scene(data: dict, fields: Fields, path: Path) -> Scene:
    _known_keys(data, PLANNING_SCENE_KEYS, fields, "")
    _refuse_resized_links(data, fields)
    robot_name = fields.get(data, "robot_model_name", "", default="fetch", kind=str)
    robot = robot_by_name(robot_name, str(path))
    root = robot.links[0].name
    if data.get("is_diff"):
        raise fields.error("is_diff", "a scene diff is not supported: give the whole PlanningScene")
    world = fields.get(data, "world", "", default={}, kind=dict)
    _known_keys(world, WORLD_KEYS, fields, "world")
    octomap = fields.get(world, "octomap", "world", default={}, kind=dict)
    octree = fields.get(octomap, "octomap", "world.octomap", {})
    # Its data one level up too (octomap_msgs/Octomap written without the OctomapWithPose around it).
    if any(isinstance(level, dict) and level.get("data") for level in (octree, octomap)):
        raise fields.error("world.octomap", "an octomap is not supported: give the obstacles as primitives")
    robot_state = fields.get(data, "robot_state", "", default={}, kind=dict)
    _known_keys(robot_state, ROBOT_STATE_KEYS, fields, "robot_state")
    _refuse_attached(robot_state, fields, "robot_state")
    objects = []
    entries: dict[str, str] = {}  # loaded object id -> the entry's field
    for i, entry in enumerate(fields.get(world, "collision_objects", "world", default=[], kind=list)):
        field = f"world.collision_objects[{i}]"
        entry = fields.mapping(entry, field)
        _known_keys(entry, COLLISION_OBJECT_KEYS, fields, field)
        object_id = str(fields.get(entry, "id", field, kind=str))
        header = fields.get(entry, "header", field, default={}, kind=dict)
        frame = fields.text(header.get("frame_id"), f"{field}.header.frame_id") or root
        if frame not in (root, "/" + root):
            raise fields.error(f"{field}.header.frame_id", f"unknown frame '{frame}' (objects must be in '{root}')")
        for key in ("meshes", "planes"):
            if entry.get(key):
                raise fields.error(f"{field}.{key}", "only primitive objects are supported")
        # A whole scene lists what is there: removing or moving an object is for a scene diff.
        if entry.get("operation", 0) != 0:
            raise fields.error(f"{field}.operation", f"only ADD (0) is supported, got {brief(entry['operation'])}")
        object_frame = np.eye(4)
        if "pose" in entry:
            object_frame = pose_matrix(*_read_pose(entry["pose"], fields, f"{field}.pose", "orientation"))
        primitives = fields.get(entry, "primitives", field, kind=list)
        if not primitives:
            raise fields.error(f"{field}.primitives", "an object needs at least one primitive")
        poses = fields.get(entry, "primitive_poses", field, kind=list)
        if len(primitives) != len(poses):
            raise fields.error(f"{field}.primitive_poses", f"{len(poses)} poses for {len(primitives)} primitives")
        for j, (primitive, pose) in enumerate(zip(primitives, poses, strict=True)):
            pfield = f"{field}.primitives[{j}]"
            primitive = fields.mapping(primitive, pfield)
            _known_keys(primitive, PRIMITIVE_KEYS, fields, pfield)
            kind = _primitive_type(fields.get(primitive, "type", pfield), fields, f"{pfield}.type")
            position, quaternion = _read_pose(pose, fields, f"{field}.primitive_poses[{j}]", "orientation")
            name = object_id if len(primitives) == 1 else f"{object_id}/{j}"
            if name in entries:
                raise fields.error(f"{field}.id", f"duplicate object id '{name}' (as in {entries[name]})")
            entries[name] = field
            dimensions = fields.get(primitive, "dimensions", pfield)
            objects.append(_make_object(name, kind, dimensions, position, quaternion, object_frame, fields, pfield))
    start = robot.defaultConfiguration()
    joint_state = fields.get(robot_state, "joint_state", "robot_state", default={}, kind=dict)
    if joint_state:
        values = _joint_state(joint_state, fields, "robot_state.joint_state")
        start = joint_values(robot, values, start, fields, "robot_state.joint_state")
    return Scene(
        name=fields.text(data.get("name"), "name") or path.stem,
        robot=robot,
        robot_name=robot_name,
        start=start,
        group="arm_with_torso",
        objects=objects,
        source=str(path),
    )
