"""nao_hal on the MuJoCo backend (MujocoBackend, wpg_core.physics): the backend holds the robot
up when commands stop, and the node publishes the physics sensors over DDS (the physics itself:
test/core/test_physics.py)."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from wpg_core.model import NaoModel  # noqa: E402
from wpg_ros.hal.backends import make_backend  # noqa: E402
from wpg_testing.ros import ros_graph, start_hal  # noqa: E402

#: these tests start processes (nodes, wpg): the multi-process part of the suite
pytestmark = pytest.mark.suite

_NAO = NaoModel()
WEIGHT = _NAO.total_mass * _NAO.gravity  # N: the robot standing still on its FSRs

T = 0.01


def test_watchdog_hold_keeps_the_robot_up(stance_q):
    """What nao_hal does when commands stop: the backend keeps getting the last posture."""
    backend = make_backend("mujoco")
    q = backend.reset(stance_q[7:])
    z0 = backend.base_pose().translation[2]
    for _ in range(200):  # 2 s
        q = backend.apply(stance_q[7:], T)
    base = backend.base_pose()
    assert abs(base.translation[2] - z0) < 5e-3
    assert np.degrees(np.arccos(base.rotation[2, 2])) < 2.0
    s = backend.sensors()
    assert s.fsr.shape == (8,) and s.fsr.sum() == pytest.approx(WEIGHT, rel=2e-3)
    assert s.foot_wrench["left"][0][2] + s.foot_wrench["right"][0][2] == pytest.approx(s.fsr.sum())
    np.testing.assert_allclose(q, stance_q[7:], atol=np.radians(1.0))


def test_nao_hal_publishes_physics_sensors():
    from wpg_msgs_py.topics import BASE_POSE_MEASURED, FOOT_WRENCH, FSR, IMU

    with ros_graph() as (env, procs, probe):
        subs = {
            t.name: probe.subscribe(t)
            for t in (FSR, IMU, BASE_POSE_MEASURED, *FOOT_WRENCH.values())
        }
        hal = start_hal(procs, probe, backend="mujoco")
        for _ in range(20):
            hal.send(np.zeros(22))
        probe.spin_until(lambda: all(subs.values()), what="physics sensor topics")
        fsr = subs[FSR.name][-1]
        assert list(fsr.name) == [
            "LFsrFL",
            "LFsrFR",
            "LFsrRL",
            "LFsrRR",
            "RFsrFL",
            "RFsrFR",
            "RFsrRL",
            "RFsrRR",
        ]
        assert sum(fsr.effort) == pytest.approx(WEIGHT, rel=0.05)
        left = subs[FOOT_WRENCH["left"].name][-1]
        assert left.header.frame_id == "l_sole" and left.wrench.force.z > 10.0
        assert subs[IMU.name][-1].linear_acceleration.z == pytest.approx(9.81, abs=0.3)
        assert subs[BASE_POSE_MEASURED.name][-1].pose.position.z > 0.3
