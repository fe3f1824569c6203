"""wpg_msgs_py: topic table, QoS YAML, conversions (round trips, rejections), schema text."""

import math

import numpy as np
import pinocchio as pin
import pytest
import yaml
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from wpg_core.joints import JOINT_NAMES
from wpg_core.model import JOINT_NAMES as MODEL_JOINT_NAMES
from wpg_msgs_py import qos, schemas, topics
from wpg_msgs_py.convert import (
    joint_positions,
    joint_state,
    joint_state_cdr,
    point_from_msg,
    point_stamped,
    pose_array_from_soles,
    pose_stamped_from_se3,
    pose_stamped_from_xytheta,
    se3_from_pose,
    soles_from_pose_array,
    time_from_ns,
    time_from_sec,
    time_to_ns,
    to_time,
    xytheta_from_pose,
)

CONTRACT_TOPICS = {  # docs/interfaces.md, "Topics" (the public contract)
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/wpg/footstep_goals": "geometry_msgs/msg/PoseArray",
    "/landmark": "geometry_msgs/msg/PointStamped",
    "/wpg/footsteps": "geometry_msgs/msg/PoseArray",
    "/wpg/zmp/reference": "geometry_msgs/msg/PointStamped",
    "/wpg/zmp/preview": "geometry_msgs/msg/PointStamped",
    "/wpg/zmp/real": "geometry_msgs/msg/PointStamped",
    "/wpg/com/reference": "geometry_msgs/msg/PointStamped",
    "/wpg/com/corrected": "geometry_msgs/msg/PointStamped",
    "/wpg/base_pose": "geometry_msgs/msg/PoseStamped",
    "/wpg/base_pose/measured": "geometry_msgs/msg/PoseStamped",
    "/joint_commands": "sensor_msgs/msg/JointState",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


def test_topic_table_matches_contract():
    table = {t.name: t.type_name for t in topics.TOPICS}
    for name, tname in CONTRACT_TOPICS.items():
        assert table[name] == tname
    assert topics.topic("joint_states") is topics.JOINT_STATES
    with pytest.raises(KeyError, match="unknown wpg topic"):
        topics.topic("/nope")
    assert JOINT_NAMES == MODEL_JOINT_NAMES


def test_qos_choices():
    assert (
        topics.LANDMARK.qos.durability.name == "TRANSIENT_LOCAL" and topics.LANDMARK.qos.depth == 1
    )
    assert topics.FOOTSTEPS.qos is qos.LATCHED
    assert topics.GOAL_POSE.qos.durability.name == "VOLATILE"
    assert topics.JOINT_COMMANDS.qos.reliability.name == "RELIABLE"
    assert topics.CLOCK_TOPIC.qos.reliability.name == "BEST_EFFORT"


def test_offered_qos_yaml_layout():
    text = qos.offered_qos_profiles_yaml(qos.LATCHED)
    lines = text.splitlines()
    assert lines[:4] == [
        "- history: keep_last",
        "  depth: 1",
        "  reliability: reliable",
        "  durability: transient_local",
    ]
    assert lines[4:7] == ["  deadline:", "    sec: 9223372036", "    nsec: 854775807"]
    assert lines[-1] == "  avoid_ros_namespace_conventions: false"
    [d] = yaml.safe_load(text)
    assert set(d) == {
        "history",
        "depth",
        "reliability",
        "durability",
        "deadline",
        "lifespan",
        "liveliness",
        "liveliness_lease_duration",
        "avoid_ros_namespace_conventions",
    }
    assert d["liveliness"] == "automatic"
    assert (
        yaml.safe_load(qos.offered_qos_profiles_yaml(qos.CLOCK))[0]["reliability"] == "best_effort"
    )


def test_time_round_trip():
    for ns in (0, 1, 10_000_000, 1_999_999_999, 123 * 10**9 + 5, -1_700_000_000):
        t = time_from_ns(ns)
        assert 0 <= t.nanosec < 10**9 and time_to_ns(t) == ns
    assert time_from_sec(-1.7) == Time(sec=-2, nanosec=300_000_000)
    assert time_to_ns(to_time(0.01)) == 10_000_000
    with pytest.raises(ValueError, match="finite"):
        time_from_sec(float("nan"))
    with pytest.raises(TypeError):
        to_time("1.0")


def test_point_and_pose_round_trips(rng):
    p = rng.normal(size=3)
    msg = point_stamped(p, 1.25)
    assert msg.header.frame_id == "world" and time_to_ns(msg.header.stamp) == 1_250_000_000
    np.testing.assert_array_equal(point_from_msg(msg), p)

    M = pin.SE3.Random()
    back = se3_from_pose(pose_stamped_from_se3(M, 0.0))
    assert back.isApprox(M, 1e-12)

    for x, y, th in [(0.1, -0.2, 0.3), (1.0, 2.0, -3.0), (0.0, 0.0, math.pi - 1e-9)]:
        np.testing.assert_allclose(
            xytheta_from_pose(pose_stamped_from_xytheta(x, y, th)), [x, y, th], atol=1e-12
        )

    soles = [[0.0, 0.0, 0.0], [0.05, 0.1, 0.2], [0.1, -0.05, -0.4]]
    arr = pose_array_from_soles(soles, 0.5)
    assert len(arr.poses) == 3
    np.testing.assert_allclose(soles_from_pose_array(arr), soles, atol=1e-12)


def test_conversions_reject_non_finite():
    with pytest.raises(ValueError, match=r"point\[1\] is nan"):
        point_stamped([0.0, float("nan"), 0.0])
    with pytest.raises(ValueError, match=r"soles\[1\]"):
        pose_array_from_soles([[0, 0, 0], [0, float("inf"), 0]])
    with pytest.raises(ValueError, match="3 numbers"):
        point_stamped([1.0, 2.0])


def test_joint_state_round_trip_and_reorder(rng):
    q = rng.uniform(-1, 1, size=22)
    msg = joint_state(q, 0.01)
    assert list(msg.name) == list(JOINT_NAMES)
    np.testing.assert_array_equal(joint_positions(msg), q)
    perm = rng.permutation(22)
    shuffled = JointState(name=[JOINT_NAMES[i] for i in perm], position=q[perm].tolist())
    np.testing.assert_array_equal(joint_positions(shuffled), q)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda n, p: (n, p[:3] + [float("nan")] + p[4:]), r"position\[3\] \(RKneePitch\) is nan"),
        (lambda n, p: (n, p[:5] + [float("inf")] + p[6:]), r"position\[5\] \(RAnkleRoll\) is inf"),
        (lambda n, p: (n[:-1] + ["Foo"], p), r"name\[21\] 'Foo' is not a known joint"),
        (lambda n, p: (n[:-1], p[:-1]), "missing 1 joint.*LElbowRoll"),
        (lambda n, p: (n[:-1] + [n[0]], p), "'RHipYawPitch' is repeated"),
        (lambda n, p: (n, p[:-1]), "21 values for 22 names"),
    ],
)
@pytest.mark.parametrize("wire", [False, True], ids=["message", "cdr bytes"])
def test_joint_state_rejections(mutate, message, wire):
    names, pos = mutate(list(JOINT_NAMES), [0.0] * 22)
    msg = JointState(name=names, position=pos)
    with pytest.raises(ValueError, match=message):
        joint_positions(serialize_message(msg) if wire else msg)


def test_joint_state_cdr_round_trip_and_reorder(rng):
    q = rng.uniform(-1, 1, size=22)
    data = joint_state_cdr(q, 10_000_000, velocities=2 * q)
    back = deserialize_message(data, JointState)
    assert list(back.name) == list(JOINT_NAMES) and back.header.stamp.nanosec == 10_000_000
    np.testing.assert_array_equal(back.velocity, 2 * q)
    np.testing.assert_array_equal(joint_positions(data), q)
    perm = rng.permutation(22)
    shuffled = JointState(name=[JOINT_NAMES[i] for i in perm], position=q[perm].tolist())
    np.testing.assert_array_equal(joint_positions(serialize_message(shuffled)), q)
    with pytest.raises(ValueError, match=r"JointState.position\[4\] is nan"):
        joint_state_cdr(np.where(np.arange(22) == 4, np.nan, q), 0)


def test_joint_state_builder_rejects_nan():
    q = np.zeros(22)
    q[7] = np.nan
    with pytest.raises(ValueError, match=r"JointState.position\[7\] is nan"):
        joint_state(q)


def _blocks(text):
    """{type: body} of a concatenated ros2msg definition ('' for the root)."""
    out, name, body = {}, "", []
    for line in text.split("\n"):
        if line == "=" * 80:
            out[name] = "\n".join(body)
            name, body = None, []
        elif name is None:
            assert line.startswith("MSG: ")
            name = line[5:]
        else:
            body.append(line)
    out[name] = "\n".join(body)
    return out


def test_schema_joint_state_resolves_nested_types():
    text = schemas.msg_definition("sensor_msgs/msg/JointState")
    blocks = _blocks(text)
    assert list(blocks) == ["", "std_msgs/Header", "builtin_interfaces/Time"]
    assert "std_msgs/Header header" in blocks[""]
    assert "\nstring[] name" in blocks[""] and "\nfloat64[] position" in blocks[""]
    assert "builtin_interfaces/Time stamp" in blocks["std_msgs/Header"]
    assert "\nint32 sec" in blocks["builtin_interfaces/Time"]
    assert "\nuint32 nanosec" in blocks["builtin_interfaces/Time"]
    assert text.startswith(schemas.msg_file_text("sensor_msgs/msg/JointState"))


def test_schema_pose_stamped_and_diagnostic_array():
    pose = _blocks(schemas.msg_definition("geometry_msgs/msg/PoseStamped"))
    assert set(pose) == {
        "",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
    }
    assert "Point position" in pose["geometry_msgs/Pose"]
    assert "float64 w 1" in pose["geometry_msgs/Quaternion"]
    diag = _blocks(schemas.msg_definition("diagnostic_msgs/msg/DiagnosticArray"))
    assert set(diag) == {
        "",
        "diagnostic_msgs/DiagnosticStatus",
        "diagnostic_msgs/KeyValue",
        "std_msgs/Header",
        "builtin_interfaces/Time",
    }
    assert "DiagnosticStatus[] status" in diag[""]
    assert "byte ERROR=2" in diag["diagnostic_msgs/DiagnosticStatus"]
    assert "KeyValue[] values" in diag["diagnostic_msgs/DiagnosticStatus"]
    assert "string key" in diag["diagnostic_msgs/KeyValue"]


def test_schema_decodes_with_mcap_ros2():
    from mcap_ros2._dynamic import generate_dynamic

    for t in topics.TOPICS:
        decoders = generate_dynamic(t.type_name, schemas.msg_definition(t.type_name))
        assert t.type_name in decoders


def test_type_hash_and_errors():
    assert schemas.type_hash("sensor_msgs/msg/JointState").startswith("RIHS01_")
    with pytest.raises(schemas.SchemaError, match="no nope_msgs/msg/Foo.msg"):
        schemas.msg_definition("nope_msgs/msg/Foo")
    with pytest.raises(schemas.SchemaError, match="not a ROS message type"):
        schemas.msg_definition("JointState")


def test_obstacle_markers_round_trip_and_refuse_other_shapes():
    from visualization_msgs.msg import Marker

    from wpg_msgs_py.convert import obstacle_markers, obstacles_from_markers

    shapes = [
        {"circle": {"center": [0.4, -0.1], "radius": 0.12}},
        {"polygon": [[1.0, 0.0], [1.2, 0.0], [1.1, 0.3]]},
    ]
    msg = obstacle_markers(shapes)
    assert msg.markers[0].action == Marker.DELETEALL
    assert msg.markers[1].type == Marker.CYLINDER and msg.markers[1].scale.x == pytest.approx(0.24)
    assert obstacles_from_markers(msg) == shapes
    # DELETE of (ns, id) removes one; DELETEALL clears
    gone = Marker(ns="obstacles", id=0, action=Marker.DELETE)
    msg.markers.append(gone)
    assert obstacles_from_markers(msg) == shapes[1:]
    msg.markers.append(Marker(action=Marker.DELETEALL))
    assert obstacles_from_markers(msg) == []
    msg.markers.append(Marker(type=Marker.SPHERE, action=Marker.ADD))
    with pytest.raises(ValueError, match=r"markers\[\d+\]: type 2 is not an obstacle"):
        obstacles_from_markers(msg)


def test_twist_from_msg_checks_finite_and_planar():
    from wpg_msgs_py.convert import twist_from_msg, twist_msg

    m = twist_msg(0.1, -0.02, 0.3)
    assert (m.linear.x, m.linear.y, m.angular.z) == (0.1, -0.02, 0.3)
    assert twist_from_msg(m).tolist() == [0.1, -0.02, 0.3]
    m.angular.z = float("nan")
    with pytest.raises(ValueError, match=r"\[2\] is nan"):
        twist_from_msg(m)
    m.angular.z, m.angular.x = 0.0, 0.5
    with pytest.raises(ValueError, match="angular.x = 0.5"):
        twist_from_msg(m)
