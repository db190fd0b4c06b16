"""Recordings are read back with rerun's own RRD reader and checked against what was logged."""

import threading
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
import vgc
from vgc import _core
from vgc.recording import FRAMES_PER_WAYPOINT, WAYPOINT_SECONDS, Recording


@dataclass
class Grasp:
    target: str
    pose: np.ndarray
    parameters: dict = field(default_factory=dict)


@pytest.fixture(scope="module")
def scene():
    return vgc.load_scene("box_table")


def endpoints(scene):
    """The start's group values and another configuration within the limits."""
    group = scene.robot.group(scene.group)
    start = scene.start[group]
    goal = np.clip(start + 0.3, scene.robot.lowerLimits()[group], scene.robot.upperLimits()[group])
    full = scene.start.copy()
    full[group] = goal
    assert scene.robot.withinLimits(full)
    return start, goal


def read(path) -> dict:
    """Entity path -> column name -> values, over all the recording's chunks; durations in nanoseconds."""
    columns = defaultdict(lambda: defaultdict(list))
    for chunk in rr.chunk.RrdReader(path).stream():
        batch = chunk.to_record_batch()
        for name, values in zip(batch.schema.names, batch.columns, strict=True):
            if pa.types.is_duration(values.type):
                values = values.cast(pa.int64())
            columns[chunk.entity_path][name] += values.to_pylist()
    return columns


def series(columns, entity, timeline="iteration") -> list:
    """(time, scalar) pairs of a Scalars entity, in time order."""
    rows = columns[entity]
    return sorted((t, v[0]) for t, v in zip(rows[timeline], rows["Scalars:scalars"], strict=True))


def record(path, scene, mus, horizons, waypoints=7):
    start, goal = endpoints(scene)
    trajectory = np.linspace(start, goal, waypoints)
    gripper = scene.robot.linkIndex(Recording.ee_link)
    grasp = Grasp(scene.target, _core.linkPose(scene.robot, scene.start, gripper), {"face": "+x", "theta": 0.5})
    with Recording(path, scene) as recording:
        for i, (mu, horizon) in enumerate(zip(mus, horizons, strict=True)):
            recording.log_grasp(i, grasp)
            recording.log_attempt(i, "outer", trajectory, success=i % 2 == 0, cost=1.0 + i, committed_count=i)
            recording.log_attempt(i, "refinement", trajectory, success=True, cost=0.5 + i)
            recording.log_candidate(i, trajectory, cost=0.5 + i)
            recording.log_state(i, mu, horizon, successes=i, success_threshold=3, committed=trajectory[: i + 1])
        recording.log_result(trajectory, success=True, cost=0.5, grasp=grasp)
    return goal


def test_recording_reads_back(scene, tmp_path):
    mus, horizons = [0.1, 0.05, 0.025], [20, 18, 16]
    path = tmp_path / "plans" / "box_table.rrd"
    goal = record(path, scene, mus, horizons)
    columns = read(path)

    for entity in (
        "/world/objects/box_target",
        "/world/objects/table",
        "/world/robot/gripper_link/0",
        "/grasps/0",
        "/grasps/2",
        "/attempts/0/outer",
        "/attempts/2/refinement",
        "/committed",
        "/candidate",
        "/result/path",
        "/result/grasp",
    ):
        assert entity in columns, entity
    target, table = (columns[f"/world/objects/{i}"]["Boxes3D:colors"] for i in ("box_target", "table"))
    assert target != table

    assert series(columns, "/state/mu") == list(enumerate(mus))
    assert series(columns, "/state/N") == list(enumerate(map(float, horizons)))
    assert series(columns, "/state/committed") == [(0, 0.0), (1, 1.0), (2, 2.0)]
    assert series(columns, "/cost/outer") == [(0, 1.0), (1, 2.0), (2, 3.0)]

    # The motion: 6 segments of FRAMES_PER_WAYPOINT frames plus the last, ending at the goal's gripper pose.
    motion = columns["/motion/robot/gripper_link"]
    frames = 6 * FRAMES_PER_WAYPOINT + 1
    step = round(WAYPOINT_SECONDS / FRAMES_PER_WAYPOINT * 1e9)
    assert sorted(motion["motion"]) == [k * step for k in range(frames)]
    assert "iteration" not in motion
    full = scene.start.copy()
    full[scene.robot.group(scene.group)] = goal
    end = _core.linkPose(scene.robot, full, scene.robot.linkIndex("gripper_link"))
    last = motion["motion"].index(max(motion["motion"]))
    np.testing.assert_allclose(motion["Transform3D:translation"][last][0], end[:3, 3], atol=1e-6)


def test_recordings_in_threads_stay_apart(scene, tmp_path):
    """Two plans recording at once in one process each get a file of their own content."""
    paths = [tmp_path / f"plan{k}.rrd" for k in range(2)]
    threads = [
        threading.Thread(target=record, args=(path, scene, [0.1 * (k + 1)] * 2, [10 + k] * 2))
        for k, path in enumerate(paths)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for k, path in enumerate(paths):
        assert series(read(path), "/state/N") == [(0, 10.0 + k), (1, 10.0 + k)]


def test_failed_plan_has_no_motion(scene, tmp_path):
    path = tmp_path / "failed.rrd"
    with Recording(path, scene) as recording:
        recording.log_result(np.zeros((0, len(scene.robot.group(scene.group)))), success=False, cost=0.0)
    columns = read(path)
    assert "/result/path" in columns
    assert not [entity for entity in columns if entity.startswith("/motion")]


def test_a_path_no_recording_can_be_written_at_is_refused_at_once(scene, tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    for path in (tmp_path, a_file / "plan.rrd", 42):
        with pytest.raises(vgc.InvalidInputError) as error:
            Recording(path, scene)
        assert (error.value.source, error.value.field) == ("Recording", "path")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"] and a_file.read_text() == ""
