"""Disturbances of a MuJoCo walk (``wpg simulate --disturbance FILE.yaml``, the nao_hal MuJoCo
backend's ``disturbance`` parameter): what :class:`wpg_core.physics.sim.NaoSim` does to the
ideal robot. Every key is optional; an empty file is the ideal simulator.

- ``pushes: [{impulse, direction_deg, at, duration}]``: an impulse (N·s) on the torso (the
  ``base`` body, at its centre of mass, through MuJoCo's ``xfrc_applied``), horizontal in
  direction ``direction_deg`` (0 = +x, 90 = +y of ``world``), as the constant force
  impulse / duration during [at, at + duration) s. ``at`` counts from the start of the walk
  (after the settle time of a replay; from ``NaoSim.reset`` otherwise). ``duration`` default 0.1 s.
- ``latency_ticks``: every joint command reaches the servos N 10-ms ticks late (the robot
  holds its start posture for the first N ticks).
- ``kp_scale``: servo softness. kp -> s kp and kv -> sqrt(s) kv: the damping ratio of each
  joint, kv / (2 sqrt(kp I)), stays what it was (the servo is slower, not less damped).
- ``slope_deg``, ``slope_direction_deg``: the floor rises by ``slope_deg`` towards
  ``slope_direction_deg`` (0 = +x: walking forward is uphill). Done by tilting gravity, not the
  floor: the floor stays z = 0 of ``world``, so the plan's footsteps, the sole frames, the
  ZMP plane and every metric keep their meaning and the robot starts resting on it; a rigid
  floor under uniform gravity only feels the angle between the two, so the contact and
  multibody physics are those of a tilted plane. The IMU then reads its attitude against
  gravity as a real IMU's filter does (orientation R_s^T R_base, R_s the tilt; the
  accelerometer sees the tilted gravity by itself).
- ``fsr_noise`` (N), ``imu_noise``, ``imu_bias``: white Gaussian noise (standard deviation)
  added to each FSR reading (then clipped at 0: a sensor cannot pull), and to the IMU: the
  gyro (rad/s per axis), the attitude (a small rotation, rad per axis) and the accelerometer
  (imu_noise x g, m/s² per axis); ``imu_bias`` is a constant offset of the gyro's x and y
  (rad/s) and of the attitude's roll and pitch (rad). The generator is
  ``numpy.random.default_rng(seed)``: the same file gives the same run.
- ``friction``: the sliding friction coefficient of the floor and soles (physics.yaml
  ``floor.friction`` otherwise).
- ``seed``: the noise generator's seed (default 0).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wpg_core.config import ParamsError, from_dict, read_yaml


class DisturbanceError(ParamsError):
    """A disturbance file that cannot describe a disturbance (one line)."""


@dataclass(frozen=True)
class Push:
    """One push on the torso: ``impulse`` N·s towards ``direction_deg`` at ``at`` s."""

    impulse: float
    direction_deg: float = 0.0
    at: float = 0.0
    duration: float = 0.1

    @property
    def force(self) -> np.ndarray:
        """(3,) the constant world force (N) during the push."""
        a = np.radians(self.direction_deg)
        return self.impulse / self.duration * np.array([np.cos(a), np.sin(a), 0.0])

    def active(self, t: float) -> bool:
        return self.at <= t < self.at + self.duration


@dataclass(frozen=True)
class Disturbance:
    """A disturbance file, typed (see the module docstring for each key)."""

    pushes: tuple[Push, ...] = ()
    latency_ticks: int = 0
    kp_scale: float = 1.0
    slope_deg: float = 0.0
    slope_direction_deg: float = 0.0
    fsr_noise: float = 0.0
    imu_noise: float = 0.0
    imu_bias: float = 0.0
    friction: float | None = None
    seed: int = 0
    source: str = field(default="", compare=False, init=False)

    @property
    def ideal(self) -> bool:
        return self == Disturbance()

    def slope_rotation(self) -> np.ndarray:
        """R_s (3, 3): the gravity frame in ``world`` (gravity = R_s (0, 0, -g))."""
        s = np.radians(self.slope_deg)
        d = np.radians(self.slope_direction_deg)
        # the floor rises towards d: gravity leans back, against d; rotate about the axis
        # perpendicular to d in the floor plane, n = (-sin d, cos d, 0), by s
        axis = np.array([-np.sin(d), np.cos(d), 0.0])
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        ang = s
        return np.eye(3) + np.sin(ang) * K + (1.0 - np.cos(ang)) * (K @ K)

    def gravity(self, g: float) -> np.ndarray:
        """(3,) gravity in ``world`` (m/s²)."""
        return self.slope_rotation() @ np.array([0.0, 0.0, -g])

    def push_force(self, t: float) -> np.ndarray:
        """(3,) the total push force (N) on the torso at walk time t."""
        f = np.zeros(3)
        for p in self.pushes:
            if p.active(t):
                f += p.force
        return f

    def replace(self, **changes) -> Disturbance:
        """A copy with ``changes`` (checked)."""
        d = dataclasses.replace(self, **changes)
        return check_disturbance(d, self.source or "disturbance")


def check_disturbance(d: Disturbance, where: str) -> Disturbance:
    """``d`` if every value is meaningful, else :class:`DisturbanceError` (one line)."""
    for i, p in enumerate(d.pushes):
        at = f"{where}: pushes[{i}]"
        if not p.duration > 0.0:
            raise DisturbanceError(f"{at}.duration must be > 0 s, got {p.duration}")
        if p.at < 0.0:
            raise DisturbanceError(f"{at}.at must be >= 0 s, got {p.at}")
        if p.impulse < 0.0:
            raise DisturbanceError(
                f"{at}.impulse must be >= 0 N·s (give the direction by direction_deg), "
                f"got {p.impulse}"
            )
    if not 0 <= d.latency_ticks <= 100:
        raise DisturbanceError(f"{where}: latency_ticks must be 0..100, got {d.latency_ticks}")
    if not 0.0 < d.kp_scale <= 10.0:
        raise DisturbanceError(f"{where}: kp_scale must be in (0, 10], got {d.kp_scale}")
    if not abs(d.slope_deg) <= 30.0:
        raise DisturbanceError(f"{where}: slope_deg must be within ±30, got {d.slope_deg}")
    for key in ("fsr_noise", "imu_noise"):
        if getattr(d, key) < 0.0:
            raise DisturbanceError(f"{where}: {key} must be >= 0, got {getattr(d, key)}")
    if d.friction is not None and not 0.0 < d.friction <= 5.0:
        raise DisturbanceError(f"{where}: friction must be in (0, 5], got {d.friction}")
    return d


def disturbance_from_dict(raw, where: str = "disturbance") -> Disturbance:
    """A :class:`Disturbance` from a parsed mapping (None or {}: the ideal simulator)."""
    if raw is None:
        raw = {}
    d = from_dict(Disturbance, raw, where, DisturbanceError)
    return check_disturbance(d, where)


def load_disturbance(path: str | Path | None) -> Disturbance:
    """Read and check a disturbance file (None or '': the ideal simulator)."""
    if path is None or str(path) == "":
        return Disturbance()
    path = Path(path)
    raw = read_yaml(path, str(path), DisturbanceError, empty={})
    d = disturbance_from_dict(raw, str(path))
    object.__setattr__(d, "source", str(path))  # frozen; not a key of the file
    return d


class DisturbanceRng:
    """The seeded noise of one run (one generator, drawn in a fixed order every tick)."""

    def __init__(self, d: Disturbance):
        self.d = d
        self.rng = np.random.default_rng(d.seed)

    def fsr(self, fsr: np.ndarray) -> np.ndarray:
        if self.d.fsr_noise == 0.0:
            return fsr
        return np.maximum(fsr + self.rng.normal(0.0, self.d.fsr_noise, fsr.shape), 0.0)

    def imu(self, quat_xyzw: np.ndarray, gyro: np.ndarray, accel: np.ndarray, g: float):
        """(orientation [x y z w], gyro, accelerometer) with the noise and the bias."""
        d = self.d
        if d.imu_noise == 0.0 and d.imu_bias == 0.0:
            return quat_xyzw, gyro, accel
        import pinocchio as pin

        n = self.rng.normal(0.0, d.imu_noise, 9) if d.imu_noise > 0.0 else np.zeros(9)
        bias = np.array([d.imu_bias, d.imu_bias, 0.0])
        gyro = gyro + n[0:3] + bias
        accel = accel + n[6:9] * g
        R = pin.Quaternion(quat_xyzw[3], *quat_xyzw[:3]).toRotationMatrix()
        R = R @ pin.exp3(n[3:6] + bias)
        q = pin.Quaternion(R)
        return np.array([q.x, q.y, q.z, q.w]), gyro, accel
