"""Item 7: the reference bags in bags/ (scripts/record_bags.py).

Every bag opens with the independent ``rosbags`` reader (ROS 2 MCAP profile, CDR, QoS metadata);
replaying a bag's inputs through the node suite gives its /joint_commands again (1e-6 rad).
"""

from pathlib import Path

import numpy as np
import pytest

from suite_runs import BAGS, commands_from_plan_start, footsteps_run, goal_run  # noqa: F401

CONTRACT_INPUTS = {"/wpg/footstep_goals", "/goal_pose", "/landmark"}
BAG_FILES = sorted(BAGS.glob("*.mcap"))


def test_bags_exist_and_are_small():
    assert {p.name for p in BAG_FILES} >= {"footsteps_short.mcap", "goal_short.mcap"}
    for p in BAG_FILES:
        assert p.stat().st_size < 2e6, p


@pytest.mark.parametrize("path", BAG_FILES, ids=lambda p: p.name)
def test_bag_opens_with_rosbags(path: Path):
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        topics = {c.topic: c for c in reader.connections}
        for name in ("/joint_commands", "/wpg/footsteps", "/landmark", "/wpg/zmp/real",
                     "/wpg/zmp/real_stage1", "/joint_states", "/diagnostics"):
            assert name in topics, name
        assert topics["/joint_commands"].msgtype == "sensor_msgs/msg/JointState"
        qos = topics["/wpg/footsteps"].ext.offered_qos_profiles[0]
        assert qos.durability.name == "TRANSIENT_LOCAL" and qos.reliability.name == "RELIABLE"
        assert topics["/joint_commands"].ext.offered_qos_profiles[0].durability.name == "VOLATILE"
        n = 0
        for conn, _, raw in reader.messages(connections=[topics["/joint_commands"]]):
            msg = reader.deserialize(raw, conn.msgtype)
            assert len(msg.name) == 22 and np.all(np.isfinite(msg.position))
            n += 1
        assert n > 300
        inputs = {c.topic for c in reader.connections if c.msgcount} & CONTRACT_INPUTS
        assert "/landmark" in inputs and inputs & {"/wpg/footstep_goals", "/goal_pose"}


STALE = ("if the planner, the pattern parameters or the IK changed on purpose, regenerate the "
         "bags: .venv/bin/python scripts/record_bags.py")


def _compare(run_mcap: Path, bag: Path):
    from wpg_msgs_py.convert import soles_from_pose_array
    from wpg_ros.recording.mcap_io import read_messages

    plans = [[soles_from_pose_array(m) for _, _, m in
              read_messages(path, topics=["/wpg/footsteps"])][-1] for path in (run_mcap, bag)]
    assert plans[0].shape == plans[1].shape and np.allclose(*plans, atol=1e-12), (
        f"{bag.name}: the replay planned other footsteps; {STALE}")
    online = commands_from_plan_start(run_mcap)
    recorded = commands_from_plan_start(bag)
    assert online.shape == recorded.shape
    err = np.abs(online - recorded).max()
    assert err < 1e-6, f"{bag.name}: max |replay - bag| = {err:.3g} rad; {STALE}"


def test_replay_footsteps_bag(footsteps_run):  # noqa: F811
    out, _ = footsteps_run
    _compare(out / "run.mcap", BAGS / "footsteps_short.mcap")


def test_replay_goal_bag(goal_run):  # noqa: F811
    out, proc = goal_run
    assert proc.returncode == 0, proc.stderr[-2000:]
    _compare(out / "run.mcap", BAGS / "goal_short.mcap")
