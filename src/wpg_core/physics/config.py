"""``params/physics.yaml`` as typed values (what a MuJoCo simulation adds to the NAO model)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wpg_core.config import ParamsError, from_dict, read_yaml
from wpg_core.joints import JOINT_NAMES
from wpg_core.paths import PARAMS_DIR

DEFAULT_PHYSICS_PARAMS = PARAMS_DIR / "physics.yaml"


class PhysicsParamsError(ParamsError):
    """A physics parameter file that cannot describe a simulation."""


@dataclass(frozen=True)
class Motor:
    """One of physics.yaml's ``motors``: stall torque (Nm) and rotor inertia (kg m^2)."""

    stall_torque: float
    rotor_inertia: float


@dataclass(frozen=True)
class ServoGroup:
    """One of physics.yaml's ``servo_groups``: joints sharing a motor, reduction and gains."""

    joints: tuple[str, ...]
    motor: str
    reduction: float
    kp: float
    kv: float


@dataclass(frozen=True)
class Contact:
    """physics.yaml's ``contact``."""

    solref: tuple[float, ...]
    solimp: tuple[float, ...]
    margin: float
    body_floor: bool


@dataclass(frozen=True)
class Floor:
    """physics.yaml's ``floor``."""

    friction: float


@dataclass(frozen=True)
class Fall:
    """physics.yaml's ``fall``: when the robot counts as fallen."""

    base_height: float
    tilt_deg: float


@dataclass(frozen=True)
class PhysicsFile:
    """``params/physics.yaml`` as written, read by :func:`wpg_core.config.from_dict`."""

    timestep: float
    integrator: str
    cone: str
    solver_iterations: int
    floor: Floor
    contact: Contact
    sole_thickness: float
    motors: dict[str, Motor]
    servo_groups: dict[str, ServoGroup]
    interpolate_targets: bool
    velocity_feedforward: bool
    joint_damping: float
    imu_position: tuple[float, float, float]
    fall: Fall
    settle_time: float
    contact_threshold: float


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
    servos: dict[str, Servo]  # joint name -> servo
    joint_damping: float
    interpolate: bool  # ramp the servo setpoints over each period
    velocity_feedforward: bool  # PD on the tracking error (see sim.NaoSim.step)
    imu_position: np.ndarray
    fall_base_height: float
    fall_tilt: float  # rad
    settle_time: float
    contact_threshold: float
    source: Path


def _positive(value: float, key: str, where: str) -> float:
    if not value > 0.0:
        raise PhysicsParamsError(f"{where}: {key} must be a positive number, got {value!r}")
    return value


def load_physics_params(path: str | Path | None = None) -> PhysicsParams:
    """Read and check ``params/physics.yaml`` (or ``path``)."""
    path = Path(path) if path is not None else DEFAULT_PHYSICS_PARAMS
    raw = from_dict(
        PhysicsFile,
        read_yaml(path, str(path), PhysicsParamsError),
        path.name,
        PhysicsParamsError,
    )
    where = path.name
    if raw.integrator not in ("Euler", "implicit", "implicitfast", "RK4"):
        raise PhysicsParamsError(f"{where}: integrator must be Euler|implicit|implicitfast|RK4")
    servos: dict[str, Servo] = {}
    for group, g in raw.servo_groups.items():
        gw = f"{where}: servo group {group}"
        if g.motor not in raw.motors:
            raise PhysicsParamsError(f"{gw}: unknown motor {g.motor!r}")
        motor = raw.motors[g.motor]
        ratio = _positive(g.reduction, "reduction", gw)
        torque = _positive(motor.stall_torque, "stall_torque", gw) * ratio
        armature = motor.rotor_inertia * ratio**2
        for joint in g.joints:
            if joint not in JOINT_NAMES:
                raise PhysicsParamsError(f"{gw}: unknown joint {joint!r}")
            if joint in servos:
                raise PhysicsParamsError(f"{gw}: joint {joint} is in two groups")
            servos[joint] = Servo(
                kp=_positive(g.kp, "kp", gw), kv=g.kv, torque=torque, armature=armature, group=group
            )
    missing = [j for j in JOINT_NAMES if j not in servos]
    if missing:
        raise PhysicsParamsError(f"{where}: no servo group for {', '.join(missing)}")
    timestep = _positive(raw.timestep, "timestep", where)
    solref = raw.contact.solref
    if not solref:
        raise PhysicsParamsError(f"{where}: contact.solref needs [time constant, damping ratio]")
    if solref[0] < 2.0 * timestep:
        raise PhysicsParamsError(
            f"{where}: contact solref time constant {solref[0]} s must be "
            f">= 2 timesteps ({2 * timestep} s)"
        )
    return PhysicsParams(
        timestep=timestep,
        integrator=raw.integrator,
        cone=raw.cone,
        solver_iterations=raw.solver_iterations,
        friction=_positive(raw.floor.friction, "friction", where),
        solref=solref,
        solimp=raw.contact.solimp,
        margin=raw.contact.margin,
        body_floor=raw.contact.body_floor,
        sole_thickness=_positive(raw.sole_thickness, "sole_thickness", where),
        servos=servos,
        joint_damping=raw.joint_damping,
        imu_position=np.asarray(raw.imu_position, dtype=float),
        interpolate=raw.interpolate_targets,
        velocity_feedforward=raw.velocity_feedforward,
        fall_base_height=raw.fall.base_height,
        fall_tilt=float(np.deg2rad(raw.fall.tilt_deg)),
        settle_time=raw.settle_time,
        contact_threshold=raw.contact_threshold,
        source=path,
    )
