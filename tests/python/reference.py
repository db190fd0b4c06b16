"""The reference Fetch description (../shared/fetch) read independently of vgc: plain-matrix
forward kinematics from the URDF text and mesh vertices from the STL files."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np


def rpy_matrix(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def axis_angle(axis, angle):
    axis = np.asarray(axis) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def origin_matrix(element):
    origin = element.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    matrix = np.eye(4)
    matrix[:3, :3] = rpy_matrix(*rpy)
    matrix[:3, 3] = xyz
    return matrix


def reference_fk(urdf_path, values):
    """Link poses of a URDF by plain matrix products (no KDL, no vgc)."""
    root = ET.parse(urdf_path).getroot()
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    poses = {}

    def pose(link):
        if link in poses:
            return poses[link]
        if link not in joints:
            poses[link] = np.eye(4)
            return poses[link]
        joint = joints[link]
        local = origin_matrix(joint)
        q = values.get(joint.get("name"), 0.0)
        axis = [
            float(v) for v in (joint.find("axis").get("xyz") if joint.find("axis") is not None else "1 0 0").split()
        ]
        motion = np.eye(4)
        if joint.get("type") in ("revolute", "continuous"):
            motion[:3, :3] = axis_angle(axis, q)
        elif joint.get("type") == "prismatic":
            motion[:3, 3] = np.asarray(axis) * q
        poses[link] = pose(joint.find("parent").get("link")) @ local @ motion
        return poses[link]

    return {link.get("name"): pose(link.get("name")) for link in root.findall("link")}


def read_stl_vertices(path):
    data = path.read_bytes()
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if 84 + 50 * count == len(data):
        record = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        return np.frombuffer(data, dtype=record, count=count, offset=84)["v"].reshape(-1, 3).astype(float)
    words = data.decode("ascii").split()
    return np.array([words[i + 1 : i + 4] for i, w in enumerate(words) if w == "vertex"], dtype=float)


def mesh_points(fetch_dir: Path) -> dict[str, np.ndarray]:
    """Every collision-mesh vertex of each link, in that link's frame."""
    root = ET.parse(fetch_dir / "fetch.urdf").getroot()
    points = {}
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            mesh = collision.find("geometry/mesh")
            if mesh is None:
                continue
            vertices = read_stl_vertices(fetch_dir / mesh.get("filename").removeprefix("package://"))
            offset = origin_matrix(collision)
            local = vertices @ offset[:3, :3].T + offset[:3, 3]
            name = link.get("name")
            points[name] = np.vstack([points[name], local]) if name in points else local
    return points


def collision_spheres(fetch_dir: Path) -> dict[str, list[tuple[np.ndarray, float]]]:
    """Each link's collision spheres (the reference's head and torso), centre in the link's frame
    and radius."""
    root = ET.parse(fetch_dir / "fetch.urdf").getroot()
    spheres = {}
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            sphere = collision.find("geometry/sphere")
            if sphere is not None:
                entry = (origin_matrix(collision)[:3, 3], float(sphere.get("radius")))
                spheres.setdefault(link.get("name"), []).append(entry)
    return spheres


def _obstacle_frame(obstacle: dict, points: np.ndarray) -> np.ndarray:
    """Points (base frame) in the frame of an obstacle given as in the result JSON."""
    x, y, z, w = obstacle["pose"]["quaternion_xyzw"]
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return (points - np.asarray(obstacle["pose"]["position"])) @ rotation


def _inside(obstacle: dict, points: np.ndarray) -> np.ndarray:
    """Which points (base frame) lie strictly inside an obstacle given as in the result JSON."""
    local = _obstacle_frame(obstacle, points)
    dims = obstacle["dimensions"]
    if obstacle["type"] == "box":
        return np.all(np.abs(local) < np.asarray(dims) / 2, axis=1)
    if obstacle["type"] == "sphere":
        return np.linalg.norm(local, axis=1) < dims[0]
    return (np.linalg.norm(local[:, :2], axis=1) < dims[1]) & (np.abs(local[:, 2]) < dims[0] / 2)


def _distance(obstacle: dict, points: np.ndarray) -> np.ndarray:
    """Distance from each point (base frame) to an obstacle's solid, 0 inside it."""
    local = _obstacle_frame(obstacle, points)
    dims = obstacle["dimensions"]
    if obstacle["type"] == "box":
        return np.linalg.norm(np.maximum(np.abs(local) - np.asarray(dims) / 2, 0.0), axis=1)
    if obstacle["type"] == "sphere":
        return np.maximum(np.linalg.norm(local, axis=1) - dims[0], 0.0)
    radial = np.maximum(np.linalg.norm(local[:, :2], axis=1) - dims[1], 0.0)
    axial = np.maximum(np.abs(local[:, 2]) - dims[0] / 2, 0.0)
    return np.hypot(radial, axial)


def mesh_penetrations(fetch_dir: Path, result: dict, steps_between: int = 4) -> list[str]:
    """Checks a planner's result JSON against the reference's collision geometry: at every
    waypoint and at `steps_between` points inside every segment, no mesh vertex of any link lies
    inside any obstacle, and no collision sphere (the head's, the torso's) reaches into one.
    Returns one line per offending (configuration, link, obstacle)."""
    meshes = mesh_points(fetch_dir)
    spheres = collision_spheres(fetch_dir)
    trajectory = np.asarray(result["trajectory"])
    problems = []
    for k in range(len(trajectory)):
        for t in np.linspace(0.0, 1.0, steps_between + 2)[:-1] if k + 1 < len(trajectory) else [0.0]:
            q = trajectory[k] if t == 0 else (1 - t) * trajectory[k] + t * trajectory[k + 1]
            values = {**result["fixed_joints"], **dict(zip(result["joint_names"], q, strict=True))}
            poses = reference_fk(fetch_dir / "fetch.urdf", values)
            for link, local in meshes.items():
                points = local @ poses[link][:3, :3].T + poses[link][:3, 3]
                for obstacle in result["obstacles"]:
                    if np.any(_inside(obstacle, points)):
                        problems.append(f"waypoint {k} + {t:.2f}: {link} inside {obstacle['id']}")
            for link, entries in spheres.items():
                for centre, radius in entries:
                    placed = (poses[link][:3, :3] @ centre + poses[link][:3, 3])[None, :]
                    for obstacle in result["obstacles"]:
                        if _distance(obstacle, placed)[0] < radius:
                            problems.append(f"waypoint {k} + {t:.2f}: {link}'s sphere inside {obstacle['id']}")
    return problems
