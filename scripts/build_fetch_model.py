"""Writes vgc's Fetch URDF: the reference kinematics with primitive collision shapes.

The reference description (``../shared/fetch/fetch.urdf``) gives the kinematic numbers and
the collision meshes. Every mesh is replaced by the primitives (box, capsule, cylinder) of
least volume, among a set of candidates, that hold every vertex with 0.1 mm to spare (the
gripper and fingers with 1 mm).
Run from the project root; it rewrites ``python/vgc/data/fetch/fetch.urdf``.
"""

import argparse
import itertools
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from stl import read_stl_triangles  # noqa: E402

# Metres added to every fitted primitive: the primitives enclose the meshes, so that a
# configuration clear in the model is clear for the reference robot.
MARGIN = 0.0001
# The gripper makes the grasp: its primitives enclose every vertex, with a 1 mm margin.
CONTACT_LINKS = {"gripper_link", "l_gripper_finger_link", "r_gripper_finger_link"}
CONTACT_MARGIN = 0.001
SPLIT_GAIN = 0.85  # a second primitive must cut the volume to this fraction; each costs queries
# Moving links get boxes only: FCL measures box-box penetration exactly (separating axes), but
# penetration of cylinders and capsules only approximately (MPR), which jumps and misleads the
# optimiser. Links no joint moves (the round base) may use any primitive.
STATIC_LINKS = {"base_link", "torso_fixed_link"}
AXES = np.eye(3)


def min_enclosing_circle(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Smallest circle containing 2-D points (Welzl's algorithm, iterative form)."""
    rng = np.random.default_rng(0)
    p = points[rng.permutation(len(points))]

    def circle_two(a, b):
        c = (a + b) / 2
        return c, np.linalg.norm(a - c)

    def circle_three(a, b, c):
        d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
        if abs(d) < 1e-14:
            pairs = [circle_two(a, b), circle_two(a, c), circle_two(b, c)]
            return max(pairs, key=lambda cr: cr[1])
        ux = (a @ a * (b[1] - c[1]) + b @ b * (c[1] - a[1]) + c @ c * (a[1] - b[1])) / d
        uy = (a @ a * (c[0] - b[0]) + b @ b * (a[0] - c[0]) + c @ c * (b[0] - a[0])) / d
        center = np.array([ux, uy])
        return center, np.linalg.norm(a - center)

    def inside(circle, q):
        return np.linalg.norm(q - circle[0]) <= circle[1] + 1e-12

    circle = (p[0], 0.0)
    for i in range(1, len(p)):
        if inside(circle, p[i]):
            continue
        circle = (p[i], 0.0)
        for j in range(i):
            if inside(circle, p[j]):
                continue
            circle = circle_two(p[i], p[j])
            for k in range(j):
                if not inside(circle, p[k]):
                    circle = circle_three(p[i], p[j], p[k])
    return circle


def frame_for_axis(axis: int) -> np.ndarray:
    """Rotation whose z column is the given link axis (URDF cylinders and capsules lie on z)."""
    z = AXES[axis]
    x = AXES[(axis + 1) % 3]
    return np.column_stack([x, np.cross(z, x), z])


def fit_box(points, margin):
    # A corner vertex can lie outside along all three axes at once.
    margin = margin / math.sqrt(3) if margin < 0 else margin
    low, high = points.min(0) - margin, points.max(0) + margin
    size = high - low
    return {"type": "box", "size": size, "xyz": (low + high) / 2, "rotation": np.eye(3)}, float(np.prod(size))


def fit_round(points, axis, capsule, margin):
    rotation = frame_for_axis(axis)
    local = points @ rotation  # coordinates in the primitive frame, z along the axis
    center2, radius = min_enclosing_circle(local[:, :2])
    radial = np.linalg.norm(local[:, :2] - center2, axis=1)
    height = local[:, 2]
    margin = margin / math.sqrt(2) if margin < 0 and not capsule else margin  # rim: radially and axially
    best = None
    for scale in np.linspace(1.0, 1.6, 25) if capsule else [1.0]:
        r = radius * scale + margin
        if capsule:
            reach = np.sqrt(np.maximum(r**2 - radial**2, 0.0))
            low, high = float(np.max(height - reach)), float(np.min(height + reach))
            # The segment runs from `low` to `high` (a point lies inside if its axial offset
            # from the segment fits within the cap at its radius).
            low, high = min(low, high), max(low, high)
            length = high - low
            volume = math.pi * r**2 * length + 4 / 3 * math.pi * r**3
        else:
            low, high = float(height.min()) - margin, float(height.max()) + margin
            length = high - low
            volume = math.pi * r**2 * length
        if best is None or volume < best[1]:
            center = rotation @ np.array([center2[0], center2[1], (low + high) / 2])
            kind = "capsule" if capsule else "cylinder"
            best = ({"type": kind, "radius": r, "length": length, "xyz": center, "rotation": rotation}, volume)
    return best


def fit_single(points, margin, round_shapes=False):
    candidates = [fit_box(points, margin)]
    for axis in range(3) if round_shapes else []:
        candidates.append(fit_round(points, axis, True, margin))
        candidates.append(fit_round(points, axis, False, margin))
    return min(candidates, key=lambda c: c[1])


def split_points(triangles, axis, cut):
    """Vertices on each side of the plane x[axis] = cut, plus where triangle edges cross it.

    A convex primitive holding a half's points holds every triangle piece on that side (to
    within the margin), so the two together cover the surface, not only its vertices.
    """
    vertices = triangles.reshape(-1, 3)
    start = triangles.reshape(-1, 3)
    end = np.roll(triangles, -1, axis=1).reshape(-1, 3)
    da, db = start[:, axis] - cut, end[:, axis] - cut
    crossing = da * db < 0
    t = da[crossing] / (da[crossing] - db[crossing])
    on_plane = start[crossing] + t[:, None] * (end[crossing] - start[crossing])
    lower = np.vstack([vertices[vertices[:, axis] <= cut], on_plane])
    upper = np.vstack([vertices[vertices[:, axis] >= cut], on_plane])
    return lower, upper


def fit_link(triangles, margin, allow_split, round_shapes):
    """Best of one primitive or two (the surface split by a plane normal to a link axis).

    A second primitive is used only where it saves SPLIT_GAIN of the volume: every
    primitive costs collision queries at every waypoint.
    """
    points = np.unique(triangles.reshape(-1, 3), axis=0)
    best_shapes, best_volume = fit_single(points, margin, round_shapes)
    best_shapes = [best_shapes]
    single_volume = best_volume
    for axis, fraction in itertools.product(range(3), np.linspace(0.2, 0.8, 13) if allow_split else []):
        lower, upper = split_points(triangles, axis, np.quantile(points[:, axis], fraction))
        if len(lower) < 4 or len(upper) < 4:
            continue
        (a, va), (b, vb) = fit_single(lower, margin, round_shapes), fit_single(upper, margin, round_shapes)
        if va + vb < min(best_volume, SPLIT_GAIN * single_volume):
            best_shapes, best_volume = [a, b], va + vb
    return best_shapes, best_volume


def outside_distance(shape, points):
    """How far each point lies outside the primitive (0 inside)."""
    local = (points - shape["xyz"]) @ shape["rotation"]
    if shape["type"] == "box":
        return np.linalg.norm(np.maximum(np.abs(local) - shape["size"] / 2, 0.0), axis=1)
    radial = np.linalg.norm(local[:, :2], axis=1)
    half = shape["length"] / 2
    if shape["type"] == "cylinder":
        return np.hypot(np.maximum(radial - shape["radius"], 0.0), np.maximum(np.abs(local[:, 2]) - half, 0.0))
    axial = np.clip(local[:, 2], -half, half)
    return np.maximum(np.hypot(radial, local[:, 2] - axial) - shape["radius"], 0.0)


def rpy_from_rotation(r):
    pitch = math.asin(-max(-1.0, min(1.0, r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def collision_element(shape, name):
    collision = ET.Element("collision", name=name)
    roll, pitch, yaw = rpy_from_rotation(shape["rotation"])
    ET.SubElement(
        collision,
        "origin",
        xyz=" ".join(f"{v:.6f}" for v in shape["xyz"]),
        rpy=" ".join(f"{v:.10f}" for v in (roll, pitch, yaw)),
    )
    geometry = ET.SubElement(collision, "geometry")
    if shape["type"] == "box":
        ET.SubElement(geometry, "box", size=" ".join(f"{v:.6f}" for v in shape["size"]))
    else:
        ET.SubElement(geometry, shape["type"], radius=f"{shape['radius']:.6f}", length=f"{shape['length']:.6f}")
    return collision


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--reference", type=Path, default=Path("../shared/fetch"))
    parser.add_argument("--out", type=Path, default=Path("python/vgc/data/fetch/fetch.urdf"))
    args = parser.parse_args()

    tree = ET.parse(args.reference / "fetch.urdf")
    root = tree.getroot()
    for link in root.findall("link"):
        for element in link.findall("visual") + link.findall("inertial"):
            link.remove(element)
        for collision in link.findall("collision"):
            mesh = collision.find("geometry/mesh")
            if mesh is None:
                continue
            link.remove(collision)
            origin = collision.find("origin")
            offset = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
            if any(float(v) != 0.0 for v in origin.get("rpy", "0 0 0").split()):
                raise SystemExit(f"{link.get('name')}: rotated mesh origins are not handled")
            mesh_file = args.reference / mesh.get("filename").removeprefix("package://")
            triangles = read_stl_triangles(mesh_file) + offset
            points = np.unique(triangles.reshape(-1, 3), axis=0)
            small = link.get("name") in CONTACT_LINKS
            margin = CONTACT_MARGIN if small else MARGIN
            shapes, volume = fit_link(triangles, margin, not small, link.get("name") in STATIC_LINKS)
            outside = np.full(len(points), np.inf)
            for index, shape in enumerate(shapes):
                outside = np.minimum(outside, outside_distance(shape, points))
                link.append(collision_element(shape, f"{link.get('name')}_{shape['type']}_{index}"))
            assert outside.max() == 0.0, link.get("name")
            hull = ", ".join(s["type"] for s in shapes)
            print(f"{link.get('name'):28s} {len(points):4d} vertices -> {hull} ({volume * 1e3:.2f} L)")
    for material in root.findall("material"):
        root.remove(material)
    root.insert(0, ET.Comment(" Generated by scripts/build_fetch_model.py from the reference Fetch description. "))
    ET.indent(tree, space="  ")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(args.out, encoding="unicode", xml_declaration=True)


if __name__ == "__main__":
    main()
