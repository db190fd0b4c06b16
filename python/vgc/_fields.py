"""Typed reads from parsed YAML/JSON that name the offending field in every error."""

import dataclasses
import math
import os
import reprlib
import tempfile
from pathlib import Path

import numpy as np

from ._core import kMaxExtent
from .errors import invalid

_BRIEF = reprlib.Repr()
_BRIEF.maxlevel, _BRIEF.maxlist, _BRIEF.maxdict, _BRIEF.maxstring, _BRIEF.maxother = 2, 4, 4, 40, 40


def brief(value) -> str:
    """A short repr for error messages: YAML aliases can make a small file a huge (or recursive) value."""
    try:
        return _BRIEF.repr(value)
    except ValueError:  # an integer beyond Python's limit on digits to print
        return f"a {type(value).__name__} too large to print"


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

    def text(self, value, field: str) -> str:
        """A string, possibly empty; None (a missing value) reads as empty."""
        if value is None:
            return ""
        if not isinstance(value, str):
            raise self.error(field, f"expected a string, got {brief(value)}")
        return value

    def number(self, value, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(field, f"expected a number, got {brief(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise self.error(field, "must be finite, got an integer too large for a float") from None
        if not math.isfinite(number):
            raise self.error(field, f"must be finite, got {value!r}")
        return number

    def joint_value(self, value, field: str) -> float:
        """A joint position (rad or m): a number within kMaxExtent, as the C++ core requires."""
        number = self.number(value, field)
        if abs(number) > kMaxExtent:
            raise self.error(field, f"must lie within +-{kMaxExtent:g}, got {number:g}")
        return number

    def vector(self, value, field: str, length: int) -> np.ndarray:
        items = self.sequence(value, field)
        if len(items) != length:
            raise self.error(field, f"expected {length} numbers, got {len(items)}")
        return np.array([self.number(v, f"{field}[{i}]") for i, v in enumerate(items)])

    def positive_vector(self, value, field: str, length: int) -> np.ndarray:
        vector = self.vector(value, field, length)
        if np.any(vector <= 0) or np.any(vector > kMaxExtent):
            raise self.error(field, f"sizes must be positive and at most {kMaxExtent:g} m, got {vector.tolist()}")
        return vector

    def position(self, value, field: str) -> np.ndarray:
        """x y z (m), each within kMaxExtent of the origin."""
        return self.bounded(self.vector(value, field, 3), field)

    def bounded(self, position: np.ndarray, field: str, origin: str = "the origin") -> np.ndarray:
        """`position`, unless a coordinate lies farther than kMaxExtent from `origin`."""
        if np.any(np.abs(position) > kMaxExtent):
            raise self.error(field, f"must lie within {kMaxExtent:g} m of {origin}, got {position.tolist()}")
        return position

    def quaternion(self, value, field: str) -> np.ndarray:
        """A unit quaternion x y z w (normalised when within 1e-3 of unit length)."""
        q = self.vector(value, field, 4)
        norm = float(np.linalg.norm(q))
        if norm < 1e-9:
            raise self.error(field, "zero quaternion")
        if abs(norm - 1.0) > 1e-3:
            raise self.error(field, f"quaternion x y z w must have unit length, got norm {norm:.6g}")
        return q / norm


def real_vector(value, length: int, source: str, field: str) -> np.ndarray:
    """`value` (a sequence or an array) as `length` finite floats, or InvalidInputError naming `field`
    (complex, text or object values are no real numbers)."""
    try:
        vector = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        raise invalid(source, field, f"expected {length} numbers, got {brief(value)}") from None
    # numpy reads a bool among numbers as 0 or 1: the values themselves say whether one is there.
    has_bool = vector.ndim == 1 and any(np.asarray(v).dtype.kind == "b" for v in np.asarray(value, dtype=object))
    if vector.dtype.kind not in "iuf" or vector.shape != (length,) or has_bool:
        raise invalid(source, field, f"expected {length} real numbers, got {brief(value)}")
    vector = vector.astype(float)
    if not np.all(np.isfinite(vector)):
        raise invalid(source, field, f"must be finite, got {brief(vector.tolist())}")
    return vector


def as_path(value, source: str, field: str) -> Path:
    """`value` as a file system path; InvalidInputError naming `field` for anything else."""
    if not isinstance(value, (str, os.PathLike)):
        raise invalid(source, field, f"expected a path (str or os.PathLike), got {type(value).__name__}")
    return Path(value)


def unwritable(target: Path) -> str:
    """Why `target` cannot be written: a file there, or one made in its nearest folder that exists
    (itself, for a folder), where its own folders would be made; "" where it can. Probed by opening
    the file to append, or by making a temporary one, so nothing changes."""
    target = target.absolute()
    try:
        if target.exists() and not target.is_dir():  # a file, or a device such as /dev/null
            open(target, "ab").close()
            return ""
        nearest = next(folder for folder in (target, *target.parents) if folder.exists())
        if not nearest.is_dir():
            return f"{nearest} is a file, not a folder"
        tempfile.TemporaryFile(dir=nearest).close()
    except OSError as error:
        return f"not writable ({error.strerror})"
    return ""


def is_number(value) -> bool:
    """A real number (numpy's included), not a bool; NaN and infinities included."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def fits_type(value, kind) -> bool:
    """Whether `value` is of the annotated type `kind` (finite where a float: an int too large for
    one is not)."""
    if kind is float:
        try:
            return is_number(value) and math.isfinite(value)
        except OverflowError:
            return False
    if kind is int:
        return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if kind is bool:
        return isinstance(value, (bool, np.bool_))
    if kind == float | None:
        return value is None or fits_type(value, float)
    if kind == tuple[float, float]:
        return isinstance(value, (tuple, list)) and len(value) == 2 and all(fits_type(v, float) for v in value)
    return isinstance(value, kind)


def checked_fields(options, source: str):
    """The dataclass `options` with numpy scalars made Python numbers (so that they compute and print
    as Python's do); raises InvalidInputError naming the first field whose value is not of its
    annotated type: a bool is no number, and a string no bool."""
    plain = {}
    for spec in dataclasses.fields(options):
        value = getattr(options, spec.name)
        if not fits_type(value, spec.type):
            name = spec.type.__name__ if isinstance(spec.type, type) else str(spec.type)
            raise invalid(source, spec.name, f"expected {name}, got {brief(value)}")
        if isinstance(value, np.generic):
            plain[spec.name] = value.item()
        elif isinstance(value, (tuple, list)):
            plain[spec.name] = tuple(v.item() if isinstance(v, np.generic) else v for v in value)
    return dataclasses.replace(options, **plain)
