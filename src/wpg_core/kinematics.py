"""Forward and differential kinematics of a floating-base tree (seed sec. 2.5.4-2.5.5, eq. 3.13).

Pinocchio does the recursions; this module states them in the seed's words and conventions.
Every function takes a pinocchio ``(model, data, q, ...)`` and a frame by name or id.

Forward kinematics (Alg. 2.1)
    p_j = p_i + R_i b_j,  R_j = R_i exp(â_j q_j)  (eq. 2.13-2.14);  c_j = p_j + R_j c̄_j (eq. 2.15).

Geometric Jacobian (eq. 2.26-2.29)
    J_G = [J_v; J_ω] with ṗ_c = J_v q̇, ω_c = J_ω q̇, both in *world* axes, ṗ_c the velocity of the
    frame *origin*: pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian. Its columns are taken
    with respect to pinocchio's velocity ``v`` (nv = 6 + n), whose first six entries for a
    free-flyer root are the base twist in the *base* frame: v_B = (R_B^T ṗ_B, R_B^T ω_B).

Euler angles (eq. 2.9, 2.34), z-y-x: R = Rz(ψ) Ry(θ) Rx(φ), α = (ψ, θ, φ) and ω = B(α) α̇ with

    B(α) = [e_z, Rz(ψ) e_y, Rz(ψ) Ry(θ) e_x] = [[0, -sψ, cψ cθ], [0, cψ, sψ cθ], [1, 0, -sθ]],
    det B = -cos θ, so B is singular at θ = ±π/2 (gimbal lock).

Analytical Jacobian (eq. 2.33): J_A = diag(I, B(α_c)^-1) J_G, rows (ṗ_c, ψ̇_c, θ̇_c, φ̇_c).

Mobile-manipulator Jacobians (eq. 2.35, 2.46-2.47) are taken with respect to the rates of
q_mm = (p_B, α_B, q_joints) (α_B: z-y-x Euler angles of the base). Since ṗ_B = R_B v_lin and
ω_B = B(α_B) α̇_B = R_B v_ang, pinocchio's v is the linear image of q̇_mm

    v = T(q) q̇_mm,   T = diag(R_B^T, R_B^T B(α_B), I_n),                          (*)

and mmJ_G = J_G T. Block by block this is eq. 2.46: the base-position block is
R_B · R_B^T = I (= J_vB), the base-orientation block is -[p_c - p_B]^ R_B · R_B^T B(α_B) =
-[R_B p_c^B]^ J_ωB in the linear rows and J_ωB = B(α_B) in the angular rows, and the joint
columns Z_k × (p_c - p_k), Z_k are the fixed-base Jacobian rotated to world, R_B J_j(q).
mmJ_A = diag(I, B(α_c)^-1) mmJ_G (eq. 2.47).

Centre of mass (eq. 2.82) and its Jacobian (eq. 3.13): J_CoM = Σ m_i J_Gi / Σ m_i, the mass
weighted mean of the linear Jacobians of the body CoMs (pinocchio's ``jacobianCenterOfMass``,
w.r.t. v, which already is the mobile-base version of footnote 11).

Momentum (eq. 2.84-2.86): P = Σ m_j ċ_j = M ċ, and L = Σ c_j × m_j ċ_j + R_j Ī_j R_j^T ω_j
about the world origin. Pinocchio's centroidal momentum gives L_G about the CoM; since
Σ m_j (c_j - c) = 0, L = c × P + L_G.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: default |cos θ| below which B(α) is treated as singular
SINGULARITY_TOLERANCE = 1e-6


class SingularityError(ValueError):
    """The z-y-x Euler rate matrix B(α) is singular (θ = ±π/2): no analytical Jacobian."""


def _frame_id(model: pin.Model, frame: str | int) -> int:
    if isinstance(frame, str):
        if not model.existFrame(frame):
            raise ValueError(f"unknown frame {frame!r}")
        return model.getFrameId(frame)
    frame = int(frame)
    if not 0 <= frame < model.nframes:
        raise ValueError(f"frame id {frame} out of range [0, {model.nframes})")
    return frame


def _require_free_flyer(model: pin.Model) -> None:
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ValueError("mobile-base Jacobians need a model whose root joint is a free-flyer")


# -- forward kinematics ---------------------------------------------------------------------
def forward_kinematics(model: pin.Model, data: pin.Data, q: np.ndarray):
    """Alg. 2.1: placements of every joint (``data.oMi``) and frame (``data.oMf``) for ``q``."""
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return data.oMf


def frame_pose(model: pin.Model, data: pin.Data, frame: str | int) -> pin.SE3:
    """Pose of ``frame`` in world (a copy), from the last ``forward_kinematics`` call."""
    return pin.SE3(data.oMf[_frame_id(model, frame)])


# -- Euler angles (eq. 2.8, 2.9, 2.34) ----------------------------------------------------
def euler_zyx(R: np.ndarray) -> tuple[float, float, float]:
    """(ψ, θ, φ) with R = Rz(ψ) Ry(θ) Rx(φ) (eq. 2.9); θ in [-π/2, π/2].

    From eq. 2.9: r31 = -sθ, r21/r11 = tan ψ, r32/r33 = tan φ. Works on stacks (..., 3, 3).
    """
    R = np.asarray(R, dtype=float)
    if R.ndim == 2:  # scalar math: ~20x faster than numpy
        (r11, _, _), (r21, _, _), (r31, r32, r33) = R.tolist()
        return (math.atan2(r21, r11), math.atan2(-r31, math.hypot(r11, r21)), math.atan2(r32, r33))
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    theta = np.arctan2(-R[..., 2, 0], np.hypot(R[..., 0, 0], R[..., 1, 0]))
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    return psi, theta, phi


def euler_zyx_matrix(psi: float, theta: float, phi: float) -> np.ndarray:
    """R_zyx(ψ, θ, φ) = Rz(ψ) Ry(θ) Rx(φ) (eq. 2.8-2.9)."""
    cs, ss = math.cos(psi), math.sin(psi)
    ct, st = math.cos(theta), math.sin(theta)
    cf, sf = math.cos(phi), math.sin(phi)
    return np.array(
        [
            [cs * ct, cs * st * sf - ss * cf, cs * st * cf + ss * sf],
            [ss * ct, ss * st * sf + cs * cf, ss * st * cf - cs * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_rate_matrix(alpha) -> np.ndarray:
    """B(α) of eq. 2.34, ω = B(α) α̇ for α = (ψ, θ, φ)."""
    psi, theta, _ = alpha
    cs, ss, ct, st = math.cos(psi), math.sin(psi), math.cos(theta), math.sin(theta)
    # columns: Rz e_z = e_z, Rz Ry e_y = Rz e_y, Rz Ry Rx e_x = Rz Ry e_x
    return np.array(
        [
            [0.0, -ss, cs * ct],
            [0.0, cs, ss * ct],
            [1.0, 0.0, -st],
        ]
    )


def _euler_rate_matrix_inverse(alpha, tol: float, what: str) -> np.ndarray:
    """B(α)^-1 in closed form; SingularityError when |cos θ| < tol."""
    psi, theta, _ = alpha
    ct = math.cos(theta)
    if not abs(ct) >= tol:
        raise SingularityError(
            f"{what}: Euler angle theta = {theta:.6f} rad ({math.degrees(theta):.4f} deg) is at "
            f"the z-y-x singularity (|cos theta| = {abs(ct):.3g} < {tol:g}); "
            "B(alpha) of eq. 2.34 has no inverse"
        )
    cs, ss, tt = math.cos(psi), math.sin(psi), math.tan(theta)
    return np.array(
        [
            [cs * tt, ss * tt, 1.0],
            [-ss, cs, 0.0],
            [cs / ct, ss / ct, 0.0],
        ]
    )


# -- Jacobians (eq. 2.26-2.33) ------------------------------------------------------------
def geometric_jacobian(
    model: pin.Model, data: pin.Data, q: np.ndarray, frame: str | int
) -> np.ndarray:
    """J_G = [J_v; J_ω] of ``frame`` (eq. 2.28), world axes, w.r.t. pinocchio's v: (6, nv).

    Also leaves the frame's placement in ``data.oMf``.
    """
    return _geometric(model, data, q, _frame_id(model, frame))[0]


def _geometric(
    model: pin.Model, data: pin.Data, q: np.ndarray, fid: int
) -> tuple[np.ndarray, np.ndarray]:
    """(J_G, R_c) of frame id ``fid``."""
    pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
    R_c = pin.updateFramePlacement(model, data, fid).rotation
    return pin.getFrameJacobian(model, data, fid, LWA), R_c


def _to_analytical(J: np.ndarray, R_c: np.ndarray, tol: float, frame) -> np.ndarray:
    """diag(I, B(α_c)^-1) J (eq. 2.33, 2.47), in place."""
    J[3:] = _euler_rate_matrix_inverse(euler_zyx(R_c), tol, f"frame {frame!r}") @ J[3:]
    return J


def analytical_jacobian(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    frame: str | int,
    tol: float = SINGULARITY_TOLERANCE,
) -> np.ndarray:
    """J_A = diag(I, B(α_c)^-1) J_G (eq. 2.33), rows (ṗ; ψ̇, θ̇, φ̇), w.r.t. pinocchio's v.

    Raises SingularityError when the frame's |cos θ| < ``tol``.
    """
    return _to_analytical(*_geometric(model, data, q, _frame_id(model, frame)), tol, frame)


# -- mobile manipulator (eq. 2.35-2.47) --------------------------------------------------
def _base_rotation(q: np.ndarray) -> np.ndarray:
    """R_B from the (normalised) quaternion (x, y, z, w) in q[3:7]."""
    x, y, z, w = q[3:7].tolist()
    n = x * x + y * y + z * z + w * w
    s = 2.0 / n
    return np.array(
        [
            [1.0 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1.0 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1.0 - s * (x * x + y * y)],
        ]
    )


def q_mm_from_configuration(q: np.ndarray) -> np.ndarray:
    """q_mm = (p_B, ψ_B, θ_B, φ_B, joints) (eq. 2.35) from pinocchio's q (free-flyer root)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[:3], euler_zyx(_base_rotation(q)), q[7:]])


def configuration_from_q_mm(q_mm: np.ndarray) -> np.ndarray:
    """Pinocchio's q = (p_B, quaternion xyzw, joints) from q_mm (eq. 2.35)."""
    q_mm = np.asarray(q_mm, dtype=float)
    quat = pin.Quaternion(euler_zyx_matrix(*q_mm[3:6])).coeffs()  # (x, y, z, w)
    return np.concatenate([q_mm[:3], quat, q_mm[6:]])


def mobile_base_velocity_map(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """T(q) of (*) in the module docstring: v = T q̇_mm, (nv, 6 + n).

    Pinocchio's free-flyer velocity is (R_B^T ṗ_B, R_B^T ω_B) and ω_B = B(α_B) α̇_B (eq. 2.32),
    so T = diag(R_B^T, R_B^T B(α_B), I_n).
    """
    _require_free_flyer(model)
    T = np.eye(model.nv)
    T[:6, :6] = _base_velocity_block(_base_rotation(np.asarray(q, dtype=float)))
    return T


def _base_velocity_block(R_B: np.ndarray) -> np.ndarray:
    """The base block diag(R_B^T, R_B^T B(α_B)) of T.

    With R = Rz Ry Rx: R^T e_z = (r31, r32, r33) = (-sθ, cθ sφ, cθ cφ), R^T Rz e_y = Rx^T e_y =
    (0, cφ, -sφ) and R^T Rz Ry e_x = e_x, so R^T B(α) needs only the last row of R.
    """
    block = np.zeros((6, 6))
    block[:3, :3] = R_B.T
    r31, r32, r33 = R_B[2].tolist()
    phi = math.atan2(r32, r33)
    cf, sf = math.cos(phi), math.sin(phi)
    block[3:, 3:] = [[r31, 0.0, 1.0], [r32, cf, 0.0], [r33, -sf, 0.0]]
    return block


def _to_mobile_base(model: pin.Model, data: pin.Data, J: np.ndarray) -> np.ndarray:
    """J T for J w.r.t. v, touching only the 6 base columns (T = I on the joints); R_B from
    ``data.oMi[1]`` (placements already computed for J)."""
    _require_free_flyer(model)
    J[:, :6] = J[:, :6] @ _base_velocity_block(data.oMi[1].rotation)
    return J


def mobile_base_geometric_jacobian(
    model: pin.Model, data: pin.Data, q: np.ndarray, frame: str | int
) -> np.ndarray:
    """mmJ_G (eq. 2.46): (ṗ_c, ω_c) in world axes w.r.t. q̇_mm = (ṗ_B, α̇_B, q̇): (6, 6 + n)."""
    return _to_mobile_base(model, data, geometric_jacobian(model, data, q, frame))


def mobile_base_analytical_jacobian(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    frame: str | int,
    tol: float = SINGULARITY_TOLERANCE,
) -> np.ndarray:
    """mmJ_A = diag(I, B(α_c)^-1) mmJ_G (eq. 2.47): (ṗ_c, α̇_c) w.r.t. q̇_mm, (6, 6 + n).

    Raises SingularityError when the frame's |cos θ| < ``tol``.
    """
    J, R_c = _geometric(model, data, q, _frame_id(model, frame))
    return _to_analytical(_to_mobile_base(model, data, J), R_c, tol, frame)


# -- centre of mass and momentum (eq. 2.82-2.86, 3.13) -----------------------------------
def com(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Whole-body CoM c = Σ m_j c_j / M (eq. 2.82), world frame: (3,)."""
    return pin.centerOfMass(model, data, np.asarray(q, dtype=float)).copy()


def com_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """J_CoM = Σ m_i J_Gi / Σ m_i (eq. 3.13, mobile base), ċ = J_CoM v: (3, nv)."""
    return pin.jacobianCenterOfMass(model, data, np.asarray(q, dtype=float)).copy()


def mobile_base_com_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """mmJ_GCoM (footnote 11 of eq. 3.13): ċ = mmJ_GCoM q̇_mm, (3, 6 + n)."""
    return _to_mobile_base(model, data, com_jacobian(model, data, q))


def momentum(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(P, L): linear momentum (eq. 2.84) and angular momentum about the world origin
    (eq. 2.85-2.86), world axes. L = c × P + L_G (module docstring)."""
    hg = pin.computeCentroidalMomentum(
        model, data, np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    )
    P = hg.linear.copy()
    return P, hg.angular + pin.skew(data.com[0]) @ P  # pin.skew: np.cross is slow
