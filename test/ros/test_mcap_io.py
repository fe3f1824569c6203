"""MCAP written by McapRosWriter opens with independent readers (rosbags, mcap_ros2)."""

import time

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from wpg_msgs_py import topics as T
from wpg_msgs_py.convert import (
    joint_positions,
    joint_state,
    point_from_msg,
    point_stamped,
    pose_array_from_soles,
    pose_stamped_from_xytheta,
    soles_from_pose_array,
    time_to_ns,
    xytheta_from_pose,
)
from wpg_ros.recording.mcap_io import (
    McapError,
    McapRosWriter,
    cdr_length,
    channel_info,
    read_messages,
    serialize,
)

N = 20


def _write_sample(path, rng):
    q = rng.uniform(-0.5, 0.5, size=(N, 22))
    zmp = rng.normal(size=(N, 3))
    with McapRosWriter(path) as w:
        w.write(T.FOOTSTEPS.name, pose_array_from_soles([[0, 0, 0], [0.05, 0.1, 0.1]]), 0)
        w.write(T.LANDMARK.name, point_stamped([1.0, 1.0, 0.5]), 0)
        for k in range(N):
            ns = k * 10_000_000
            w.write(T.JOINT_COMMANDS.name, joint_state(q[k], ns * 1e-9), ns)
            w.write(T.ZMP_REFERENCE.name, point_stamped(zmp[k], ns * 1e-9), ns)
            w.write(
                T.BASE_POSE.name, pose_stamped_from_xytheta(0.01 * k, 0.0, 0.02 * k, ns * 1e-9), ns
            )
        w.write(
            T.DIAGNOSTICS.name,
            DiagnosticArray(
                status=[
                    DiagnosticStatus(
                        level=DiagnosticStatus.WARN,
                        name="wpg: test",
                        message="hé",
                        values=[KeyValue(key="k", value="v")],
                    )
                ]
            ),
            N * 10_000_000,
        )
    return q, zmp


def test_written_file_is_complete_and_atomic(tmp_path, rng):
    path = tmp_path / "run.mcap"
    _write_sample(path, rng)
    assert path.exists() and not (tmp_path / "run.mcap.tmp").exists()
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    info = channel_info(path)
    assert info[T.JOINT_COMMANDS.name]["count"] == N
    for topic, ch in info.items():
        assert ch["encoding"] == "cdr" and ch["schema_encoding"] == "ros2msg"
        assert ch["type"] == T.BY_NAME[topic].type_name
        profiles = yaml.safe_load(ch["metadata"]["offered_qos_profiles"])
        assert isinstance(profiles, list) and profiles[0]["reliability"] == "reliable"
        assert ch["metadata"]["topic_type_hash"].startswith("RIHS01_")
    assert (
        yaml.safe_load(info["/landmark"]["metadata"]["offered_qos_profiles"])[0]["durability"]
        == "transient_local"
    )
    bag = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert bag["version"] == 9 and bag["storage_identifier"] == "mcap"
    assert bag["message_count"] == 3 * N + 3


def test_rosbags_anyreader_reads_values(tmp_path, rng):
    from rosbags.highlevel import AnyReader

    path = tmp_path / "run.mcap"
    q, zmp = _write_sample(path, rng)
    got = {}
    with AnyReader([path]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns["/landmark"].ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
        for conn, t, raw in reader.messages():
            got.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    cmds = got[T.JOINT_COMMANDS.name]
    assert [t for t, _ in cmds] == [k * 10_000_000 for k in range(N)]
    np.testing.assert_array_equal(np.array([m.position for _, m in cmds]), q)
    assert list(cmds[0][1].name) == list(joint_state(q[0]).name)
    np.testing.assert_array_equal(
        np.array([[m.point.x, m.point.y, m.point.z] for _, m in got[T.ZMP_REFERENCE.name]]), zmp
    )
    diag = got[T.DIAGNOSTICS.name][0][1]
    assert diag.status[0].message == "hé" and diag.status[0].level == 1


@pytest.mark.filterwarnings(
    "ignore::DeprecationWarning"
)  # read_ros2_messages imports a deprecated shim
def test_mcap_ros2_reader_reads_values(tmp_path, rng):
    from mcap_ros2.reader import read_ros2_messages

    path = tmp_path / "run.mcap"
    q, zmp = _write_sample(path, rng)
    cmds = [m for m in read_ros2_messages(str(path), topics=[T.JOINT_COMMANDS.name])]
    assert len(cmds) == N
    np.testing.assert_array_equal(np.array([m.ros_msg.position for m in cmds]), q)
    assert cmds[3].ros_msg.header.stamp.nanosec == 30_000_000
    foot = next(read_ros2_messages(str(path), topics=[T.FOOTSTEPS.name])).ros_msg
    assert len(foot.poses) == 2 and foot.poses[1].position.y == pytest.approx(0.1)


def test_own_reader_round_trip(tmp_path, rng):
    path = tmp_path / "run.mcap"
    q, zmp = _write_sample(path, rng)
    msgs = list(read_messages(path))
    assert [t for t, _ in [(m[1], 0) for m in msgs]] == sorted(m[1] for m in msgs)
    cmds = [m for topic, _, m in msgs if topic == T.JOINT_COMMANDS.name]
    np.testing.assert_array_equal(np.array([joint_positions(m) for m in cmds]), q)
    zs = [point_from_msg(m) for _, _, m in read_messages(path, topics=[T.ZMP_REFERENCE.name])]
    np.testing.assert_array_equal(np.array(zs), zmp)
    base = [m for topic, _, m in msgs if topic == T.BASE_POSE.name]
    np.testing.assert_allclose(xytheta_from_pose(base[5]), [0.05, 0.0, 0.1], atol=1e-12)
    steps = next(m for topic, _, m in msgs if topic == T.FOOTSTEPS.name)
    np.testing.assert_allclose(soles_from_pose_array(steps)[1], [0.05, 0.1, 0.1], atol=1e-12)
    assert time_to_ns(cmds[7].header.stamp) == 70_000_000


def test_error_leaves_no_file(tmp_path):
    path = tmp_path / "out" / "run.mcap"
    with pytest.raises(RuntimeError, match="boom"):
        with McapRosWriter(path) as w:
            w.write(T.ZMP_REAL.name, point_stamped([0, 0, 0]), 0)
            raise RuntimeError("boom")
    assert not path.exists() and not path.with_name("run.mcap.tmp").exists()


def test_type_mismatch_and_closed_writer(tmp_path):
    w = McapRosWriter(tmp_path / "x.mcap")
    with pytest.raises(McapError, match="carries sensor_msgs/msg/JointState"):
        w.write(T.JOINT_STATES.name, point_stamped([0, 0, 0]), 0)
    with pytest.raises(McapError, match="pass msg_type"):
        w.write_raw("/not_a_contract_topic", b"\x00\x01\x00\x00", 0)
    w.write_raw("/custom", serialize_message(JointState()), 5, msg_type=JointState)
    w.close()
    with pytest.raises(McapError, match="closed"):
        w.write(T.ZMP_REAL.name, point_stamped([0, 0, 0]), 0)
    [(topic, t, msg)] = list(read_messages(tmp_path / "x.mcap"))
    assert topic == "/custom" and t == 5 and isinstance(msg, JointState)


def test_serialize_trims_rclpy_padding():
    """rclpy hands back FastDDS's size *estimate*; the writer stores the exact CDR length."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    cases = [
        joint_state(np.arange(22) * 0.1, 0.5),
        JointState(name=["x"], effort=[2.0]),
        JointState(),
        point_stamped([1, 2, 3]),
        pose_array_from_soles([[0, 0, 0]] * 3),
        DiagnosticArray(status=[DiagnosticStatus(name="é", values=[KeyValue(key="a")])]),
    ]
    for msg in cases:
        data = serialize(msg)
        assert len(data) == cdr_length(msg) <= len(serialize_message(msg))
        assert deserialize_message(data, type(msg)) == msg
        tname = T.type_name(msg)
        again = store.serialize_cdr(store.deserialize_cdr(data, tname), tname)
        assert len(again) == len(data)


def test_write_speed_800_samples_12_topics(tmp_path):
    """Report only (no timing assertion): the offline generator writes ~800 x 12 messages."""
    n = 800
    streams = [T.ZMP_REFERENCE, T.ZMP_PREVIEW, T.ZMP_REAL, T.COM_REFERENCE, T.COM_CORRECTED]
    msgs = []
    for k in range(n):
        t = k * 0.01
        ns = k * 10_000_000
        msgs += [(s.name, point_stamped([t, 0.05, 0.27], t), ns) for s in streams]
        msgs += [
            (T.JOINT_COMMANDS.name, joint_state(np.zeros(22), t), ns),
            (T.JOINT_STATES.name, joint_state(np.zeros(22), t), ns),
            (T.BASE_POSE.name, pose_stamped_from_xytheta(t, 0, 0, t), ns),
            (T.BASE_POSE_MEASURED.name, pose_stamped_from_xytheta(t, 0, 0, t), ns),
            (T.LANDMARK.name, point_stamped([1, 1, 0.5], t), ns),
            (T.GOAL_POSE.name, pose_stamped_from_xytheta(1, 0, 0, t), ns),
            (T.FOOTSTEPS.name, pose_array_from_soles([[0, 0, 0], [0.05, 0.1, 0]] * 4, t), ns),
        ]
    t0 = time.perf_counter()
    with McapRosWriter(tmp_path / "speed.mcap") as w:
        for topic, msg, ns in msgs:
            w.write(topic, msg, ns)
    dt = time.perf_counter() - t0
    print(
        f"\nMcapRosWriter: {len(msgs)} messages in {dt * 1e3:.0f} ms "
        f"({dt / len(msgs) * 1e6:.1f} us/message)"
    )
    assert w.message_count == n * 12
