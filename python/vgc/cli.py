"""The `vgc` command line. Errors print one line naming the file and field, and exit with status 2."""

import argparse
import json
import sys

from .errors import VgcError
from .scene_io import builtin_scene_names, load_scene


def _scene_info(args) -> int:
    scene = load_scene(args.scene, args.request)
    info = {**scene.to_dict(), **scene.start_report()}
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(
        f"scene {info['name']} ({info['source']}): robot {info['robot']}, "
        f"group {info['group']}, target {info['target']}"
    )
    for obj in info["objects"]:
        position = ", ".join(f"{v:.3f}" for v in obj["pose"]["position"])
        quaternion = ", ".join(f"{v:.3f}" for v in obj["pose"]["quaternion_xyzw"])
        dims = ", ".join(f"{v:.3f}" for v in obj["dimensions"])
        print(f"  {obj['id']:<16} {obj['type']:<8} [{dims}] at ({position}) quaternion_xyzw ({quaternion})")
    pair = " vs ".join(info["closest_pair"]) if info["closest_pair"] else "none within cutoff"
    print(f"start_valid: {info['start_valid']}  min clearance: {info['min_clearance']:.4f} m ({pair})")
    return 0


def _scenes(args) -> int:
    for name in builtin_scene_names():
        print(name)
    return 0


def parser() -> argparse.ArgumentParser:
    root = argparse.ArgumentParser(prog="vgc", description="Grasp-aware trajectory optimisation.")
    commands = root.add_subparsers(dest="command", required=True)
    scene = commands.add_parser("scene", help="inspect scenes").add_subparsers(dest="scene_command", required=True)
    info = scene.add_parser("info", help="print a scene as loaded and the start's clearance")
    info.add_argument("scene", help="a vgc scene file, a MoveIt PlanningScene YAML or a built-in scene name")
    info.add_argument("--request", help="a MotionPlanRequest YAML giving the start state")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(run=_scene_info)
    scenes = commands.add_parser("scenes", help="list the built-in scenes")
    scenes.set_defaults(run=_scenes)
    return root


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except VgcError as error:
        print(f"vgc: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
