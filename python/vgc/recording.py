"""Rerun recordings of a grasp plan: the scene, every grasp and TrajOpt attempt, the commitment state, the answer.

Open a recording with `rerun plan.rrd`. Two timelines: `iteration` (the algorithm's steps) and `motion`
(the final trajectory played back in seconds).
"""

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from . import _core
from ._fields import as_path, unwritable
from .errors import invalid

OBJECT_COLOUR = (160, 160, 160)
TARGET_COLOUR = (255, 140, 0)
START_COLOUR = (110, 130, 190, 90)  # faint, so the moving robot stands out against it
MOTION_COLOUR = (70, 110, 220)
SUCCESS_COLOUR = (40, 200, 80)
FAILURE_COLOUR = (220, 50, 50)
CANDIDATE_COLOUR = (240, 200, 0)
COMMITTED_COLOUR = (60, 140, 255)
WAYPOINT_SECONDS = 0.1
FRAMES_PER_WAYPOINT = 5  # interpolated frames per segment, so the playback is smooth
GRASP_AXIS_LENGTH = 0.08

BLUEPRINT = rrb.Blueprint(
    rrb.Horizontal(
        rrb.Spatial3DView(name="plan", origin="/", contents=["+ /**", "- /state/**", "- /cost/**", "- /log"]),
        rrb.Vertical(
            rrb.TimeSeriesView(name="commitment state", origin="/state"),
            rrb.TimeSeriesView(name="cost", origin="/cost"),
            rrb.TextLogView(name="log", origin="/log"),
        ),
        column_shares=[3, 2],
    ),
    rrb.TimePanel(timeline="iteration"),
)


def _part(name: str) -> str:
    """An id or link name as one entity-path part (ids may hold '/' or spaces)."""
    return rr.escape_entity_path_part(name)


def _transform(pose) -> rr.Transform3D:
    pose = np.asarray(pose)
    return rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3])


def _shape(shape, colour, fill_mode):
    """The rerun archetype of a vgc shape centred at its entity's origin."""
    style = {"colors": [colour], "fill_mode": fill_mode}
    if shape.type == _core.ShapeType.Box:
        return rr.Boxes3D(half_sizes=[np.asarray(shape.box_size) / 2], **style)
    if shape.type == _core.ShapeType.Sphere:
        return rr.Ellipsoids3D(half_sizes=[[shape.radius] * 3], **style)
    if shape.type == _core.ShapeType.Cylinder:
        return rr.Cylinders3D(lengths=[shape.length], radii=[shape.radius], **style)
    # A rerun capsule starts at its origin and runs along +z; vgc's is centred.
    return rr.Capsules3D(
        lengths=[shape.length], radii=[shape.radius], translations=[[0, 0, -shape.length / 2]], **style
    )


def _interpolate(trajectory, frames_per_waypoint):
    """Waypoint coordinates (waypoint i at i) and the joint values linearly interpolated there."""
    s = np.arange((len(trajectory) - 1) * frames_per_waypoint + 1) / frames_per_waypoint
    waypoints = np.arange(len(trajectory))
    return s, np.column_stack([np.interp(s, waypoints, column) for column in trajectory.T])


def _describe(parameters) -> str:
    return " ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in parameters.items())


class Recording:
    """A plan's story in a .rrd file: the scene, every grasp and TrajOpt result, the commitment state, the answer."""

    ee_link = "gripper_link"

    def __init__(self, path, scene):
        self.scene = scene
        self._group = np.asarray(scene.robot.group(scene.group))
        self._links = [i for i, link in enumerate(scene.robot.links) if link.collision]
        self._last_iteration = -1
        self._path = as_path(path, "Recording", "path")
        # Checked now, though made at the first entry: a bad path fails before any planning.
        problem = "is a folder, not a file" if self._path.is_dir() else unwritable(self._path)
        if problem:
            raise invalid("Recording", "path", f"cannot write {self._path}: {problem}")
        self._target = scene.target
        self._stream = None  # opened by the first entry (_rec)

    @property
    def _rec(self) -> rr.RecordingStream:
        """The file's stream, opened (with the scene) at the first entry: a plan refused as bad input,
        before any, writes no file and leaves an earlier one there as it was."""
        if self._stream is None:
            try:
                self._path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise invalid("Recording", "path", f"cannot make {self._path.parent} ({error.strerror})") from None
            # A stream of its own rather than the global one, so plans in several threads record side by side.
            stream = rr.RecordingStream("vgc")
            # Wall-clock log_time would be a third timeline on which the motion robot has no pose.
            stream.set_log_time_enabled(False)
            try:
                stream.save(self._path, default_blueprint=BLUEPRINT)
            except RuntimeError as error:  # rerun's file sink: a full disk, a device that takes no data
                raise invalid("Recording", "path", f"cannot write {self._path} ({error})") from None
            self._stream = stream
            stream.send_recording_name(self.scene.name)
            stream.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            self._log_objects()
            self._log_robot_geometry("world/robot", START_COLOUR, rr.components.FillMode.MajorWireframe, static=True)
            poses = _core.linkPoses(self.scene.robot, self.scene.start)
            for i in self._links:
                stream.log(self._link_path("world/robot", i), _transform(poses[i]), static=True)
        return self._stream

    def log_target(self, target: str | None) -> None:
        """Draws the object with id `target` in orange, the others grey (plan() names the target it
        plans for, which may not be the scene's own)."""
        self._target = target
        if self._stream is not None:
            self._log_objects()

    def _log_objects(self) -> None:
        for obj in self.scene.objects:
            colour = TARGET_COLOUR if obj.id == self._target else OBJECT_COLOUR
            shape = _shape(obj.shape(), colour, rr.components.FillMode.Solid)
            self._rec.log(f"world/objects/{_part(obj.id)}", _transform(obj.pose), shape, static=True)

    def log_grasp(self, iteration: int, grasp) -> None:
        """The grasp pose as axes at grasps/<iteration>, its parameters as values there and as a log line."""
        self._at(iteration)
        values = rr.AnyValues(**{"target": grasp.target, **grasp.parameters})
        self._rec.log(f"grasps/{iteration}", _transform(grasp.pose), rr.TransformAxes3D(GRASP_AXIS_LENGTH), values)
        self._log_text(f"iteration {iteration}: grasp on {grasp.target}: {_describe(grasp.parameters)}")

    def log_attempt(
        self, iteration: int, kind: str, trajectory, success: bool, cost: float, committed_count: int | None = None
    ) -> None:
        """A TrajOpt result ("outer", "refinement" or "refinement_afresh") as a gripper path at
        attempts/<iteration>/<kind>; `committed_count`: the committed waypoints it starts from."""
        self._at(iteration)
        verdict = "success" if success else "failure"
        label = f"{kind} {iteration}: {verdict}, cost {cost:.4g}"
        colour = SUCCESS_COLOUR if success else FAILURE_COLOUR
        self._log_path(f"attempts/{iteration}/{_part(kind)}", trajectory, colour, 0.004, label)
        self._rec.log(f"cost/{_part(kind)}", rr.Scalars(cost))
        committed = "" if committed_count is None else f", from {committed_count} committed waypoints"
        self._log_text(label + committed, level="INFO" if success else "WARN")

    def log_state(
        self, iteration: int, mu: float, horizon: int, successes: int, success_threshold: int, committed
    ) -> None:
        """The commitment state as scalars under state/, and the committed waypoints' gripper path at
        committed (`committed`: the start, then the waypoints committed)."""
        self._at(iteration)
        committed = np.asarray(committed, dtype=float).reshape(-1, len(self._group))
        for name, value in (("mu", mu), ("N", horizon), ("s", successes), ("s_thres", success_threshold)):
            self._rec.log(f"state/{name}", rr.Scalars(float(value)))
        self._rec.log("state/committed", rr.Scalars(float(len(committed) - 1)))  # row 0 is the start
        positions = self._gripper_positions(committed)
        self._rec.log(
            "committed",
            rr.LineStrips3D([positions], colors=[COMMITTED_COLOUR], radii=0.006),
            rr.Points3D(positions, colors=[COMMITTED_COLOUR], radii=0.01),
        )

    def log_candidate(self, iteration: int, trajectory, cost: float) -> None:
        """A new best trajectory, at candidate (it replaces the last one there)."""
        self._at(iteration)
        self._log_path("candidate", trajectory, CANDIDATE_COLOUR, 0.005, f"candidate {iteration}: cost {cost:.4g}")
        self._rec.log("cost/candidate", rr.Scalars(cost))

    def log_result(self, trajectory, success: bool, cost: float, grasp=None) -> None:
        """The answer, after the last iteration, and the robot moving along it on the motion timeline."""
        trajectory = np.asarray(trajectory, dtype=float)
        self._at(self._last_iteration + 1)
        # The path and grasp start the motion timeline too, so they are seen while it plays.
        self._rec.set_time("motion", duration=0.0)
        verdict = "success" if success else "failure"
        label = f"result: {verdict}, cost {cost:.4g}"
        self._log_path("result/path", trajectory, SUCCESS_COLOUR if success else FAILURE_COLOUR, 0.008, label)
        if grasp is not None:
            self._rec.log("result/grasp", _transform(grasp.pose), rr.TransformAxes3D(GRASP_AXIS_LENGTH))
        self._log_text(label, level="INFO" if success else "WARN")
        if len(trajectory):  # a failed plan has no waypoints, so nothing moves
            self._log_motion(trajectory)

    def close(self) -> None:
        """Flush and close the file (none where nothing was logged)."""
        if self._stream is None:
            return
        try:
            self._rec.flush()
        except RuntimeError as error:
            raise invalid("Recording", "path", f"cannot write {self._path} ({error})") from None
        finally:
            self._rec.disconnect()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _at(self, iteration: int) -> None:
        # Time is per thread and per stream in rerun: reset it so no earlier call's time leaks into this one.
        self._rec.reset_time()
        self._rec.set_time("iteration", sequence=iteration)
        self._last_iteration = max(self._last_iteration, iteration)

    def _log_text(self, text: str, level: str = "INFO") -> None:
        self._rec.log("log", rr.TextLog(text, level=level))

    def _log_path(self, entity: str, trajectory, colour, radius: float, label: str) -> None:
        positions = self._gripper_positions(trajectory)
        self._rec.log(entity, rr.LineStrips3D([positions], colors=[colour], radii=radius, labels=[label]))

    def _gripper_positions(self, trajectory) -> np.ndarray:
        ee = self.scene.robot.linkIndex(self.ee_link)
        return np.array([_core.linkPose(self.scene.robot, q, ee)[:3, 3] for q in self._full(trajectory)]).reshape(-1, 3)

    def _full(self, trajectory) -> np.ndarray:
        """Full configurations of group trajectory rows; the other joints stay at the start."""
        trajectory = np.asarray(trajectory, dtype=float).reshape(-1, len(self._group))
        full = np.tile(self.scene.start, (len(trajectory), 1))
        full[:, self._group] = trajectory
        return full

    def _link_path(self, prefix: str, link: int) -> str:
        return f"{prefix}/{_part(self.scene.robot.links[link].name)}"

    def _log_robot_geometry(self, prefix: str, colour, fill_mode, static: bool) -> None:
        """Each collision primitive at <prefix>/<link>/<k>, placed in its link's frame."""
        for i in self._links:
            for k, primitive in enumerate(self.scene.robot.links[i].collision):
                archetype = _shape(primitive.shape, colour, fill_mode)
                self._rec.log(f"{self._link_path(prefix, i)}/{k}", _transform(primitive.pose), archetype, static=static)

    def _log_motion(self, trajectory) -> None:
        # Not static: on the iteration timeline the moving robot has no link poses and must not be drawn.
        self._rec.reset_time()
        self._rec.set_time("motion", duration=0.0)
        self._log_robot_geometry("motion/robot", MOTION_COLOUR, rr.components.FillMode.Solid, static=False)
        s, frames = _interpolate(trajectory, FRAMES_PER_WAYPOINT)
        poses = np.array([_core.linkPoses(self.scene.robot, q) for q in self._full(frames)])
        # Whole nanoseconds (rerun's unit): float seconds would be truncated, 0.46 s to 459999999 ns.
        times = rr.TimeColumn("motion", duration=np.rint(s * WAYPOINT_SECONDS * 1e9).astype("timedelta64[ns]"))
        for i in self._links:
            columns = rr.Transform3D.columns(translation=poses[:, i, :3, 3], mat3x3=poses[:, i, :3, :3])
            self._rec.send_columns(self._link_path("motion/robot", i), indexes=[times], columns=columns)
