import json

from vgc.cli import main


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
