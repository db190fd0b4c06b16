"""Box-box signed distances against an independent exact solve: the bounded least-squares problem
min |Ra u + ta - Rb v - tb| over the boxes' local coordinates u, v (scipy's BVLS)."""

import numpy as np
import pytest
from scipy.optimize import lsq_linear
from scipy.spatial.transform import Rotation
from vgc import _core

TURNS = [np.eye(3)] + [Rotation.from_euler(axis, 45, degrees=True).as_matrix() for axis in "xyz"]


def box(half, rotation, translation):
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, translation
    return _core.Primitive(_core.Shape.box(*(2 * half)), pose)


def exact_distance(half_a, rotation_a, half_b, rotation_b, translation_b):
    system = np.hstack([rotation_a, -rotation_b])
    bounds = (np.r_[-half_a, -half_b], np.r_[half_a, half_b])
    solution = lsq_linear(system, translation_b, bounds=bounds, method="bvls", tol=1e-14)
    return np.linalg.norm(system @ solution.x - translation_b)


@pytest.mark.parametrize("aligned", [False, True])
def test_disjoint_boxes_are_measured_exactly(aligned):
    # Aligned: axis-aligned or 45-degree boxes at centimetre offsets, where FCL's GJK overestimated.
    rng = np.random.default_rng(3)
    measured = 0
    for _ in range(600):
        if aligned:
            half_a, half_b = rng.choice([0.02, 0.05, 0.1], 3), rng.choice([0.02, 0.05, 0.1], 3)
            rotation_a, rotation_b = TURNS[rng.integers(4)], TURNS[rng.integers(4)]
            translation = np.round(rng.uniform(-0.3, 0.3, 3), 2)
        else:
            half_a, half_b = rng.uniform(0.01, 0.15, 3), rng.uniform(0.01, 0.15, 3)
            rotation_a, rotation_b = Rotation.random(2, random_state=rng.integers(2**31)).as_matrix()
            translation = rng.uniform(-0.4, 0.4, 3)
        distance, point_a, point_b = _core.primitiveSignedDistance(
            box(half_a, rotation_a, np.zeros(3)), box(half_b, rotation_b, translation)
        )
        if distance <= 0.0:
            continue
        measured += 1
        assert distance == pytest.approx(exact_distance(half_a, rotation_a, half_b, rotation_b, translation), abs=1e-9)
        assert np.linalg.norm(point_a - point_b) == pytest.approx(distance, abs=1e-12)
    assert measured > 300
