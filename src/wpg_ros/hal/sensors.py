"""Foot force sensors and IMU of a nao_hal backend as ROS messages (published by nao_hal when the
backend measures them, e.g. ``backend:=mujoco``).

- ``/wpg/foot_wrench/left``, ``/wpg/foot_wrench/right`` (geometry_msgs/WrenchStamped): each
  foot's load from its 4 FSRs, in its sole frame (``l_sole``/``r_sole``) about the sole origin:
  force (0, 0, Σf), torque (Σ y f, −Σ x f, 0);
- ``/wpg/fsr`` (sensor_msgs/JointState): the 8 raw FSR forces (N) in ``effort``, ``name`` =
  LFsrFL … RFsrRR (LoLA order);
- ``/imu`` (sensor_msgs/Imu): torso IMU: orientation (world), angular velocity, linear
  acceleration (specific force), frame ``imu``.

Why JointState for the raw FSRs: it is the common_interfaces message with a header stamp (sim
time in lock-step, needed to align samples in a recording) *and* a name per value, so the 8
readings stay self-describing; ``std_msgs/Float32MultiArray`` has neither a stamp nor names
(only a layout label) and is deprecated for new interfaces.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Imu, JointState

from wpg_core.joints import FSR_NAMES, SOLE_FRAME
from wpg_msgs_py.convert import to_time
from wpg_msgs_py.topics import FOOT_WRENCH, FSR, IMU, Topic
from wpg_ros.hal.backends import BackendSensors


def fsr_message(fsr, stamp) -> JointState:
    msg = JointState()
    msg.header.stamp = to_time(stamp)
    msg.name = list(FSR_NAMES)
    msg.effort = [float(v) for v in fsr]
    return msg


def wrench_message(force, torque, stamp, frame_id: str) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = frame_id
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z = (float(v) for v in force)
    t.x, t.y, t.z = (float(v) for v in torque)
    return msg


def imu_message(s: BackendSensors, stamp) -> Imu:
    msg = Imu()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = "imu"
    o = msg.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in s.imu_orientation)
    w, a = msg.angular_velocity, msg.linear_acceleration
    w.x, w.y, w.z = (float(v) for v in s.gyro)
    a.x, a.y, a.z = (float(v) for v in s.accelerometer)
    return msg


class SensorPublisher:
    """Creates the publishers on first use and publishes what the backend measured."""

    def __init__(self, node):
        self.node = node
        self._pubs: dict[str, object] = {}

    def _pub(self, topic: Topic):
        if topic.name not in self._pubs:
            self._pubs[topic.name] = self.node.publisher(topic)
        return self._pubs[topic.name]

    def publish(self, s: BackendSensors | None, stamp) -> None:
        if s is None:
            return
        if s.fsr is not None:
            self._pub(FSR).publish(fsr_message(s.fsr, stamp))
        if s.foot_wrench is not None:
            for side, (force, torque) in s.foot_wrench.items():
                self._pub(FOOT_WRENCH[side]).publish(
                    wrench_message(force, torque, stamp, SOLE_FRAME[side])
                )
        if s.imu_orientation is not None:
            self._pub(IMU).publish(imu_message(s, stamp))
