"""Grasp poses on primitive objects, parametrised as in the paper (Section II-B); see docs/grasps.md.

A grasp is a pose of the gripper frame (x: approach, into the object; y: the direction the fingers
close along; its origin the centre point between the open finger pads). It is seen in a side view:
the vertical plane through the object's centre spanned by the outward normal n of the face
approached and the object's up axis u. There the object's cross-section is a rectangle (cuboid,
cylinder) or a disc (sphere), and

- theta in [0, 90 deg] is the approach angle from horizontal: approach a = -(cos theta n + sin theta u),
  so theta = 0 goes straight into the face and theta = 90 deg comes from the top;
- s is the position of the centre point along the chord of the cross-section at `depth` below its
  outermost point in the approach direction (no deeper than the cross-section's centre, for objects
  thinner than the palm allows): the centre point always lies inside the object, so the pads
  overlap it, and the arc s can cover shrinks near the corners (it varies with theta);
- a cuboid has three faces as seen from the robot (front, left, right; the back faces away); a
  cylinder or sphere instead has the approach azimuth alpha around its up axis, alpha = 0 facing the
  robot, within [-alpha_range, alpha_range]. A sphere's up axis is the base frame's z, whatever its
  orientation; a cylinder whose axis points at the robot faces up at alpha = 0 instead.

The fingers close along w = n x u, horizontal: a face is graspable only where the object's extent
along w fits between the pads with `clearance` to spare on each side; no other grasp is sampled.
"""

from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._fields import checked_fields
from .errors import invalid
from .scene import Scene, SceneObject, quaternion_from_rotation

FACES = ("front", "left", "right")


@dataclass(frozen=True)
class Gripper:
    """A parallel gripper with open fingers, measured in its own frame from the robot's collision shapes."""

    link: str
    opening: float  # gap between the inner faces of the pads (m)
    palm_depth: float  # from the centre point back to the palm, along -x (m)
    pad_height: float  # extent of a pad along z (m)

    @classmethod
    def from_robot(cls, robot: _core.RobotModel, link: str, fingers: tuple[str, str]) -> "Gripper":
        """Reads the pads' and the palm's boxes: fingers at +-y of `link`, palm behind along -x."""
        index = _link_index(robot, link, "gripper.link")
        poses = _core.linkPoses(robot, robot.defaultConfiguration())
        to_gripper = np.linalg.inv(poses[index])
        inner, heights = [], []
        for name in fingers:
            corners = _corners(robot, _link_index(robot, name, "gripper.fingers"), to_gripper, poses)
            if not len(corners):
                raise invalid("gripper", "fingers", f"link '{name}' has no collision shape")
            y = corners[:, 1]
            inner.append(y.min() if y.mean() > 0 else -y.max())
            heights.append(np.ptp(corners[:, 2]))
        palm = _corners(robot, index, to_gripper, poses)
        palm_front = palm[:, 0].max() if len(palm) else 0.0
        if min(inner) <= 0 or palm_front >= 0:
            raise invalid("gripper", "fingers", "pads must lie either side of the centre point, the palm behind it")
        return cls(link, float(2 * min(inner)), float(-palm_front), float(min(heights)))


FETCH_GRIPPER_LINKS = ("gripper_link", ("l_gripper_finger_link", "r_gripper_finger_link"))


def scene_gripper(scene: Scene) -> Gripper:
    """The gripper of the scene's robot: Fetch's parallel gripper, read from the robot's own links
    of its names (whatever the robot's or its file's name)."""
    link, fingers = FETCH_GRIPPER_LINKS
    names = {robot_link.name for robot_link in scene.robot.links}
    missing = [name for name in (link, *fingers) if name not in names]
    if missing:
        problem = f"grasp planning knows Fetch's parallel gripper only, and the robot has no link '{missing[0]}'"
        raise invalid(scene.source or scene.name, "robot", problem)
    return Gripper.from_robot(scene.robot, link, fingers)


@dataclass(frozen=True)
class GraspOptions:
    """How grasps are sampled. Distances in metres, angles in radians."""

    clearance: float = 0.004  # Free space between each pad (and the palm) and the object.
    depth: float | None = None  # Centre point depth inside the object; None: as deep as the palm allows.
    theta_range: tuple[float, float] = (0.0, np.pi / 2)  # Approach angles from horizontal.
    alpha_range: float = np.pi / 2  # Round objects: largest approach azimuth either side of facing the robot.

    def validate(self) -> "GraspOptions":
        """These options in Python numbers; raises InvalidInputError naming the first field of the
        wrong type or out of range (the bounds that depend on the gripper are checked by GraspSampler)."""
        options = checked_fields(self, "GraspOptions")
        low, high = options.theta_range
        checks = {
            "clearance": 0 <= options.clearance <= 1,
            "depth": options.depth is None or 0 < options.depth <= 1,
            "theta_range": 0 <= low <= high <= np.pi / 2,
            "alpha_range": 0 <= options.alpha_range <= np.pi,
        }
        for name, ok in checks.items():
            if not ok:
                raise invalid("GraspOptions", name, f"out of range: {getattr(options, name)!r}")
        return options


@dataclass(frozen=True)
class Grasp:
    """A grasp pose of the gripper frame in the robot base frame, and the parameters that made it."""

    target: str
    pose: np.ndarray
    face: str  # front | left | right (cuboid), or "round" (cylinder, sphere: see alpha)
    theta: float
    s: float
    alpha: float = 0.0
    parameters: dict = field(default_factory=dict)

    def flipped(self) -> "Grasp":
        """The same grasp with the gripper turned half a turn about its approach axis (fingers swapped)."""
        pose = self.pose.copy()
        pose[:3, 1:3] *= -1.0
        flipped = not self.parameters.get("flipped", False)
        return Grasp(
            self.target, pose, self.face, self.theta, self.s, self.alpha, {**self.parameters, "flipped": flipped}
        )

    def to_dict(self) -> dict:
        return {
            "target": self.target,
            "pose": {
                "position": [float(v) for v in self.pose[:3, 3]],
                "quaternion_xyzw": [float(v) for v in quaternion_from_rotation(self.pose[:3, :3])],
            },
            "face": self.face,
            "theta": float(self.theta),
            "s": float(self.s),
            "alpha": float(self.alpha),
        }


@dataclass(frozen=True)
class _Side:
    """One side view: outward normal n, up axis u, and the cross-section's half extents along them."""

    normal: np.ndarray
    up: np.ndarray
    half_depth: float  # along n
    half_height: float  # along u
    round: bool  # disc (sphere) rather than rectangle


class GraspSampler:
    """Samples grasps on one target object; `grasp` maps parameters to a pose, `sample` draws them."""

    def __init__(self, scene: Scene, target: str, gripper: Gripper, options: GraspOptions = GraspOptions()):
        options = options.validate()
        self.scene, self.gripper, self.options = scene, gripper, options
        self.object: SceneObject = scene.object(target)
        self.target = target
        # The palm stays `clearance` off the object: the centre point is at most that deep inside.
        deepest = gripper.palm_depth - options.clearance
        if deepest <= 0:
            raise invalid(
                "GraspOptions", "clearance", f"{options.clearance} m: the palm is only {gripper.palm_depth:.4f} m deep"
            )
        self.depth = deepest if options.depth is None else options.depth
        if not 0 < self.depth <= deepest + 1e-12:
            raise invalid(
                "GraspOptions", "depth", f"{self.depth} m: the palm allows a centre point 0 to {deepest:.4f} m deep"
            )
        self.faces = [face for face in FACES if self._fits(face)] if self.object.type == "box" else ["round"]
        if not self.faces or (self.object.type != "box" and not self._fits("round")):
            raise invalid(
                scene.source or scene.name,
                "target",
                f"'{target}' does not fit between the fingers ({gripper.opening:.3f} m open) with "
                f"{options.clearance} m to spare on each side (GraspOptions.clearance)",
            )

    def sample(self, rng: np.random.Generator) -> Grasp:
        """A grasp drawn uniformly over face (or alpha), theta, then s along its chord."""
        face = self.faces[rng.integers(len(self.faces))]
        alpha = rng.uniform(-self.options.alpha_range, self.options.alpha_range) if face == "round" else 0.0
        theta = rng.uniform(*self.options.theta_range)
        low, high = self.s_range(face, theta, alpha)
        return self.grasp(face, theta, rng.uniform(low, high), alpha)

    def s_range(self, face: str, theta: float, alpha: float = 0.0) -> tuple[float, float]:
        """Where the centre point may lie along its chord (m, 0 = the chord's middle)."""
        side = self._side(face, alpha)
        return _chord(side, theta, _depth(side, theta, self.depth), 0.5 * self.gripper.pad_height)

    def check(
        self, face: str, theta: float, s: float, alpha: float = 0.0, source: str = "grasp", prefix: str = ""
    ) -> None:
        """Raises InvalidInputError (field `prefix` + `face`, `theta`, `s` or `alpha`) unless these
        are parameters the sampler could draw: a graspable face, theta in theta_range, s on its
        chord, alpha within alpha_range on a round object (and 0 on a box)."""
        if face not in self.faces:
            raise invalid(
                source, prefix + "face", f"'{face}' is not graspable on '{self.target}' (one of {self.faces})"
            )
        for name, value in (("theta", theta), ("s", s), ("alpha", alpha)):
            if not np.isfinite(value):
                raise invalid(source, prefix + name, f"must be finite, got {value!r}")
        low, high = self.options.theta_range
        if not low - 1e-9 <= theta <= high + 1e-9:
            raise invalid(source, prefix + "theta", f"{theta:.4f} is outside [{low:.4f}, {high:.4f}]")
        limit = self.options.alpha_range if face == "round" else 0.0
        if abs(alpha) > limit + 1e-9:
            raise invalid(
                source, prefix + "alpha", f"{alpha:.4f} is outside [{-limit:.4f}, {limit:.4f}] for face '{face}'"
            )
        low, high = self.s_range(face, theta, alpha)
        if not low - 1e-9 <= s <= high + 1e-9:
            raise invalid(
                source, prefix + "s", f"{s:.4f} m is outside the chord [{low:.4f}, {high:.4f}] at theta {theta:.4f}"
            )

    def grasp(self, face: str, theta: float, s: float, alpha: float = 0.0) -> Grasp:
        """The grasp with these parameters (checked by `check`)."""
        self.check(face, theta, s, alpha)
        side = self._side(face, alpha)
        n, u = side.normal, side.up
        approach = -(np.cos(theta) * n + np.sin(theta) * u)
        along = np.sin(theta) * n - np.cos(theta) * u  # in the side plane, perpendicular to the approach
        depth = _depth(side, theta, self.depth)
        s = float(np.clip(s, *_chord(side, theta, depth, 0.5 * self.gripper.pad_height)))  # within 1e-9
        centre = self.object.pose[:3, 3] - (_support(side, theta) - depth) * approach + s * along
        pose = np.eye(4)
        closing = np.cross(n, u)
        pose[:3, :3] = np.column_stack([approach, closing, np.cross(approach, closing)])
        pose[:3, 3] = centre
        parameters = {"face": face, "theta": float(theta), "s": s, "flipped": False}
        if face == "round":
            parameters["alpha"] = float(alpha)
        return Grasp(self.target, pose, face, float(theta), s, float(alpha), parameters)

    def _fits(self, face: str) -> bool:
        width = 2 * self._half_width(face)
        return width + 2 * self.options.clearance <= self.gripper.opening

    def _axes(self) -> tuple[np.ndarray, int]:
        """The object's axes (columns, base frame) and which one is up (most aligned with base z; a
        cylinder's own axis; a sphere's the base frame's, as its orientation means nothing)."""
        if self.object.type == "sphere":
            return np.eye(3), 2
        rotation = self.object.pose[:3, :3]
        if self.object.type != "box":
            return rotation, 2
        # The first of the most vertical (within rounding: q and -q, or a box tilted 45 degrees,
        # must not pick an axis by the last bit).
        vertical = np.abs(rotation[2])
        return rotation, int(np.flatnonzero(vertical >= vertical.max() - 1e-9)[0])

    def _up_vector(self) -> np.ndarray:
        """The up axis (_axes), pointing up. A lying cylinder's, with no up to speak of, points
        towards the robot (the tilted approaches come from its near end), else to the robot's left,
        so that how its quaternion is written cannot change its grasps."""
        rotation, up = self._axes()
        axis = rotation[:, up]
        toward = self._toward_robot()
        for direction in (np.array([0.0, 0.0, 1.0]), toward, np.cross([0.0, 0.0, 1.0], toward)):
            if abs(axis @ direction) > 1e-6:
                return axis * np.sign(axis @ direction)
        return axis

    def _half_width(self, face: str) -> float:
        if self.object.type != "box":
            return self._radius()
        _, up = self._axes()
        normal_axis, _ = self._face_axis(face)
        width_axis = 3 - up - normal_axis
        return 0.5 * self.object.dimensions[width_axis]

    def _radius(self) -> float:
        return self.object.dimensions[1] if self.object.type == "cylinder" else self.object.dimensions[0]

    def _toward_robot(self) -> np.ndarray:
        """Horizontal unit direction from the object to the robot base."""
        direction = -self.object.pose[:3, 3].copy()
        direction[2] = 0.0
        norm = np.linalg.norm(direction)
        return direction / norm if norm > 1e-9 else np.array([-1.0, 0.0, 0.0])

    def _face_axis(self, face: str) -> tuple[int, float]:
        """A box face as (object axis, sign) of its outward normal: front faces the robot, left and
        right are its neighbours as the robot sees them."""
        rotation, up = self._axes()
        toward = self._toward_robot()
        horizontal = [axis for axis in range(3) if axis != up]
        candidates = [(axis, sign) for axis in horizontal for sign in (1.0, -1.0)]
        front = max(candidates, key=lambda c: c[1] * rotation[:, c[0]] @ toward)
        if face == "front":
            return front
        side_axis = horizontal[0] if horizontal[1] == front[0] else horizontal[1]
        up_vector = self._up_vector()
        # Seen from the robot (looking along -toward), its left is up x (-toward).
        left = np.cross(up_vector, -toward)
        sign = 1.0 if rotation[:, side_axis] @ left > 0 else -1.0
        return (side_axis, sign) if face == "left" else (side_axis, -sign)

    def _side(self, face: str, alpha: float) -> _Side:
        rotation, up = self._axes()
        up_vector = self._up_vector()
        if self.object.type == "box":
            axis, sign = self._face_axis(face)
            dims = self.object.dimensions
            return _Side(sign * rotation[:, axis], up_vector, 0.5 * dims[axis], 0.5 * dims[up], False)
        toward = self._toward_robot()
        if self.object.type == "cylinder":
            toward = toward - (toward @ up_vector) * up_vector
            if np.linalg.norm(toward) < 1e-6:  # the axis points at the robot: face up instead
                toward = np.array([0.0, 0.0, 1.0]) - up_vector[2] * up_vector
            toward /= np.linalg.norm(toward)
        normal = _rotate(toward, up_vector, alpha)
        radius = self._radius()
        half_height = 0.5 * self.object.dimensions[0] if self.object.type == "cylinder" else radius
        return _Side(normal, up_vector, radius, half_height, self.object.type == "sphere")


def _rotate(vector: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    return (
        vector * np.cos(angle) + np.cross(axis, vector) * np.sin(angle) + axis * (axis @ vector) * (1 - np.cos(angle))
    )


def _support(side: _Side, theta: float) -> float:
    """How far the cross-section reaches against the approach (from its centre)."""
    if side.round:
        return side.half_depth
    return side.half_depth * np.cos(theta) + side.half_height * np.sin(theta)


def _depth(side: _Side, theta: float, depth: float) -> float:
    """The centre point's depth below the outermost point: `depth`, but no deeper than the
    cross-section's centre, so that the chord crosses an object thinner than the palm allows."""
    return min(depth, _support(side, theta))


def _chord(side: _Side, theta: float, depth: float, margin: float) -> tuple[float, float]:
    """The centre point's range along the chord `depth` inside the cross-section, shrunk by `margin`
    at each end while the chord is long enough (else its middle)."""
    if side.round:
        r = side.half_depth
        half = np.sqrt(max(r * r - (r - min(depth, r)) ** 2, 0.0))
        low, high = -half, half
    else:
        # Rectangle [-D, D] x [-H, H] in (n, u); the chord is the line {p : p . (-a) = support - depth}.
        c, s = np.cos(theta), np.sin(theta)
        level = _support(side, theta) - depth
        along = np.array([s, -c])
        outward = np.array([c, s])
        low, high = -np.inf, np.inf
        base = level * outward
        for k, half in ((0, side.half_depth), (1, side.half_height)):
            if abs(along[k]) < 1e-12:
                continue
            ends = sorted(((-half - base[k]) / along[k], (half - base[k]) / along[k]))
            low, high = max(low, ends[0]), min(high, ends[1])
    if high - low > 2 * margin:
        return float(low + margin), float(high - margin)
    middle = 0.5 * (low + high)
    return float(middle), float(middle)


def _link_index(robot: _core.RobotModel, name: str, field_name: str) -> int:
    names = [link.name for link in robot.links]
    if name not in names:
        raise invalid("gripper", field_name, f"unknown link '{name}'")
    return names.index(name)


def _corners(robot: _core.RobotModel, link: int, to_gripper: np.ndarray, poses) -> np.ndarray:
    """Corners of a link's box primitives (bounding boxes for round ones) in the gripper frame."""
    points = []
    for primitive in robot.links[link].collision:
        shape = primitive.shape
        if shape.type == _core.ShapeType.Box:
            half = 0.5 * np.asarray(shape.box_size)
        else:
            half = np.full(3, shape.radius + 0.5 * shape.length)
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        local = signs * half
        transform = to_gripper @ poses[link] @ primitive.pose
        points.extend((transform[:3, :3] @ local.T).T + transform[:3, 3])
    return np.array(points)
