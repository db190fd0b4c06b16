"""Typed reads from parsed YAML/JSON that name the offending field in every error."""

import math

import numpy as np

from .errors import invalid


class Fields:
    """Reads values from nested mappings; `source` is the file, errors name the dotted field path."""

    def __init__(self, source):
        self.source = str(source)

    def error(self, field: str, problem: str):
        return invalid(self.source, field, problem)

    def mapping(self, value, field: str) -> dict:
        if not isinstance(value, dict):
            raise self.error(field, f"expected a mapping, got {type(value).__name__}")
        return value

    def sequence(self, value, field: str) -> list:
        if not isinstance(value, list):
            raise self.error(field, f"expected a list, got {type(value).__name__}")
        return value

    def get(self, mapping: dict, key: str, field: str, default=..., kind=None):
        """mapping[key]; a missing key without default is an error. `kind` checks the type."""
        full = f"{field}.{key}" if field else key
        if key not in mapping or mapping[key] is None:
            if default is ...:
                raise self.error(full, "missing")
            return default
        value = mapping[key]
        if kind is dict:
            return self.mapping(value, full)
        if kind is list:
            return self.sequence(value, full)
        if kind is str and (not isinstance(value, str) or not value):
            raise self.error(full, "expected a non-empty string")
        return value

    def number(self, value, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(field, f"expected a number, got {value!r}")
        if not math.isfinite(value):
            raise self.error(field, f"must be finite, got {value!r}")
        return float(value)

    def vector(self, value, field: str, length: int) -> np.ndarray:
        items = self.sequence(value, field)
        if len(items) != length:
            raise self.error(field, f"expected {length} numbers, got {len(items)}")
        return np.array([self.number(v, f"{field}[{i}]") for i, v in enumerate(items)])

    def positive_vector(self, value, field: str, length: int) -> np.ndarray:
        vector = self.vector(value, field, length)
        if np.any(vector <= 0):
            raise self.error(field, f"sizes must be positive, got {vector.tolist()}")
        return vector

    def quaternion(self, value, field: str) -> np.ndarray:
        """A unit quaternion x y z w (normalised when within 1e-3 of unit length)."""
        q = self.vector(value, field, 4)
        norm = float(np.linalg.norm(q))
        if norm < 1e-9:
            raise self.error(field, "zero quaternion")
        if abs(norm - 1.0) > 1e-3:
            raise self.error(field, f"quaternion x y z w must have unit length, got norm {norm:.6g}")
        return q / norm
