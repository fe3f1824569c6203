"""Item 7: the reference bags in bags/ (scripts/record_bags.py) as files: small, and every bag
opens with the independent ``rosbags`` reader (ROS 2 MCAP profile, CDR, QoS metadata). Replaying
them through the node suite: test/suite/test_bags.py.
"""

from pathlib import Path

import numpy as np
import pytest

from wpg_testing.suite import BAGS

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
        for name in (
            "/joint_commands",
            "/wpg/footsteps",
            "/landmark",
            "/wpg/zmp/real",
            "/wpg/zmp/real_stage1",
            "/joint_states",
            "/diagnostics",
        ):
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
