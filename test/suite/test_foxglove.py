"""foxglove_bridge serves the live topics over the Foxglove WebSocket protocol: a plain
WebSocket client (subprotocol foxglove.websocket.v1, or its successor foxglove.sdk.v1: the
only one foxglove-sdk 0.30 accepts, same messages) reads serverInfo and the advertised
channels (cdr, ros2msg schemas), subscribes to /tf, /joint_commands and /robot_description and
decodes the binary message frames (opcode 1, subscription id u32 LE, log time u64 LE, payload):
/joint_commands with rclpy, /tf with wpg_msgs_py.tf, throttled to max_rate_hz and >= 30 Hz."""

from __future__ import annotations

import asyncio
import threading
import time

import numpy as np
import pinocchio as pin

from wpg_core.model import nao_model
from wpg_testing.foxglove import foxglove_client, free_port

RATE_HZ = 40.0
FEED_S = 3.0


def test_the_bridge_serves_tf_and_joint_commands_to_a_websocket_client(nao):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from wpg_msgs_py.convert import joint_state, pose_stamped_from_se3, time_from_ns
    from wpg_msgs_py.tf import tf_message_from
    from wpg_msgs_py.topics import BASE_POSE, JOINT_COMMANDS
    from wpg_testing.ros import ros_graph

    port = free_port()
    q = pin.neutral(nao.model)
    q[7 + 3], q[7 + 9] = 0.4, 0.3  # knees bent
    with ros_graph() as (_env, procs, probe):
        procs.start_node(
            "wpg_ros.nodes.foxglove_bridge",
            name="foxglove_bridge",
            params={"port": port, "max_rate_hz": RATE_HZ},
        )
        probe.wait_for_subscribers(JOINT_COMMANDS)
        probe.wait_for_subscribers(BASE_POSE)
        result: dict = {}
        topics = ["/tf", "/joint_commands", "/robot_description"]
        client = threading.Thread(
            target=lambda: result.update(
                zip(("info", "channels", "got"), asyncio.run(foxglove_client(port, topics, FEED_S)))
            )
        )
        client.start()
        k, t0 = 0, time.monotonic()
        while client.is_alive():  # the 100 Hz streams, for the client's whole window
            stamp = time_from_ns(k * 10_000_000)
            qk = q.copy()
            qk[0] = 0.001 * k
            probe.publish(JOINT_COMMANDS, joint_state(qk[7:], stamp))
            probe.publish(BASE_POSE, pose_stamped_from_se3(pin.XYZQUATToSE3(qk[:7]), stamp))
            probe.executor.spin_once(timeout_sec=0)
            k += 1
            time.sleep(max(t0 + 0.01 * k - time.monotonic(), 0.0))
        client.join()
    assert result, "the client failed"
    assert result["info"]["name"] == "wpg"
    chans = result["channels"]
    assert chans["/joint_commands"]["encoding"] == "cdr"
    assert chans["/joint_commands"]["schemaName"] == "sensor_msgs/msg/JointState"
    assert chans["/tf"]["schemaEncoding"] == "ros2msg"
    assert "geometry_msgs/TransformStamped" in chans["/tf"]["schema"]
    got = result["got"]
    [(_, _, urdf)] = got["/robot_description"][:1]  # latched: sent on subscription
    assert deserialize_message(urdf, String).data.startswith("<?xml")
    for topic in ("/joint_commands", "/tf"):
        times = np.array([t for t, _, _ in got[topic]])
        assert len(times) > 10, topic
        rate = (len(times) - 1) / (times[-1] - times[0])
        assert 30.0 <= rate <= RATE_HZ * 1.15, (topic, rate)
    cmd = deserialize_message(got["/joint_commands"][-1][2], JointState)
    assert len(cmd.position) == 22 and cmd.position[3] == 0.4
    model = nao_model()
    data = model.createData()
    for _, _, payload in got["/tf"][-3:]:
        frames = {child: (parent, t, r) for _, parent, child, t, r in tf_message_from(payload)}
        parent, t, _ = frames["base"]
        assert parent == "world"
        qk = q.copy()
        qk[0] = t[0]
        pin.framesForwardKinematics(model, data, qk)
        np.testing.assert_allclose(t, data.oMf[model.getFrameId("base")].translation, atol=1e-9)
        assert {"RTibia", "LTibia", "Head"} <= set(frames)
