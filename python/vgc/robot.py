"""Robot models: the shipped Fetch and any URDF (+ optional SRDF) with primitive collision shapes."""

from functools import cache
from importlib import resources
from pathlib import Path

from . import _core
from ._fields import as_path
from .errors import invalid

RobotModel = _core.RobotModel

FETCH_DIR = Path(str(resources.files("vgc") / "data" / "fetch"))
BUILTIN_ROBOTS = {"fetch": (FETCH_DIR / "fetch.urdf", FETCH_DIR / "fetch.srdf")}


def load_fetch() -> RobotModel:
    """The Fetch model shipped with vgc (primitive collision shapes enclosing the reference meshes)."""
    return robot_by_name("fetch")


def load_robot(urdf_path, srdf_path=None) -> RobotModel:
    """A robot from a URDF file and an optional SRDF file (groups, named states, allowed collisions)."""
    as_path(urdf_path, "load_robot", "urdf_path")  # required; the SRDF is optional
    for path, field in ((urdf_path, "urdf"), (srdf_path, "srdf")):
        if path is not None and not as_path(path, "load_robot", f"{field}_path").is_file():
            raise invalid(path, field, "not a regular file" if Path(path).exists() else "no such file")
    return RobotModel.fromFiles(str(urdf_path), "" if srdf_path is None else str(srdf_path))


@cache
def robot_by_name(name: str, source: str = "robot") -> RobotModel:
    """A built-in robot by name, loaded once."""
    if name not in BUILTIN_ROBOTS:
        raise invalid(source, "robot", f"unknown robot '{name}' (built-in: {', '.join(BUILTIN_ROBOTS)})")
    return load_robot(*BUILTIN_ROBOTS[name])
