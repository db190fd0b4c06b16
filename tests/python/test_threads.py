"""The solvers give the serial answers when Python threads call them at once (the bindings release
the GIL, so the calls overlap; this checks that they share no state)."""

import threading

import numpy as np
import vgc
from vgc.scene_io import load_request
from vgc.solvers import joint_goal, solve


def test_concurrent_solves_equal_serial_solves(shared):
    folder = shared / "mbm" / "fetch" / "table_pick_fetch"
    problems = []
    for index in ("0002", "0008", "0012", "0013"):
        scene = vgc.load_scene(folder / f"scene{index}.yaml", folder / f"request{index}.yaml")
        problems.append((scene, joint_goal(scene, load_request(folder / f"request{index}.yaml", scene.robot).goal)))

    # TrajOpt seeded by RRT-Connect exercises both solvers; limits are generous so no clock decides.
    def run(scene, goal):
        return solve(scene, goal, "trajopt", seed=0, waypoints=25, time_limit=60.0, initial="rrt_connect")

    serial = [run(*problem) for problem in problems]
    concurrent = [None] * len(problems)

    def worker(k):
        concurrent[k] = run(*problems[k])

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(len(problems))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for a, b in zip(serial, concurrent, strict=True):
        assert a.success == b.success
        np.testing.assert_array_equal(a.trajectory, b.trajectory)
