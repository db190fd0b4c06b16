"""Sweeps (local and Dask give the same trials; an interrupted sweep resumes), reports recomputed
from the trial files, scene sets and the randomised scene generator."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import vgc
from vgc.bench import TRIALS_FILE, load_records, make_trials, run_sweep, scene_set
from vgc.generate import generate_scenes
from vgc.planner import plan
from vgc.report import bootstrap_interval, summarize, wilson_interval, write_report
from vgc.scene_io import SCENES_DIR

TIMING = {"planning_time_s", "solve_time_s", "host"}


def comparable(record):
    """A trial record without what depends on where and how fast it ran."""
    if isinstance(record, dict):
        return {k: comparable(v) for k, v in record.items() if k not in TIMING}
    if isinstance(record, list):
        return [comparable(v) for v in record]
    return record


def tiny_sweep():
    return make_trials(scene_set("cylinder_2"), ["fixed_goal", "vg_single"], trials=2, time_limit=30.0)


def test_local_and_dask_sweeps_give_identical_trials(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    local = run_sweep(tiny_sweep(), tmp_path / "local", workers=2, progress=False)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = run_sweep(tiny_sweep(), tmp_path / "dask", scheduler=client, progress=False)
    key = lambda r: (r["label"], r["method"], r["trial"])  # noqa: E731
    assert len(local) == len(remote) == 4
    assert [comparable(r) for r in sorted(local, key=key)] == [comparable(r) for r in sorted(remote, key=key)]
    assert {r["seed"] for r in local} == {0, 1}


def test_a_scheduler_that_cannot_be_reached_is_named(tmp_path):
    pytest.importorskip("dask.distributed")
    with pytest.raises(vgc.InvalidInputError) as caught:
        run_sweep(tiny_sweep(), tmp_path / "dask", scheduler="no-port-here", progress=False)
    assert caught.value.field == "scheduler"


def test_an_interrupted_sweep_resumes_without_losing_or_repeating_a_trial(tmp_path):
    out = tmp_path / "sweep"
    # Our method takes about a second per trial here, far longer than one poll: the kill always
    # lands midway (Fixed Goal trials, at 20 ms, could all finish between two polls).
    command = [sys.executable, "-m", "vgc.cli", "bench", "--scenes", "cylinder_2", "--methods", "ours"]
    command += ["--trials", "3", "--workers", "1", "--quiet", "--out", str(out)]
    process = subprocess.Popen(command, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not load_records(out):
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    finished = len(load_records(out))
    assert 1 <= finished < 3, "the sweep should have been killed midway"
    with (out / TRIALS_FILE).open("a") as handle:
        handle.write('{"label": "cut sho')  # a line the kill cut short
    assert subprocess.run(command, check=False).returncode == 0
    lines = (out / TRIALS_FILE).read_text().splitlines()
    keys = [(r["label"], r["method"], r["trial"]) for r in map(json.loads, lines)]
    assert len(keys) == 3 and len(set(keys)) == 3


def test_ctrl_c_stops_a_sweep_and_its_workers_at_once(tmp_path):
    # Each trial would plan for its whole minute: a million iterations.
    command = [sys.executable, "-m", "vgc.cli", "bench", "--scenes", "box_table", "--methods", "ours"]
    command += ["--trials", "4", "--workers", "2", "--time-limit", "60", "--quiet", "--out", str(tmp_path / "s")]
    command += ["--option", "max_iterations=1000000"]
    process = subprocess.Popen(command, start_new_session=True, stderr=subprocess.PIPE)
    time.sleep(8)  # past the imports, the workers' start and into the first trials
    assert process.poll() is None
    os.killpg(process.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to every process of the group
    interrupted = time.monotonic()
    assert process.wait(timeout=30) == 130, process.stderr.read()
    assert time.monotonic() - interrupted < 10  # not after the trials' minute
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:  # the workers go with it
        try:
            os.killpg(process.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        raise AssertionError("worker processes outlived the interrupted sweep")


def test_trials_run_with_their_options_and_a_folder_keeps_one_set(tmp_path):
    options = {"grasp_draws": 1, "grasp.clearance": 0.005}
    trials = make_trials(scene_set("cylinder_2"), ["vg_single"], trials=1, time_limit=30.0, options=options)
    (record,) = run_sweep(trials, tmp_path, workers=1, progress=False)
    assert record["options"]["grasp_draws"] == 1
    assert record["options"]["grasp"]["clearance"] == 0.005
    resumed = run_sweep(trials, tmp_path, workers=1, progress=False)  # nothing left to run
    assert resumed == [json.loads(json.dumps(record))]
    others = make_trials(scene_set("cylinder_2"), ["vg_single"], trials=1, time_limit=30.0)
    with pytest.raises(vgc.InvalidInputError) as error:
        run_sweep(others, tmp_path, workers=1, progress=False)
    assert error.value.field == "trials"
    with pytest.raises(vgc.InvalidInputError) as error:
        make_trials(scene_set("cylinder_2"), ["vg_single"], trials=1, time_limit=30.0, options={"grasp.bogus": 1})
    assert error.value.field == "bogus"
    # Another seed under the same labels is another trial, not one to skip.
    reseeded = make_trials(scene_set("cylinder_2"), ["vg_single"], trials=1, time_limit=30.0, seed=5, options=options)
    with pytest.raises(vgc.InvalidInputError) as error:
        run_sweep(reseeded, tmp_path, workers=1, progress=False)
    assert error.value.field == "trials"


def test_a_sweep_that_would_repeat_or_mislabel_trials_is_refused(tmp_path):
    scenes = scene_set("cylinder_2")
    (tmp_path / "a").mkdir()
    copy = tmp_path / "a" / "cylinder_2.yaml"
    copy.write_text((SCENES_DIR / "box_table.yaml").read_text())
    bad = [
        (dict(scenes=scenes + scene_set(str(copy))), "scenes"),  # two scenes labelled cylinder_2
        (dict(methods=["vg_single", "vg_single"]), "methods"),
        (dict(seed=2**32 - 1, trials=2), "seed"),
        (dict(seed=-1), "seed"),
        (dict(options={"time_limit": 1.0}), "option"),
    ]
    for change, field in bad:
        arguments = {"scenes": scenes, "methods": ["vg_single"], "trials": 1, "time_limit": 5.0, **change}
        with pytest.raises(vgc.InvalidInputError) as error:
            make_trials(**arguments)
        assert error.value.field == field, change
    with pytest.raises(vgc.InvalidInputError) as error:
        run_sweep(make_trials(scenes, ["vg_single"], 1, 5.0), tmp_path, workers=-1, progress=False)
    assert error.value.field == "workers"
    for spec in ("mbm:/nowhere:x", "mbm:/nowhere:0", "mbm:/nowhere:-2"):
        with pytest.raises(vgc.InvalidInputError) as error:
            scene_set(spec)
        assert error.value.field == "scenes"
    folder = tmp_path / "mbm"
    folder.mkdir()
    for text, field in (
        ('[{"scenario":', "file"),
        ('{"a": 1}', "tasks"),
        ('[{"index": "1", "scene": "s.yaml"}]', "[0].scenario"),
    ):
        (folder / "tasks.json").write_text(text)
        with pytest.raises(vgc.InvalidInputError) as error:
            scene_set(f"mbm:{folder}")
        assert error.value.field == field
    # A trial recorded twice (two sweeps into one folder at once, say) is named, not counted twice.
    record = synthetic("cylinder_2", "vg_single", [(True, 1.0, 1.0)])[0]
    (tmp_path / TRIALS_FILE).write_text((json.dumps(record) + "\n") * 2)
    with pytest.raises(vgc.InvalidInputError) as error:
        load_records(tmp_path)
    assert error.value.field == "record" and ":2" in error.value.source
    with pytest.raises(vgc.InvalidInputError, match="no such folder"):
        write_report(tmp_path / "nowhere")


def synthetic(label, method, outcomes):
    return [
        {"label": label, "method": method, "trial": i, "success": ok, "cost": cost, "planning_time_s": seconds}
        for i, (ok, cost, seconds) in enumerate(outcomes)
    ]


RECORD = {**synthetic("box_table", "ours", [(True, 0.4, 1.0)])[0], "trial": 5}  # a good line to spoil


def test_the_report_is_recomputed_from_the_trial_files(tmp_path):
    rng = np.random.default_rng(0)
    outcomes = [(i < 7, float(rng.uniform(0.2, 0.8)), float(rng.uniform(1, 3))) for i in range(10)]
    records = synthetic("box_table", "ours", outcomes) + synthetic("box_table", "rrt_connect", outcomes[:4])
    (tmp_path / TRIALS_FILE).write_text("".join(json.dumps(r) + "\n" for r in records))
    report = write_report(tmp_path).read_text()
    row = next(line for line in report.splitlines() if "Ours" in line)
    # 7 of 10: the Wilson interval is [0.397, 0.892] (z = 1.96).
    assert "| 70 [40, 89] (n=10) |" in row
    costs = [c for ok, c, _ in outcomes if ok]
    assert f"{np.mean(costs):.3f} ± {np.std(costs, ddof=1):.3f}" in row
    times = [t for _, _, t in outcomes]
    assert f"{np.mean(times):.2f} ± {np.std(times, ddof=1):.2f}" in row
    assert "| 97, 0.61, 123.3 |" in row  # the paper's Table II beside ours
    low, high = wilson_interval(7, 10)
    assert (round(low, 3), round(high, 3)) == (0.397, 0.892)
    for trials in (1, 10, 50, 300, 1000):  # every interval holds its rate; all or none end at 1 or 0
        assert all(low <= k / trials <= high for k in range(trials + 1) for low, high in [wilson_interval(k, trials)])
        assert wilson_interval(trials, trials)[1] == 1.0 and wilson_interval(0, trials)[0] == 0.0
    cost_low, cost_high = bootstrap_interval(costs)
    assert cost_low < np.mean(costs) < cost_high
    assert summarize(records)[("box_table", "rrt_connect")]["successes"] == 4
    for name in ("success", "cost", "time", "cost_vs_time"):
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_scene_sets(shared, tmp_path):
    assert [s["label"] for s in scene_set("paper")] == ["box_shelf", "box_table", "cylinder_1", "cylinder_2"]
    tasks = scene_set(f"mbm:{shared / 'mbm' / 'fetch'}:1")
    assert len(tasks) == 4 and all(t["target"] and t["request"] for t in tasks)
    with pytest.raises(vgc.InvalidInputError) as error:
        scene_set(str(tmp_path / "missing"))
    assert error.value.field == "scenes"
    with pytest.raises(vgc.InvalidInputError) as error:
        make_trials(scene_set("paper"), ["nope"], 1, 1.0)
    assert error.value.field == "methods"


def test_fixed_goal_runs_only_where_a_scene_has_a_hand_chosen_grasp_of_its_target(shared):
    tasks = scene_set(f"mbm:{shared / 'mbm' / 'fetch'}:1")  # MoveIt scenes: no hand-chosen grasps
    scene = vgc.load_scene("cylinder_2")
    other = next(o.id for o in scene.objects if o.id != scene.target)
    scenes = [*scene_set("cylinder_2"), {"scene": "cylinder_2", "label": "other", "target": other}, *tasks]
    trials = make_trials(scenes, ["fixed_goal", "vg_single"], trials=2, time_limit=30.0)
    assert {t.label for t in trials if t.method == "fixed_goal"} == {"cylinder_2"}
    assert {t.label for t in trials if t.method == "vg_single"} == {s["label"] for s in scenes}
    with pytest.raises(vgc.InvalidInputError) as error:
        make_trials(tasks, ["fixed_goal"], trials=1, time_limit=30.0)
    assert error.value.field == "methods"
    assert make_trials([], ["ours", "fixed_goal"], trials=1, time_limit=30.0) == []
    # A hand-chosen grasp the sweep's grasp options exclude: refused before any trial runs.
    with pytest.raises(vgc.InvalidInputError) as error:
        make_trials(scene_set("box_table"), ["fixed_goal"], 1, 30.0, options={"grasp.theta_range": [0.0, 0.5]})
    assert error.value.field == "fixed_grasp.theta" and "GraspOptions" in str(error.value)


@pytest.mark.parametrize("kind", ["table", "shelf"])
def test_generated_scenes_are_valid_and_seeded(tmp_path, kind):
    (path,) = generate_scenes(kind, 1, seed=3, out=tmp_path / "a")
    (again,) = generate_scenes(kind, 1, seed=3, out=tmp_path / "b")
    assert path.read_text() == again.read_text()
    scene = vgc.load_scene(path)
    assert scene.start_report()["start_valid"]
    assert scene.target == "target" and len(scene.objects) >= 3
    result = plan(scene, method="fixed_goal")
    assert result.success, result.message  # the stored grasp was planned when the scene was made


@pytest.mark.parametrize(
    ("bad_line", "field"),
    [
        ("garbage", "record"),
        ("[1, 2]", "record"),
        ('{"label": "box_table", "method": "ours"}', "trial"),
        (json.dumps({**RECORD, "method": "chomp"}), "method"),
        (json.dumps({**RECORD, "cost": -0.5}), "cost"),
        (json.dumps({**RECORD, "trial": -1}), "trial"),
        (json.dumps({**RECORD, "planning_time_s": 1e308}), "planning_time_s"),
        (json.dumps({**RECORD, "planning_time_s": float("nan")}), "planning_time_s"),
    ],
)
def test_a_report_names_a_bad_trial_line_and_leaves_the_file_as_it_was(tmp_path, bad_line, field):
    records = synthetic("box_table", "ours", [(True, 0.4, 1.0), (False, 0.0, 2.0)])
    text = json.dumps(records[0]) + "\n" + bad_line + "\n" + json.dumps(records[1]) + "\n"
    (tmp_path / TRIALS_FILE).write_text(text)
    with pytest.raises(vgc.InvalidInputError) as error:
        write_report(tmp_path)
    assert error.value.source.endswith(f"{TRIALS_FILE}:2") and error.value.field == field
    assert (tmp_path / TRIALS_FILE).read_text() == text


def test_only_a_sweep_removes_a_line_cut_short(tmp_path):
    records = synthetic("box_table", "ours", [(True, 0.4, 1.0)])
    text = json.dumps(records[0]) + "\n" + '{"label": "cut sho'
    (tmp_path / TRIALS_FILE).write_text(text)
    assert load_records(tmp_path) == records
    assert (tmp_path / TRIALS_FILE).read_text() == text  # reading alone changes nothing
    assert load_records(tmp_path, repair=True) == records
    assert (tmp_path / TRIALS_FILE).read_text() == json.dumps(records[0]) + "\n"
