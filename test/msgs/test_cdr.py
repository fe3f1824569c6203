"""wpg_msgs_py.cdr against rclpy's own serializer (a second implementation): rclpy's
``deserialize_message`` reads every writer's bytes back into the message, the bytes equal
``serialize_message``'s outside padding (rclpy leaves it uninitialised), and every reader gets
the fields back from rclpy's bytes."""

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import (
    Point,
    PointStamped,
    Pose,
    PoseStamped,
    Quaternion,
    Transform,
    Twist,
    Vector3,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from wpg_core.joints import JOINT_NAMES
from wpg_msgs_py import cdr

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
stamps = st.integers(min_value=-(2**31) * 10**9, max_value=(2**31 - 1) * 10**9 + 999_999_999)
frames = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_/", max_size=12)
names = st.lists(st.text(alphabet="ABCRLHipKneYawPitchol", min_size=0, max_size=14), max_size=8)


def _same_wire(ours: bytes, msg) -> None:
    theirs = serialize_message(msg)
    assert deserialize_message(ours, type(msg)) == msg
    # byte for byte outside padding: ours pads with zeros, rclpy's padding is uninitialised
    # (and its buffer can run past the message), so compare where ours is not zero
    assert len(theirs) >= len(ours)
    nonzero = [i for i, b in enumerate(ours) if b]
    assert bytes(theirs[i] for i in nonzero) == bytes(ours[i] for i in nonzero)


def _time(ns):
    sec, nsec = divmod(ns, 10**9)
    return Time(sec=sec, nanosec=nsec)


@settings(max_examples=60, deadline=None)
@given(stamps, frames, st.lists(finite, min_size=3, max_size=3))
def test_point_stamped(stamp, frame, xyz):
    msg = PointStamped()
    msg.header.stamp, msg.header.frame_id = _time(stamp), frame
    msg.point = Point(x=xyz[0], y=xyz[1], z=xyz[2])
    data = cdr.point_stamped(stamp, frame, xyz)
    _same_wire(data, msg)
    s, f, p = cdr.point_stamped_from(serialize_message(msg))
    assert (s, f, p.tolist()) == (stamp, frame, xyz)
    assert cdr.header_of(data) == (stamp, frame)


@settings(max_examples=60, deadline=None)
@given(stamps, frames, st.lists(finite, min_size=7, max_size=7))
def test_pose_stamped(stamp, frame, v):
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = _time(stamp), frame
    msg.pose = Pose(
        position=Point(x=v[0], y=v[1], z=v[2]),
        orientation=Quaternion(x=v[3], y=v[4], z=v[5], w=v[6]),
    )
    _same_wire(cdr.pose_stamped(stamp, frame, v[:3], v[3:]), msg)
    s, f, got = cdr.pose_stamped_from(serialize_message(msg))
    assert (s, f, got.tolist()) == (stamp, frame, v)


@settings(max_examples=60, deadline=None)
@given(stamps, frames, st.lists(st.lists(finite, min_size=7, max_size=7), max_size=5))
def test_pose_array(stamp, frame, rows):
    from geometry_msgs.msg import PoseArray

    msg = PoseArray()
    msg.header.stamp, msg.header.frame_id = _time(stamp), frame
    msg.poses = [
        Pose(
            position=Point(x=r[0], y=r[1], z=r[2]),
            orientation=Quaternion(x=r[3], y=r[4], z=r[5], w=r[6]),
        )
        for r in rows
    ]
    _same_wire(cdr.pose_array(stamp, frame, np.array(rows).reshape(-1, 7)), msg)
    s, f, got = cdr.pose_array_from(serialize_message(msg))
    assert (s, f, got.tolist()) == (stamp, frame, rows)


@settings(max_examples=80, deadline=None)
@given(stamps, frames, names, st.data())
def test_joint_state(stamp, frame, joint_names, data):
    n = len(joint_names)
    pos = data.draw(st.lists(finite, min_size=n, max_size=n))
    vel = data.draw(st.sampled_from([[], pos[::-1]]))
    eff = data.draw(st.lists(finite, max_size=3))
    msg = JointState(name=joint_names, position=pos, velocity=vel, effort=eff)
    msg.header.stamp, msg.header.frame_id = _time(stamp), frame
    wire = serialize_message(msg)
    _same_wire(cdr.joint_state(stamp, joint_names, pos, vel, eff, frame), msg)
    s, f, nm, p, v, e = cdr.joint_state_from(wire)
    assert (s, f, nm) == (stamp, frame, joint_names)
    assert (p.tolist(), v.tolist(), e.tolist()) == (pos, vel, eff)


def test_joint_state_of_the_contract_joints():
    q = np.linspace(-1.0, 1.0, len(JOINT_NAMES))
    msg = JointState(name=list(JOINT_NAMES), position=q.tolist(), velocity=(2 * q).tolist())
    msg.header.stamp = _time(1_230_000_000)
    _same_wire(cdr.joint_state(1_230_000_000, JOINT_NAMES, q, 2 * q), msg)
    back = deserialize_message(cdr.joint_state(1_230_000_000, JOINT_NAMES, q, 2 * q), JointState)
    assert list(back.name) == list(JOINT_NAMES) and np.array_equal(back.position, q)


@given(stamps)
def test_clock(stamp):
    _same_wire(cdr.clock(stamp), Clock(clock=_time(stamp)))


@settings(max_examples=60, deadline=None)
@given(stamps, frames, names, st.data())
def test_multi_dof_trajectory(stamp, frame, joint_names, data):
    n = data.draw(st.integers(0, 4))
    rows = [data.draw(st.lists(finite, min_size=7, max_size=7)) for _ in range(n)]
    msg = MultiDOFJointTrajectory(joint_names=joint_names)
    msg.header.stamp, msg.header.frame_id = _time(stamp), frame
    msg.points = [
        MultiDOFJointTrajectoryPoint(
            transforms=[
                Transform(
                    translation=Vector3(x=r[0], y=r[1], z=r[2]),
                    rotation=Quaternion(x=r[3], y=r[4], z=r[5], w=r[6]),
                )
                for r in rows
            ]
        )
    ]
    wire = serialize_message(msg)
    _same_wire(cdr.multi_dof_trajectory(stamp, frame, joint_names, np.reshape(rows, (-1, 7))), msg)
    s, f, nm, points = cdr.multi_dof_trajectory_from(wire)
    assert (s, f, nm) == (stamp, frame, joint_names)
    assert len(points) == 1 and points[0].tolist() == rows


def test_trajectory_reader_skips_velocities_and_reads_every_point():
    a, b = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0], [4.0, 5.0, 6.0, 0.0, 0.0, 1.0, 0.0]
    tw = Twist(linear=Vector3(x=7.0), angular=Vector3(z=8.0))
    msg = MultiDOFJointTrajectory(
        joint_names=["x"],
        points=[
            MultiDOFJointTrajectoryPoint(
                transforms=[
                    Transform(
                        translation=Vector3(x=a[0], y=a[1], z=a[2]), rotation=Quaternion(w=1.0)
                    )
                ],
                velocities=[tw],
                accelerations=[tw, tw],
            ),
            MultiDOFJointTrajectoryPoint(
                transforms=[
                    Transform(
                        translation=Vector3(x=b[0], y=b[1], z=b[2]),
                        rotation=Quaternion(z=1.0, w=0.0),
                    )
                ]
            ),
        ],
    )
    _, _, _, points = cdr.multi_dof_trajectory_from(serialize_message(msg))
    assert [p.tolist() for p in points] == [[a], [b]]


def test_big_endian_is_read():
    # the same PointStamped as a big-endian writer would send it
    import struct

    body = struct.pack(">iII", 3, 7, 6) + b"world\x00" + b"\x00" * 6 + struct.pack(">3d", 1, 2, 3)
    stamp, frame, p = cdr.point_stamped_from(b"\x00\x00\x00\x00" + body)
    assert (stamp, frame, p.tolist()) == (3_000_000_007, "world", [1.0, 2.0, 3.0])


@pytest.mark.parametrize("data", [b"", b"\x00\x01", b"\x07\x01\x00\x00" + bytes(40)])
def test_not_cdr_is_refused(data):
    with pytest.raises(cdr.CdrError, match="not a plain CDR"):
        cdr.point_stamped_from(data)


def test_truncated_and_absurd_counts_are_refused():
    wire = cdr.joint_state(0, JOINT_NAMES, np.zeros(len(JOINT_NAMES)))
    with pytest.raises(cdr.CdrError, match="truncated|sequence"):
        cdr.joint_state_from(wire[:-9])
    bad = bytearray(wire)
    bad[20:24] = (10**6).to_bytes(4, "little")  # the name count, after stamp and ""
    with pytest.raises(cdr.CdrError, match="sequence of 1000000"):
        cdr.joint_state_from(bytes(bad))


def test_expected_names_are_a_shortcut_not_an_assumption():
    q = np.arange(len(JOINT_NAMES), dtype=float)
    same = serialize_message(JointState(name=list(JOINT_NAMES), position=q.tolist()))
    other = list(JOINT_NAMES[1:]) + [JOINT_NAMES[0]]
    moved = serialize_message(JointState(name=other, position=q.tolist()))
    assert cdr.joint_state_from(same, JOINT_NAMES)[2] == list(JOINT_NAMES)
    assert cdr.joint_state_from(moved, JOINT_NAMES)[2] == other  # parsed, not assumed
    assert np.array_equal(cdr.joint_state_from(moved, JOINT_NAMES)[3], q)
