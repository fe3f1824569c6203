"""A LoLA-speaking simulator: the MuJoCo NAO (:class:`wpg_core.physics.sim.NaoSim`) behind a unix
stream socket that talks LoLA's protocol (:mod:`wpg_ros.hal.lola`), for ``wpg lola-sim``.

Every cycle (12 ms of simulated time) it

1. steps the physics 12 ms with the newest reply it has (servo targets ramp from the previous
   reply to it, as NaoSim does between two commands; the shared hip motor: RHipYawPitch
   follows LHipYawPitch; each joint's torque limit is its stall torque x its Stiffness, so
   stiffness 0 is a limp joint);
2. sends the sensor packet of the new state (the V6 layout, byte-compatible: 896 bytes with
   its default 20-character ids): joints, stiffness, FSRs in kg, accelerometer, gyroscope, the
   torso Angles (roll, pitch), temperatures, battery;
3. collects the replies until the cycle ends (``realtime``: 12 ms of wall time, like LoLA, which
   never waits for its client; ``speed`` < 1 stretches the cycle's wall time for a loaded
   machine, the protocol's clock stays 12 ms a packet) or until the first reply
   (``realtime=False``: lock-step, for deterministic tests, at most ``lockstep_timeout`` s).

The robot starts standing at ``posture`` (default: the still stance the node suite's PIK
starts from) with its servos at ``start_stiffness``. :meth:`LolaSim.push` tips it (a force on
the torso); :meth:`LolaSim.set_temperature` heats a joint. ``truth``: a JSON file with the
simulator's ground truth (base pose, mid-stance pose, fell), rewritten every 0.5 s and at the
end (what a real robot cannot tell, for tests).
"""

from __future__ import annotations

import json
import math
import os
import select
import socket
import threading
import time
from pathlib import Path

import numpy as np

from wpg_ros.hal.lola import (
    CONTRACT_TO_LOLA,
    CYCLE,
    FSR_TO_NEWTON,
    HELD_INDEX,
    LOLA_FROM_CONTRACT,
    LOLA_INDEX,
    LOLA_JOINTS,
    N_LOLA,
    LolaProtocolError,
    PacketStream,
    SensorFrame,
    decode_actuators,
    encode_sensors,
    from_lola,
    to_lola,
)

#: 20-character ids, as a V6 reports them (the packet is then the V6's 896 bytes)
ROBOT_CONFIG = ("P0000WPGLOLASIM00001", "6.0.0", "P0000WPGLOLASIM00002", "6.0.0")
#: joint temperatures of a robot at rest (deg C), legs / the others
REST_TEMPERATURE = (27.0, 38.0)


def default_posture() -> np.ndarray:
    """The 22 joints of the still stance the suite's PIK nodes start from."""
    from wpg_core.config import load_pattern_params
    from wpg_core.ik import PrioritizedIK
    from wpg_core.model import NaoModel
    from wpg_core.pattern import standing_configuration

    pattern, nao = load_pattern_params(None), NaoModel()
    return np.asarray(standing_configuration(nao, PrioritizedIK(nao, pattern.ik), pattern)[7:])


def _roll_pitch(R: np.ndarray) -> tuple[float, float]:
    return (
        float(math.atan2(R[2, 1], R[2, 2])),
        float(math.atan2(-R[2, 0], math.hypot(R[2, 1], R[2, 2]))),
    )


class LolaSim:
    """The simulator (see the module docstring)."""

    def __init__(
        self,
        socket_path: str,
        *,
        posture=None,
        physics=None,
        realtime: bool = True,
        start_stiffness: float = 1.0,
        truth: str | Path | None = None,
        lockstep_timeout: float = 1.0,
        speed: float = 1.0,
    ):
        from wpg_core.model import NaoModel
        from wpg_core.physics.sim import NaoSim

        self.socket_path = str(socket_path)
        self.realtime = realtime
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self.speed = float(speed)  # real time: a 12 ms cycle takes 12 ms / speed of wall time
        self.lockstep_timeout = lockstep_timeout
        self.truth_path = Path(truth) if truth else None
        self.nao = NaoModel()
        self.sim = NaoSim(self.nao, physics)
        q0 = default_posture() if posture is None else np.asarray(posture, dtype=float)
        self.state = self.sim.reset(self._standing(q0))
        self.q_start = self.sim.pin_from_qpos(self.sim.data.qpos)
        self.targets = np.asarray(q0, dtype=float).copy()
        self.held = np.zeros(N_LOLA)  # wrists and hands: the last commanded values
        self.stiffness = np.full(N_LOLA, float(start_stiffness))
        self._torque = np.array(self.sim.model.actuator_forcerange[self.sim.act])
        self._apply_stiffness()
        self.temperature = np.array(
            [
                REST_TEMPERATURE[0]
                if ("Hip" in n or "Knee" in n or "Ankle" in n)
                else REST_TEMPERATURE[1]
                for n in LOLA_JOINTS
            ]
        )
        self.status = np.zeros(N_LOLA, dtype=int)
        self._push: tuple[np.ndarray, int] | None = None
        self.cycles = 0
        self.replies = 0
        self.missed_replies = 0  # cycles without a reply
        self.overruns = 0  # realtime cycles that started late
        self.last_reply: tuple[np.ndarray, np.ndarray] | None = None
        self.clients = 0
        self.fell = False
        self._lock = threading.Lock()

    def _standing(self, q) -> np.ndarray:
        """Pinocchio configuration of joints q with the right sole frame at the origin."""
        import pinocchio as pin

        model = self.nao.model
        data = model.createData()
        q_full = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], np.asarray(q, dtype=float)])
        pin.framesForwardKinematics(model, data, q_full)
        base_in_sole = data.oMf[self.nao.frame_id["r_sole"]].inverse()
        return np.concatenate([pin.SE3ToXYZQUAT(base_in_sole), q_full[7:]])

    # ------------------------------------------------------------------ what tests do
    def push(self, force=(25.0, 0.0, 0.0), duration: float = 0.3) -> None:
        """Tip the robot: ``force`` (N, world) on the torso for ``duration`` s."""
        with self._lock:
            self._push = (np.asarray(force, dtype=float), max(1, round(duration / CYCLE)))

    def set_temperature(self, joint: str, celsius: float, status: int | None = None) -> None:
        with self._lock:
            i = LOLA_INDEX[joint]
            self.temperature[i] = celsius
            if status is not None:
                self.status[i] = status

    # ------------------------------------------------------------------ physics
    def _apply_stiffness(self) -> None:
        s = self.stiffness[CONTRACT_TO_LOLA]  # RHipYawPitch: the shared motor's
        self.sim.model.actuator_forcerange[self.sim.act] = self._torque * np.clip(s, 0, 1)[:, None]

    def step(self) -> None:
        """One 12 ms cycle of physics with the newest reply."""
        with self._lock:
            base = self.sim.base_body
            if self._push is not None:
                force, left = self._push
                self.sim.data.xfrc_applied[base, :3] = force
                self._push = (force, left - 1) if left > 1 else None
            else:
                self.sim.data.xfrc_applied[base, :3] = 0.0
            self._apply_stiffness()
            self.state = self.sim.step(self.targets, CYCLE)
            self.cycles += 1
            self.fell = self.fell or self.sim.fallen()

    def frame(self) -> SensorFrame:
        """The sensor packet of the current state."""
        st = self.state
        roll, pitch = _roll_pitch(st.base.rotation)
        current = np.zeros(N_LOLA)
        force = np.abs(np.asarray(self.sim.data.actuator_force)[self.sim.act])
        current[LOLA_FROM_CONTRACT >= 0] = 0.1 * force[LOLA_FROM_CONTRACT[LOLA_FROM_CONTRACT >= 0]]
        return SensorFrame(
            position=to_lola(st.joints, self.held),
            stiffness=self.stiffness.copy(),
            temperature=self.temperature.copy(),
            current=current,
            status=self.status.copy(),
            fsr=st.fsr / FSR_TO_NEWTON,
            accelerometer=st.accelerometer.copy(),
            gyroscope=st.gyro.copy(),
            angles=np.array([roll, pitch]),
            battery=np.array([0.9, 0.0, -1.2, 30.0]),
            sonar=np.array([2.55, 2.55]),
            touch=np.zeros(14),
            robot_config=ROBOT_CONFIG,
        )

    def take_reply(self, m) -> None:
        position, stiffness = decode_actuators(m)
        with self._lock:
            self.targets = from_lola(position)  # RHipYawPitch = LHipYawPitch: one motor
            self.held = np.where(np.isin(np.arange(N_LOLA), HELD_INDEX), position, self.held)
            self.stiffness = np.clip(stiffness, 0.0, 1.0)
            self.last_reply = (position, stiffness)
            self.replies += 1

    def truth(self) -> dict:
        from wpg_core.physics.metrics import mid_stance

        q = self.sim.pin_from_qpos(self.sim.data.qpos)
        base = self.state.base
        return {
            "time": self.cycles * CYCLE,
            "cycles": self.cycles,
            "replies": self.replies,
            "missed_replies": self.missed_replies,
            "overruns": self.overruns,
            "base": [float(v) for v in base.translation],
            "tilt_deg": math.degrees(self.sim.tilt()),
            "mid_stance": [float(v) for v in mid_stance(self.nao, q)],
            "mid_stance_start": [float(v) for v in mid_stance(self.nao, self.q_start)],
            "fell": bool(self.fell),
            "stiffness_max": float(self.stiffness.max()),
        }

    def write_truth(self) -> None:
        if self.truth_path is None:
            return
        tmp = self.truth_path.with_name(self.truth_path.name + ".tmp")
        tmp.write_text(json.dumps(self.truth(), indent=1) + "\n")
        tmp.replace(self.truth_path)

    # ------------------------------------------------------------------ the socket
    def serve(self, stop: threading.Event, ready: threading.Event | None = None) -> None:
        """Serve clients one at a time until ``stop`` is set."""
        path = self.socket_path
        if os.path.exists(path):
            os.unlink(path)
        server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        server.bind(path)
        server.listen(1)
        server.settimeout(0.1)
        if ready is not None:
            ready.set()
        try:
            while not stop.is_set():
                try:
                    conn, _ = server.accept()
                except TimeoutError:
                    continue
                self.clients += 1
                try:
                    self._serve_client(conn, stop)
                except OSError:
                    pass  # the client went away: wait for the next one
                finally:
                    conn.close()
                    self.write_truth()
        finally:
            server.close()
            if os.path.exists(path):
                os.unlink(path)
            self.write_truth()

    def _serve_client(self, conn: socket.socket, stop: threading.Event) -> None:
        packets = PacketStream()
        period = CYCLE / self.speed
        t_cycle = time.monotonic()
        truth_every = max(1, round(0.5 / CYCLE))
        while not stop.is_set():
            self.step()
            conn.sendall(encode_sensors(self.frame()))
            if self.cycles % truth_every == 0:
                self.write_truth()
            got = False
            t_cycle += period
            deadline = t_cycle if self.realtime else time.monotonic() + self.lockstep_timeout
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or (got and not self.realtime):
                    break
                ready, _, _ = select.select([conn], [], [], remaining)
                if not ready:
                    continue
                data = conn.recv(65536)
                if not data:
                    raise OSError("client closed")
                for m in packets.feed(data):
                    try:
                        self.take_reply(m)
                        got = True
                    except LolaProtocolError:
                        pass
            if not got:
                self.missed_replies += 1
            if self.realtime and time.monotonic() - t_cycle > period:
                self.overruns += 1  # the physics took longer than a cycle: resync
                t_cycle = time.monotonic()
            if not self.realtime:
                t_cycle = time.monotonic()


def run_lola_sim(
    socket_path: str,
    *,
    truth=None,
    realtime: bool = True,
    physics=None,
    duration: float | None = None,
    tip_at: float | None = None,
    speed: float = 1.0,
    say=print,
) -> int:
    """``wpg lola-sim``: serve until SIGINT/SIGTERM (or ``duration`` s of wall time)."""
    import signal

    sim = LolaSim(socket_path, physics=physics, realtime=realtime, truth=truth, speed=speed)
    stop = threading.Event()
    ready = threading.Event()

    def _stop(signum, frame):
        stop.set()

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    thread = threading.Thread(target=sim.serve, args=(stop, ready), daemon=True)
    thread.start()
    ready.wait(10.0)
    pace = "lock-step" if not realtime else f"{speed:g} x real time"
    say(f"wpg lola-sim: serving LoLA on {socket_path} (12 ms cycle, {pace})")
    t0 = time.monotonic()
    tipped = False
    try:
        while not stop.is_set():
            stop.wait(0.05)
            if duration is not None and time.monotonic() - t0 > duration:
                stop.set()
            if tip_at is not None and not tipped and sim.cycles * CYCLE >= tip_at:
                sim.push()
                tipped = True
    finally:
        stop.set()
        thread.join(timeout=5.0)
        for s, h in old.items():
            signal.signal(s, h)
    t = sim.truth()
    say(
        f"wpg lola-sim: {t['cycles']} cycles, {t['replies']} replies, "
        f"{t['missed_replies']} cycles without a reply, fell: {t['fell']}"
    )
    return 0
