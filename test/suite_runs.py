"""Session-wide runs of the node suite shared by test_equivalence, test_bags and test_demo
(each run starts every node as its own process and walks once, ~20-30 s on 2 cores)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
sys.path.insert(0, str(ROOT / "scripts"))

import record_bags  # noqa: E402


def bag_inputs(path):
    """(footsteps (n, 3) or None, goal (3,) or None, landmark (3,)) recorded in a bag."""
    from wpg_msgs_py.convert import point_from_msg, soles_from_pose_array, xytheta_from_pose
    from wpg_ros.recording.mcap_io import read_messages

    footsteps = goal = landmark = None
    for topic, _, msg in read_messages(path, topics=["/wpg/footstep_goals", "/goal_pose",
                                                     "/landmark"]):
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
    from wpg_core.zmp_reference import build_timeline
    from wpg_ros.recording.run_reader import read_run
    from wpg_core.config import load_pattern_params

    p = load_pattern_params(None)
    run = read_run(path)
    data, plan, start = run.series, run.plan, run.plan_start
    n = build_timeline(plan, p.timing, p.sample_time).n_samples
    cmd = data["/joint_commands"]
    return np.array([cmd[k] for k in range(start, start + n)])


#: one run per session, whichever test module asks first (fixtures imported into several
#: modules are separate fixtures for pytest, so the result is cached here)
_RUNS: dict[str, tuple] = {}


@pytest.fixture
def footsteps_run(tmp_path_factory):
    """The inputs of bags/footsteps_short.mcap walked by the suite (run_suite)."""
    if "footsteps" not in _RUNS:
        from wpg_ros.runtime.launch import run_suite

        footsteps, _, landmark = bag_inputs(BAGS / "footsteps_short.mcap")
        out = tmp_path_factory.mktemp("footsteps_run")
        summary = run_suite(out, footsteps=footsteps, landmark=landmark, quiet=True)
        _RUNS["footsteps"] = (out, summary)
    return _RUNS["footsteps"]


@pytest.fixture
def goal_run(tmp_path_factory):
    """``wpg demo`` on the goal and landmark of bags/goal_short.mcap (the console script)."""
    if "goal" not in _RUNS:
        _, goal, landmark = bag_inputs(BAGS / "goal_short.mcap")
        out = tmp_path_factory.mktemp("goal_run")
        proc = subprocess.run([str(ROOT / ".venv/bin/wpg"), "demo", "--goal", *map(str, goal),
                               "--landmark", *map(str, landmark), "--out", str(out)],
                              capture_output=True, text=True, timeout=400)
        _RUNS["goal"] = (out, proc)
    return _RUNS["goal"]
