"""wpg_core.stabilizer_stream: the sensor watchdog (hand-worked ages) and the stabilizer's time
alignment and readiness (the command of sample j from the measurement stamped jT against the
plan of sample j - 1, as wpg_core.physics.sim.replay_joints pairs them)."""

import numpy as np
import pytest

from wpg_core.config import load_pattern_params
from wpg_core.stabilizer_stream import SensorWatchdog, StabilizerStream

MS = 1_000_000
T_NS = 10 * MS


def test_watchdog_ages_by_stamp():
    w = SensorWatchdog(50 * MS, ("a", "b", "c"))
    w.seen("a", 0)
    w.seen("a", 30 * MS)
    w.seen("a", 20 * MS)  # an older stamp arriving late does not make it younger
    w.seen("b", 10 * MS)
    # at 60 ms: a is 30 ms old, b exactly 50 ms (not more: fresh), c never came
    assert w.missing(60 * MS) == {"c": None}
    # at 61 ms: b is 51 ms old
    assert w.missing(61 * MS) == {"b": 51 * MS, "c": None}
    assert w.missing(81 * MS) == {"a": 51 * MS, "b": 71 * MS, "c": None}
    text = w.describe(w.missing(61 * MS), {"b": "/imu"})
    assert text == "/imu: no message for more than 50 ms; c: never received"
    assert w.describe({}) == ""
    w.seen("c", 61 * MS)
    assert w.missing(61 * MS) == {"b": 51 * MS}
    with pytest.raises(ValueError):
        SensorWatchdog(0, ("a",))


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _stream(**kw):
    clock = FakeClock()
    s = StabilizerStream(
        T_NS, load_pattern_params(None), timeout=0.05, wait=0.005, clock=clock, **kw
    )
    return s, clock


def _plan(s, j):
    """Sample j of a made-up plan: each value names its sample."""
    s.add_zmp(j, [0.001 * j, -0.001 * j])
    s.add_base(j, np.array([j, 0, 0.3, 0, 0, 0, 1.0]))
    s.add_feedforward(j, np.full(22, 0.01 * j))


def _sensors(s, j, imu=True, fsr=True, joints=True):
    if joints:
        s.add_joints(j * T_NS, np.full(22, -0.01 * j))
    if fsr:
        s.add_fsr(j * T_NS, np.full(8, 1.0 + j))
    if imu:
        s.add_imu(j * T_NS, [0, 0, 0, 1.0], [0.1 * j, 0, 0])


def test_command_j_from_measurement_j_against_plan_j_minus_1():
    s, _ = _stream()
    for j in range(10, 14):
        _sensors(s, j)  # lock-step: the state of tick j, then the feed-forward of tick j
        _plan(s, j)
        (tick,) = s.ready()
        i = j - 1 if j > 10 else j  # the first sample: its own plan
        assert tick.j == j
        np.testing.assert_array_equal(tick.reference.command, np.full(22, 0.01 * j))
        np.testing.assert_array_equal(tick.reference.q[:7], [i, 0, 0.3, 0, 0, 0, 1.0])
        np.testing.assert_array_equal(tick.reference.q[7:], np.full(22, 0.01 * i))
        np.testing.assert_array_equal(tick.reference.zmp, [0.001 * i, -0.001 * i])
        assert (tick.reference.support, tick.reference.phase) == ("right", "double")  # standing
        m = tick.measurement
        assert tick.late == ()
        np.testing.assert_array_equal(m.joints, np.full(22, -0.01 * j))
        np.testing.assert_array_equal(m.fsr, np.full(8, 1.0 + j))
        np.testing.assert_array_equal(m.gyro, [0.1 * j, 0, 0])
        assert s.ready() == []


def test_a_tick_waits_for_its_readings_then_the_watchdog_decides():
    s, clock = _stream()
    _sensors(s, 0)
    _plan(s, 0)
    assert len(s.ready()) == 1
    # real time: the feed-forward of tick 1 is made before the state of tick 1 comes
    _plan(s, 1)
    assert s.ready() == [] and s.pending() == pytest.approx(clock.t + 0.05)
    clock.t += 0.008  # the state comes 8 ms later, the IMU reading of it late
    _sensors(s, 1, imu=False)
    assert s.ready() == [] and s.pending() == pytest.approx(clock.t + 0.005)
    clock.t += 0.006  # waited long enough: the IMU of tick 0 (10 ms old) is used
    (tick,) = s.ready()
    np.testing.assert_array_equal(tick.measurement.gyro, [0.0, 0, 0])
    assert tick.late == ("imu",)
    # the IMU is dead: ticks 2 ... 5 (IMU 20 ... 50 ms old) wait, then use the old reading
    for j in range(2, 6):
        _sensors(s, j, imu=False)
        _plan(s, j)
        assert s.ready() == []
        clock.t += 0.006
        (tick,) = s.ready()
        assert tick.measurement is not None and tick.missing == ""
    # tick 6: 60 ms > 50 ms, missing: ready at once, no measurement, the reason names the IMU
    _sensors(s, 6, imu=False)
    _plan(s, 6)
    (tick,) = s.ready()
    assert tick.measurement is None and "IMU: no message for more than 50 ms" in tick.missing
    # the IMU is back
    _sensors(s, 7)
    _plan(s, 7)
    (tick,) = s.ready()
    assert tick.measurement is not None and tick.missing == ""


def test_every_sensor_dead_waits_the_timeout_then_falls_back():
    s, clock = _stream()
    _sensors(s, 0)
    _plan(s, 0)
    s.ready()
    _plan(s, 1)  # no sensor ever reaches tick 1
    clock.t += 0.049
    assert s.ready() == []
    clock.t += 0.002
    (tick,) = s.ready()
    # measured at 10 ms, the readings of 0 ms are 10 ms old: not missing yet
    assert tick.measurement is not None
    for j in range(2, 7):
        _plan(s, j)
        clock.t += 0.051
        (tick,) = s.ready()
    assert tick.measurement is None
    for name in ("joints", "FSR", "IMU"):
        assert f"{name}: no message" in tick.missing


def test_off_needs_no_sensor():
    s, _ = _stream(sensors=False)
    _plan(s, 3)
    (tick,) = s.ready()
    assert tick.measurement is None and tick.missing == ""
    np.testing.assert_array_equal(tick.reference.command, np.full(22, 0.03))


def test_lead_1_makes_command_j_from_measurement_j_minus_1():
    s, _ = _stream(lead=1)
    for j in (8, 9):  # the first samples (their own plan as the reference)
        _sensors(s, j)
        _plan(s, j + 1)
        assert [t.j for t in s.ready()] == [j + 1]
    for j in range(10, 14):
        _sensors(s, j)  # real time, lead 1: the state of tick j, then the feed-forward of j + 1
        _plan(s, j + 1)
        (tick,) = s.ready()
        assert tick.j == j + 1
        # measurement j (the robot after command j - 1) against the plan of sample j - 1
        np.testing.assert_array_equal(tick.reference.command, np.full(22, 0.01 * (j + 1)))
        np.testing.assert_array_equal(tick.reference.q[7:], np.full(22, 0.01 * (j - 1)))
        np.testing.assert_array_equal(tick.reference.zmp, [0.001 * (j - 1), -0.001 * (j - 1)])
        np.testing.assert_array_equal(tick.measurement.joints, np.full(22, -0.01 * j))


def test_support_and_phase_follow_the_plans(nao):
    """The schedule of /wpg/footsteps: a walk, then a second walk from where the first ended."""
    from wpg_core.footsteps import initial_stance
    from wpg_core.planner import plan_to_goal
    from wpg_core.zmp_reference import build_timeline, phase_kinds, support_sides

    p = load_pattern_params(None)
    s, _ = _stream()
    first = plan_to_goal(initial_stance(), np.array([0.15, 0.0, 0.0]), p, nao)
    n1 = build_timeline(first, p.timing, p.sample_time).n_samples
    s.set_plan(first, 100)
    soles = first.soles()
    second = plan_to_goal(
        {soles[-1].side: soles[-1], soles[-2].side: soles[-2]}, np.array([0.3, 0.0, 0.0]), p, nao
    )
    s.set_plan(second, 100 + n1 + 20)
    tl = build_timeline(second, p.timing, p.sample_time)
    sup, ph = support_sides(tl), phase_kinds(tl)
    for i in range(0, tl.n_samples, 7):
        t = s.schedule.sample(100 + n1 + 20 + i)
        assert (t.support, t.phase) == (str(sup[i]), str(ph[i]))
    assert {str(x) for x in ph} == {"single", "double"}


def test_a_sensor_not_heard_from_at_the_start_is_a_fault_only_after_the_timeout():
    s, clock = _stream()
    for j in range(0, 6):  # 0 ... 50 ms after the first sample: starting
        _sensors(s, j, imu=False)
        _plan(s, j)
        clock.t += 0.06
        (tick,) = s.ready()
        assert tick.starting and tick.measurement is None and tick.missing == ""
    _sensors(s, 6, imu=False)  # 60 ms: the IMU never came, a fault
    _plan(s, 6)
    (tick,) = s.ready()
    assert not tick.starting and tick.missing == "IMU: never received"
    _sensors(s, 7)
    _plan(s, 7)
    (tick,) = s.ready()
    assert tick.measurement is not None and not tick.starting
