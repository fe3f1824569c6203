"""NAO's tree-structured kinematic model (seed sec. 2.5.2, Appendix E) as a pinocchio model.

The seed describes each body j by its mother i, a joint axis a_j and an offset b_j in the mother
frame, so that (eq. 2.10, 2.13, 2.14)

    p_j = p_i + R_i b_j,        R_j = R_i exp(â_j q_j).

Pinocchio composes ``oMi = oMparent * jointPlacement * jointMotion(q)``; with
``jointPlacement = (I, b_j)`` and a revolute joint about ``a_j`` this is exactly eq. 2.10. The
base (body 1) hangs on a free-flyer joint, so the configuration ``q`` (nq = 29) starts with the
pose of ``base`` in ``world`` ([x, y, z, qx, qy, qz, qw]) and the velocity ``v`` (nv = 28) starts
with the base twist expressed in the base frame, pinocchio's convention.

Every body's CoM and inertia (about its CoM, in its own axes: the term R_j Ī_j R_j^T of eq. 2.86)
is attached to its joint. Frames ``r_sole``, ``l_sole`` and ``head`` are the end points of bodies
7, 13 and 15 (docs/interfaces.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from .config import ParamsError, from_dict, read_yaml
from .joints import JOINT_NAMES
from .paths import PARAMS_DIR

DEFAULT_MODEL_PARAMS = PARAMS_DIR / "nao.yaml"


ROOT_JOINT = "root_joint"
BASE_FRAME = "base"
FRAME_NAMES = ("r_sole", "l_sole", "head")


class ModelError(ParamsError):
    """A model parameter file that cannot describe a robot."""


Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class BodyEntry:
    """One item of nao.yaml's ``bodies``, as written (degrees, inertia as printed)."""

    id: int
    mother: int
    name: str
    joint: str | None
    mass: float
    axis: Vec3
    position: Vec3
    com: Vec3
    end_point: Vec3
    inertia: tuple[Vec3, Vec3, Vec3]
    limits_deg: tuple[float, float]
    velocity_limit: float


@dataclass(frozen=True)
class FrameEntry:
    """One of nao.yaml's ``frames``: a point of a body."""

    body: int
    placement: Vec3


@dataclass(frozen=True)
class FsrEntry:
    """nao.yaml's ``fsr``: the (x, y) of each foot's force sensors in its sole frame."""

    left: tuple[tuple[float, float], ...]
    right: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class BodyParams:
    """One column of Appendix E (angles converted to radians, inertia symmetrised)."""

    id: int
    mother: int
    name: str
    joint: str | None
    mass: float
    axis: np.ndarray
    position: np.ndarray
    com: np.ndarray
    end_point: np.ndarray
    inertia: np.ndarray
    limits: tuple[float, float]
    velocity_limit: float


@dataclass(frozen=True)
class SoleRectangle:
    """Sole outline in the sole frame: distances from the sole origin to each edge (m)."""

    front: float
    back: float
    inner: float
    outer: float

    def corners(self, side: str) -> np.ndarray:
        """(4, 2) counter-clockwise corners in the sole frame of ``side`` ('left'|'right')."""
        if side == "left":
            y_min, y_max = -self.inner, self.outer
        elif side == "right":
            y_min, y_max = -self.outer, self.inner
        else:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        return np.array(
            [[-self.back, y_min], [self.front, y_min], [self.front, y_max], [-self.back, y_max]]
        )


@dataclass(frozen=True)
class NaoFile:
    """``params/nao.yaml`` as written, read by :func:`wpg_core.config.from_dict`."""

    gravity: float
    bodies: tuple[BodyEntry, ...]
    frames: dict[str, FrameEntry]
    sole: SoleRectangle
    fsr: FsrEntry
    couple_hip_yaw_pitch: bool


@dataclass(frozen=True)
class NaoParams:
    """Everything ``params/nao.yaml`` holds, typed."""

    bodies: tuple[BodyParams, ...]
    frames: dict[str, tuple[int, np.ndarray]]
    sole: SoleRectangle
    fsr: dict[str, np.ndarray]
    gravity: float
    couple_hip_yaw_pitch: bool
    source: Path


def load_params(path: str | Path | None = None) -> NaoParams:
    """Read and check a model YAML (default ``params/nao.yaml``)."""
    path = Path(path) if path is not None else DEFAULT_MODEL_PARAMS
    raw = from_dict(NaoFile, read_yaml(path, path.name, ModelError), path.name, ModelError)
    bodies = []
    for b in raw.bodies:
        where = f"{path.name}: body {b.id}"
        # Appendix E prints some tensors slightly asymmetric (base, elbow roll); a physical
        # inertia tensor is symmetric, so keep its symmetric part.
        inertia = np.asarray(b.inertia, dtype=float)
        inertia = 0.5 * (inertia + inertia.T)
        if np.any(np.linalg.eigvalsh(inertia) <= 0.0):
            raise ModelError(f"{where}: inertia is not positive definite")
        lo, hi = np.deg2rad(np.asarray(b.limits_deg, dtype=float))
        if b.joint is not None and not lo < hi:
            raise ModelError(f"{where}: limits_deg must be [lower, upper] with lower < upper")
        axis = np.asarray(b.axis, dtype=float)
        if b.joint is not None:
            norm = np.linalg.norm(axis)
            if not abs(norm - 1.0) < 1e-5:
                raise ModelError(f"{where}: axis must be a unit vector (|a| = {norm})")
            axis = axis / norm
        if not b.mass > 0.0:
            raise ModelError(f"{where}: mass must be positive")
        bodies.append(
            BodyParams(
                id=b.id,
                mother=b.mother,
                name=b.name,
                joint=b.joint,
                mass=b.mass,
                axis=axis,
                position=np.asarray(b.position, dtype=float),
                com=np.asarray(b.com, dtype=float),
                end_point=np.asarray(b.end_point, dtype=float),
                inertia=inertia,
                limits=(float(lo), float(hi)),
                velocity_limit=b.velocity_limit,
            )
        )
    ids = [b.id for b in bodies]
    if ids != list(range(1, len(bodies) + 1)):
        raise ModelError(f"{path.name}: body ids must be 1..N in order, got {ids}")
    for b in bodies[1:]:
        if not 1 <= b.mother < b.id:
            raise ModelError(f"{path.name}: body {b.id} has mother {b.mother} (must precede it)")
    joints = tuple(b.joint for b in bodies[1:])
    if joints != JOINT_NAMES:
        raise ModelError(f"{path.name}: joints must be, in order, {' '.join(JOINT_NAMES)}")
    missing = set(FRAME_NAMES) - set(raw.frames)
    if missing:
        raise ModelError(f"{path.name}: frames {sorted(missing)} are missing")
    for name, frame in raw.frames.items():
        if not 1 <= frame.body <= len(bodies):
            raise ModelError(f"{path.name}: frame {name} is on body {frame.body}, which is not one")
    return NaoParams(
        bodies=tuple(bodies),
        frames={
            name: (f.body, np.asarray(f.placement, dtype=float)) for name, f in raw.frames.items()
        },
        sole=raw.sole,
        fsr={
            "left": np.asarray(raw.fsr.left, dtype=float),
            "right": np.asarray(raw.fsr.right, dtype=float),
        },
        gravity=raw.gravity,
        couple_hip_yaw_pitch=raw.couple_hip_yaw_pitch,
        source=path,
    )


def _revolute(axis: np.ndarray) -> pin.JointModel:
    """Axis-aligned joints get pinocchio's specialised (faster) models."""
    for k, joint in enumerate((pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)):
        if np.allclose(axis, np.eye(3)[k]):
            return joint()
    return pin.JointModelRevoluteUnaligned(axis)


def build_model(params: NaoParams) -> pin.Model:
    """Pinocchio model of ``params``: free-flyer base + one revolute joint per body."""
    model = pin.Model()
    model.name = "nao"
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    joint_of_body: dict[int, int] = {}
    frame_of_body: dict[int, int] = {}
    for b in params.bodies:
        if b.joint is None:
            jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), ROOT_JOINT)
        else:
            jid = model.addJoint(
                joint_of_body[b.mother],
                _revolute(b.axis),
                pin.SE3(np.eye(3), b.position),
                b.joint,
                np.array([np.inf]),
                np.array([b.velocity_limit]),
                np.array([b.limits[0]]),
                np.array([b.limits[1]]),
            )
        joint_of_body[b.id] = jid
        joint_frame = model.addJointFrame(jid, frame_of_body.get(b.mother, 0))
        model.appendBodyToJoint(jid, pin.Inertia(b.mass, b.com, b.inertia), pin.SE3.Identity())
        name = BASE_FRAME if b.joint is None else b.name
        frame_of_body[b.id] = model.addBodyFrame(name, jid, pin.SE3.Identity(), joint_frame)
    for name, (body, placement) in params.frames.items():
        model.addFrame(
            pin.Frame(
                name,
                joint_of_body[body],
                frame_of_body[body],
                pin.SE3(np.eye(3), placement),
                pin.FrameType.OP_FRAME,
            )
        )
    # Free-flyer: unbounded translation, unit quaternion components within [-1, 1].
    model.lowerPositionLimit[:7] = [-np.inf] * 3 + [-1.0] * 4
    model.upperPositionLimit[:7] = [np.inf] * 3 + [1.0] * 4
    return model


def nao_model(params: str | Path | None = None) -> pin.Model:
    """The seed's NAO as a pinocchio model (contract API). ``params``: a model YAML path."""
    return build_model(load_params(params))


class NaoModel:
    """The pinocchio model plus the facts the rest of wpg_core asks for by name.

    Index spaces: ``q`` (nq = 29, pinocchio configuration), ``v`` (nv = 28, pinocchio velocity)
    and the 22 *joint* coordinates in the contract order (``joints = q[7:] = v-part[6:]``).
    """

    def __init__(self, params: str | Path | NaoParams | None = None):
        self.params = params if isinstance(params, NaoParams) else load_params(params)
        self.model = build_model(self.params)
        self.data = self.model.createData()
        self.joint_names = JOINT_NAMES
        self.n_joints = len(JOINT_NAMES)
        self.joint_index = {name: i for i, name in enumerate(JOINT_NAMES)}
        self.lower = np.array([b.limits[0] for b in self.params.bodies[1:]])
        self.upper = np.array([b.limits[1] for b in self.params.bodies[1:]])
        self.velocity_limit = np.array([b.velocity_limit for b in self.params.bodies[1:]])
        self.masses = np.array([b.mass for b in self.params.bodies])
        self.total_mass = float(self.masses.sum())
        self.gravity = self.params.gravity
        self.sole = self.params.sole
        self.fsr = self.params.fsr
        self.couple_hip_yaw_pitch = self.params.couple_hip_yaw_pitch
        self.frame_id = {name: self.model.getFrameId(name) for name in (*FRAME_NAMES, BASE_FRAME)}

    # -- configuration helpers ------------------------------------------------------------
    def q_index(self, joint: str) -> int:
        """Index of ``joint`` in pinocchio's q (7 + contract index)."""
        return 7 + self.joint_index[joint]

    def v_index(self, joint: str) -> int:
        """Index of ``joint`` in pinocchio's v (6 + contract index)."""
        return 6 + self.joint_index[joint]

    def configuration(self, base: pin.SE3, joints: np.ndarray) -> np.ndarray:
        """Pinocchio q from a base pose in ``world`` and the 22 joint angles."""
        joints = np.asarray(joints, dtype=float)
        if joints.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint angles, got shape {joints.shape}")
        return np.concatenate([pin.SE3ToXYZQUAT(base), joints])

    @cached_property
    def hip_coupling_row(self) -> np.ndarray:
        """Row c of the coupling equality c·v = 0 (LHipYawPitch rate = RHipYawPitch rate)."""
        row = np.zeros(self.model.nv)
        row[self.v_index("LHipYawPitch")] = 1.0
        row[self.v_index("RHipYawPitch")] = -1.0
        return row

    def within_limits(self, joints: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Boolean mask of joints inside [lower - tol, upper + tol]."""
        return (joints >= self.lower - tol) & (joints <= self.upper + tol)

    def summary(self) -> str:
        """Human-readable table of the model."""
        lines = [
            f"NAO model from {self.params.source}",
            f"  bodies: {len(self.params.bodies)}  joints: {self.n_joints}  "
            f"nq: {self.model.nq}  nv: {self.model.nv}  total mass: {self.total_mass:.5f} kg",
            f"  {'joint':<16}{'axis':<26}{'lower':>8}{'upper':>8}  deg   vmax rad/s",
        ]
        for b in self.params.bodies[1:]:
            axis = "(" + ", ".join(f"{a:+.3f}" for a in b.axis) + ")"
            lo, hi = np.rad2deg(b.limits)
            lines.append(f"  {b.joint:<16}{axis:<26}{lo:8.1f}{hi:8.1f}  {b.velocity_limit:10.2f}")
        lines.append(
            f"  frames: {', '.join(FRAME_NAMES)}; hip yaw-pitch coupled: "
            f"{self.couple_hip_yaw_pitch}"
        )
        return "\n".join(lines)
