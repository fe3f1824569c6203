"""Velocity walking through the whole node suite (separate processes, lock-step): a twist on
/cmd_vel walks, the planner replans at every footstep boundary (same start stamp, walked prefix
kept), a zero twist closes the stance, and the walk ends still with the feet side by side —
the pattern-generator targets holding on the executed plan."""

import math

import numpy as np
import pytest

from wpg_core.model import NaoModel
from wpg_testing.suite import assert_commands_safe

TWIST = (0.05, 0.0, 0.1)  # m/s forward, rad/s left: 3.5 cm and 0.07 rad per 0.7 s step


def test_cmd_vel_walks_replans_and_stops_still(tmp_path):
    from wpg_msgs_py.convert import soles_from_pose_array
    from wpg_ros.recording.mcap_io import read_messages
    from wpg_ros.recording.run_reader import read_run
    from wpg_ros.runtime.launch import run_suite

    summary = run_suite(tmp_path, cmd_vel=TWIST, cmd_vel_time=4.0, quiet=True)
    plans = [m for _, _, m in read_messages(tmp_path / "run.mcap", topics=["/wpg/footsteps"])]
    assert len(plans) >= 3  # first plan, replans, the stop
    assert all(m.header.stamp == plans[0].header.stamp for m in plans)
    rows = [soles_from_pose_array(m) for m in plans]
    for a, b in zip(rows, rows[1:]):  # each keeps what was walked
        n = min(len(a), len(b)) - 2
        assert n >= 3 and np.allclose(a[:n], b[:n], atol=1e-12)
    # every twist step: 3.5 cm along the support sole, 0.07 rad of turn per step pair
    last = rows[-1]
    steps = last[2:]
    rel_yaw = np.diff(steps[:, 2])
    assert np.all(np.abs(rel_yaw[:-1]) <= 2 * 0.1 * 0.7 + 1e-9)
    # ends side by side: parallel, 0.1 m apart, the mid-stance frame turned by the walk
    a, b = last[-2], last[-1]
    assert abs(a[2] - b[2]) < 1e-9
    assert math.hypot(a[0] - b[0], a[1] - b[1]) == pytest.approx(0.1, abs=1e-6)
    assert a[2] > 0.2  # it did turn left
    # the pattern-generator targets on the executed (replanned) walk
    assert summary["joint_limit_violations"] == 0
    assert summary["support_margin_min"] > 0.0
    assert summary["foot_placement_error_max"] < 1e-3
    assert summary["gaze_error_max_deg"] < 1.0
    assert summary["zmp_error_stage2"]["max"] < summary["zmp_error_stage1"]["max"] / 5
    data = read_run(tmp_path / "run.mcap").series
    assert_commands_safe(data["/joint_commands"], NaoModel())
    com = data["/wpg/com/corrected"]
    c = np.array([com[k][:2] for k in sorted(com)])
    assert np.linalg.norm(np.diff(c, axis=0), axis=1).max() < 0.005  # continuous CoM
