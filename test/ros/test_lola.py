"""nao_hal's ``lola`` backend (wpg_ros.hal.lola, lola_safety, lola_sim): LoLA's packets against
hand-built MessagePack maps of the documented layout, the joint mapping and the shared hip, the
12 ms <- 10 ms resampling, the V6 limits / velocity clamp / stiffness ramps / temperatures, a
dropped command stream and a slow reader against a fake LoLA, a fall in lola-sim, and nao_hal
itself on ``backend:=lola`` (the walk through lola-sim: test/suite/test_lola_walk.py)."""

from __future__ import annotations

import math
import socket
import threading
import time

import msgpack
import numpy as np
import pytest

from wpg_core.joints import JOINT_NAMES
from wpg_ros.hal import lola_safety as ls
from wpg_ros.hal.lola import (
    CYCLE,
    LOLA_JOINTS,
    V6_PACKET_BYTES,
    CommandStream,
    LolaBackend,
    LolaProtocolError,
    PacketStream,
    SensorFrame,
    decode_actuators,
    decode_sensors,
    encode_actuators,
    encode_sensors,
    from_lola,
    to_lola,
    worst_margin,
)

#: these tests start processes (nodes, wpg): the multi-process part of the suite
pytestmark = pytest.mark.suite

IDS = ["P0000073A07S94700012", "6.0.0", "P0000074A05S93M00061", "6.0.0"]


def hand_built_map(position=None) -> dict:
    """A sensor map as a V6 sends it (NaoTH LolaData.h's example layout), written out by hand."""
    return {
        "RobotConfig": IDS,
        "Accelerometer": [0.25, -0.5, 9.75],
        "Angles": [0.03125, -0.0625],
        "Battery": [0.875, 0.0, -1.25, 36.5],
        "Current": [0.125] * 25,
        "FSR": [0.5, 0.25, 1.0, 0.75, 0.0, 0.125, 2.0, 1.5],
        "Gyroscope": [0.001953125, -0.00390625, 0.0],
        "Position": [0.5 + i / 64 for i in range(25)] if position is None else position,
        "Sonar": [0.25, 1.25],
        "Stiffness": [1.0] * 23 + [0.25, 0.25],
        "Temperature": [27.0] * 12 + [38.0] * 13,
        "Touch": [0.0] * 14,
        "Status": [0] * 24 + [3],
    }


# --------------------------------------------------------------------------- packets
def test_sensor_packet_decodes_and_encodes_to_the_documented_bytes():
    m = hand_built_map()
    raw = msgpack.packb(m, use_single_float=True)
    assert len(raw) == V6_PACKET_BYTES  # nao_lola's fixed read length: the V6 layout
    f = decode_sensors(msgpack.unpackb(raw))
    assert f.position[LOLA_JOINTS.index("HeadYaw")] == 0.5
    assert f.position[LOLA_JOINTS.index("RHand")] == 0.5 + 24 / 64
    np.testing.assert_array_equal(f.fsr, m["FSR"])
    np.testing.assert_array_equal(f.angles, m["Angles"])
    np.testing.assert_array_equal(f.battery, m["Battery"])  # charge, status, current, temp
    assert f.status[-1] == 3 and f.status.dtype.kind == "i"
    assert f.robot_config == tuple(IDS)
    # and back: byte for byte the hand-built packet (float32, keys in the V6's order)
    assert encode_sensors(f) == raw
    # Status sent as floats (nao_lola: some firmware does) is read too
    m["Status"] = [0.0] * 24 + [3.0]
    assert decode_sensors(m).status[-1] == 3


def test_bad_packets_are_refused():
    m = hand_built_map()
    del m["Position"]
    with pytest.raises(LolaProtocolError, match="Position"):
        decode_sensors(m)
    with pytest.raises(LolaProtocolError, match="25"):
        decode_sensors(hand_built_map(position=[0.0] * 24))
    with pytest.raises(LolaProtocolError):
        decode_sensors([1, 2, 3])


def test_actuator_packet():
    pos, stiff = np.linspace(-1, 1, 25), np.full(25, 0.5)
    raw = encode_actuators(pos, stiff)
    m = msgpack.unpackb(raw)
    assert list(m) == [
        "Position",
        "Stiffness",
        "REar",
        "LEar",
        "Chest",
        "LEye",
        "REye",
        "LFoot",
        "RFoot",
        "Skull",
        "Sonar",
    ]
    assert [len(m[k]) for k in m] == [25, 25, 10, 10, 3, 24, 24, 3, 3, 12, 2]
    assert m["Sonar"] == [True, True]
    p, s = decode_actuators(m)
    np.testing.assert_allclose(p, pos, atol=1e-7)  # float32 on the wire
    np.testing.assert_array_equal(s, stiff)
    hand = msgpack.packb({"Position": [0.0] * 25, "Stiffness": [1.0] * 25})
    p, s = decode_actuators(msgpack.unpackb(hand))
    assert p.sum() == 0.0 and s.sum() == 25.0


def test_stream_decoding_needs_no_packet_size():
    """One map at a time whatever the chunking: split packets, two in one read, other sizes."""
    a = msgpack.packb(hand_built_map(), use_single_float=True)
    m = hand_built_map()
    m["RobotConfig"] = ["short", "6", "id", "6"]  # another firmware: another size
    m["Extra"] = [1, 2, 3]
    b = msgpack.packb(m)  # float64 this time
    assert len(b) != len(a)
    stream = PacketStream()
    data = a + b + a
    got = []
    for i in range(0, len(data), 100):
        got += stream.feed(data[i : i + 100])
    assert len(got) == 3
    assert [decode_sensors(x).robot_config[0] for x in got] == [IDS[0], "short", IDS[0]]


# --------------------------------------------------------------------------- joints
def test_joint_mapping_both_ways_and_the_shared_hip():
    assert len(LOLA_JOINTS) == 25 and "RHipYawPitch" not in LOLA_JOINTS
    assert ls.LOLA_JOINTS == LOLA_JOINTS
    q = np.arange(22) * 0.01 + 0.1
    held = np.full(25, 7.0)
    p = to_lola(q, held)
    for i, name in enumerate(JOINT_NAMES):
        if name != "RHipYawPitch":
            assert p[LOLA_JOINTS.index(name)] == q[i]
    # the shared motor follows LHipYawPitch (Aldebaran: "LHipYawPitch always takes the
    # priority"), RHipYawPitch's command is dropped
    assert p[LOLA_JOINTS.index("LHipYawPitch")] == q[JOINT_NAMES.index("LHipYawPitch")]
    for name in ("LWristYaw", "RWristYaw", "LHand", "RHand"):
        assert p[LOLA_JOINTS.index(name)] == 7.0
    back = from_lola(p)
    assert back[JOINT_NAMES.index("RHipYawPitch")] == back[JOINT_NAMES.index("LHipYawPitch")]
    keep = [i for i, n in enumerate(JOINT_NAMES) if n != "RHipYawPitch"]
    np.testing.assert_array_equal(back[keep], q[keep])
    np.testing.assert_array_equal(to_lola(from_lola(p), p), p)


# --------------------------------------------------------------------------- 12 ms <- 10 ms
def test_resampling_is_exact_and_never_needs_a_command_of_its_own_cycle():
    stream = CommandStream(0.01, 0.03)
    line = lambda t: np.full(22, 2.0 * t)  # noqa: E731  (a ramp: linear interpolation is exact)
    for k in range(200):
        stream.add(k, line((k + 1) * 0.01 + 0.03))  # sample k is reached at (k + 1) T + D
    for n in range(5, 150):
        t_us = round(n * CYCLE * 1e6)
        q, missed = stream.at(t_us)
        assert not missed
        np.testing.assert_allclose(q, line(t_us * 1e-6), atol=1e-12)
    # every phase of the 12/10 ms pattern: 30 ms of delay leave >= 0 samples of slack with no
    # command lead, 1 with the real-time suite's command_lead 1
    assert worst_margin(delay=0.03, lead=0) == 0.0
    assert worst_margin(delay=0.03, lead=1) == 1.0
    assert worst_margin(delay=0.0, lead=1) < 0  # no delay: a reply would wait
    # a missing sample: the cycle is late (held), counted by the backend
    stream = CommandStream(0.01, 0.03)
    for k in range(10):
        stream.add(k, np.zeros(22))
    q, missed = stream.at(round(0.2 * 1e6))
    assert q is None and missed
    assert CommandStream().at(0) == (None, False)  # no stream yet: hold, not late


def test_ticks_at_every_10ms_boundary_with_a_simulated_pipeline():
    """LoLA packets every 12 ms; a tick at each 10 ms boundary crossed; a pipeline answering
    tick k with sample k + 1 (command_lead 1) before the next packet: no late cycle."""
    stream = CommandStream(0.01, 0.03)
    ticks, late, next_tick = [], 0, 0
    for n in range(500):
        t_us = n * 12000
        _, missed = stream.at((n + 1) * 12000)  # this cycle's reply
        late += missed
        while next_tick * 10000 <= t_us:
            ticks.append(next_tick)
            stream.add(next_tick + 1, np.zeros(22))  # answered before the next packet
            if next_tick == 0:
                stream.add(0, np.zeros(22))
            next_tick += 1
    assert late == 0
    assert ticks == list(range(len(ticks))) and len(ticks) == 599  # 1.2 per cycle


# --------------------------------------------------------------------------- safety
def _frame(**kw) -> SensorFrame:
    f = SensorFrame.standing(position=to_lola(np.zeros(22), np.zeros(25)))
    for k, v in kw.items():
        setattr(f, k, v)
    return f


def test_v6_limits_are_documented_and_tighter_than_the_seed(nao):
    lim = ls.V6_LIMITS_DEG
    assert lim["LHipYawPitch"] == (-65.62, 42.44) and lim["LKneePitch"] == (-5.29, 121.04)
    assert lim["LElbowRoll"] == (-88.5, -2.0) and lim["HeadPitch"] == (-38.5, 29.5)
    for joint in ("HipRoll", "AnkleRoll", "ShoulderRoll", "ElbowRoll"):  # mirrored on a V6
        lo, hi = lim["L" + joint]
        assert lim["R" + joint] == pytest.approx((-hi, -lo), abs=0.02)
    seed = {n: np.degrees([nao.lower[i], nao.upper[i]]) for i, n in enumerate(JOINT_NAMES)}
    for name in ("LHipYawPitch", "HeadPitch", "LElbowRoll", "RElbowRoll", "HeadYaw"):
        assert seed[name][0] < lim[name][0] and lim[name][1] < seed[name][1]  # the seed's wider
    assert lim["LKneePitch"][1] < seed["LKneePitch"][1] and lim["LHipPitch"][0] > -100.0
    # (the seed gives both hip rolls the right one's range and both ankle rolls the left one's;
    # the lola backend enforces the V6 ranges after nao_hal's filter: the intersection)
    assert (ls.V6_LOWER[23], ls.V6_UPPER[23]) == (0.0, 1.0)  # hands: 0-1


def test_limits_velocity_clamp_and_stiffness_ramps():
    s = ls.LolaSafety()
    f = _frame()
    s.begin(f)
    assert s.state == ls.STARTING
    knee = LOLA_JOINTS.index("LKneePitch")
    want = f.position.copy()
    want[knee] = math.radians(140.0)  # beyond the V6's 121.04 deg
    stiff_up = []
    for _ in range(round(1.2 / CYCLE)):
        prev = s.position.copy()
        pos, stiff = s.step(want, f, CYCLE)
        step = np.abs(pos - prev)
        vmax = ls.V6_VELOCITY * (0.25 if s.state == ls.STARTING else 1.0)
        assert np.all(step <= vmax * CYCLE * (1 + 1e-9) + 1e-12)
        stiff_up.append(stiff[knee])
    # ramp up: from the measured 0 to nominal over 1 s, monotonic
    assert stiff_up[0] == pytest.approx(CYCLE / 1.0)
    assert np.all(np.diff(stiff_up) >= 0) and stiff_up[-1] == 1.0
    assert round(1.0 / CYCLE) - 1 <= np.argmax(np.array(stiff_up) >= 1.0) <= round(1.0 / CYCLE)
    assert s.state == ls.RUNNING
    for _ in range(100):
        pos, _ = s.step(want, f, CYCLE)
    assert pos[knee] == pytest.approx(ls.V6_UPPER[knee])  # clamped to the V6 limit
    assert "LKneePitch" in s.clamped and s.counters["limit_clamped_cycles"] > 0
    assert s.counters["velocity_clamped_cycles"] > 0
    assert s.level_and_message()[0] == "WARN"
    # ramp down on stop: to 0 in 0.5 s, the posture held
    s.request_stop()
    held = pos.copy()
    for _ in range(round(0.5 / CYCLE) + 2):
        pos, stiff = s.step(want, f, CYCLE)
    assert s.state == ls.STOPPED and stiff.max() == 0.0
    np.testing.assert_allclose(pos, np.clip(held, ls.V6_LOWER, ls.V6_UPPER), atol=0.03)


def test_temperatures_warn_lower_stiffness_then_stop():
    s = ls.LolaSafety(ramp_up_time=0.1)
    f = _frame()
    s.begin(f)
    for _ in range(20):
        s.step(f.position, f, CYCLE)
    knee = LOLA_JOINTS.index("RKneePitch")
    temp = f.temperature.copy()
    temp[knee] = 75.0
    s.step(f.position, _frame(temperature=temp), CYCLE)
    assert s.level_and_message() == ("WARN", "joints hot: RKneePitch")
    temp[knee] = 85.0
    for _ in range(60):
        _, stiff = s.step(f.position, _frame(temperature=temp), CYCLE)
    assert stiff[knee] == pytest.approx(0.5) and stiff[knee - 1] == 1.0
    assert s.level_and_message()[0] == "WARN"
    status = np.zeros(25, dtype=int)
    status[knee] = 3  # critically hot (LoLA's Status)
    for _ in range(round(6.0 / CYCLE)):
        pos, stiff = s.step(f.position, _frame(temperature=temp, status=status), CYCLE)
    assert s.state == ls.STOPPED and stiff.max() == 0.0
    np.testing.assert_allclose(pos, s._safe_target(), atol=1e-9)  # crouched first
    assert s.level_and_message()[0] == "ERROR"


def test_fall_detector_latches_safe_posture_and_low_stiffness():
    s = ls.LolaSafety(ramp_up_time=0.1)
    f = _frame()
    s.begin(f)
    for _ in range(20):
        s.step(f.position, f, CYCLE)
    s.step(f.position, _frame(angles=np.array([0.0, math.radians(30.0)])), CYCLE)
    assert s.state == ls.RUNNING  # a lean is no fall
    for _ in range(round(1.0 / CYCLE)):
        pos, stiff = s.step(f.position, _frame(angles=np.array([0.5, 0.6])), CYCLE)
    assert s.state == ls.FALLEN and s.counters["falls"] == 1
    assert np.all(stiff == pytest.approx(0.1))
    np.testing.assert_allclose(pos, s._safe_target(), atol=1e-9)
    s.step(f.position, f, CYCLE)  # upright again: still fallen (latched)
    assert s.state == ls.FALLEN and s.level_and_message()[0] == "ERROR"


# --------------------------------------------------------------------------- a fake LoLA
class FakeLola:
    """A LoLA server: sends ``frame`` packets every 12 ms (or ``burst`` at once), keeps replies."""

    def __init__(self, path, burst: int = 1):
        self.path, self.burst = str(path), burst
        self.replies: list[tuple[np.ndarray, np.ndarray]] = []
        self.sent = 0
        self.stop = threading.Event()
        self.server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.server.bind(self.path)
        self.server.listen(1)
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        conn, _ = self.server.accept()
        conn.setblocking(False)
        stream = PacketStream()
        packet = encode_sensors(SensorFrame.standing(to_lola(np.zeros(22), np.zeros(25))))
        t = time.monotonic()
        while not self.stop.is_set():
            conn.sendall(packet * self.burst)
            self.sent += self.burst
            t += CYCLE * self.burst
            while time.monotonic() < t:
                try:
                    for m in stream.feed(conn.recv(65536)):
                        self.replies.append(decode_actuators(m))
                except BlockingIOError:
                    time.sleep(0.001)
        conn.close()

    def close(self):
        self.stop.set()
        self.thread.join(2.0)
        self.server.close()


def wait_for(pred, timeout=5.0):
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.005)


def test_dropped_command_stream_repeats_the_last_set_point(tmp_path):
    lola = FakeLola(tmp_path / "robocup")
    b = LolaBackend(tmp_path / "robocup", safety=ls.LolaSafety(ramp_up_time=0.05))
    b.reset(np.zeros(22))
    b.start(lambda: None)
    try:
        wait_for(lambda: len(lola.replies) > 5)
        head = JOINT_NAMES.index("HeadYaw")
        for k in range(40):  # 0.4 s of samples, then nothing
            q = np.zeros(22)
            q[head] = 0.002 * k
            b.command(k, q)
        wait_for(lambda: b.counters["late_cycles"] >= 20)
        last = [p[LOLA_JOINTS.index("HeadYaw")] for p, _ in lola.replies[-10:]]
        assert len(set(last)) == 1  # held: the same set-point every cycle
        assert 0.0 < last[0] <= 0.002 * 39 + 1e-6
        assert b.late_streak >= 10 and b.last_late_cycle > 0
        assert len(lola.replies) >= lola.sent - 2  # every cycle still answered
    finally:
        b.close()
        lola.close()


def test_slow_reader_answers_the_newest_packet_and_keeps_time(tmp_path):
    lola = FakeLola(tmp_path / "robocup", burst=4)  # 4 packets at once, every 48 ms
    b = LolaBackend(tmp_path / "robocup")
    b.reset(np.zeros(22))
    b.start(lambda: None)
    try:
        wait_for(lambda: b.counters["lola_cycles"] >= 10)
        cycles = b.cycles()
        assert b.counters["skipped_packets"] >= 3 * (b.counters["lola_cycles"] - 1)
        ns = [c.n for c in cycles]
        assert all(d % 4 == 0 for d in np.diff(ns))  # the clock counts every packet
        assert len(lola.replies) <= b.counters["lola_cycles"]  # one reply per read
    finally:
        b.close()
        lola.close()


# --------------------------------------------------------------------------- lola-sim
@pytest.fixture(scope="module")
def sim_and_backend(tmp_path_factory, stance_q):
    pytest.importorskip("mujoco")
    from wpg_ros.hal.lola_sim import LolaSim

    path = tmp_path_factory.mktemp("lola") / "robocup"
    sim = LolaSim(str(path), posture=stance_q[7:], realtime=False)
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(target=sim.serve, args=(stop, ready), daemon=True)
    thread.start()
    ready.wait(10)
    b = LolaBackend(str(path))
    b.reset(stance_q[7:])
    b.start(lambda: None)
    yield sim, b
    b.close()
    stop.set()
    thread.join(5)


def test_lola_sim_packets_and_standing(sim_and_backend, stance_q):
    sim, b = sim_and_backend
    wait_for(lambda: sim.cycles >= 60, timeout=20)
    assert len(encode_sensors(sim.frame())) == V6_PACKET_BYTES  # byte-compatible
    f = b._latest.frame
    np.testing.assert_allclose(from_lola(f.position), stance_q[7:], atol=0.01)
    weight = sim.nao.total_mass * sim.nao.gravity
    assert b.sensors_of(f).fsr.sum() == pytest.approx(weight, rel=0.05)  # kg on the wire -> N
    assert b.counters["late_cycles"] == 0 and sim.missed_replies == 0


def test_a_fall_ends_in_the_safe_posture(sim_and_backend):
    sim, b = sim_and_backend
    wait_for(lambda: sim.cycles >= 100, timeout=20)
    assert b.safety.state == ls.RUNNING
    sim.push((40.0, 0.0, 0.0), 0.4)
    wait_for(lambda: b.safety.state == ls.FALLEN, timeout=20)
    n = sim.cycles
    wait_for(lambda: sim.cycles >= n + 60, timeout=20)
    pos, stiff = sim.last_reply
    np.testing.assert_allclose(pos, b.safety._safe_target(), atol=1e-6)
    assert stiff.max() == pytest.approx(0.1) and sim.stiffness.max() == pytest.approx(0.1)
    assert sim.fell and b.safety.counters["falls"] == 1


# --------------------------------------------------------------------------- nao_hal
def test_nao_hal_on_lola(tmp_path, stance_q):
    """The node: ticks at 10 ms of LoLA time, the shared hip by name, LoLA on /diagnostics."""
    pytest.importorskip("mujoco")
    from wpg_msgs_py.topics import DIAGNOSTICS, FSR, JOINT_STATES
    from wpg_ros.hal.lola_sim import LolaSim
    from wpg_testing.ros import ros_graph

    path = tmp_path / "robocup"
    sim = LolaSim(str(path), posture=stance_q[7:], realtime=True)
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(target=sim.serve, args=(stop, ready), daemon=True)
    thread.start()
    ready.wait(10)
    try:
        with ros_graph() as (env, procs, probe):
            states, diags = probe.subscribe(JOINT_STATES), probe.subscribe(DIAGNOSTICS)
            fsr = probe.subscribe(FSR)
            procs.start_node(
                "wpg_ros.hal.nao_hal",
                params={
                    "backend": "lola",
                    "lola_socket": str(path),
                    "initial_posture": [float(v) for v in stance_q[7:]],
                },
            )
            probe.spin_until(lambda: len(states) >= 60 and fsr, what="/joint_states from LoLA")
            stamps = [s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in states]
            d = np.diff(stamps)  # ticks on the 10 ms grid (a busy probe may miss some)
            assert np.all(d > 0) and np.all(d % 10_000_000 == 0)
            assert np.mean(d == 10_000_000) > 0.5
            last = states[-1]
            assert list(last.name) == list(JOINT_NAMES)
            pos = dict(zip(last.name, last.position))
            assert pos["RHipYawPitch"] == pos["LHipYawPitch"]

            def lola_values():
                for d in diags:
                    for st in d.status:
                        keys = {kv.key: kv.value for kv in st.values}
                        if "battery_charge" in keys:
                            return keys
                return None

            probe.spin_until(lambda: lola_values() is not None, what="LoLA values")
            v = lola_values()
            assert v["backend"] == "lola" and v["lola_connected"] == "True"
            assert float(v["temperature.RKneePitch"]) == pytest.approx(27.0)
            assert float(v["battery_charge"]) == pytest.approx(0.9)
            assert v["safety_state"] in ("starting", "running")
            # ticks follow LoLA's clock: at most one per 10 ms boundary of n * 12 ms
            cycles = int(v["lola_cycles"]) + int(v["skipped_packets"])
            assert int(v["tick"]) <= (cycles * 12) // 10 + 1
    finally:
        stop.set()
        thread.join(5)
