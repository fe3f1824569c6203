"""Item 7: the reference bags in bags/ (scripts/record_bags.py), replayed: the inputs of each
bag through the node suite give its /joint_commands again (1e-6 rad). The bag files themselves
(size, the ``rosbags`` reader): test/ros/test_bag_files.py.
"""

from pathlib import Path

import numpy as np

from wpg_testing.suite import BAGS, commands_from_plan_start

STALE = (
    "if the planner, the pattern parameters or the IK changed on purpose, regenerate the "
    "bags: .venv/bin/python scripts/record_bags.py"
)


def _compare(run_mcap: Path, bag: Path):
    from wpg_msgs_py.convert import soles_from_pose_array
    from wpg_ros.recording.mcap_io import read_messages

    plans = [
        [soles_from_pose_array(m) for _, _, m in read_messages(path, topics=["/wpg/footsteps"])][-1]
        for path in (run_mcap, bag)
    ]
    assert plans[0].shape == plans[1].shape and np.allclose(*plans, atol=1e-12), (
        f"{bag.name}: the replay planned other footsteps; {STALE}"
    )
    online = commands_from_plan_start(run_mcap)
    recorded = commands_from_plan_start(bag)
    assert online.shape == recorded.shape
    err = np.abs(online - recorded).max()
    assert err < 1e-6, f"{bag.name}: max |replay - bag| = {err:.3g} rad; {STALE}"


def test_replay_footsteps_bag(footsteps_run):
    out, _ = footsteps_run
    _compare(out / "run.mcap", BAGS / "footsteps_short.mcap")


def test_replay_goal_bag(goal_run):
    out, proc = goal_run
    assert proc.returncode == 0, proc.stderr[-2000:]
    _compare(out / "run.mcap", BAGS / "goal_short.mcap")
