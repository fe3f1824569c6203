"""What the ``lola`` backend does to every reply before LoLA gets it (numpy only, no I/O, so it
never blocks a cycle): the real NAO V6 joint limits, a velocity clamp, stiffness ramps, an IMU
fall detector and the joint temperatures (:class:`LolaSafety`). Arrays in LoLA's joint order
(:data:`LOLA_JOINTS`, the same as :data:`wpg_ros.hal.lola.LOLA_JOINTS`; this module imports
nothing of the protocol, which imports it).

**Position limits** (:data:`V6_LIMITS_DEG`): Aldebaran's joint pages for NAO V4 and later (the
V6 keeps the V4/V5 ranges; doc.aldebaran.com "NAO - Joints", mirrored e.g. at
cs.cmu.edu/~cga/nao/doc/reference-documentation/nao/hardware/kinematics/nao-joints-40.html):
head yaw ±119.5°, head pitch −38.5°/29.5°; shoulder pitch and elbow yaw ±119.5°, shoulder roll
−18°/76° (left; the right mirrored), elbow roll −88.5°/−2° (left), wrist yaw ±104.5°; legs:
hip yaw-pitch −65.62°/42.44°, hip roll −21.74°/45.29° (left), hip pitch −88.00°/27.73°, knee
−5.29°/121.04° (right −5.90°/121.47°), ankle pitch −68.15°/52.86° (right −67.97°/53.40°), ankle
roll −22.79°/44.06° (left); the same leg values in radians are those of the NaoH25V50 URDF
(ros-naoqi/nao_robot ``naoV50_generated_urdf/nao.urdf``). The seed's Appendix E limits used by
the pattern are wider (e.g. hip yaw-pitch ±90°, knee 0°/130°, elbow roll 0°/90°). Hip pitch:
the V3.3 pages and some simulators allow −101.63°; the V6 page's −88° is kept (the tighter).
Hands: 0 (open) … 1 (closed).

**Velocity limits** (:data:`V6_VELOCITY`, rad/s): the NaoH25V50 URDF's ``velocity`` (also the
model's ``velocity_limit``): 4.16 (hip yaw-pitch, hip roll, ankle roll), 6.40 (hip pitch, knee,
ankle pitch), 8.27 (head yaw, shoulder pitch, elbow yaw), 7.19 (head pitch, shoulder and elbow
roll), 24.62 (wrist yaw), 8.33 (hands). Each reply moves a joint at most v_max x 12 ms from the
previous reply (a quarter of that while stiffness ramps up at start).

**Stiffness**: ramps from what LoLA reports (0 on a limp robot) to :data:`NOMINAL_STIFFNESS`
over ``ramp_up_time`` at start, and to 0 over ``ramp_down_time`` on stop.

**Fall detector**: the torso tilt from LoLA's ``Angles`` (the on-board filter's roll and pitch),
acos(cos roll cos pitch) > ``fall_tilt`` (40°; the still stance leans the torso ~10° forward and
the walk sways a few degrees about it; the simulator calls 45° a fall) -> latched FALLEN: the
set-point goes to :data:`SAFE_POSTURE` (a crouch: knees bent, arms down) at full speed and the
stiffness drops to ``fall_stiffness`` (0.1) within ``fall_ramp_time`` (0.1 s), so the joints are
compliant when the robot lands. A reconnection (:meth:`LolaSafety.reset`) clears it.

**Temperatures**: per joint, LoLA's ``Temperature`` (°C) and ``Status`` (0 regular, 1 hot,
2 very hot, 3 critically hot). ≥ ``temp_warn`` (70 °C) or status 1: WARN; ≥ ``temp_reduce``
(80 °C) or status 2: that joint's stiffness is capped at ``reduce_stiffness`` (0.5: less current,
less heat); ≥ ``temp_stop`` (90 °C) or status 3: STOP: the robot crouches into the safe posture
at a quarter speed, then the stiffness ramps down to 0. (HULKs cut the step size from 76 °C and
lower stiffness by the status, with hysteresis to 70 °C: HULKs/hulk issue #1826.)
"""

from __future__ import annotations

import math

import numpy as np

#: (lower, upper) degrees (hands: 0-1), LoLA order; sources in the module docstring
V6_LIMITS_DEG: dict[str, tuple[float, float]] = {
    "HeadYaw": (-119.5, 119.5),
    "HeadPitch": (-38.5, 29.5),
    "LShoulderPitch": (-119.5, 119.5),
    "LShoulderRoll": (-18.0, 76.0),
    "LElbowYaw": (-119.5, 119.5),
    "LElbowRoll": (-88.5, -2.0),
    "LWristYaw": (-104.5, 104.5),
    "LHipYawPitch": (-65.62, 42.44),
    "LHipRoll": (-21.74, 45.29),
    "LHipPitch": (-88.00, 27.73),
    "LKneePitch": (-5.29, 121.04),
    "LAnklePitch": (-68.15, 52.86),
    "LAnkleRoll": (-22.79, 44.06),
    "RHipRoll": (-45.29, 21.74),
    "RHipPitch": (-88.00, 27.73),
    "RKneePitch": (-5.90, 121.47),
    "RAnklePitch": (-67.97, 53.40),
    "RAnkleRoll": (-44.06, 22.80),
    "RShoulderPitch": (-119.5, 119.5),
    "RShoulderRoll": (-76.0, 18.0),
    "RElbowYaw": (-119.5, 119.5),
    "RElbowRoll": (2.0, 88.5),
    "RWristYaw": (-104.5, 104.5),
    "LHand": (0.0, 1.0),
    "RHand": (0.0, 1.0),
}
#: LoLA's joint order (the table above is written in it; wpg_ros.hal.lola.LOLA_JOINTS is the
#: same tuple: test_lola pins it), the joints held, the hands (0-1, not radians)
LOLA_JOINTS = tuple(V6_LIMITS_DEG)
N_LOLA = len(LOLA_JOINTS)
HANDS = ("LHand", "RHand")
HELD_INDEX = np.array([LOLA_JOINTS.index(n) for n in ("LWristYaw", "RWristYaw", *HANDS)])
_IS_HAND = np.array([n in HANDS for n in LOLA_JOINTS])
_LIM = np.array([V6_LIMITS_DEG[n] for n in LOLA_JOINTS])
V6_LOWER = np.where(_IS_HAND, _LIM[:, 0], np.radians(_LIM[:, 0]))
V6_UPPER = np.where(_IS_HAND, _LIM[:, 1], np.radians(_LIM[:, 1]))

_VEL = {
    "HipYawPitch": 4.16,
    "HipRoll": 4.16,
    "HipPitch": 6.40,
    "KneePitch": 6.40,
    "AnklePitch": 6.40,
    "AnkleRoll": 4.16,
    "HeadYaw": 8.27,
    "HeadPitch": 7.19,
    "ShoulderPitch": 8.27,
    "ShoulderRoll": 7.19,
    "ElbowYaw": 8.27,
    "ElbowRoll": 7.19,
    "WristYaw": 24.62,
    "Hand": 8.33,
}
V6_VELOCITY = np.array([_VEL[n if n.startswith("Head") else n[1:]] for n in LOLA_JOINTS])

#: stiffness while walking: legs full (the MuJoCo servos' torque = stiffness x stall torque),
#: head and arms lower, hands low
NOMINAL_STIFFNESS = np.array(
    [
        1.0 if ("Hip" in n or "Knee" in n or "Ankle" in n) else 0.3 if n in HANDS else 0.6
        for n in LOLA_JOINTS
    ]
)

#: the crouch the robot drops to on a fall or a thermal stop (rad; wrists and hands held)
SAFE_POSTURE_DEG = {
    "HeadYaw": 0.0,
    "HeadPitch": 0.0,
    "LShoulderPitch": 85.0,
    "LShoulderRoll": 8.0,
    "LElbowYaw": 0.0,
    "LElbowRoll": -20.0,
    "LHipYawPitch": 0.0,
    "LHipRoll": 0.0,
    "LHipPitch": -45.0,
    "LKneePitch": 90.0,
    "LAnklePitch": -45.0,
    "LAnkleRoll": 0.0,
    "RHipRoll": 0.0,
    "RHipPitch": -45.0,
    "RKneePitch": 90.0,
    "RAnklePitch": -45.0,
    "RAnkleRoll": 0.0,
    "RShoulderPitch": 85.0,
    "RShoulderRoll": -8.0,
    "RElbowYaw": 0.0,
    "RElbowRoll": 20.0,
}
SAFE_POSTURE = np.array([math.radians(SAFE_POSTURE_DEG.get(n, 0.0)) for n in LOLA_JOINTS])

#: states of :class:`LolaSafety`
IDLE, STARTING, RUNNING, FALLEN, HOT, STOPPING, STOPPED = (
    "idle",
    "starting",
    "running",
    "fallen",
    "hot-stop",
    "stopping",
    "stopped",
)


def tilt_of(angles) -> float:
    """Torso tilt (rad) from LoLA's Angles (roll, pitch)."""
    return float(math.acos(max(-1.0, min(1.0, math.cos(angles[0]) * math.cos(angles[1])))))


class LolaSafety:
    """Limits, velocity clamp, stiffness ramps, fall detector and temperature watch on the
    replies (see the module docstring). :meth:`step` is called once per LoLA cycle."""

    def __init__(
        self,
        lower=V6_LOWER,
        upper=V6_UPPER,
        velocity=V6_VELOCITY,
        nominal=NOMINAL_STIFFNESS,
        *,
        ramp_up_time: float = 1.0,
        ramp_down_time: float = 0.5,
        start_speed_scale: float = 0.25,
        fall_tilt: float = math.radians(40.0),
        fall_stiffness: float = 0.1,
        fall_ramp_time: float = 0.1,
        temp_warn: float = 70.0,
        temp_reduce: float = 80.0,
        temp_stop: float = 90.0,
        reduce_stiffness: float = 0.5,
    ):
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.velocity = np.asarray(velocity, float)
        self.nominal = np.asarray(nominal, float)
        self.ramp_up_time, self.ramp_down_time = ramp_up_time, ramp_down_time
        self.start_speed_scale = start_speed_scale
        self.fall_tilt, self.fall_stiffness = fall_tilt, fall_stiffness
        self.fall_ramp_time = fall_ramp_time
        self.temp_warn, self.temp_reduce, self.temp_stop = temp_warn, temp_reduce, temp_stop
        self.reduce_stiffness = reduce_stiffness
        self.counters = {"limit_clamped_cycles": 0, "velocity_clamped_cycles": 0, "falls": 0}
        self.reset()

    def reset(self) -> None:
        """Back to IDLE (a new connection: ramp up again, fall cleared)."""
        self.state = IDLE
        self.position = np.zeros(N_LOLA)
        self.stiffness = np.zeros(N_LOLA)
        self.clamped: list[str] = []
        self.temperature_level = np.zeros(N_LOLA, dtype=int)
        self.max_temperature = (float("nan"), "")
        self.tilt = 0.0
        self._stop_requested = False

    @property
    def stopped(self) -> bool:
        return self.state == STOPPED

    def begin(self, frame) -> None:
        """The first packet of a connection: start from where the robot is."""
        self.position = np.clip(frame.position, self.lower, self.upper)
        self.stiffness = np.clip(frame.stiffness, 0.0, 1.0)
        self.state = STOPPING if self._stop_requested else STARTING

    def request_stop(self) -> None:
        """Ramp the stiffness down holding the posture (nao_hal stopping)."""
        self._stop_requested = True
        if self.state not in (STOPPED, IDLE):
            self.state = STOPPING

    # ------------------------------------------------------------------ per cycle
    def _watch(self, frame) -> None:
        self.tilt = tilt_of(frame.angles)
        if self.tilt > self.fall_tilt and self.state in (STARTING, RUNNING, HOT):
            self.state = FALLEN
            self.counters["falls"] += 1
        temp = np.asarray(frame.temperature, float)
        status = np.asarray(frame.status, int)
        level = np.zeros(N_LOLA, dtype=int)
        level[(temp >= self.temp_warn) | (status >= 1)] = 1
        level[(temp >= self.temp_reduce) | (status >= 2)] = 2
        level[(temp >= self.temp_stop) | (status >= 3)] = 3
        self.temperature_level = level
        i = int(np.argmax(temp))
        self.max_temperature = (float(temp[i]), LOLA_JOINTS[i])
        if level.max() >= 3 and self.state in (STARTING, RUNNING):
            self.state = HOT

    def step(self, desired: np.ndarray | None, frame, dt: float):
        """(Position, Stiffness) of this cycle's reply; ``desired`` None: hold the last.
        ``frame``: the cycle's :class:`wpg_ros.hal.lola.SensorFrame` (angles, temperature,
        status are read)."""
        self._watch(frame)
        target = self.position if desired is None else np.asarray(desired, float)
        if self.state in (STOPPING, STOPPED):
            target = self.position  # stopping: the posture is held, commands are not followed
        if self.state in (FALLEN, HOT):
            target = SAFE_POSTURE.copy()
            target[HELD_INDEX] = self.position[HELD_INDEX]
        clipped = np.clip(target, self.lower, self.upper)
        bad = np.flatnonzero(np.abs(clipped - target) > 1e-12)
        self.clamped = [LOLA_JOINTS[i] for i in bad]
        if len(bad):
            self.counters["limit_clamped_cycles"] += 1
        scale = self.start_speed_scale if self.state in (STARTING, HOT) else 1.0
        step = self.velocity * scale * dt
        delta = clipped - self.position
        if np.any(np.abs(delta) > step * (1 + 1e-9)):
            self.counters["velocity_clamped_cycles"] += 1
        self.position = self.position + np.clip(delta, -step, step)
        self.stiffness = self._ramp(dt)
        return self.position.copy(), self.stiffness.copy()

    def _ramp(self, dt: float) -> np.ndarray:
        s = self.stiffness
        if self.state == IDLE:
            return s
        if self.state == FALLEN:
            goal, rate = np.full(N_LOLA, self.fall_stiffness), 1.0 / self.fall_ramp_time
        elif self.state == STOPPING or self.state == STOPPED:
            goal, rate = np.zeros(N_LOLA), 1.0 / self.ramp_down_time
        elif self.state == HOT:
            at_rest = np.max(np.abs(self.position - self._safe_target())) < 1e-3
            goal = np.zeros(N_LOLA) if at_rest else self._capped(self.nominal)
            rate = 1.0 / self.ramp_down_time
        else:
            goal, rate = self._capped(self.nominal), 1.0 / self.ramp_up_time
        up = np.minimum(goal, s + rate * dt)
        down = np.maximum(goal, s - rate * dt)
        s = np.where(goal > s, up, down)
        if self.state == STARTING and np.all(np.abs(s - goal) < 1e-12):
            self.state = RUNNING
        if self.state in (STOPPING, HOT) and not np.any(s > 0.0):
            self.state = STOPPED
        return s

    def _safe_target(self) -> np.ndarray:
        t = SAFE_POSTURE.copy()
        t[HELD_INDEX] = self.position[HELD_INDEX]
        return np.clip(t, self.lower, self.upper)

    def _capped(self, s: np.ndarray) -> np.ndarray:
        return np.where(self.temperature_level >= 2, np.minimum(s, self.reduce_stiffness), s)

    # ------------------------------------------------------------------ reporting
    def level_and_message(self) -> tuple[str, str]:
        """The /diagnostics level and message of the safety state."""
        hot = [LOLA_JOINTS[i] for i in np.flatnonzero(self.temperature_level >= 1)]
        if self.state == FALLEN:
            return (
                "ERROR",
                f"fall detected (torso tilt > {math.degrees(self.fall_tilt):.0f} deg): safe "
                f"posture, stiffness {self.fall_stiffness:g}",
            )
        if self.state == HOT or (self.state == STOPPED and self.temperature_level.max() >= 3):
            return "ERROR", "joint temperature critical, stopping: " + ", ".join(hot)
        if self.temperature_level.max() >= 2:
            return "WARN", "joints very hot, stiffness lowered: " + ", ".join(hot)
        if self.temperature_level.max() >= 1:
            return "WARN", "joints hot: " + ", ".join(hot)
        if self.clamped:
            return "WARN", "set-point clamped to the NAO V6 limits: " + ", ".join(self.clamped)
        return "OK", ""

    def values(self) -> dict:
        t, j = self.max_temperature
        return dict(
            self.counters,
            safety_state=self.state,
            stiffness_max=f"{float(self.stiffness.max()):.3f}",
            torso_tilt_deg=f"{math.degrees(self.tilt):.1f}",
            temperature_max=f"{t:.1f} ({j})",
        )
