"""``params/physics.yaml`` as typed values (what a MuJoCo simulation adds to the NAO model)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from wpg_core.joints import JOINT_NAMES
from wpg_core.paths import PARAMS_DIR

DEFAULT_PHYSICS_PARAMS = PARAMS_DIR / "physics.yaml"


class PhysicsParamsError(ValueError):
    """A physics parameter file that cannot describe a simulation."""


@dataclass(frozen=True)
class Servo:
    """Position servo of one joint: kp (Nm/rad), kv (Nm s/rad), torque limit (Nm), armature."""

    kp: float
    kv: float
    torque: float
    armature: float
    group: str


@dataclass(frozen=True)
class PhysicsParams:
    timestep: float
    integrator: str
    cone: str
    solver_iterations: int
    friction: float
    # MuJoCo's contact solref (timeconst, dampratio) and solimp (dmin, dmax, width[, midpoint,
    # power]), as many numbers as physics.yaml gives: MJCF reads them as written.
    solref: tuple[float, ...]
    solimp: tuple[float, ...]
    margin: float
    body_floor: bool
    sole_thickness: float
    servos: dict[str, Servo]          # joint name -> servo
    joint_damping: float
    interpolate: bool                 # ramp the servo setpoints over each period
    velocity_feedforward: bool        # PD on the tracking error (see sim.NaoSim.step)
    imu_position: np.ndarray
    fall_base_height: float
    fall_tilt: float                  # rad
    settle_time: float
    contact_threshold: float
    source: Path


def _positive(raw, key, where) -> float:
    value = float(raw[key])
    if not value > 0.0 or not np.isfinite(value):
        raise PhysicsParamsError(f"{where}: {key} must be a positive number, got {raw[key]!r}")
    return value


def load_physics_params(path: str | Path | None = None) -> PhysicsParams:
    """Read and check ``params/physics.yaml`` (or ``path``)."""
    path = Path(path) if path is not None else DEFAULT_PHYSICS_PARAMS
    with open(path, encoding="utf-8") as f:
        raw = yaml.safe_load(f)
    where = path.name
    if raw.get("integrator") not in ("Euler", "implicit", "implicitfast", "RK4"):
        raise PhysicsParamsError(f"{where}: integrator must be Euler|implicit|implicitfast|RK4")
    motors = raw["motors"]
    servos: dict[str, Servo] = {}
    for group, g in raw["servo_groups"].items():
        gw = f"{where}: servo group {group}"
        if g["motor"] not in motors:
            raise PhysicsParamsError(f"{gw}: unknown motor {g['motor']!r}")
        motor = motors[g["motor"]]
        ratio = _positive(g, "reduction", gw)
        torque = _positive(motor, "stall_torque", gw) * ratio
        armature = float(motor["rotor_inertia"]) * ratio ** 2
        for joint in g["joints"]:
            if joint not in JOINT_NAMES:
                raise PhysicsParamsError(f"{gw}: unknown joint {joint!r}")
            if joint in servos:
                raise PhysicsParamsError(f"{gw}: joint {joint} is in two groups")
            servos[joint] = Servo(kp=_positive(g, "kp", gw), kv=float(g["kv"]), torque=torque,
                                  armature=armature, group=group)
    missing = [j for j in JOINT_NAMES if j not in servos]
    if missing:
        raise PhysicsParamsError(f"{where}: no servo group for {', '.join(missing)}")
    contact = raw["contact"]
    timestep = _positive(raw, "timestep", where)
    solref = tuple(float(v) for v in contact["solref"])
    if solref[0] < 2.0 * timestep:
        raise PhysicsParamsError(f"{where}: contact solref time constant {solref[0]} s must be "
                                 f">= 2 timesteps ({2 * timestep} s)")
    imu = np.asarray(raw["imu_position"], dtype=float)
    if imu.shape != (3,):
        raise PhysicsParamsError(f"{where}: imu_position must be 3 numbers")
    return PhysicsParams(
        timestep=timestep, integrator=str(raw["integrator"]), cone=str(raw["cone"]),
        solver_iterations=int(raw["solver_iterations"]),
        friction=_positive(raw["floor"], "friction", where), solref=solref,
        solimp=tuple(float(v) for v in contact["solimp"]), margin=float(contact["margin"]),
        body_floor=bool(contact["body_floor"]),
        sole_thickness=_positive(raw, "sole_thickness", where), servos=servos,
        joint_damping=float(raw["joint_damping"]), imu_position=imu,
        interpolate=bool(raw["interpolate_targets"]),
        velocity_feedforward=bool(raw["velocity_feedforward"]),
        fall_base_height=float(raw["fall"]["base_height"]),
        fall_tilt=float(np.deg2rad(raw["fall"]["tilt_deg"])),
        settle_time=float(raw["settle_time"]), contact_threshold=float(raw["contact_threshold"]),
        source=path)
