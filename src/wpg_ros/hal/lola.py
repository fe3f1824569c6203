"""LoLA, the NAO V6's real-time joint interface, as a nao_hal backend (``backend:=lola``).

**Protocol** (what RoboCup SPL teams speak; sources below). LoLA serves a unix stream socket,
``/tmp/robocup`` on the robot. Every cycle (12 ms, 83 Hz: Aldebaran's LoLA page, "LoLA is a
real-time process. It runs at 83Hz") it sends one MessagePack map of the sensors and expects
one MessagePack map of actuator values back. The sensor map (layout as received from a V6,
NaoTH ``LolaData.h``; key set as parsed by ros-sports/nao_lola ``msgpack_parser.cpp``):

========== ============ ======================================================================
key         values       meaning
========== ============ ======================================================================
RobotConfig 4 str        body id, body version, head id, head version
Accelerometer 3 float    x y z, m/s^2
Angles      2 float      torso x (roll), y (pitch), rad, from the on-board filter
Battery     4 float      charge (0-1), status, current (A), temperature (deg C) (this order:
                         NaoTH/HTWK "the order ... in Softbank's documentation is wrong")
Current     25 float     joint currents (A), joint order below
FSR         8 float      L FL FR RL RR, R FL FR RL RR, kg (Aldebaran's FSR page; converted to N)
Gyroscope   3 float      x y z, rad/s
Position    25 float     joint angles (rad; hands 0-1)
Sonar       2 float      left right, m
Stiffness   25 float     0-1
Temperature 25 float     deg C
Touch       14 float     chest button, head front/middle/rear, foot bumpers, hand touch
Status      25 int       temperature status per joint (0 regular ... 3 critically hot)
========== ============ ======================================================================

With float32 floats, fixint statuses and 20-character ids this map is **896 bytes**, the read
length of nao_lola's client (``MSGPACK_READ_LENGTH 896``): that is the byte count
:func:`encode_sensors` reproduces. This module does not rely on it: :class:`PacketStream` feeds
whatever the socket gives to a ``msgpack.Unpacker`` and takes one map at a time, so a firmware
with other ids or extra keys works as well. The reply map has ``Position`` (25, rad; hands 0-1)
and ``Stiffness`` (25, 0-1), then the LEDs and sonar (``Chest`` 3, ``LEar``/``REar`` 10,
``LEye``/``REye`` 24, ``LFoot``/``RFoot`` 3, ``Skull`` 12, ``Sonar`` 2 bool; nao_lola
``msgpack_packer.cpp``, NaoTH ``ActuatorData``).

**Joints.** LoLA's 25 joints (``LolaEnums::Joint``, "exactly as ... in 'Lola RoboCupper
Official Documentation.pdf'") have no RHipYawPitch: LHipYawPitch and RHipYawPitch are one motor
("In case of conflicting orders, LHipYawPitch always takes the priority", Aldebaran). So the
contract's RHipYawPitch is reported equal to LHipYawPitch and its command is dropped
(:func:`to_lola`, :func:`from_lola`); the wrists and hands, which the contract does not have,
are held where they were at connection (hands take 0-1, not radians).

**12 ms against 10 ms** (:class:`CommandStream`). The pattern, its preview gains and every
pipeline node stay at the thesis's T = 10 ms; the HAL resamples exactly. Sample k of
``/joint_commands`` is the set-point the robot reaches at (k + 1) T + ``delay`` (the HAL's
semantics in every backend: command k is executed over [kT, (k+1)T], plus a fixed latency);
each 12 ms reply is the set-point of the *next* cycle, linearly interpolated between the two
10 ms samples around that time. ``/joint_states`` ticks (which drive the pipeline) are
published at every 10 ms boundary the LoLA clock crosses (1 or 2 per cycle, 100 per second on
average), with the joints interpolated to the boundary. A reply never waits: a sample that has
not arrived when its cycle is answered makes that cycle repeat the last safe set-point
(counted: ``late_cycles``). With ``delay`` = 30 ms every reply only needs samples answering
ticks published at least one cycle earlier, for any phase of the 12/10 ms pattern, even
without a command lead (:func:`worst_margin` checks it).

**Safety** (:mod:`wpg_ros.hal.lola_safety`): the real V6 limits, a per-cycle velocity clamp,
stiffness ramps, an IMU fall detector and the joint temperatures, applied to every reply in
the I/O thread.

The I/O runs in a thread of its own (:class:`LolaBackend`): connect (retrying until LoLA is
up), read, decode, answer, hand the cycle to nao_hal through a wake-up callback (a guard
condition: nao_hal publishes in its executor, never in the I/O thread).
"""

from __future__ import annotations

import collections
import math
import socket
import sys
import threading
import time
from dataclasses import dataclass, field

import msgpack  # type: ignore[import-untyped]
import numpy as np

from wpg_core.joints import JOINT_NAMES
from wpg_ros.hal.backends import BACKENDS, BackendError, BackendSensors, HalBackend
from wpg_ros.hal.lola_safety import LolaSafety

#: LoLA's joint order (LolaEnums::Joint, nao_lola ``lola_enums.hpp``); no RHipYawPitch.
LOLA_JOINTS = (
    "HeadYaw",
    "HeadPitch",
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LWristYaw",
    "LHipYawPitch",
    "LHipRoll",
    "LHipPitch",
    "LKneePitch",
    "LAnklePitch",
    "LAnkleRoll",
    "RHipRoll",
    "RHipPitch",
    "RKneePitch",
    "RAnklePitch",
    "RAnkleRoll",
    "RShoulderPitch",
    "RShoulderRoll",
    "RElbowYaw",
    "RElbowRoll",
    "RWristYaw",
    "LHand",
    "RHand",
)
N_LOLA = len(LOLA_JOINTS)
#: LoLA joints the contract does not command: held where they were at connection
HELD_JOINTS = ("LWristYaw", "RWristYaw", "LHand", "RHand")
HANDS = ("LHand", "RHand")
LOLA_INDEX = {name: i for i, name in enumerate(LOLA_JOINTS)}
#: contract joint i -> its LoLA index (RHipYawPitch -> LHipYawPitch: one motor)
CONTRACT_TO_LOLA = np.array(
    [LOLA_INDEX["LHipYawPitch" if n == "RHipYawPitch" else n] for n in JOINT_NAMES]
)
#: LoLA joint j -> the contract index that commands it (-1: held); LHipYawPitch from
#: LHipYawPitch ("LHipYawPitch always takes the priority")
LOLA_FROM_CONTRACT = np.array(
    [JOINT_NAMES.index(n) if n in JOINT_NAMES else -1 for n in LOLA_JOINTS]
)
HELD_INDEX = np.array([LOLA_INDEX[n] for n in HELD_JOINTS])

#: LoLA's clock: one packet every 12 ms
CYCLE = 0.012
DEFAULT_SOCKET = "/tmp/robocup"
#: FSR readings are in kg (Aldebaran's FSR page); nao_hal publishes N
FSR_TO_NEWTON = 9.81

#: the sensor map's keys in the order a V6 sends them, and their lengths
SENSOR_LAYOUT: tuple[tuple[str, int], ...] = (
    ("RobotConfig", 4),
    ("Accelerometer", 3),
    ("Angles", 2),
    ("Battery", 4),
    ("Current", N_LOLA),
    ("FSR", 8),
    ("Gyroscope", 3),
    ("Position", N_LOLA),
    ("Sonar", 2),
    ("Stiffness", N_LOLA),
    ("Temperature", N_LOLA),
    ("Touch", 14),
    ("Status", N_LOLA),
)
#: the actuator map's keys and lengths (Position and Stiffness, then LEDs and sonar)
ACTUATOR_LAYOUT: tuple[tuple[str, int], ...] = (
    ("Position", N_LOLA),
    ("Stiffness", N_LOLA),
    ("REar", 10),
    ("LEar", 10),
    ("Chest", 3),
    ("LEye", 24),
    ("REye", 24),
    ("LFoot", 3),
    ("RFoot", 3),
    ("Skull", 12),
    ("Sonar", 2),
)
#: the size of a V6 sensor packet (nao_lola's fixed read length)
V6_PACKET_BYTES = 896


class LolaProtocolError(ValueError):
    """A packet that is not a LoLA map of the documented layout."""


# --------------------------------------------------------------------------- joints
def to_lola(q: np.ndarray, held: np.ndarray) -> np.ndarray:
    """LoLA's 25 positions from the contract's 22 (``held``: the 25-vector whose wrist and hand
    entries are kept). RHipYawPitch is dropped: the shared motor follows LHipYawPitch."""
    q = np.asarray(q, dtype=float)
    out = np.array(held, dtype=float)
    mask = LOLA_FROM_CONTRACT >= 0
    out[mask] = q[LOLA_FROM_CONTRACT[mask]]
    return out


def from_lola(p: np.ndarray) -> np.ndarray:
    """The contract's 22 joints from LoLA's 25 positions (RHipYawPitch = LHipYawPitch)."""
    return np.asarray(p, dtype=float)[CONTRACT_TO_LOLA]


# --------------------------------------------------------------------------- packets
@dataclass
class SensorFrame:
    """One LoLA sensor packet (arrays in LoLA order)."""

    position: np.ndarray
    stiffness: np.ndarray
    temperature: np.ndarray
    current: np.ndarray
    status: np.ndarray  # int, temperature status per joint
    fsr: np.ndarray  # kg
    accelerometer: np.ndarray
    gyroscope: np.ndarray
    angles: np.ndarray  # torso roll, pitch (rad)
    battery: np.ndarray  # charge, status, current, temperature
    sonar: np.ndarray = field(default_factory=lambda: np.full(2, 2.55))
    touch: np.ndarray = field(default_factory=lambda: np.zeros(14))
    robot_config: tuple[str, ...] = (
        "P0000000000000000000",
        "6.0.0",
        "P0000000000000000000",
        "6.0.0",
    )

    @classmethod
    def standing(cls, position=None) -> SensorFrame:
        """A plausible frame of a V6 standing (tests, the simulator's defaults)."""
        return cls(
            position=np.zeros(N_LOLA) if position is None else np.asarray(position, float),
            stiffness=np.zeros(N_LOLA),
            temperature=np.full(N_LOLA, 27.0),
            current=np.zeros(N_LOLA),
            status=np.zeros(N_LOLA, dtype=int),
            fsr=np.full(8, 0.6),
            accelerometer=np.array([0.0, 0.0, 9.81]),
            gyroscope=np.zeros(3),
            angles=np.zeros(2),
            battery=np.array([0.9, 0.0, -1.2, 30.0]),
        )

    def as_map(self) -> dict:
        """The map LoLA sends, keys in the V6's order (floats as Python floats)."""
        f = lambda a: [float(v) for v in a]  # noqa: E731
        return {
            "RobotConfig": list(self.robot_config),
            "Accelerometer": f(self.accelerometer),
            "Angles": f(self.angles),
            "Battery": f(self.battery),
            "Current": f(self.current),
            "FSR": f(self.fsr),
            "Gyroscope": f(self.gyroscope),
            "Position": f(self.position),
            "Sonar": f(self.sonar),
            "Stiffness": f(self.stiffness),
            "Temperature": f(self.temperature),
            "Touch": f(self.touch),
            "Status": [int(v) for v in self.status],
        }


def _floats(m: dict, key: str, n: int) -> np.ndarray:
    try:
        v = m[key]
    except KeyError:
        raise LolaProtocolError(f"sensor packet without {key!r}") from None
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise LolaProtocolError(f"sensor packet: {key!r} must be {n} numbers")
    try:
        return np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise LolaProtocolError(f"sensor packet: {key!r} must be {n} numbers") from None


def decode_sensors(m) -> SensorFrame:
    """A decoded sensor map -> :class:`SensorFrame` (unknown keys ignored; ``Status`` may come
    as ints, as documented, or as floats, as nao_lola reports some firmware sends)."""
    if not isinstance(m, dict):
        raise LolaProtocolError(f"sensor packet is a {type(m).__name__}, not a map")
    sizes = dict(SENSOR_LAYOUT)
    cfg = m.get("RobotConfig", ())
    return SensorFrame(
        position=_floats(m, "Position", N_LOLA),
        stiffness=_floats(m, "Stiffness", N_LOLA),
        temperature=_floats(m, "Temperature", N_LOLA),
        current=_floats(m, "Current", N_LOLA),
        status=_floats(m, "Status", N_LOLA).astype(int),
        fsr=_floats(m, "FSR", sizes["FSR"]),
        accelerometer=_floats(m, "Accelerometer", 3),
        gyroscope=_floats(m, "Gyroscope", 3),
        angles=_floats(m, "Angles", 2),
        battery=_floats(m, "Battery", 4),
        sonar=_floats(m, "Sonar", 2) if "Sonar" in m else np.full(2, np.nan),
        touch=_floats(m, "Touch", 14) if "Touch" in m else np.zeros(14),
        robot_config=tuple(str(s) for s in cfg),
    )


def _packer() -> msgpack.Packer:
    return msgpack.Packer(use_single_float=True, use_bin_type=True)


def encode_sensors(frame: SensorFrame) -> bytes:
    """The sensor packet of ``frame``: float32 floats, keys in the V6's order."""
    return _packer().pack(frame.as_map())


def actuator_map(position, stiffness) -> dict:
    """The reply map: Position and Stiffness (25 each), LEDs off, sonar on."""
    pos = np.asarray(position, dtype=float)
    stiff = np.asarray(stiffness, dtype=float)
    if pos.shape != (N_LOLA,) or stiff.shape != (N_LOLA,):
        raise ValueError(f"Position and Stiffness must be {N_LOLA} values each")
    out: dict = {"Position": [float(v) for v in pos], "Stiffness": [float(v) for v in stiff]}
    for key, n in ACTUATOR_LAYOUT[2:]:
        out[key] = [True, True] if key == "Sonar" else [0.0] * n
    return out


def encode_actuators(position, stiffness) -> bytes:
    """The reply packet (float32)."""
    return _packer().pack(actuator_map(position, stiffness))


def decode_actuators(m) -> tuple[np.ndarray, np.ndarray]:
    """(Position, Stiffness) of a reply map (what LoLA, or lola-sim, reads)."""
    if not isinstance(m, dict):
        raise LolaProtocolError(f"actuator packet is a {type(m).__name__}, not a map")
    return _floats(m, "Position", N_LOLA), _floats(m, "Stiffness", N_LOLA)


class PacketStream:
    """MessagePack maps out of a byte stream, one at a time, whatever the chunking."""

    def __init__(self, max_buffer: int = 1 << 20):
        self._unpacker = msgpack.Unpacker(raw=False, max_buffer_size=max_buffer)

    def feed(self, data: bytes) -> list:
        """Feed bytes; return every complete object they finished (oldest first)."""
        self._unpacker.feed(data)
        return list(self._unpacker)


# --------------------------------------------------------------------------- 12 ms <- 10 ms
def _us(seconds: float) -> int:
    return int(round(seconds * 1e6))


class CommandStream:
    """The 10 ms joint command samples and the set-point they give at any time.

    Sample k (contract joints) is reached at ``(k + 1) T + delay``; between two samples the
    set-point is their linear interpolation (exact resampling of the piecewise-linear servo
    target of the 10 ms backends, delayed by ``delay``). Times in integer microseconds."""

    def __init__(self, period: float = 0.01, delay: float = 0.03):
        self.T = _us(period)
        self.D = _us(delay)
        self.samples: dict[int, np.ndarray] = {}
        self.first: int | None = None
        self.newest = -1
        self._lock = threading.Lock()

    def knot(self, k: int) -> int:
        """Time (us) at which sample k is reached."""
        return (k + 1) * self.T + self.D

    def add(self, k: int, q: np.ndarray) -> None:
        with self._lock:
            self.samples[int(k)] = np.array(q, dtype=float)
            if self.first is None:
                self.first = int(k)
            self.newest = max(self.newest, int(k))

    def at(self, t_us: int) -> tuple[np.ndarray | None, bool]:
        """(set-point at t, missed). ``None, False``: no stream yet (or t before its first
        sample's time): hold. ``None, True``: a sample t needs has not arrived (late)."""
        with self._lock:
            if self.first is None:
                return None, False
            if t_us < self.knot(self.first):
                return None, False
            j = (t_us - self.D) // self.T - 1  # knot(j) <= t < knot(j + 1)
            for old in [k for k in self.samples if k < j - 2]:
                del self.samples[old]
            a = (t_us - self.knot(j)) / self.T
            qj = self.samples.get(j)
            if qj is None and j > self.newest:
                return None, True
            if qj is None:  # a hole: the samples around it are not both here
                return None, True
            if a == 0.0:
                return qj.copy(), False
            qn = self.samples.get(j + 1)
            if qn is None:
                return None, True
            return (1.0 - a) * qj + a * qn, False


def worst_margin(period=0.01, cycle=CYCLE, delay=0.03, lead: int = 0, cycles: int = 50) -> float:
    """Samples of slack, over every phase of the cycle/period pattern, between the newest
    sample computed for a tick published one cycle before a reply (plus ``lead``, the
    pipeline's command lead) and the newest sample that reply interpolates. >= 0: no reply
    waits for a command answering a tick of its own cycle."""
    T, C, D = _us(period), _us(cycle), _us(delay)
    worst = math.inf
    for n in range(2, cycles):
        need = ((n + 1) * C - D + T - 1) // T - 1  # newest sample of the reply to cycle n
        have = ((n - 1) * C) // T + lead  # ticks published up to cycle n - 1
        worst = min(worst, have - need)
    return float(worst)


# --------------------------------------------------------------------------- the backend
@dataclass
class Cycle:
    """One answered LoLA cycle, handed to nao_hal."""

    n: int  # cycle count since connection (time n * CYCLE)
    frame: SensorFrame
    position: np.ndarray  # reply (LoLA order)
    stiffness: np.ndarray
    skipped: int = 0  # packets of this read that were not answered (a slow reader)


class LolaBackend(HalBackend):
    """nao_hal's ``lola`` backend (see the module docstring).

    LoLA's clock drives nao_hal (``drives_clock``): :meth:`start` runs the I/O thread; each
    answered cycle is queued (:meth:`cycles`) and ``wake()`` is called; commands come in as
    samples (:meth:`command`). ``reset(q)`` sets the posture held until the first command.
    """

    name = "lola"
    drives_clock = True

    def __init__(
        self,
        socket_path: str = DEFAULT_SOCKET,
        period: float = 0.01,
        delay: float = 0.03,
        retry_interval: float = 0.1,
        safety=None,
        fsr_positions: dict | None = None,
    ):
        self.socket_path = str(socket_path)
        self.period = float(period)
        self.stream = CommandStream(period, delay)
        self.retry_interval = retry_interval
        self.safety = safety if safety is not None else LolaSafety()
        self._fsr_xy = fsr_positions
        self._q0 = np.zeros(len(JOINT_NAMES))
        self._queue: collections.deque[Cycle] = collections.deque(maxlen=1000)
        self._wake = lambda: None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._stopping = threading.Event()
        self._sock: socket.socket | None = None
        self.connected = False
        self.counters = {
            "lola_cycles": 0,
            "late_cycles": 0,
            "skipped_packets": 0,
            "send_failures": 0,
            "protocol_errors": 0,
            "connections": 0,
        }
        self.last_late_cycle = -1
        self.late_streak = 0  # consecutive late cycles
        self._n = -1  # LoLA cycles since the first packet (time n * CYCLE; kept on reconnect)
        self.last_error = ""
        self._latest: Cycle | None = None
        #: ms from a packet's read to its reply (the last 500 cycles)
        self.reply_ms: collections.deque[float] = collections.deque(maxlen=500)
        self.test_read_delay = 0.0  # tests: a slow reader (s of sleep before each read)

    # -- HalBackend ---------------------------------------------------------------------------
    def reset(self, q: np.ndarray) -> np.ndarray:
        self._q0 = np.array(q, dtype=float)
        return self._q0.copy()

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        """(Not used by nao_hal with this backend.) The command as the next sample."""
        self.command(self.stream.newest + 1, command)
        latest = self._latest
        return self._q0.copy() if latest is None else from_lola(latest.frame.position)

    def sensors(self) -> BackendSensors | None:
        latest = self._latest
        return None if latest is None else self.sensors_of(latest.frame)

    def close(self) -> None:
        """Ramp the stiffness down (while LoLA keeps cycling), then stop the thread."""
        if self._thread is None:
            return
        self._stopping.set()
        self.safety.request_stop()
        deadline = time.monotonic() + self.safety.ramp_down_time + 0.5
        while self.connected and not self.safety.stopped and time.monotonic() < deadline:
            time.sleep(0.01)
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._thread = None

    # -- nao_hal's side -------------------------------------------------------------------------
    def start(self, wake) -> None:
        """Start the I/O thread; ``wake()`` is called after each answered cycle."""
        self._wake = wake
        # the reply must not wait for the GIL behind the node's executor thread: Python's
        # default switch interval (5 ms) is nearly half a LoLA cycle
        sys.setswitchinterval(min(sys.getswitchinterval(), 0.0005))
        self._thread = threading.Thread(target=self._run, name="lola-io", daemon=True)
        self._thread.start()

    def command(self, k: int, q: np.ndarray) -> None:
        """Sample k of the joint commands (contract order, already through nao_hal's filter)."""
        self.stream.add(k, q)

    def cycles(self) -> list[Cycle]:
        out = []
        while self._queue:
            out.append(self._queue.popleft())
        return out

    def sensors_of(self, frame: SensorFrame) -> BackendSensors:
        """FSRs (N), foot wrenches from them, IMU (orientation from Angles, yaw 0)."""
        fsr = frame.fsr * FSR_TO_NEWTON
        wrench = None
        if self._fsr_xy is not None:
            wrench = {}
            for k, side in enumerate(("left", "right")):
                f, xy = fsr[4 * k : 4 * k + 4], self._fsr_xy[side]
                wrench[side] = (
                    np.array([0.0, 0.0, f.sum()]),
                    np.array([xy[:, 1] @ f, -(xy[:, 0] @ f), 0.0]),
                )
        roll, pitch = frame.angles
        cr, sr, cp, sp = (
            math.cos(roll / 2),
            math.sin(roll / 2),
            math.cos(pitch / 2),
            math.sin(pitch / 2),
        )
        quat = np.array([sr * cp, cr * sp, -sr * sp, cr * cp])  # R = Ry(pitch) Rx(roll), xyzw
        return BackendSensors(
            fsr=fsr,
            foot_wrench=wrench,
            imu_orientation=quat,
            gyro=frame.gyroscope.copy(),
            accelerometer=frame.accelerometer.copy(),
        )

    # -- the I/O thread ---------------------------------------------------------------------------
    def _connect(self) -> socket.socket | None:
        while not self._stop.is_set():
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                s.connect(self.socket_path)
                s.settimeout(0.5)
                return s
            except OSError as exc:
                s.close()
                self.last_error = f"LoLA not up at {self.socket_path} ({exc.strerror or exc})"
                self._stop.wait(self.retry_interval)
        return None

    def _run(self) -> None:
        while not self._stop.is_set():
            sock = self._connect()
            if sock is None:
                return
            self._sock = sock
            self.connected = True
            self.counters["connections"] += 1
            self.last_error = ""
            try:
                self._serve(sock)
            except (OSError, LolaProtocolError) as exc:
                self.last_error = f"LoLA connection lost: {exc}"
            finally:
                self.connected = False
                sock.close()
                self._sock = None
                self._wake()
            if self._stopping.is_set():
                return
            self.safety.reset()  # a new connection ramps up again

    def _serve(self, sock: socket.socket) -> None:
        packets = PacketStream()
        held = None
        while not self._stop.is_set():
            if self.test_read_delay:
                time.sleep(self.test_read_delay)
            try:
                data = sock.recv(65536)
            except TimeoutError:
                continue
            t_read = time.perf_counter()
            if not data:
                raise OSError("LoLA closed the socket")
            maps = packets.feed(data)
            if not maps:
                continue
            self._n += len(maps)
            n = self._n
            frame = None
            for m in reversed(maps):  # answer the newest; older ones were missed
                try:
                    frame = decode_sensors(m)
                    break
                except LolaProtocolError as exc:
                    self.counters["protocol_errors"] += 1
                    self.last_error = str(exc)
            if frame is None:
                continue
            skipped = len(maps) - 1
            self.counters["skipped_packets"] += skipped
            if held is None:
                held = frame.position.copy()
                self.safety.begin(frame)
            pos, stiff = self._answer(n, frame, held)
            try:
                sock.send(encode_actuators(pos, stiff), socket.MSG_DONTWAIT)
            except BlockingIOError:
                self.counters["send_failures"] += 1
            self.reply_ms.append(1e3 * (time.perf_counter() - t_read))
            self.counters["lola_cycles"] += 1
            cycle = Cycle(n, frame, pos, stiff, skipped)
            self._latest = cycle
            self._queue.append(cycle)
            self._wake()
            if self.safety.stopped and self._stopping.is_set():
                return

    def _answer(self, n: int, frame: SensorFrame, held: np.ndarray):
        """The reply to cycle n: the set-point of time (n + 1) * CYCLE through the safety."""
        t_next = (n + 1) * _us(CYCLE)
        q, missed = self.stream.at(t_next)
        if missed:
            self.counters["late_cycles"] += 1
            self.last_late_cycle = n
            self.late_streak += 1
        else:
            self.late_streak = 0
        if q is None and self.stream.first is None:
            q = self._q0  # no command yet: move to / hold the initial posture
        desired = None if q is None else to_lola(q, held)
        return self.safety.step(desired, frame, CYCLE)


def lola_backend(socket_path: str = DEFAULT_SOCKET, period: float = 0.01) -> LolaBackend:
    """The backend nao_hal builds (FSR positions from the NAO model)."""
    try:
        from wpg_core.model import NaoModel

        fsr = NaoModel().fsr
    except Exception as exc:  # pragma: no cover - the model is part of the package
        raise BackendError(f"backend 'lola': {exc}") from None
    return LolaBackend(socket_path=socket_path, period=period, fsr_positions=fsr)


#: nao_hal's ``backend:=lola`` (registered on import: nao_hal imports this module, and
#: backends.py cannot import it back without an import cycle)
BACKENDS["lola"] = lola_backend
