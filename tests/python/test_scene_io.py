"""Scene loading: vgc's format, MoveIt import of every MotionBenchMaker problem, and bad input."""

import dataclasses
import json
import math
import os

import numpy as np
import pytest
import vgc
import yaml
from vgc.planner import plan
from vgc.scene_io import SCENES_DIR, load_request, read_yaml
from vgc.solvers import solve


def test_builtin_scene_loads_with_a_valid_start():
    assert "box_table" in vgc.builtin_scene_names()
    scene = vgc.load_scene("box_table")
    assert scene.target == "box_target"
    report = scene.start_report()
    assert report["start_valid"] and report["min_clearance"] > 0


def test_all_motion_bench_maker_problems_load(shared):
    tasks = json.loads((shared / "mbm" / "fetch" / "tasks.json").read_text())
    assert len(tasks) == 400
    invalid_goals = 0
    for task in tasks:
        scene = vgc.load_scene(shared / "mbm" / "fetch" / task["scene"], shared / "mbm" / "fetch" / task["request"])
        request = load_request(shared / "mbm" / "fetch" / task["request"], scene.robot)
        assert scene.group == "arm_with_torso"
        if task["target"] is not None:
            assert scene.object(task["target"])
        # Every start is the tucked arm, collision-free for the model.
        assert not scene.collision_model.inCollision(scene.start), task["scene"]
        goal = scene.start.copy()
        for name, value in request.goal.items():
            goal[scene.robot.jointIndex(name)] = value
        invalid_goals += scene.collision_model.inCollision(goal)
    # The primitives are more conservative than the meshes: some grasp goals touch (see the issue note).
    print(f"goals in collision for the primitive model: {invalid_goals} of {len(tasks)}")
    assert invalid_goals <= 0.2 * len(tasks)  # 66 since the boxes enclose every mesh vertex


def test_moveit_conventions(shared):
    scene = vgc.load_scene(shared / "mbm" / "fetch" / "table_pick_fetch" / "scene0001.yaml")
    can = scene.object("Can1")
    assert can.type == "cylinder" and can.dimensions == (0.12, 0.03)  # [height, radius]
    shape = can.shape()
    assert shape.length == pytest.approx(0.12) and shape.radius == pytest.approx(0.03)
    np.testing.assert_allclose(can.quaternion_xyzw, [0, 0, 0.4966790222940755, 0.8679342998251661], atol=1e-12)


def write(tmp_path, data, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def base_scene():
    return {
        "vgc_scene": 1,
        "robot": "fetch",
        "start": "tuck",
        "target": "box",
        "objects": [
            {
                "id": "box",
                "type": "box",
                "dimensions": [0.1, 0.1, 0.1],
                "pose": {"position": [0.8, 0.0, 0.8], "quaternion_xyzw": [0, 0, 0, 1]},
            }
        ],
    }


BAD_SCENES = [
    (lambda d: d["objects"][0].pop("dimensions"), "objects[0].dimensions"),
    (lambda d: d["objects"][0].update(dimensions=[0.1, -0.1, 0.1]), "objects[0].dimensions"),
    (lambda d: d["objects"][0].update(dimensions=[0.1, 0.1]), "objects[0].dimensions"),
    (lambda d: d["objects"][0].update(type="torus"), "objects[0].type"),
    (lambda d: d["objects"][0]["pose"].update(quaternion_xyzw=[0, 0, 0, 0]), "objects[0].pose.quaternion_xyzw"),
    (lambda d: d["objects"][0]["pose"].update(quaternion_xyzw=[0, 0, 0, 2]), "objects[0].pose.quaternion_xyzw"),
    (lambda d: d["objects"][0]["pose"].update(position=[math.nan, 0, 0]), "objects[0].pose.position[0]"),
    (lambda d: d["objects"].append(dict(d["objects"][0])), "objects[1].id"),
    (lambda d: d.update(target="nothing"), "target"),
    (lambda d: d.update(start="nowhere"), "start"),
    (lambda d: d.update(start={"elbow_joint_typo": 0.0}), "start.elbow_joint_typo"),
    (lambda d: d.update(start={"shoulder_lift_joint": 9.0}), "start.shoulder_lift_joint"),
    (lambda d: d.update(robot="pr2"), "robot"),
    (lambda d: d.update(group="legs"), "group"),
    (lambda d: d.update(vgc_scene=7), "vgc_scene"),
    # A misspelt key would be ignored, with its value.
    (lambda d: d.update(base_pos={"position": [1, 0, 0], "quaternion_xyzw": [0, 0, 0, 1]}), "base_pos"),
    (lambda d: d["objects"][0].update(colour="red"), "objects[0].colour"),
    (lambda d: d["objects"][0]["pose"].update(orientation=[0, 0, 0, 1]), "objects[0].pose.orientation"),
    *[
        (lambda d, grasp=grasp: with_fixed_grasp(d, grasp), f"fixed_grasp.{field}" if field else "fixed_grasp")
        for grasp, field in [
            ({"face": "back", "theta": 0.0, "s": 0.0}, "face"),
            ({"face": "front", "theta": 2.0, "s": 0.0}, "theta"),
            ({"face": "front", "theta": 0.5, "s": 0.2}, "s"),
            ({"face": "front", "theta": 0.0, "s": 0.0, "alpha": 0.3}, "alpha"),
            ({"face": "front", "theta": 0.0, "s": 0.0, "grip": 1}, "grip"),
        ]
    ],
    (lambda d: with_fixed_grasp(d, {"face": "front", "theta": 0.0, "s": 0.0}).pop("target"), "fixed_grasp"),
]


def with_fixed_grasp(data, grasp):
    """A target narrow enough to grasp, with a hand-chosen grasp."""
    data["objects"][0]["dimensions"] = [0.06, 0.06, 0.06]
    data["fixed_grasp"] = grasp
    return data


def test_a_fixed_grasp_the_sampler_could_draw_loads(tmp_path):
    grasp = {"face": "left", "theta": 0.7, "s": 0.005}
    scene = vgc.load_scene(write(tmp_path, with_fixed_grasp(base_scene(), grasp)))
    assert scene.fixed_grasp == {**grasp, "alpha": 0.0}
    assert vgc.load_scene(write(tmp_path, with_fixed_grasp(base_scene(), None))).fixed_grasp is None  # null: none


def test_strings_that_read_as_numbers_are_written_quoted(tmp_path):
    data = {**base_scene(), "name": "1e5"}
    path = write(tmp_path, yaml.dump(data, Dumper=vgc.scene_io.YamlDumper))
    assert vgc.load_scene(path).name == "1e5"


def test_numbers_without_a_decimal_point_are_read_as_yaml_1_2_reads_them(tmp_path):
    text = yaml.safe_dump(base_scene()).replace("target: box", "target: box\nnote: 1e-5")
    assert "note: 1e-5" in text and vgc.scene_io.read_yaml(write(tmp_path, text))["note"] == 1e-5
    box = base_scene()["objects"][0]
    data = {**base_scene(), "objects": [{**box, "pose": {**box["pose"], "position": "POSITION"}}]}
    scene = vgc.load_scene(write(tmp_path, yaml.safe_dump(data).replace("POSITION", "[6e-1, 0, 8e-1]")))
    assert scene.object("box").position.tolist() == [0.6, 0.0, 0.8]


def test_a_joint_value_a_hair_past_its_limit_is_moved_onto_it(tmp_path, fetch):
    """MotionBenchMaker writes pi for Fetch's rolls, limited at 3.14159: such a value is taken at the
    limit, one a millimetre of a radian past it is an error naming the joint."""
    wrist = fetch.jointIndex("wrist_roll_joint")
    data = {**base_scene(), "start": {"wrist_roll_joint": float(np.pi)}}
    scene = vgc.load_scene(write(tmp_path, data))
    assert scene.start[wrist] == fetch.upperLimits()[wrist] == 3.14159
    data["start"] = {"wrist_roll_joint": 3.14259}
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_scene(write(tmp_path, data))
    assert caught.value.field == "start.wrist_roll_joint"


@pytest.mark.parametrize(("mutate", "field"), BAD_SCENES)
def test_bad_scene_names_file_and_field(tmp_path, mutate, field):
    data = base_scene()
    mutate(data)
    path = write(tmp_path, data)
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_scene(path)
    assert caught.value.field == field
    assert caught.value.source == str(path)
    assert str(path) in str(caught.value)


def test_malformed_yaml_and_missing_file(tmp_path):
    with pytest.raises(vgc.InvalidInputError, match="line"):
        vgc.load_scene(write(tmp_path, "objects: [1, 2\n  - : :"))
    with pytest.raises(vgc.InvalidInputError, match="no such file"):
        vgc.load_scene(tmp_path / "missing.yaml")
    os.mkfifo(tmp_path / "pipe.yaml")  # never read: it may never end
    with pytest.raises(vgc.InvalidInputError, match="not a regular file"):
        vgc.load_scene(tmp_path / "pipe.yaml")
    with pytest.raises(vgc.InvalidInputError, match="no such file or built-in scene .*box_table"):
        vgc.load_scene("box_tabel")  # a misspelt name lists the built-in scenes
    with pytest.raises(vgc.InvalidInputError, match=r"unknown object 'nope' \(objects: table, box_front"):
        vgc.load_scene("box_table").object("nope")
    with pytest.raises(vgc.InvalidInputError, match="neither"):
        vgc.load_scene(write(tmp_path, {"something": 1}))
    with pytest.raises(vgc.InvalidInputError, match="folder"):
        vgc.load_scene(tmp_path)
    # PyYAML would keep the second `target`; a key given twice is a mistake to name, not to guess.
    text = "vgc_scene: 1\ntarget: a\nobjects: []\ntarget: b\n"
    with pytest.raises(vgc.InvalidInputError, match="duplicate key 'target'") as caught:
        vgc.load_scene(write(tmp_path, text))
    assert caught.value.field == "line 4"
    merged = "base: &base {type: box}\nvgc_scene: 1\nobjects: []\nother: {<<: *base, type: sphere}\n"
    assert read_yaml(write(tmp_path, merged))["other"] == {"type": "sphere"}  # a merge may be overridden
    # libyaml composes on the C stack: 30,000 levels (60 kB) would crash the process, not raise.
    for depth in (101, 30000):
        with pytest.raises(vgc.InvalidInputError, match="nested more than 100 levels deep"):
            vgc.load_scene(write(tmp_path, "vgc_scene: 1\nobjects: " + "[" * depth + "]" * depth))
    innermost = read_yaml(write(tmp_path, "a: " + "[" * 99 + "]" * 99))["a"]  # 100 levels, the mapping's included
    for _ in range(98):
        (innermost,) = innermost
    assert innermost == []


def test_bad_request_names_the_field(tmp_path, fetch):
    request = {"start_state": {"joint_state": {"name": ["torso_lift_joint", "no_such_joint"], "position": [0.1, 0.0]}}}
    with pytest.raises(vgc.InvalidInputError) as caught:
        load_request(write(tmp_path, request, "request.yaml"), fetch)
    assert caught.value.field == "start_state.joint_state.name"
    request = {"start_state": {"joint_state": {"name": ["torso_lift_joint"], "position": [0.1, 0.2]}}}
    with pytest.raises(vgc.InvalidInputError, match="2 positions for 1 names"):
        load_request(write(tmp_path, request, "request.yaml"), fetch)
    request = {"goal_constraints": [{"joint_constraints": [{"joint_name": "torso_lift_joint", "position": "high"}]}]}
    with pytest.raises(vgc.InvalidInputError) as caught:
        load_request(write(tmp_path, request, "request.yaml"), fetch)
    assert caught.value.field == "goal_constraints[0].joint_constraints[0].position"
    # Constraints and attached objects vgc would not honour are refused.
    goal = {"joint_name": "torso_lift_joint", "position": 0.1}
    held = {"link_name": "gripper_link", "object": {"id": "held"}}
    for request, field in (
        (
            {"goal_constraints": [{"joint_constraints": [{**goal, "tolerance_above": -1.0}]}]},
            "goal_constraints[0].joint_constraints[0].tolerance_above",
        ),
        (
            {"goal_constraints": [], "path_constraints": {"joint_constraints": [goal]}},
            "path_constraints.joint_constraints",
        ),
        (
            {"goal_constraints": [], "trajectory_constraints": {"constraints": [{"joint_constraints": [goal]}]}},
            "trajectory_constraints.constraints",
        ),
        ({"start_state": {"attached_collision_objects": [held]}}, "start_state.attached_collision_objects"),
        # Misspelt keys, whose values would be dropped: a start left at the scene's, a goal never met.
        ({"group_name": "arm", "goal_constraint": [{"joint_constraints": [goal]}]}, "goal_constraint"),
        ({"start_state": {"joint_states": {"name": [], "position": []}}}, "start_state.joint_states"),
        ({"start_state": {"joint_state": {"name": [], "positions": []}}}, "start_state.joint_state.positions"),
        ({"goal_constraints": [{"joint_constraint": [goal]}]}, "goal_constraints[0].joint_constraint"),
        (
            {"goal_constraints": [{"joint_constraints": [{**goal, "tolerance": 0.1}]}]},
            "goal_constraints[0].joint_constraints[0].tolerance",
        ),
    ):
        with pytest.raises(vgc.InvalidInputError) as caught:
            load_request(write(tmp_path, request, "request.yaml"), fetch)
        assert caught.value.field == field
    empty = {
        "goal_constraints": [{"joint_constraints": [goal]}],
        "path_constraints": {},
        "start_state": {"attached_collision_objects": []},
    }
    assert load_request(write(tmp_path, empty, "request.yaml"), fetch).goal == {"torso_lift_joint": 0.1}
    for document in ({"vgc_scene": 1, "objects": []}, {"planner_id": "RRTConnect"}):  # a scene; nothing it reads
        with pytest.raises(vgc.InvalidInputError) as caught:
            load_request(write(tmp_path, document, "request.yaml"), fetch)
        assert caught.value.field == "document"


def test_bad_planning_scene_names_the_field(tmp_path):
    scene = {
        "world": {
            "collision_objects": [
                {
                    "id": "a",
                    "header": {"frame_id": "map"},
                    "primitives": [{"type": "box", "dimensions": [1, 1, 1]}],
                    "primitive_poses": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}],
                }
            ]
        }
    }
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_scene(write(tmp_path, scene))
    assert caught.value.field == "world.collision_objects[0].header.frame_id"
    # An object to remove (MoveIt's REMOVE = 1), or a diff, would silently become an obstacle.
    obstacle = scene["world"]["collision_objects"][0]
    obstacle["header"]["frame_id"] = "base_link"
    assert vgc.load_scene(write(tmp_path, scene)).objects[0].id == "a"

    # What vgc cannot plan with is refused, not dropped: attached objects, octomaps, planes, meshes.
    def world(*entries):
        return {"world": {"collision_objects": list(entries)}}

    held = {"link_name": "gripper_link", "object": obstacle}
    octomap = {"octomap": {"binary": True, "id": "OcTree", "resolution": 0.02, "data": [1, 2, 3]}}
    twice = {**obstacle, "primitives": obstacle["primitives"] * 2, "primitive_poses": obstacle["primitive_poses"] * 2}
    first = "world.collision_objects[0]"
    for document, field in (
        (world({**obstacle, "operation": 1}), f"{first}.operation"),
        ({**scene, "is_diff": True}, "is_diff"),
        ({**scene, "robot_state": {"attached_collision_objects": [held]}}, "robot_state.attached_collision_objects"),
        ({"world": {**scene["world"], "octomap": octomap}}, "world.octomap"),
        ({"world": {**scene["world"], "octomap": octomap["octomap"]}}, "world.octomap"),  # one level up
        (world({**obstacle, "planes": [{"coef": [0, 0, 1, 0]}]}), f"{first}.planes"),
        (world({**obstacle, "meshes": [{"vertices": []}]}), f"{first}.meshes"),
        (world({**obstacle, "primitives": [], "primitive_poses": []}), f"{first}.primitives"),
        (world(obstacle, twice, obstacle), "world.collision_objects[2].id"),  # the entry's index, not the object's
        # A misspelt key would drop what it holds: no obstacles at all, an object without its colour...
        ({"world": {"collision_object": [obstacle]}}, "world.collision_object"),
        ({**scene, "robot_sate": {}}, "robot_sate"),
        ({**scene, "robot_state": {"joint_states": {}}}, "robot_state.joint_states"),
        (world({**obstacle, "colour": "red"}), f"{first}.colour"),
        (
            world({**obstacle, "primitives": [{"type": "box", "dimension": [1, 1, 1]}]}),
            f"{first}.primitives[0].dimension",
        ),
        (
            world({**obstacle, "primitive_poses": [{**obstacle["primitive_poses"][0], "scale": 2}]}),
            f"{first}.primitive_poses[0].scale",
        ),
        # ... and padding or scaling would grow the robot's shapes beyond vgc's model.
        ({**scene, "link_padding": [{"link_name": "gripper_link", "padding": 0.05}]}, "link_padding[0].padding"),
        ({**scene, "link_scale": [{"link_name": "gripper_link", "scale": 1.1}]}, "link_scale[0].scale"),
    ):
        with pytest.raises(vgc.InvalidInputError) as caught:
            vgc.load_scene(write(tmp_path, document))
        assert caught.value.field == field
    unchanged = {"link_padding": [{"link_name": "gripper_link", "padding": 0}], "link_scale": [{"scale": 1.0}]}
    assert vgc.load_scene(write(tmp_path, {**scene, **unchanged})).objects[0].id == "a"


def test_planning_scenes_as_ros_writes_them(tmp_path):
    # Poses as mappings of x, y, z (, w), and primitive types by their shape_msgs numbers.
    entry = {
        "id": "can",
        "header": {"frame_id": "base_link"},
        "primitives": [{"type": 3, "dimensions": [0.12, 0.03]}],
        "primitive_poses": [
            {"position": {"x": 0.7, "y": 0.1, "z": 0.8}, "orientation": {"x": 0, "y": 0, "z": 0.6, "w": 0.8}}
        ],
    }
    can = vgc.load_scene(write(tmp_path, {"world": {"collision_objects": [entry]}})).object("can")
    assert can.type == "cylinder" and can.dimensions == (0.12, 0.03)
    np.testing.assert_allclose(can.position, [0.7, 0.1, 0.8])
    np.testing.assert_allclose(can.quaternion_xyzw, [0, 0, 0.6, 0.8])
    for change, field in (
        ({"type": 4}, "world.collision_objects[0].primitives[0].type"),  # a cone
        ({"type": 9}, "world.collision_objects[0].primitives[0].type"),
    ):
        document = {"world": {"collision_objects": [{**entry, "primitives": [{**entry["primitives"][0], **change}]}]}}
        with pytest.raises(vgc.InvalidInputError) as caught:
            vgc.load_scene(write(tmp_path, document))
        assert caught.value.field == field
    entry["primitive_poses"][0]["position"] = {"x": 0.7, "y": 0.1}
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_scene(write(tmp_path, {"world": {"collision_objects": [entry]}}))
    assert caught.value.field == "world.collision_objects[0].primitive_poses[0].position"
    # An object of two primitives is two objects; naming the whole says so.
    entry["primitive_poses"] = [{"position": [0.7, 0.1, 0.8], "orientation": [0, 0, 0, 1]}] * 2
    entry["primitives"] = [{"type": "box", "dimensions": [0.05, 0.05, 0.05]}] * 2
    scene = vgc.load_scene(write(tmp_path, {"world": {"collision_objects": [entry]}}))
    with pytest.raises(vgc.InvalidInputError, match="can/0, can/1"):
        scene.object("can")


def test_unknown_planning_scene_robot(tmp_path):
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_scene(write(tmp_path, {"robot_model_name": "pr2", "world": {}}))
    assert caught.value.field == "robot"


def test_bad_srdf_names_the_srdf(tmp_path):
    srdf = write(tmp_path, "<robot name='fetch'><group name='g'><joint name='nope'/></group></robot>", "bad.srdf")
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_robot(vgc.robot.BUILTIN_ROBOTS["fetch"][0], srdf)
    assert caught.value.source == str(srdf) and caught.value.field == "group g joint"
    empty = write(tmp_path, "", "empty.srdf")  # not the same as no SRDF: no groups, no disabled pairs
    with pytest.raises(vgc.InvalidInputError, match="empty") as caught:
        vgc.load_robot(vgc.robot.BUILTIN_ROBOTS["fetch"][0], empty)
    assert caught.value.source == str(empty) and caught.value.field == "srdf"


def test_bad_urdf_raises_a_vgc_error(tmp_path):
    broken = write(tmp_path, "<robot name='r'><link name='a'>", "broken.urdf")
    with pytest.raises(vgc.InvalidInputError) as caught:
        vgc.load_robot(broken)
    assert caught.value.source == str(broken) and caught.value.field == "xml"
    cyclic = write(
        tmp_path,
        "<robot name='r'><link name='a'/><link name='b'/>"
        "<joint name='j1' type='fixed'><parent link='a'/><child link='b'/></joint>"
        "<joint name='j2' type='fixed'><parent link='b'/><child link='a'/></joint></robot>",
        "cyclic.urdf",
    )
    with pytest.raises(vgc.InvalidInputError, match="cycle"):
        vgc.load_robot(cyclic)


def test_any_primitive_urdf_loads(tmp_path):
    urdf = write(
        tmp_path,
        """<robot name="arm"><link name="base"/>
      <link name="upper"><collision><origin xyz="0.25 0 0"/>
        <geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
      <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>""",
        "arm.urdf",
    )
    robot = vgc.load_robot(urdf)
    assert robot.dof == 1 and robot.group("all") == [0]


def test_a_group_without_a_joint_to_move_is_named_so(tmp_path):
    urdf = write(
        tmp_path,
        """<robot name="arm"><link name="base"/><link name="upper"/><link name="tool"/>
      <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="mount" type="fixed"><parent link="upper"/><child link="tool"/></joint></robot>""",
        "arm.urdf",
    )
    srdf = write(
        tmp_path,
        "<robot name='arm'><group name='arm'><joint name='shoulder'/></group>"
        "<group name='tool'><link name='tool'/></group></robot>",
        "arm.srdf",
    )
    robot = vgc.load_robot(urdf, srdf)
    assert robot.groupNames() == ["arm"] and robot.groupsWithoutJoints() == ["tool"]
    for group, problem in (("tool", "planning group 'tool' has no joint to move"), ("hand", "unknown")):
        with pytest.raises(vgc.InvalidInputError, match=problem) as error:
            vgc.Scene("s", robot, "arm", np.zeros(1), group, [])
        assert error.value.field == "group"
        request = write(
            tmp_path, {"group_name": group, "start_state": {"joint_state": {"name": [], "position": []}}}, "r.yaml"
        )
        with pytest.raises(vgc.InvalidInputError, match=problem) as error:
            vgc.load_request(request, robot)
        assert (error.value.source, error.value.field) == (str(request), "group_name")


def test_wrong_configurations_raise_vgc_errors(fetch):
    scene = vgc.load_scene("box_table")
    with pytest.raises(vgc.InvalidInputError):
        scene.collision_model.inCollision(np.zeros(3))
    with pytest.raises(vgc.InvalidInputError):
        scene.collision_model.signedDistances(np.full(fetch.dof, np.nan), 0.05)


def test_entry_points_name_an_argument_of_the_wrong_type(fetch):
    calls = [
        (lambda: vgc.load_scene(5), "scene"),
        (lambda: vgc.load_scene("box_table", 5), "request"),
        (lambda: vgc.load_robot(None), "urdf_path"),
        (lambda: load_request(SCENES_DIR / "box_table.yaml", None), "robot"),
        (lambda: load_request(SCENES_DIR / "box_table.yaml", fetch), "document"),  # a scene, not a request
        (lambda: solve(vgc.load_scene("box_table"), np.zeros(8), time_limit="3"), "time_limit"),
        (lambda: solve(vgc.load_scene("box_table"), ["a"] * 8), "goal"),
        (lambda: solve(vgc.load_scene("box_table"), np.zeros(8), seed=True), "seed"),
    ]
    for call, field in calls:
        with pytest.raises(vgc.InvalidInputError) as caught:
            call()
        assert caught.value.field == field
    with pytest.raises(vgc.InvalidInputError, match="unknown object ''"):
        plan(vgc.load_scene("box_table"), target="")  # not the scene's own target


def test_the_collision_model_follows_the_objects_as_they_change():
    scene = vgc.load_scene("box_table")
    assert not scene.collision_model.inCollision(scene.start)
    around_the_base = vgc.SceneObject("block", "box", (0.2, 0.2, 0.2), [0.0, 0.0, 0.2], [0, 0, 0, 1])
    scene.objects.append(around_the_base)
    assert scene.collision_model.inCollision(scene.start)
    scene.objects.remove(around_the_base)
    assert not scene.collision_model.inCollision(scene.start)
    model = scene.collision_model
    assert scene.collision_model is model  # unchanged objects: the model is built once
    with pytest.raises(ValueError):  # nor can an object change under it
        scene.objects[0].position[0] += 1.0


def test_hand_built_scenes_are_checked():
    """A Scene or SceneObject built in Python is checked as a file's would be, naming the field."""
    scene = vgc.load_scene("cylinder_1")
    table = scene.object("table")
    bad_objects = [
        (dict(dimensions=(1.0, 1.0)), "dimensions"),  # a box needs three
        (dict(type="cylinder", dimensions=(0.12, 0.03, 0.5)), "dimensions"),
        (dict(dimensions=(1.0, -1.0, 1.0)), "dimensions"),
        (dict(quaternion_xyzw=np.zeros(4)), "quaternion_xyzw"),
        (dict(quaternion_xyzw=[0, 0, 0, 5]), "quaternion_xyzw"),
        (dict(quaternion_xyzw=[0, 0, 1]), "quaternion_xyzw"),
        (dict(position=[0.5, 0.0]), "position"),
        (dict(position=[0.5, math.nan, 0.0]), "position"),
        (dict(type="cone"), "type"),
        (dict(type="Box"), "type"),
        (dict(id=5), "id"),
    ]
    for change, field in bad_objects:
        with pytest.raises(vgc.InvalidInputError) as caught:
            dataclasses.replace(table, **change)
        assert caught.value.field == field, change
    turned = dataclasses.replace(table, quaternion_xyzw=[0, 0, 0, 1.0005], position=[1, 0, 0])
    assert turned.quaternion_xyzw.tolist() == [0, 0, 0, 1] and turned.position.dtype == float
    bad_scenes = [
        (dict(objects=[*scene.objects, dataclasses.replace(table, position=np.ones(3))]), "objects[4].id"),
        (dict(objects=[{"id": "a"}]), "objects"),
        (dict(start=scene.start[:5]), "start"),
        (dict(start=np.full_like(scene.start, np.nan)), "start"),
        (dict(group="legs"), "group"),
        (dict(target=3), "target"),
        (dict(fixed_grasp={"face": "top", "theta": "x"}), "fixed_grasp.theta"),
        (dict(fixed_grasp={"face": "round", "theta": 0.0}), "fixed_grasp.s"),
        (dict(fixed_grasp={"face": "round", "theta": 0.0, "s": 0.0, "grip": 1}), "fixed_grasp.grip"),
    ]
    for change, field in bad_scenes:
        with pytest.raises(vgc.InvalidInputError) as caught:
            dataclasses.replace(scene, **change)
        assert caught.value.field == field, change
    assert dataclasses.replace(scene, start=list(scene.start)).start.dtype == float
