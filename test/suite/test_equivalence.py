"""Item 8: the online walk (node suite) gives the joint commands of ``wpg generate``.

The core test (test/core/test_online_equivalence.py) runs the online pipeline without ROS
against PatternGenerator.generate (the ``offline`` fixture, test/conftest.py); the ROS tests
here compare the /joint_commands of a suite run on explicit footsteps with the offline run of
the same table, from the plan's start sample on (within 1e-6 rad; we get ~1e-13).
"""

import numpy as np

from wpg_testing.suite import commands_from_plan_start


def test_suite_joint_commands_equal_wpg_generate(footsteps_run, offline):
    out, summary = footsteps_run
    online = commands_from_plan_start(out / "run.mcap")
    assert online.shape == offline.final.q[:, 7:].shape
    err = np.abs(online - offline.final.q[:, 7:]).max()
    assert err < 1e-6, f"max |online - offline| = {err:.3g} rad"


def test_realtime_suite_gives_the_same_joint_commands(offline, tmp_path):
    """``wpg demo --realtime`` (wall-clock ticks, SCHED_FIFO, the command of tick k + 1 made at
    tick k, the pre-roll spread over a start delay) computes the same walk: the pattern is
    feed-forward, so how late or early a command is made cannot change it."""
    from wpg_core.model import NaoModel
    from wpg_ros.recording.run_reader import read_run
    from wpg_ros.runtime.launch import run_suite
    from wpg_testing.suite import BAGS, assert_commands_safe, bag_inputs

    footsteps, _, landmark = bag_inputs(BAGS / "footsteps_short.mcap")
    run_suite(tmp_path, footsteps=footsteps, landmark=landmark, quiet=True, realtime=True)
    online = commands_from_plan_start(tmp_path / "run.mcap")
    assert online.shape == offline.final.q[:, 7:].shape
    err = np.abs(online - offline.final.q[:, 7:]).max()
    assert err < 1e-6, f"max |realtime - offline| = {err:.3g} rad"
    assert_commands_safe(read_run(tmp_path / "run.mcap").series["/joint_commands"], NaoModel())
