"""vgc.core: the public face of the bindings holds all of them, under their C++ names."""

import numpy as np
from vgc import _core, core


def test_the_facade_holds_every_binding_as_it_is():
    bound = sorted(name for name in dir(_core) if not name.startswith("_"))
    assert sorted(core.__all__) == bound
    for name in bound:
        assert getattr(core, name) is getattr(_core, name), name


def test_a_goal_tells_its_kind():
    joints = core.TrajOptGoal.jointGoal(np.zeros(3))
    pose = core.TrajOptGoal.poseGoal(2, np.eye(4))
    assert (joints.kind, pose.kind) == (core.TrajOptGoal.Kind.Joints, core.TrajOptGoal.Kind.Pose)
    assert pose.link == 2 and np.array_equal(pose.pose, np.eye(4))
