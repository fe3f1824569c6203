"""A balance stabilizer on top of the feed-forward pattern: DCM feedback to the ZMP, realised by
ankle CoP damping, plus gyro damping, every 10 ms from the robot's own sensors. Pure numerics
(no ROS): ``Stabilizer(params, nao).step(measured, reference) -> StabilizerOutput``.

Inputs each tick (:class:`Measurement`): the measured joints q_m, the 8 FSR forces, the IMU
attitude R_imu (against gravity) and gyro ω_g; (:class:`Reference`): the plan's configuration
q_ref (base + joints) at the measurement's time, its ZMP p_ref, the support side and phase,
and the feed-forward joint targets q_ff of the next tick.

1. **Estimated base** (the robot's own estimate, not the simulator's truth). The support sole
   s is assumed at its planned pose ᵂT_s (it does not slip); the measured joints give ᴮT_s by
   forward kinematics. The attitude is the IMU's roll and pitch with the yaw of the kinematic
   chain (ᵂR_s ᴮR_sᵀ), the IMU's yaw drifting on a real robot:

       ᵂR_B = R_z(ψ_kin − ψ_imu) R_imu,     ᵂp_B = ᵂp_s − ᵂR_B ᴮp_s,

   and c = ᵂp_B + ᵂR_B ᴮc (ᴮc the CoM of q_m in the base frame), the soles ᵂT_B ᴮT_side.
2. **Measured ZMP** from the FSRs at the estimated soles (eqs. 2.112-2.115,
   :func:`wpg_core.zmp_estimation.zmp_from_fsr`): p_m.
3. **DCM error** (:mod:`wpg_core.dcm`): Δc = c − c_ref (horizontal, c_ref the CoM of q_ref),
   Δċ its backward difference through a first-order low-pass (time constant τ_v), and

       Δξ = Δc + Δċ / ω,   ω = √(g / z_c),   z_c = c_ref,z − (support sole height),

   clamped to |Δξ| ≤ Δξ_max.
4. **ZMP command**: p_cmd = p_ref + k_dcm Δξ (k_dcm > 1; see :mod:`wpg_core.dcm` for why), with
   p_cmd − p_ref clamped along and across the support sole to Δp_max = (Δp_x, Δp_y).
5. **Ankle CoP damping** (admittance with a leak) on the support foot in single support
   (planned in contact and loaded > ``contact_load``; both feet in double support only with
   ``double_support_damping``: there the ZMP moves by the weight transfer, which the ankles
   cannot follow), the ZMP error in that sole's planned frame, e = R_ψᵀ (p_cmd − p_m):

       δθ̇_pitch = A_x e_x − δθ_pitch / τ_leak,      δθ̇_roll = −A_y e_y − δθ_roll / τ_leak

   (a positive ankle pitch pushes the toes down, the CoP forward; a positive ankle roll lifts
   the sole's +y edge, the CoP goes −y); a foot in the air lets its offsets decay with τ_swing.
6. **Gyro damping** (as NAO walks do: B-Human, HULKs 0.05, rUNSWift 0.07 on ankle pitch) of
   the gyro's departure from the plan's own base rate, ω_e = ω_g − log(R_ref,k−1ᵀ R_ref,k) / T
   (the pattern rolls and pitches the torso by itself), low-passed with τ_g, on the feet in
   contact:

       θ_pitch += δθ_pitch + K_gp ω_e,y,      θ_roll += δθ_roll + K_gr ω_e,x

   (pitching forward, ω_e,y > 0, needs the CoP forward: the same sign as a forward error).
   Each foot's total correction is clamped to ±θ_max (pitch, roll).
7. **Swing height against the body's tilt** (ours): in single support the swing sole's estimated
   height (step 1's base, the measured joints) below its planned one, Δz = z_ref − z_est (the
   body rolling or pitching towards the swing foot lowers it, and it then lands early and
   bounces on a stiff floor), raises it by

       h ← h + a (K_h Δz − h),   a = T / (τ_h + T),   0 ≤ h ≤ h_max,

   along the base's z axis (:class:`wpg_core.leg_offsets.LegOffsets`); h decays with τ_h in
   double support and while |Δξ| > Δξ_gate (a push towards the swing foot must let it land).
8. **Limits**: q = q_ff + δq, then q ∈ [q_prev − v_max T, q_prev + v_max T] (the joint
   velocity limits against the previous command) and q ∈ [lower, upper]
   (``NaoModel.lower/upper/velocity_limit``); ``clamped`` says a limit acted.

Fallback: non-finite or impossible sensor data (NaN/inf FSR or joints, negative forces, an IMU
quaternion that is not unit, e.g. a dead IMU reading zeros) → status ``fallback`` with a
one-line message: the corrections and filters are reset and the command is the feed-forward
q_ff, reached under the same velocity limit (never a jump). With ``enabled: false`` the command
is q_ff itself, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from wpg_core import dcm
from wpg_core.config import ParamsError, from_dict, read_yaml
from wpg_core.footsteps import other
from wpg_core.joints import JOINT_NAMES, SOLE_FRAME
from wpg_core.leg_offsets import LegOffsets
from wpg_core.model import NaoModel
from wpg_core.paths import PARAMS_DIR
from wpg_core.zmp_estimation import zmp_from_fsr

DEFAULT_STABILIZER_PARAMS = PARAMS_DIR / "stabilizer.yaml"
SIDES = ("right", "left")
#: LoLA order of the 8 FSRs: left FL FR RL RR, right FL FR RL RR
FSR_SIDES = ("left", "right")


class StabilizerParamsError(ParamsError):
    """A stabilizer parameter file with a missing, unknown or bad value."""


@dataclass(frozen=True)
class StabilizerParams:
    """``params/stabilizer.yaml`` (each key documented there)."""

    enabled: bool = True
    dcm_gain: float = 2.0
    velocity_filter: float = 0.03
    cop_admittance: tuple[float, float] = (4.0, 4.0)
    leak: float = 0.5
    swing_leak: float = 0.05
    gyro_gain: tuple[float, float] = (0.05, 0.05)
    gyro_filter: float = 0.02
    max_dcm_error: float = 0.05
    max_zmp_offset: tuple[float, float] = (0.04, 0.04)
    max_ankle_offset: tuple[float, float] = (0.15, 0.10)
    min_load: float = 5.0
    contact_load: float = 3.0
    double_support_damping: bool = False
    z_c: float | None = None
    swing_height_gain: float = 0.0
    swing_height_filter: float = 0.02
    max_swing_raise: float = 0.01
    swing_height_gate: float = 0.02


def check_stabilizer_params(p: StabilizerParams, where: str) -> StabilizerParams:
    if not p.dcm_gain > 1.0 and p.enabled:
        raise StabilizerParamsError(f"{where}: dcm_gain must be > 1 (the DCM diverges otherwise)")
    for key in ("velocity_filter", "leak", "swing_leak", "gyro_filter", "swing_height_filter"):
        if not getattr(p, key) > 0.0:
            raise StabilizerParamsError(f"{where}: {key} must be > 0 s, got {getattr(p, key)}")
    for key in ("max_dcm_error", "max_swing_raise", "swing_height_gate"):
        if not getattr(p, key) >= 0.0:
            raise StabilizerParamsError(f"{where}: {key} must be >= 0 m, got {getattr(p, key)}")
    if not p.swing_height_gain >= 0.0:
        raise StabilizerParamsError(f"{where}: swing_height_gain must be >= 0")
    if min(p.max_zmp_offset) < 0.0:
        raise StabilizerParamsError(f"{where}: max_zmp_offset must be >= 0 m")
    if min(p.max_ankle_offset) < 0.0 or min(p.cop_admittance) < 0.0:
        raise StabilizerParamsError(f"{where}: max_ankle_offset and cop_admittance must be >= 0")
    if p.z_c is not None and not p.z_c > 0.0:
        raise StabilizerParamsError(f"{where}: z_c must be > 0 m or null, got {p.z_c}")
    return p


def stabilizer_params_from_dict(raw, where: str = "stabilizer") -> StabilizerParams:
    p = from_dict(StabilizerParams, {} if raw is None else raw, where, StabilizerParamsError)
    return check_stabilizer_params(p, where)


def load_stabilizer_params(path: str | Path | None = None) -> StabilizerParams:
    """Read and check ``params/stabilizer.yaml`` (or ``path``)."""
    path = Path(path) if path is not None else DEFAULT_STABILIZER_PARAMS
    raw = read_yaml(path, path.name, StabilizerParamsError, empty={})
    return stabilizer_params_from_dict(raw, path.name)


@dataclass
class Measurement:
    """What the robot measured at the end of the last tick (contract joint order)."""

    joints: np.ndarray  # (22,) rad
    fsr: np.ndarray  # (8,) N, LoLA order (L FL FR RL RR, R FL FR RL RR)
    imu_orientation: np.ndarray  # (4,) [x y z w] attitude against gravity
    gyro: np.ndarray  # (3,) rad/s, base frame


@dataclass
class Reference:
    """The plan at the measurement's time, and the feed-forward targets to send now."""

    q: np.ndarray  # (29,) planned pinocchio configuration (base + joints)
    zmp: np.ndarray  # (2,) planned ZMP p_ref
    support: str  # 'right' | 'left'
    phase: str  # 'single' | 'double'
    command: np.ndarray  # (22,) feed-forward joint targets q_ff


@dataclass
class StabilizerOutput:
    """One tick of the stabilizer: the command and what it saw (NaN where not computed)."""

    command: np.ndarray  # (22,)
    status: str  # 'off' | 'ok' | 'fallback'
    message: str = ""
    clamped: bool = False
    zmp_measured: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    zmp_command: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    dcm: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    dcm_reference: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    com: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    base: np.ndarray = field(default_factory=lambda: np.full(7, np.nan))  # estimated [xyz, xyzw]
    ankle: np.ndarray = field(default_factory=lambda: np.zeros(4))  # R pitch, R roll, L p, L r


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Stabilizer:
    """The stabilizer of the module docstring; one instance per walk (it keeps filter state)."""

    def __init__(
        self, params: StabilizerParams | None = None, nao: NaoModel | None = None, sample_time=0.01
    ):
        self.params = params if params is not None else load_stabilizer_params()
        self.nao = nao if nao is not None else NaoModel()
        self.T = float(sample_time)
        self._data = self.nao.model.createData()
        self._ankle = {
            s: (JOINT_NAMES.index(f"{s[0].upper()}AnklePitch"),
                JOINT_NAMES.index(f"{s[0].upper()}AnkleRoll"))
            for s in SIDES
        }  # fmt: skip
        self._step_max = self.nao.velocity_limit * self.T
        self._legs = LegOffsets(self.nao)
        self.reset()

    def reset(self) -> None:
        """Forget the corrections and filters (a new walk, or after a fallback)."""
        self.offsets = {s: np.zeros(2) for s in SIDES}  # integrated (pitch, roll)
        self._dc_prev: np.ndarray | None = None
        self._dc_dot = np.zeros(2)
        self._cref_prev: np.ndarray | None = None
        self._cref_dot = np.zeros(2)
        self._R_ref_prev: np.ndarray | None = None
        self._gyro = np.zeros(2)
        self._raise = 0.0  # h, m
        self._raised = "left"  # the foot h applies to
        self.last_command: np.ndarray | None = None

    # -- helpers ---------------------------------------------------------------------------
    def _frames(self, q: np.ndarray) -> tuple[np.ndarray, dict[str, pin.SE3]]:
        model, data = self.nao.model, self._data
        c = pin.centerOfMass(model, data, q)
        pin.updateFramePlacements(model, data)
        soles = {s: data.oMf[self.nao.frame_id[f]].copy() for s, f in SOLE_FRAME.items()}
        return np.array(c), soles

    @staticmethod
    def check(measured: Measurement | None) -> str:
        """'' if the measurement is usable, else a one-line reason."""
        if measured is None:
            return "no measurement"
        for name, value, n in (
            ("joints", measured.joints, 22),
            ("FSR", measured.fsr, 8),
            ("IMU orientation", measured.imu_orientation, 4),
            ("gyro", measured.gyro, 3),
        ):
            v = np.asarray(value, dtype=float)
            if v.shape != (n,):
                return f"{name}: expected {n} values, got shape {v.shape}"
            if not np.all(np.isfinite(v)):
                return f"{name}: non-finite reading {v.tolist()}"
        if np.any(np.asarray(measured.fsr) < -1e-9):
            return f"FSR: negative force {np.asarray(measured.fsr).tolist()}"
        norm = float(np.linalg.norm(measured.imu_orientation))
        if not 0.9 < norm < 1.1:
            return f"IMU orientation: not a unit quaternion (norm {norm:.3g}): dead IMU?"
        return ""

    def _limit(self, q: np.ndarray) -> tuple[np.ndarray, bool]:
        out = q
        if self.last_command is not None:
            out = np.clip(
                out, self.last_command - self._step_max, self.last_command + self._step_max
            )
        out = np.clip(out, self.nao.lower, self.nao.upper)
        return out, bool(np.any(out != q))

    # -- one tick --------------------------------------------------------------------------
    def step(self, measured: Measurement | None, reference: Reference) -> StabilizerOutput:
        """The joint targets of this tick (see the module docstring)."""
        p = self.params
        q_ff = np.asarray(reference.command, dtype=float)
        if not p.enabled:
            self.last_command = q_ff
            return StabilizerOutput(command=q_ff, status="off")
        why = self.check(measured)
        if why:
            self.reset_corrections()
            cmd, clamped = self._limit(q_ff)
            self.last_command = cmd
            return StabilizerOutput(command=cmd, status="fallback", message=why, clamped=clamped)
        assert measured is not None
        T = self.T
        support = reference.support
        q_ref = np.asarray(reference.q, dtype=float)
        joints = np.asarray(measured.joints, dtype=float)
        # 1. the base from the IMU and the support foot's kinematics
        c_ref, soles_ref = self._frames(q_ref)
        q_b = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], joints])
        c_b, soles_b = self._frames(q_b)
        x, y, z, w = np.asarray(measured.imu_orientation, dtype=float)
        R_imu = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        s_ref, s_b = soles_ref[support], soles_b[support]
        psi_kin = _yaw(s_ref.rotation @ s_b.rotation.T)
        R_B = _rz(psi_kin - _yaw(R_imu)) @ R_imu
        p_B = s_ref.translation - R_B @ s_b.translation
        base = pin.SE3(R_B, p_B)
        c = p_B + R_B @ c_b
        soles = {s: base * soles_b[s] for s in SIDES}
        # 2. the FSR ZMP
        fsr = np.asarray(measured.fsr, dtype=float)
        readings = {s: fsr[4 * k : 4 * k + 4] for k, s in enumerate(FSR_SIDES)}
        loads = {s: float(readings[s].sum()) for s in SIDES}
        if sum(loads.values()) > p.min_load:
            p_m, _ = zmp_from_fsr(self.nao, soles, readings)
        else:
            p_m = np.full(2, np.nan)
        # 3. the DCM error
        z_c = p.z_c if p.z_c is not None else float(c_ref[2] - s_ref.translation[2])
        w_lipm = dcm.omega(max(z_c, 0.05), self.nao.gravity)
        dc = c[:2] - c_ref[:2]
        a = T / (p.velocity_filter + T)
        if self._dc_prev is not None and self._cref_prev is not None:
            self._dc_dot += a * ((dc - self._dc_prev) / T - self._dc_dot)
            self._cref_dot += a * ((c_ref[:2] - self._cref_prev) / T - self._cref_dot)
        self._dc_prev, self._cref_prev = dc, c_ref[:2].copy()
        dxi = dcm.dcm(dc, self._dc_dot, w_lipm)
        xi_ref = dcm.dcm(c_ref[:2], self._cref_dot, w_lipm)
        xi = xi_ref + dxi
        n = float(np.linalg.norm(dxi))
        if n > p.max_dcm_error:
            dxi *= p.max_dcm_error / n
        # 4. the ZMP command
        p_ref = np.asarray(reference.zmp, dtype=float)
        dp = dcm.zmp_command(np.zeros(2), dxi, np.zeros(2), p.dcm_gain)
        R_s = _rz(_yaw(s_ref.rotation))[:2, :2]  # clamped along and across the support sole
        dp = R_s @ np.clip(R_s.T @ dp, -np.asarray(p.max_zmp_offset), np.asarray(p.max_zmp_offset))
        p_cmd = p_ref + dp
        # 5-6. ankle CoP damping and gyro damping
        a_g = T / (p.gyro_filter + T)
        R_ref = pin.Quaternion(q_ref[6], *q_ref[3:6]).normalized().toRotationMatrix()
        g_ref = (
            pin.log3(self._R_ref_prev.T @ R_ref) / T
            if self._R_ref_prev is not None
            else np.zeros(3)
        )
        self._R_ref_prev = R_ref
        g = np.asarray(measured.gyro, dtype=float) - g_ref  # against the plan's own rotation
        self._gyro += a_g * (g[[1, 0]] - self._gyro)  # (pitch rate ω_y, roll rate ω_x)
        planned = {support} if reference.phase == "single" else set(SIDES)
        err = p_cmd - p_m if np.all(np.isfinite(p_m)) else np.zeros(2)
        cmd = q_ff.copy()
        ankle = np.zeros(4)
        lim = np.asarray(p.max_ankle_offset, dtype=float)
        A = np.asarray(p.cop_admittance, dtype=float)
        kg = np.asarray(p.gyro_gain, dtype=float)
        for i, side in enumerate(SIDES):
            off = self.offsets[side]
            if side in planned and loads[side] > p.contact_load:
                e = _rz(_yaw(soles_ref[side].rotation))[:2, :2].T @ err
                if reference.phase != "single" and not p.double_support_damping:
                    e = np.zeros(2)
                off += T * (np.array([A[0] * e[0], -A[1] * e[1]]) - off / p.leak)
                off[:] = np.clip(off, -lim, lim)
                total = np.clip(off + kg * self._gyro, -lim, lim)
            else:
                off *= np.exp(-T / p.swing_leak)
                total = off.copy()
            ip, ir = self._ankle[side]
            cmd[ip] += total[0]
            cmd[ir] += total[1]
            ankle[2 * i : 2 * i + 2] = total
        # 7. the swing foot's height against the body's tilt
        swing = other(support) if reference.phase == "single" else None
        drop = (
            0.0 if swing is None else soles_ref[swing].translation[2] - soles[swing].translation[2]
        )
        held = swing is not None and float(np.linalg.norm(dxi)) <= p.swing_height_gate
        self._raise += (T / (p.swing_height_filter + T)) * (
            (p.swing_height_gain * drop if held else 0.0) - self._raise
        )
        self._raise = float(np.clip(self._raise, 0.0, p.max_swing_raise))
        self._raised = swing if swing is not None else self._raised
        if self._raise > 0.0:
            up = R_B.T @ np.array([0.0, 0.0, self._raise])
            try:
                cmd += self._legs.offsets(q_ff, {self._raised: up})
            except np.linalg.LinAlgError:  # a straight, singular leg: no raise this tick
                self._raise = 0.0
        # 8. limits
        if not np.all(np.isfinite(cmd)):  # never a non-finite command: the feed-forward instead
            self.reset_corrections()
            cmd, clamped = self._limit(q_ff)
            self.last_command = cmd
            return StabilizerOutput(
                command=cmd, status="fallback", message="non-finite correction", clamped=clamped
            )
        cmd, clamped = self._limit(cmd)
        self.last_command = cmd
        return StabilizerOutput(
            command=cmd,
            status="ok",
            clamped=clamped,
            zmp_measured=p_m,
            zmp_command=p_cmd,
            dcm=xi,
            dcm_reference=xi_ref,
            com=c,
            base=pin.SE3ToXYZQUAT(base),
            ankle=ankle,
        )

    def reset_corrections(self) -> None:
        """Drop the corrections and filters but keep the last command (the velocity limit)."""
        last = self.last_command
        self.reset()
        self.last_command = last
