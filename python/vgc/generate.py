"""Randomised grasp scenes (the paper's main stated limitation: four hand-built scenes). A table
or shelf of random size and place, random graspable primitives clustered round the target, and a
start that is tucked, random, or (shelf) reaching into a compartment. Every scene is kept only
when its start is collision-free and a grasp of its target is planned (stored as `fixed_grasp`)."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from . import _core
from .errors import invalid
from .robot import load_fetch
from .scene import Scene, SceneObject, quaternion_from_rotation
from .scene_io import YamlDumper

KINDS = ("table", "shelf")


def _yaw(angle: float) -> np.ndarray:
    return quaternion_from_rotation(
        np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    )


def _box(object_id, size, centre, yaw=0.0) -> SceneObject:
    return SceneObject(object_id, "box", tuple(float(v) for v in size), np.asarray(centre, float), _yaw(yaw))


def _graspable(rng: np.random.Generator, object_id: str, support: float, x: float, y: float) -> SceneObject:
    """A box, cylinder or sphere that fits Fetch's gripper one way at least, standing on `support`."""
    kind = rng.choice(["box", "box", "cylinder", "sphere"])
    yaw = rng.uniform(-np.pi, np.pi)
    if kind == "box":
        size = (rng.uniform(0.04, 0.18), rng.uniform(0.04, 0.08), rng.uniform(0.06, 0.2))
        return _box(object_id, size, (x, y, support + size[2] / 2), yaw)
    if kind == "cylinder":
        radius, height = rng.uniform(0.02, 0.04), rng.uniform(0.08, 0.2)
        return SceneObject(object_id, "cylinder", (height, radius), np.array([x, y, support + height / 2]), _yaw(0.0))
    radius = rng.uniform(0.025, 0.04)
    return SceneObject(object_id, "sphere", (radius,), np.array([x, y, support + radius]), _yaw(0.0))


def _clear(candidate: SceneObject, placed: list[SceneObject], gap: float) -> bool:
    body = _core.Primitive(candidate.shape(), candidate.pose)
    return all(_core.primitiveSignedDistance(body, _core.Primitive(o.shape(), o.pose))[0] > gap for o in placed)


def _cluster(rng, furniture, support, x_range, y_range, count) -> list[SceneObject]:
    """The target, then `count` others placed 8 to 25 cm from it, none touching another."""
    objects = []
    centre = (rng.uniform(*x_range), rng.uniform(*y_range))
    for i in range(count + 1):
        for _ in range(50):
            if i == 0:
                x, y = centre
            else:
                angle, distance = rng.uniform(-np.pi, np.pi), rng.uniform(0.08, 0.25)
                x, y = centre[0] + distance * np.cos(angle), centre[1] + distance * np.sin(angle)
            if not (x_range[0] - 0.05 <= x <= x_range[1] + 0.05 and y_range[0] - 0.1 <= y <= y_range[1] + 0.1):
                continue
            candidate = _graspable(rng, "target" if i == 0 else f"object_{i}", support, x, y)
            if _clear(candidate, objects, 0.02) and _clear(candidate, furniture, -1e-3):
                objects.append(candidate)
                break
    return objects


def _table(rng) -> tuple[list[SceneObject], list[SceneObject], float | None]:
    depth, width, height = rng.uniform(0.6, 1.0), rng.uniform(1.0, 1.6), rng.uniform(0.6, 0.8)
    front = rng.uniform(0.45, 0.6)
    table = _box("table", (depth, width, height), (front + depth / 2, rng.uniform(-0.2, 0.2), height / 2))
    objects = _cluster(rng, [table], height, (front + 0.08, front + 0.35), (-0.35, 0.35), int(rng.integers(2, 5)))
    return [table], objects, None


def _shelf(rng) -> tuple[list[SceneObject], list[SceneObject], float | None]:
    """Surfaces at s0 (the base's top), s1, s2, a top board at s3; objects on s0 or s1, and the
    height of the middle of the other compartment (for a start reaching into it)."""
    depth, width = rng.uniform(0.3, 0.45), rng.uniform(0.8, 1.2)
    front, offset = rng.uniform(0.65, 0.8), rng.uniform(-0.2, 0.2)
    x = front + depth / 2
    surfaces = rng.uniform(0.4, 0.6) + np.arange(4) * rng.uniform(0.35, 0.42)
    top = surfaces[-1]
    furniture = [_box("shelf_base", (depth, width, surfaces[0]), (x, offset, surfaces[0] / 2))]
    furniture += [
        _box(f"shelf_board_{i}", (depth, width, 0.02), (x, offset, h - 0.01)) for i, h in enumerate(surfaces[1:], 1)
    ]
    for side, name in ((-1, "right"), (1, "left")):
        furniture.append(
            _box(f"shelf_{name}_wall", (depth, 0.02, top), (x, offset + side * (width / 2 + 0.01), top / 2))
        )
    furniture.append(_box("shelf_back", (0.02, width, top), (front + depth + 0.01, offset, top / 2)))
    level = int(rng.integers(0, 2))
    y_range = (offset - width / 2 + 0.12, offset + width / 2 - 0.12)
    count = int(rng.integers(2, 4))
    objects = _cluster(rng, furniture, surfaces[level], (front + 0.06, front + depth - 0.1), y_range, count)
    other = 1 - level
    return furniture, objects, float((surfaces[other] + surfaces[other + 1]) / 2)


def _start(rng, robot, scene: Scene, reach_height: float | None) -> np.ndarray | None:
    """tuck, a random collision-free configuration, or (shelf) the gripper reaching into the
    compartment the target is not in, at `reach_height`."""
    joints = list(robot.group(scene.group))
    choice = rng.choice(["tuck", "random"] if reach_height is None else ["tuck", "random", "reach"])
    if choice == "tuck":
        return robot.namedConfiguration("tuck")
    lower, upper = robot.lowerLimits()[joints], robot.upperLimits()[joints]
    lower, upper = np.where(np.isfinite(lower), lower, -np.pi), np.where(np.isfinite(upper), upper, np.pi)
    base = next((o for o in scene.objects if o.id == "shelf_base"), None)
    front = None if base is None else base.position[0] - base.dimensions[0] / 2
    for _ in range(200):
        q = robot.namedConfiguration("tuck").copy()
        if choice == "random":
            q[joints] = rng.uniform(lower, upper)
        else:
            pose = np.eye(4)
            pose[:3, 3] = (front + 0.12, rng.uniform(-0.2, 0.2), reach_height)
            ik = _core.IkOptions()
            ik.seed = int(rng.integers(2**31))
            found = _core.solveIk(robot, joints, robot.linkIndex("gripper_link"), pose, q, ik).solutions
            if not found:
                continue
            q = np.asarray(found[0])
        if scene.collision_model.minimumDistance(q, 1.0) > 0.02:
            return q
    return None


def generate_scene(kind: str, seed: int, attempts: int = 20) -> Scene:
    """One randomised scene of `kind`, verified: a collision-free start, and a grasp of the target
    planned (Variable Goal, multi-iteration, at full tolerance) and stored as `fixed_grasp`."""
    from .planner import plan, planner_options

    if kind not in KINDS:
        raise invalid("generate", "kind", f"unknown kind '{kind}' (one of {', '.join(KINDS)})")
    rng = np.random.default_rng(seed)
    robot = load_fetch()
    for attempt in range(attempts):
        furniture, objects, reach_height = (_table if kind == "table" else _shelf)(rng)
        if len(objects) < 2:
            continue
        name = f"{kind}_{seed}"
        scene = Scene(name, robot, "fetch", robot.namedConfiguration("tuck"), "arm_with_torso", furniture + objects)
        scene = replace(scene, target="target")
        start = _start(rng, robot, scene, reach_height)
        if start is None:
            continue
        scene = replace(scene, start=start)
        plan_seed = (seed * 1000 + attempt) % 2**32  # plan's seeds are 32-bit, the scene's may be any
        result = plan(scene, method="vg_multi", seed=plan_seed, options=planner_options(multi_grasps=8))
        if result.success:
            grasp = result.details["grasp"]
            fixed = {k: grasp[k] for k in ("face", "theta", "s", "alpha")}
            return replace(scene, fixed_grasp=fixed)
    raise invalid("generate", "seed", f"no valid {kind} scene after {attempts} attempts")


def scene_document(scene: Scene) -> dict:
    """The vgc scene file (docs/scenes.md) of a scene."""
    group = set(scene.joint_names)
    return {
        "vgc_scene": 1,
        "name": scene.name,
        "robot": scene.robot_name,
        "group": scene.group,
        "start": {j.name: float(v) for j, v in zip(scene.robot.joints, scene.start, strict=True) if j.name in group},
        "target": scene.target,
        "fixed_grasp": {k: (v if isinstance(v, str) else float(v)) for k, v in scene.fixed_grasp.items()},
        "objects": [o.to_dict() for o in scene.objects],
    }


def generate_scenes(kind: str, count: int, seed: int, out: Path) -> list[Path]:
    """`count` verified scenes, seeds `seed`..`seed + count - 1`, written as `<kind>_<seed>.yaml`."""
    if count < 1:
        raise invalid("generate", "count", "must be at least 1")
    if not 0 <= seed <= 2**32 - count:
        raise invalid("generate", "seed", f"must lie in [0, 2**32 - count] (count {count}), got {seed}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise invalid("generate", "out", f"cannot make {out} ({error.strerror})") from None
    paths = []
    for index in range(count):
        scene = generate_scene(kind, seed + index)
        path = out / f"{scene.name}.yaml"
        path.write_text(yaml.dump(scene_document(scene), Dumper=YamlDumper, sort_keys=False))
        paths.append(path)
    return paths
