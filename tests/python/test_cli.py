import dataclasses
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from vgc.cli import BENCH_FLAGS, PLAN_FLAGS, main
from vgc.grasps import GraspOptions
from vgc.planner import PlannerOptions, planner_options_from
from vgc.scene_io import SCENES_DIR


def test_scene_info_json(capsys):
    assert main(["scene", "info", "box_table", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["start_valid"] is True
    ids = [o["id"] for o in info["objects"]]
    assert "box_target" in ids
    obj = info["objects"][0]
    assert set(obj) == {"id", "type", "dimensions", "pose"}
    assert set(obj["pose"]) == {"position", "quaternion_xyzw"}


def test_scene_info_with_request(shared, capsys):
    folder = shared / "mbm" / "fetch" / "table_pick_fetch"
    assert (
        main(["scene", "info", str(folder / "scene0001.yaml"), "--request", str(folder / "request0001.yaml"), "--json"])
        == 0
    )
    info = json.loads(capsys.readouterr().out)
    assert info["start"]["elbow_flex_joint"] == 1.72
    cylinder = next(o for o in info["objects"] if o["id"] == "Can1")
    assert cylinder["dimensions"] == [0.12, 0.03]


def test_errors_exit_2_naming_file_and_field(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("vgc_scene: 1\nobjects:\n  - id: a\n    type: box\n")
    assert main(["scene", "info", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "objects[0].pose" in err[0]


def test_plan_writes_the_result_and_a_recording(tmp_path, capsys):
    out, rrd = tmp_path / "runs" / "result.json", tmp_path / "recordings" / "plan.rrd"  # folders made as written
    code = main(["plan", "--scene", "cylinder_2", "--seed", "2", "--out", str(out), "--record", str(rrd)])
    printed = capsys.readouterr().out
    result = json.loads(out.read_text())
    assert code == (0 if result["success"] else 1)
    assert result["method"] == "ours" and result["scene"] == "cylinder_2" and result["seed"] == 2
    if result["success"]:
        grasp = result["grasp"]
        assert grasp["target"] == "cylinder_target" and set(grasp["pose"]) == {"position", "quaternion_xyzw"}
        assert f"cost {result['cost']:.4f}" in printed and "cylinder_target" in printed
    assert rrd.stat().st_size > 0 and f"rerun {rrd}" in printed


def test_plan_errors_exit_2(capsys, tmp_path):
    record, out = tmp_path / "plan.rrd", tmp_path / "plan.json"
    command = ["plan", "--scene", "cylinder_2", "--target", "nothing", "--record", str(record), "--out", str(out)]
    assert main(command) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "target" in err[0] and "nothing" in err[0]
    assert not record.exists() and not out.exists()  # bad input leaves no files


def test_a_sweep_or_generation_refused_makes_no_folder(tmp_path, capsys):
    out = tmp_path / "new" / "folder"
    assert main(["bench", "--scenes", "cylinder_2", "--methods", "nope", "--out", str(out)]) == 2
    assert main(["scenes", "generate", "--kind", "table", "--count", "0", "--out", str(out)]) == 2
    assert main(["bench", "--scenes", "cylinder_2", "--out", "/proc/sweep"]) == 2  # not writable
    assert list(tmp_path.iterdir()) == []
    assert len(capsys.readouterr().err.strip().splitlines()) == 3


@pytest.mark.parametrize(
    "bad, field",
    [
        (["--target", "table"], "target"),  # too wide for the fingers
        (["--method", "fixed_goal", "--option", "grasp.theta_range=[0, 0.5]"], "fixed_grasp.theta"),
    ],
)
def test_plan_input_refused_leaves_earlier_outputs_as_they_were(tmp_path, capsys, bad, field):
    old = tmp_path / "old"
    old.mkdir()
    (old / "plan.rrd").write_bytes(b"an earlier recording")
    (old / "plan.json").write_text("{}")
    for record in (old / "plan.rrd", tmp_path / "new" / "deeper" / "plan.rrd"):
        command = ["plan", "--scene", "box_table", *bad, "--record", str(record), "--out", str(old / "plan.json")]
        assert main(command) == 2
        assert f": {field}: " in capsys.readouterr().err
    assert (old / "plan.rrd").read_bytes() == b"an earlier recording" and (old / "plan.json").read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old"]  # no folder made for the new recording


def test_plan_takes_planner_options_and_no_abbreviations(tmp_path, capsys):
    out = tmp_path / "plan.json"
    options = ["--option", "max_iterations=2", "--option", "grasp.clearance=6e-3"]  # YAML 1.2's floats too
    assert main(["plan", "--scene", "cylinder_2", "--method", "vg_single", *options, "--out", str(out)]) in (0, 1)
    ran = json.loads(out.read_text())["options"]
    assert ran["max_iterations"] == 2 and ran["grasp"]["clearance"] == 0.006
    for option, field in (("workers=1", "--workers"), ("nope=1", "nope"), ("grasp.nope=1", "nope"), ("x", "x")):
        assert main(["plan", "--scene", "cylinder_2", "--option", option]) == 2
        assert field in capsys.readouterr().err
    for options, problem in (
        (["max_iterations=2", "max_iterations=3"], "max_iterations: given twice"),
        (["mu_max=[1"], "mu_max: unreadable value '[1'"),
        ([f"mu_max={'[' * 30000}{']' * 30000}"], "mu_max: unreadable value: nested more than 100 levels deep"),
    ):
        assert main(["plan", "--scene", "cylinder_2", *(f"--option={o}" for o in options)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and problem in err[0]
    with pytest.raises(SystemExit):  # argparse's usage error: --see is not taken for --seed
        main(["plan", "--scene", "cylinder_2", "--see", "3"])
    assert "unrecognized arguments: --see 3" in capsys.readouterr().err


def test_a_reader_that_goes_away_is_no_error(shared):
    scene = shared / "mbm" / "fetch" / "cage_fetch" / "scene0001.yaml"
    command = [sys.executable, "-m", "vgc.cli", "scene", "info", str(scene)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()  # as `| head -1` does once it has its line, long before vgc has imported
    errors = process.stderr.read()
    assert process.wait() == 141 and errors == b""  # SIGPIPE's status, and no traceback


def test_output_paths_are_checked_before_any_work(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    commands = [
        (["plan", "--scene", "cylinder_2", "--out", str(tmp_path)], "--out"),  # a folder
        (["plan", "--scene", "cylinder_2", "--record", str(tmp_path)], "--record"),
        (["plan", "--scene", "cylinder_2", "--out", str(a_file / "result.json")], "--out"),  # under a file
        (["scenes", "generate", "--kind", "table", "--count", "1", "--out", str(a_file)], "--out"),
        (["bench", "--scenes", "cylinder_2", "--trials", "1", "--out", str(a_file)], "--out"),
        (["plan", "--scene", "cylinder_2", "--out", ""], "--out"),
        (["plan", "--scene", "cylinder_2", "--out", "/proc/result.json"], "--out"),  # root may, /proc may not
        (["plan", "--scene", "cylinder_2", "--record", "/proc/plan.rrd"], "--record"),
        (["plan", "--scene", "cylinder_2", "--record", str(a_file), "--out", str(a_file)], "--record"),
        (["scenes", "generate", "--kind", "table", "--count", "1", "--seed", "-1", "--out", str(tmp_path)], "generate"),
        (["plan", "--scene", "nowhere", "--out", str(tmp_path / "new" / "result.json")], "nowhere"),  # no folder left
    ]
    for command, flag in commands:
        assert main(command) == 2, command
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"vgc: error: {flag}: "), err
    assert a_file.read_text() == "" and list(tmp_path.iterdir()) == [a_file]


def test_no_output_overwrites_an_input(tmp_path, capsys):
    scene, request = tmp_path / "scene.yaml", tmp_path / "request.yaml"
    shutil.copy(SCENES_DIR / "cylinder_2.yaml", scene)
    request.write_text("start_state: {}\n")
    commands = [
        (["plan", "--scene", str(scene), "--out", str(scene)], "--out", "--scene"),
        (["plan", "--scene", str(scene), "--record", str(scene)], "--record", "--scene"),
        (["plan", "--scene", str(scene), "--request", str(request), "--out", str(request)], "--out", "--request"),
        (["solve", "--scene", str(scene), "--request", str(request), "--out", str(request)], "--out", "--request"),
    ]
    texts = {path: path.read_bytes() for path in (scene, request)}
    for command, flag, input_flag in commands:
        assert main(command) == 2, command
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"vgc: error: {flag}: ") and f"the {input_flag} file" in err[0], err
    assert {path: path.read_bytes() for path in (scene, request)} == texts


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
def test_a_recording_that_cannot_be_written_is_an_error(capsys):
    assert main(["plan", "--scene", "cylinder_2", "--record", "/dev/full", "--option", "max_iterations=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vgc: error: ") and "cannot write /dev/full" in err[0], err
    assert Path("/dev/full").exists()


def interrupt_solve(arguments: list[str], after: float = 4.0) -> float:
    """Runs `vgc solve` with `arguments`, sends SIGINT `after` seconds in (past the imports, while it
    still works), checks that it ends with one line and the shell's status for SIGINT, and returns
    how long it took to end after the signal."""
    command = [sys.executable, "-m", "vgc.cli", "solve", *arguments]
    # SIGINT as a terminal gives it, even where the test runner was started with SIGINT ignored.
    default = lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)  # noqa: E731
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default)
    time.sleep(after)
    assert process.poll() is None, process.communicate()
    signalled = time.perf_counter()
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130 and err.strip().splitlines()[-1] == "vgc: interrupted", err
    return time.perf_counter() - signalled


def test_ctrl_c_prints_one_line_and_exits_130(shared):
    """SIGINT in the middle of a long RRT-Connect search ends `vgc solve` at once. OMPL's RRT-Connect
    (seed 0) finds no path on bookshelf_small 0002 in 30 s on the 2-core VM, so it is still searching
    at the signal."""
    folder = shared / "mbm" / "fetch" / "bookshelf_small_fetch"
    problem = ["--scene", str(folder / "scene0002.yaml"), "--request", str(folder / "request0002.yaml")]
    assert interrupt_solve([*problem, "--solver", "rrt_connect", "--time-limit", "120"]) < 30.0  # not the 120 s left


def test_ctrl_c_stops_a_long_trajopt_solve_before_its_next_subproblem(shared):
    """SIGINT in the middle of a TrajOpt solve of 1000 waypoints (100 SQP iterations, 10-20 s on the
    2-core VM, each QP well under a second) ends `vgc solve` within about one QP, not at the end."""
    folder = shared / "mbm" / "fetch" / "cage_fetch"
    problem = ["--scene", str(folder / "scene0002.yaml"), "--request", str(folder / "request0002.yaml")]
    arguments = [*problem, "--solver", "trajopt", "--waypoints", "1000", "--time-limit", "120"]
    assert interrupt_solve(arguments, after=2.0) < 3.0  # 2 s: past the imports, early in the SQP


@pytest.mark.parametrize(("command", "flags"), [("plan", PLAN_FLAGS), ("bench", BENCH_FLAGS)])
def test_the_help_lists_every_option_field_with_a_default_that_option_reads_back(command, flags, capsys, tmp_path):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    listed = {}
    for line in capsys.readouterr().out.splitlines():
        name, equals, rest = line.strip().partition("=")
        if equals and " " not in name:
            value, doc = rest.split("  ", 1)  # each field with its one-line doc
            listed[name] = yaml.safe_load(value)
    grasp = {f"grasp.{f.name}" for f in dataclasses.fields(GraspOptions)}
    assert set(listed) == {f.name for f in dataclasses.fields(PlannerOptions)} - {"grasp", *flags} | grasp
    assert planner_options_from(listed) == PlannerOptions()
    scene = ["--scenes" if command == "bench" else "--scene", "cylinder_2"]
    for name in flags:  # set by their flags, which --option refuses to stand in for
        assert main([command, *scene, "--option", f"{name}=1", "--out", str(tmp_path / "out")]) == 2
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "command, shown",
    [
        (["solve"], ["--waypoints WAYPOINTS", "(default: 30)", "(default: trajopt)", "(default: 10.0)"]),
        (["plan"], ["(default: ours)", "(default: 30.0)", "(default: 0)"]),
        (["bench"], ["(default: 300)", "(default: ours rrt_connect fixed_goal vg_single vg_multi)"]),
    ],
)
def test_every_subcommand_names_its_defaults_in_its_help(command, shown, capsys):
    with pytest.raises(SystemExit) as exit_status:
        main([*command, "--help"])
    assert exit_status.value.code == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps lines at the terminal's width
    for part in shown:
        assert part in text
    assert "(default: None)" not in text and "(default: False)" not in text
