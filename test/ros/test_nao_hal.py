"""nao_hal: limits, rate limits, NaN refusal, watchdog, /diagnostics -- over DDS, HAL in its own
process."""

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import JointState

from wpg_core.joints import JOINT_NAMES
from wpg_core.model import NaoModel
from wpg_msgs_py.convert import joint_positions, joint_state, time_to_ns
from wpg_msgs_py.topics import CLOCK_TOPIC, JOINT_COMMANDS
from wpg_ros.hal.backends import BackendError, KinematicBackend, make_backend
from wpg_ros.hal.safety import SafetyFilter
from wpg_testing.ros import ros_graph, start_hal

#: these tests start processes (nodes, wpg): the multi-process part of the suite
pytestmark = pytest.mark.suite

MODEL = NaoModel()
T = 0.01
J = JOINT_NAMES.index


# --------------------------------------------------------------------------- in-process units


def test_safety_filter_clamps_and_rate_limits():
    f = SafetyFilter(MODEL.lower, MODEL.upper, MODEL.velocity_limit, np.zeros(22))
    target = np.zeros(22)
    target[J("RKneePitch")] = 10.0  # far above the 130 deg limit
    target[J("HeadYaw")] = 0.001  # a small move: not limited
    r = f.step(target, T)
    assert r.clamped == ["RKneePitch"] and r.rate_limited == ["RKneePitch"]
    assert r.sent[J("RKneePitch")] == pytest.approx(MODEL.velocity_limit[J("RKneePitch")] * T)
    assert r.sent[J("HeadYaw")] == pytest.approx(0.001)
    for _ in range(100):
        r = f.step(target, T)
    assert r.sent[J("RKneePitch")] == pytest.approx(MODEL.upper[J("RKneePitch")])
    held = f.step(None, T)
    np.testing.assert_array_equal(held.sent, r.sent)


def test_backends():
    b = make_backend("kinematic")
    assert isinstance(b, KinematicBackend) and b.base_pose() is None
    q = np.linspace(-0.1, 0.1, 22)
    np.testing.assert_array_equal(b.reset(q), q)
    np.testing.assert_array_equal(b.apply(2 * q, T), 2 * q)
    assert make_backend("mujoco").name == "mujoco"  # physics: see test_physics.py
    with pytest.raises(BackendError, match="unknown backend 'gazebo'"):
        make_backend("gazebo")


# --------------------------------------------------------------------------- over DDS


def test_hal_clamps_out_of_limit_command():
    with ros_graph() as (env, procs, probe):
        hal = start_hal(procs, probe)
        clock = probe.subscribe(CLOCK_TOPIC)
        q = np.zeros(22)
        q[J("RKneePitch")] = 3.0  # > 130 deg
        q[J("LShoulderRoll")] = -1.0  # < 0 deg
        upper, lower = MODEL.upper[J("RKneePitch")], MODEL.lower[J("LShoulderRoll")]
        for _ in range(200):
            got = hal.send(q)
            if got[J("RKneePitch")] == pytest.approx(upper):
                break
        assert got[J("RKneePitch")] == pytest.approx(upper)
        assert got[J("LShoulderRoll")] == pytest.approx(lower)
        assert np.all(got <= MODEL.upper + 1e-12) and np.all(got >= MODEL.lower - 1e-12)
        s = hal.wait_status(DiagnosticStatus.WARN, "clamped to joint limits")
        assert "RKneePitch" in s.message
        # lock-step simulated time: the state stamps advance by T per tick, /clock follows
        stamps = [time_to_ns(m.header.stamp) for m in hal.states]
        assert all(b - a == 10_000_000 for a, b in zip(stamps, stamps[1:]))
        probe.spin_until(lambda: len(clock) > 0, what="/clock")


def test_hal_rate_limits_a_jump():
    with ros_graph() as (env, procs, probe):
        hal = start_hal(procs, probe)
        q0 = hal.q.copy()
        target = q0.copy()
        target[J("RHipPitch")] = -1.5  # within limits, a 1.5 rad jump
        before = len(hal.states)
        hal.send(target)
        moved = [
            m
            for m in hal.states[before:]
            if abs(m.position[J("RHipPitch")] - q0[J("RHipPitch")]) > 0
        ]
        first = moved[0] if moved else hal.states[-1]
        step = MODEL.velocity_limit[J("RHipPitch")] * T
        assert first.position[J("RHipPitch")] == pytest.approx(q0[J("RHipPitch")] - step)
        hal.wait_status(DiagnosticStatus.WARN, "rate-limited")


def test_hal_holds_on_nan_and_unknown_names():
    with ros_graph() as (env, procs, probe):
        hal = start_hal(procs, probe)
        q = np.zeros(22)
        q[J("HeadYaw")] = 0.05  # reachable in one tick
        held = hal.send(q, ticks=2)
        assert held[J("HeadYaw")] == pytest.approx(0.05)
        bad = joint_state(q)
        bad.position[J("HeadPitch")] = float("nan")
        after = hal.send(bad)
        np.testing.assert_array_equal(after, held)
        s = hal.wait_status(DiagnosticStatus.ERROR, "refused /joint_commands")
        assert "HeadPitch" in s.message and "nan" in s.message
        unknown = JointState(name=list(JOINT_NAMES[:-1]) + ["Foo"], position=[0.3] * 22)
        np.testing.assert_array_equal(hal.send(unknown), held)
        hal.wait_status(DiagnosticStatus.ERROR, "'Foo' is not a known joint")
        # a valid command again: back to OK, tracking
        hal.send(q)
        hal.wait_status(DiagnosticStatus.OK, "tracking")


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_hal_watchdog_holds_and_warns(mode):
    with ros_graph() as (env, procs, probe):
        hal = start_hal(procs, probe, mode=mode)
        q = np.zeros(22)
        q[J("LElbowYaw")] = 0.04
        sent = 0
        for _ in range(100):
            held = hal.send(q)
            sent += 1
            if held[J("LElbowYaw")] == pytest.approx(0.04):
                break

        def watchdog_after_commands():
            for st in hal.statuses():
                values = {kv.key: kv.value for kv in st.values}
                if "watchdog" in st.message and int(values.get("commands", 0)) >= sent:
                    return st
            return None

        # silence: the watchdog fires after 3 periods, ticks go on, the posture is held
        probe.spin_until(
            lambda: watchdog_after_commands() is not None, what="a watchdog WARN after our commands"
        )
        s = watchdog_after_commands()
        assert s.level == DiagnosticStatus.WARN
        assert "no /joint_commands for 3 periods" in s.message
        ticks = len(hal.states)
        probe.spin_until(lambda: len(hal.states) > ticks + 3, what="ticks during the watchdog")
        np.testing.assert_array_equal(hal.q, held)


def test_a_second_commander_is_refused_with_an_error_and_a_hold():
    """One commander: a second publisher on /joint_commands is an ERROR and nao_hal holds the
    last safe posture; its commands (10 rad, valid names) do not move the robot."""
    with ros_graph() as (env, procs, probe):
        hal = start_hal(procs, probe)
        q0 = hal.send(hal.q.copy())  # the probe commands: fine
        intruder = rclpy.create_node(
            "intruder", context=probe.context, start_parameter_services=False
        )
        pub = intruder.create_publisher(
            JOINT_COMMANDS.type, JOINT_COMMANDS.name, JOINT_COMMANDS.qos
        )
        s = hal.wait_status(DiagnosticStatus.ERROR, "2 publishers on /joint_commands")
        assert "holding the last safe posture" in s.message  # (names: as far as the graph knows)
        bad = q0.copy()
        bad[J("HeadYaw")] = 10.0
        n = len(hal.states)
        for _ in range(20):
            pub.publish(joint_state(bad, 0.0))
            probe.executor.spin_once(timeout_sec=0.01)
        probe.spin_until(lambda: len(hal.states) > n + 3, what="watchdog ticks")
        assert all(np.array_equal(joint_positions(m), q0) for m in hal.states[n:])
        intruder.destroy_node()


def test_only_the_named_commander_is_executed():
    with ros_graph() as (env, procs, probe):
        hal = start_hal(procs, probe, commander="pik_stage2")
        hal.send(hal.q)
        s = hal.wait_status(DiagnosticStatus.ERROR, "publishers on /joint_commands")
        assert "wpg_test_probe" in s.message and "commander: pik_stage2" in s.message
