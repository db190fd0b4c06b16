"""Draws docs/grasps.png from the sampler itself: the (theta, s) side view of a box face and the
alpha top view of a cylinder. Needs matplotlib (`pip install matplotlib`)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import vgc  # noqa: E402
from vgc.grasps import FETCH_GRIPPER_LINKS, GraspSampler, Gripper  # noqa: E402
from vgc.scene import Scene, SceneObject  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "grasps.png"


def scene_with(robot, kind, dimensions):
    target = SceneObject("target", kind, dimensions, np.array([0.8, 0.0, 0.8]), np.array([0.0, 0.0, 0.0, 1.0]))
    return Scene("figure", robot, "fetch", robot.defaultConfiguration(), "arm_with_torso", [target], "target")


def side_view(ax, sampler, gripper):
    """Plane (n, u): n = the front face's outward normal (towards the robot, drawn to the left)."""
    obj = sampler.object
    depth, height = obj.dimensions[0], obj.dimensions[2]
    ax.add_patch(plt.Rectangle((-depth / 2, -height / 2), depth, height, color="0.8", label="object"))
    for theta, colour in ((0.0, "tab:red"), (np.pi / 4, "tab:green"), (np.pi / 2, "tab:blue")):
        low, high = sampler.s_range("front", theta)
        ends = [sampler.grasp("front", theta, s).pose[:3, 3] - obj.pose[:3, 3] for s in (low, high)]
        # Base x points away from the robot, so the side view's horizontal axis is -x.
        ax.plot([-e[0] for e in ends], [e[2] for e in ends], color="purple", lw=3)
        pose = sampler.grasp("front", theta, 0.5 * (low + high)).pose
        centre = pose[:3, 3] - obj.pose[:3, 3]
        approach = pose[:3, 0]
        ax.plot(-centre[0], centre[2], "o", color=colour)
        ax.annotate(
            "",
            xy=(-centre[0], centre[2]),
            xytext=(-(centre[0] - 0.07 * approach[0]), centre[2] - 0.07 * approach[2]),
            arrowprops={"arrowstyle": "->", "color": colour},
        )
        back = centre - gripper.palm_depth * approach
        ax.plot([-back[0], -centre[0] - 0.03 * approach[0]], [back[2], centre[2] + 0.03 * approach[2]], color=colour)
        ax.text(
            -centre[0] + 0.07 * approach[0] * 1.2, centre[2] - 0.07 * approach[2] * 1.2, f"{np.degrees(theta):.0f}°"
        )
    ax.set_title("side view of a face: theta, and s along its chord (purple)", fontsize=11)
    ax.set_xlabel("towards the robot (m)")
    ax.set_ylabel("up (m)")
    ax.set_aspect("equal")
    ax.set_xlim(-0.12, 0.18)
    ax.set_ylim(-0.1, 0.16)


def top_view(ax, sampler):
    obj = sampler.object
    radius = obj.dimensions[1]
    ax.add_patch(plt.Circle((0, 0), radius, color="0.8"))
    for alpha in np.linspace(-sampler.options.alpha_range, sampler.options.alpha_range, 7):
        pose = sampler.grasp("round", 0.0, 0.0, alpha).pose
        centre = pose[:3, 3] - obj.pose[:3, 3]
        approach, closing = pose[:3, 0], pose[:3, 1]
        tail = centre - 0.08 * approach
        ax.annotate("", xy=(-centre[0], centre[1]), xytext=(-tail[0], tail[1]), arrowprops={"arrowstyle": "->"})
        for side in (-1, 1):
            pad = centre + side * 0.5 * sampler.gripper.opening * closing
            ax.plot(
                [-(pad[0] - 0.03 * approach[0]), -(pad[0] + 0.03 * approach[0])],
                [pad[1] - 0.03 * approach[1], pad[1] + 0.03 * approach[1]],
                color="tab:orange",
            )
        ax.text(-tail[0] * 1.15, tail[1] * 1.15, f"{np.degrees(alpha):.0f}°", ha="center", fontsize=8)
    ax.set_title("top view of a cylinder: azimuth alpha (pads orange)")
    ax.set_xlabel("towards the robot (m)")
    ax.set_ylabel("left (m)")
    ax.set_aspect("equal")
    ax.set_xlim(-0.14, 0.14)
    ax.set_ylim(-0.14, 0.14)


def main() -> int:
    robot = vgc.load_fetch()
    gripper = Gripper.from_robot(robot, *FETCH_GRIPPER_LINKS)
    figure, (left, right) = plt.subplots(1, 2, figsize=(12, 5))
    side_view(left, GraspSampler(scene_with(robot, "box", (0.06, 0.06, 0.15)), "target", gripper), gripper)
    top_view(right, GraspSampler(scene_with(robot, "cylinder", (0.12, 0.03)), "target", gripper))
    figure.tight_layout()
    figure.savefig(OUT, dpi=110)
    print(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
