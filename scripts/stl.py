"""Minimal STL reader (binary and ASCII) returning the triangles as an (n, 3, 3) array."""

from pathlib import Path

import numpy as np


def read_stl_triangles(path: Path) -> np.ndarray:
    data = Path(path).read_bytes()
    if len(data) >= 84:
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if 84 + 50 * count == len(data):
            record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
            triangles = np.frombuffer(data, dtype=record, count=count, offset=84)
            return triangles["vertices"].astype(float)
    text = data.decode("ascii", errors="replace").split()
    vertices = [text[i + 1 : i + 4] for i, word in enumerate(text) if word == "vertex"]
    if not vertices or len(vertices) % 3:
        raise ValueError(f"{path}: no vertices found")
    return np.array(vertices, dtype=float).reshape(-1, 3, 3)
