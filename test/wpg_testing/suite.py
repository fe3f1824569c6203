"""What the suite tests read from a run of the node suite: the inputs recorded in a bag, the
executed plan's /joint_commands, the joint-command safety check. The runs themselves are the
fixtures of test/suite/conftest.py."""

from __future__ import annotations

import numpy as np

from wpg_testing import ROOT

BAGS = ROOT / "bags"


def bag_inputs(path):
    """(footsteps (n, 3) or None, goal (3,) or None, landmark (3,)) recorded in a bag."""
    from wpg_msgs_py.convert import point_from_msg, soles_from_pose_array, xytheta_from_pose
    from wpg_ros.recording.mcap_io import read_messages

    footsteps = goal = landmark = None
    for topic, _, msg in read_messages(
        path, topics=["/wpg/footstep_goals", "/goal_pose", "/landmark"]
    ):
        if topic == "/wpg/footstep_goals":
            footsteps = soles_from_pose_array(msg)
        elif topic == "/goal_pose":
            goal = xytheta_from_pose(msg)
        else:
            landmark = point_from_msg(msg)
    return footsteps, goal, landmark


def assert_commands_safe(commands: dict, nao, sample_time: float = 0.01) -> None:
    """Every recorded joint command ({sample: 22 angles}) finite, inside the joint limits and
    below the velocity limits between consecutive samples."""
    q = np.array([commands[k] for k in sorted(commands)])
    assert np.all(np.isfinite(q))
    assert np.all(q >= nao.lower - 1e-9) and np.all(q <= nao.upper + 1e-9)
    assert np.all(np.abs(np.diff(q, axis=0)) <= nao.velocity_limit * sample_time + 1e-9)


def commands_from_plan_start(path) -> np.ndarray:
    """/joint_commands (K, 22) from the executed plan's start sample to its end."""
    from wpg_core.config import load_pattern_params
    from wpg_core.zmp_reference import build_timeline
    from wpg_ros.recording.run_reader import read_run

    p = load_pattern_params(None)
    run = read_run(path)
    data, plan, start = run.series, run.plan, run.plan_start
    n = build_timeline(plan, p.timing, p.sample_time).n_samples
    cmd = data["/joint_commands"]
    return np.array([cmd[k] for k in range(start, start + n)])
