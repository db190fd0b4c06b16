"""vgc: grasp-aware trajectory optimisation (variable grasp pose and commitment)."""

from .errors import InvalidInputError, VgcError
from .planner import PlannerOptions, plan, planner_options
from .robot import load_fetch, load_robot
from .scene import Scene, SceneObject
from .scene_io import PlanRequest, builtin_scene_names, load_request, load_scene
from .solvers import PlanResult, joint_goal, solve

__version__ = "0.1.0"

__all__ = [
    "InvalidInputError",
    "PlanRequest",
    "PlanResult",
    "PlannerOptions",
    "Scene",
    "SceneObject",
    "VgcError",
    "builtin_scene_names",
    "joint_goal",
    "load_fetch",
    "load_request",
    "load_robot",
    "load_scene",
    "plan",
    "planner_options",
    "solve",
]
