"""The in-memory scene: a robot, its start configuration and primitive objects in the robot base frame."""

import copy
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._fields import brief, fits_type, real_vector
from .errors import invalid
from .robot import RobotModel

OBJECT_TYPES = ("box", "cylinder", "sphere")
# Number of MoveIt dimensions per type: box [x, y, z], cylinder [height, radius], sphere [radius].
DIMENSION_COUNT = {"box": 3, "cylinder": 2, "sphere": 1}


def rotation_from_quaternion(q_xyzw) -> np.ndarray:
    """3x3 rotation of a unit quaternion given x y z w."""
    x, y, z, w = q_xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_rotation(r) -> np.ndarray:
    """Unit quaternion x y z w (w >= 0) of a 3x3 rotation."""
    trace = np.trace(r)
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    return q if q[3] >= 0 else -q


def pose_matrix(position, quaternion_xyzw) -> np.ndarray:
    """4x4 homogeneous transform from a position and a quaternion x y z w."""
    matrix = np.eye(4)
    matrix[:3, :3] = rotation_from_quaternion(quaternion_xyzw)
    matrix[:3, 3] = position
    return matrix


def grasp_parameters(grasp, source: str) -> dict:
    """A hand-chosen grasp as {face, theta, s, alpha}: face a string, theta and s finite numbers,
    alpha one too (default 0); InvalidInputError naming the field otherwise."""
    if not isinstance(grasp, dict):
        raise invalid(source, "fixed_grasp", f"expected a mapping (face, theta, s, alpha), got {brief(grasp)}")
    for key in grasp:
        if key not in ("face", "theta", "s", "alpha"):
            raise invalid(source, f"fixed_grasp.{key}", "unknown key (face, theta, s, alpha)")
    if not isinstance(grasp.get("face"), str) or not grasp["face"]:
        raise invalid(source, "fixed_grasp.face", f"expected a face name, got {brief(grasp.get('face'))}")
    parameters = {"face": grasp["face"]}
    for key in ("theta", "s", "alpha"):
        value = grasp.get(key, 0.0 if key == "alpha" else None)
        if not fits_type(value, float):
            raise invalid(source, f"fixed_grasp.{key}", f"expected a finite number, got {brief(value)}")
        parameters[key] = float(value)
    return parameters


@dataclass(frozen=True)
class SceneObject:
    """A primitive object. Dimensions follow MoveIt: box [x, y, z] full extents, cylinder
    [height, radius] (axis along z), sphere [radius]; metres. The pose is in the robot base frame."""

    id: str
    type: str
    dimensions: tuple
    position: np.ndarray
    quaternion_xyzw: np.ndarray

    def __post_init__(self):
        """Checks every field (InvalidInputError naming it), as the scene loaders do for files: a
        hand-built object must not reach the collision model malformed. The position and
        quaternion become float arrays, the quaternion normalised (within 1e-3 of unit length)."""
        source = f"SceneObject '{self.id}'" if isinstance(self.id, str) else "SceneObject"
        if not isinstance(self.id, str) or not self.id:
            raise invalid(source, "id", f"expected a non-empty string, got {brief(self.id)}")
        if self.type not in OBJECT_TYPES:
            raise invalid(source, "type", f"unknown type {brief(self.type)} (one of {', '.join(OBJECT_TYPES)})")
        dimensions = real_vector(self.dimensions, DIMENSION_COUNT[self.type], source, "dimensions")
        if np.any(dimensions <= 0) or np.any(dimensions > _core.kMaxExtent):
            raise invalid(
                source,
                "dimensions",
                f"must be positive and at most {_core.kMaxExtent:g} m, got {brief(dimensions.tolist())}",
            )
        position = real_vector(self.position, 3, source, "position")
        if np.any(np.abs(position) > _core.kMaxExtent):
            raise invalid(source, "position", f"must lie within {_core.kMaxExtent:g} m of the robot base")
        quaternion = real_vector(self.quaternion_xyzw, 4, source, "quaternion_xyzw")
        norm = float(np.linalg.norm(quaternion))
        if abs(norm - 1.0) > 1e-3:
            raise invalid(source, "quaternion_xyzw", f"x y z w must have unit length, got norm {norm:.6g}")
        quaternion = quaternion / norm
        for array in (position, quaternion):  # read-only, as the frozen object: a Scene's collision model relies on it
            array.setflags(write=False)
        object.__setattr__(self, "dimensions", tuple(float(v) for v in dimensions))
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "quaternion_xyzw", quaternion)

    def shape(self) -> _core.Shape:
        d = self.dimensions
        if self.type == "box":
            return _core.Shape.box(*d)
        if self.type == "cylinder":
            return _core.Shape.cylinder(d[1], d[0])
        return _core.Shape.sphere(d[0])

    def bounding_radius(self) -> float:
        """The radius (m) of the smallest ball about `position` that holds the whole object."""
        d = self.dimensions
        if self.type == "box":
            return 0.5 * float(np.linalg.norm(d))
        if self.type == "cylinder":
            return float(np.hypot(0.5 * d[0], d[1]))
        return d[0]

    @property
    def pose(self) -> np.ndarray:
        return pose_matrix(self.position, self.quaternion_xyzw)

    def to_dict(self) -> dict:
        return {
            "id": self.id,
            "type": self.type,
            "dimensions": [float(v) for v in self.dimensions],
            "pose": {
                "position": [float(v) for v in self.position],
                "quaternion_xyzw": [float(v) for v in self.quaternion_xyzw],
            },
        }


def group_problem(robot: RobotModel, group) -> str:
    """Why `group` is no planning group of `robot`, or "" when it is one."""
    known = ", ".join(robot.groupNames())
    if isinstance(group, str) and group in robot.groupNames():
        return ""
    if isinstance(group, str) and group in robot.groupsWithoutJoints():
        return f"planning group '{group}' has no joint to move (planning groups: {known})"
    return f"unknown planning group {brief(group)} (known: {known})"


def _same_items(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))


@dataclass
class Scene:
    """A planning problem's world: robot, start configuration (all joints), group, objects, target."""

    name: str
    robot: RobotModel
    robot_name: str
    start: np.ndarray
    group: str
    objects: list[SceneObject]
    target: str | None = None
    source: str = ""
    base_pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    fixed_grasp: dict | None = None  # hand-chosen grasp parameters (face, theta, s, alpha) for Fixed Goal
    # The collision model and the robot and objects it was built from (collision_model).
    _collision: tuple | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        self._check()

    def _check(self):
        """Checks the fields a hand-built scene could get wrong (InvalidInputError naming them);
        the start and the base pose become float arrays of their own."""
        for name in ("name", "robot_name", "source"):
            if not isinstance(getattr(self, name), str):
                raise invalid("Scene", name, f"expected a string, got {brief(getattr(self, name))}")
        source = self.source or self.name
        if not isinstance(self.robot, RobotModel):
            raise invalid(source, "robot", f"expected a RobotModel, got {type(self.robot).__name__}")
        problem = group_problem(self.robot, self.group)
        if problem:
            raise invalid(source, "group", problem)
        self.start = real_vector(self.start, self.robot.dof, source, "start")
        if not isinstance(self.objects, list) or not all(isinstance(o, SceneObject) for o in self.objects):
            raise invalid(source, "objects", "expected a list of SceneObject")
        seen = set()
        for i, obj in enumerate(self.objects):
            if obj.id in seen:
                raise invalid(source, f"objects[{i}].id", f"duplicate object id '{obj.id}'")
            seen.add(obj.id)
        if self.target is not None and not isinstance(self.target, str):
            raise invalid(source, "target", f"expected an object id or None, got {brief(self.target)}")
        if self.fixed_grasp is not None:
            self.fixed_grasp = grasp_parameters(self.fixed_grasp, source)
        try:
            base_pose = np.array(self.base_pose, dtype=float)
        except (TypeError, ValueError):
            base_pose = None
        if base_pose is None or base_pose.shape != (4, 4) or not np.all(np.isfinite(base_pose)):
            raise invalid(source, "base_pose", f"expected a finite 4 x 4 transform, got {brief(self.base_pose)}")
        self.base_pose = base_pose

    def snapshot(self) -> "Scene":
        """This scene as it is now, checked again (a field set after construction is checked here):
        a copy that later changes to this scene leave alone. Its robot and objects are shared, since
        neither can change, and so is its collision model if it has built one."""
        copied = copy.copy(self)
        if isinstance(copied.objects, list):  # the list this scene holds, not the one checked
            copied.objects = list(copied.objects)
        copied._check()  # new start, base pose and fixed grasp
        return copied

    def object(self, object_id: str) -> SceneObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        parts = [obj.id for obj in self.objects if obj.id.startswith(f"{object_id}/")]
        if parts:  # a MoveIt object of several primitives
            problem = f"'{object_id}' has {len(parts)} primitives, loaded as {', '.join(parts)}: name one of them"
            raise invalid(self.source or self.name, "target", problem)
        known = ", ".join(obj.id for obj in self.objects) or "none"
        raise invalid(self.source or self.name, "target", f"unknown object '{object_id}' (objects: {known})")

    @property
    def joint_names(self) -> list[str]:
        """Names of the planning group's joints, in group order."""
        return [self.robot.joints[i].name for i in self.robot.group(self.group)]

    @property
    def fixed_joints(self) -> dict[str, float]:
        """Every joint outside the planning group, by name, at its start value."""
        group = set(self.robot.group(self.group))
        return {joint.name: float(self.start[i]) for i, joint in enumerate(self.robot.joints) if i not in group}

    @property
    def collision_model(self) -> _core.CollisionModel:
        """FCL collision queries for this robot among this scene's objects, built again once the
        robot or the list of objects has changed (SceneObjects themselves cannot change)."""
        built_from = (self.robot, *self.objects)
        if self._collision is None or not _same_items(self._collision[0], built_from):
            world = [_core.WorldObject(o.id, o.shape(), o.pose) for o in self.objects]
            self._collision = (built_from, _core.CollisionModel(self.robot, world))
        return self._collision[1]

    def invalidity(self, q: np.ndarray) -> str:
        """Why the configuration `q` (every joint) is invalid: outside the joint limits, or in
        collision (naming the deepest overlapping pair); "" when it is valid."""
        if not self.robot.withinLimits(q, 1e-9):
            joints = zip(self.robot.joints, q, strict=True)
            beyond = [joint.name for joint, v in joints if not joint.lower - 1e-9 <= v <= joint.upper + 1e-9]
            return f"outside the joint limits ({', '.join(beyond)})"
        overlap = _core.describeCollision(self.collision_model, q)
        return f"in collision: {overlap}" if overlap else ""

    def start_report(self, cutoff: float = 2.0) -> dict:
        """Validity of the start: limits, collision and minimum clearance (with the closest pair)."""
        model = self.collision_model
        distances = model.signedDistances(self.start, cutoff, False)
        closest = min(distances, key=lambda d: d.distance, default=None)
        in_limits = bool(self.robot.withinLimits(self.start, 1e-9))
        report = {
            "start_valid": in_limits and not model.inCollision(self.start),
            "start_in_limits": in_limits,
            "min_clearance": float(closest.distance) if closest else float(cutoff),
            "closest_pair": None,
        }
        if closest is not None:
            other = (
                self.objects[closest.object].id if closest.object >= 0 else self.robot.links[closest.other_link].name
            )
            report["closest_pair"] = [self.robot.links[closest.link].name, other]
        return report

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "source": self.source,
            "robot": self.robot_name,
            "group": self.group,
            "target": self.target,
            "fixed_grasp": self.fixed_grasp,
            "start": {j.name: float(v) for j, v in zip(self.robot.joints, self.start, strict=True)},
            "objects": [o.to_dict() for o in self.objects],
        }
