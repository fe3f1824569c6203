"""Jacobians against central finite differences, Euler angles against eq. 2.8-2.9 and 2.34,
momentum against a rigid motion (M v_com, I_total ω by the parallel-axis theorem) and eq. 2.84-2.86.
"""

import numpy as np
import pinocchio as pin
import pytest

from wpg_core import kinematics as kin

FRAMES = ("r_sole", "l_sole", "head", "base", "RForeArm")
H = 1e-6  # finite-difference step; central error O(H²) ~ 1e-12, round-off ~ 1e-10
ATOL = 1e-8


# -- independent references -----------------------------------------------------------
def Rx(a):
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def Ry(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def Rz(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def zyx(psi, theta, phi):
    """eq. 2.9 from the elementary rotations of eq. 2.8"""
    return Rz(psi) @ Ry(theta) @ Rx(phi)


def q_from_mm(q_mm):
    """Pinocchio q from (p_B, ψ, θ, φ, joints), the quaternion through eq. 2.9 in this file."""
    quat = pin.Quaternion(zyx(*q_mm[3:6]))
    return np.concatenate([q_mm[:3], [quat.x, quat.y, quat.z, quat.w], q_mm[6:]])


def random_q(rng, nao):
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return np.concatenate([rng.uniform(-1, 1, 3), quat, rng.uniform(nao.lower, nao.upper)])


def random_q_mm(rng, nao):
    return np.concatenate(
        [
            rng.uniform(-1, 1, 3),
            rng.uniform(-np.pi, np.pi, 1),
            rng.uniform(-1.2, 1.2, 1),
            rng.uniform(-np.pi, np.pi, 1),
            rng.uniform(nao.lower, nao.upper),
        ]
    )


def pose(nao, q, frame):
    pin.framesForwardKinematics(nao.model, nao.data, q)
    M = nao.data.oMf[nao.model.getFrameId(frame)]
    return M.translation.copy(), M.rotation.copy()


def angles(R):
    """(ψ, θ, φ) of R = Rz Ry Rx read off eq. 2.9 (r31 = -sθ, r21/r11 = tψ, r32/r33 = tφ)."""
    return np.array(
        [
            np.arctan2(R[1, 0], R[0, 0]),
            -np.arcsin(np.clip(R[2, 0], -1, 1)),
            np.arctan2(R[2, 1], R[2, 2]),
        ]
    )


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def fd_columns(f, n):
    """Central differences of f(i, ±h) -> R^m, one column per i."""
    return np.column_stack([(f(i, H) - f(i, -H)) / (2 * H) for i in range(n)])


def fd_geometric(nao, q, frame, perturb):
    """(ṗ; ω) world columns; perturb(q, i, h) -> perturbed configuration."""
    cols = []
    for i in range(len(perturb.dims(q))):
        p1, R1 = pose(nao, perturb(q, i, H), frame)
        p0, R0 = pose(nao, perturb(q, i, -H), frame)
        cols.append(np.concatenate([(p1 - p0) / (2 * H), pin.log3(R1 @ R0.T) / (2 * H)]))
    return np.column_stack(cols)


def fd_analytical(nao, q, frame, perturb):
    cols = []
    for i in range(len(perturb.dims(q))):
        p1, R1 = pose(nao, perturb(q, i, H), frame)
        p0, R0 = pose(nao, perturb(q, i, -H), frame)
        cols.append(np.concatenate([(p1 - p0), wrap(angles(R1) - angles(R0))]) / (2 * H))
    return np.column_stack(cols)


class OnManifold:
    """q ⊕ h e_i with pinocchio's integrate: derivatives w.r.t. pinocchio's v."""

    def __init__(self, model):
        self.model = model

    def dims(self, q):
        return range(self.model.nv)

    def __call__(self, q, i, h):
        return pin.integrate(self.model, q, h * np.eye(self.model.nv)[i])


class OnEuler:
    """q_mm + h e_i: derivatives w.r.t. q̇_mm (eq. 2.35)."""

    def dims(self, q_mm):
        return range(len(q_mm))

    def __call__(self, q_mm, i, h):
        return q_from_mm(q_mm + h * np.eye(len(q_mm))[i])


# -- Euler angles ------------------------------------------------------------------------
def test_euler_matrix_is_eq_2_9(rng):
    for psi, theta, phi in rng.uniform(-3, 3, (20, 3)):
        np.testing.assert_allclose(
            kin.euler_zyx_matrix(psi, theta, phi), zyx(psi, theta, phi), atol=1e-15
        )


def test_euler_round_trip(rng):
    for _ in range(50):
        alpha = [rng.uniform(-np.pi, np.pi), rng.uniform(-1.55, 1.55), rng.uniform(-np.pi, np.pi)]
        np.testing.assert_allclose(kin.euler_zyx(zyx(*alpha)), alpha, atol=1e-12)
    for _ in range(50):
        R = pin.Quaternion(*(rng.normal(size=4))).normalized().toRotationMatrix()
        np.testing.assert_allclose(kin.euler_zyx_matrix(*kin.euler_zyx(R)), R, atol=1e-12)
    stack = np.stack([zyx(0.1 * k, 0.05 * k, -0.2 * k) for k in range(5)])
    psi, theta, phi = kin.euler_zyx(stack)
    np.testing.assert_allclose(theta, 0.05 * np.arange(5), atol=1e-14)


def test_euler_rate_matrix_maps_rates_to_angular_velocity(rng):
    # ω̂ = Ṙ Rᵀ (eq. 2.19): ω = log(R(α + h α̇) R(α - h α̇)ᵀ) / 2h  must be B(α) α̇ (eq. 2.32)
    for _ in range(10):
        alpha, rate = rng.uniform(-1.5, 1.5, 3), rng.normal(size=3)
        omega = pin.log3(zyx(*(alpha + H * rate)) @ zyx(*(alpha - H * rate)).T) / (2 * H)
        np.testing.assert_allclose(kin.euler_rate_matrix(alpha) @ rate, omega, atol=ATOL)


# -- Jacobians ---------------------------------------------------------------------------
@pytest.mark.parametrize("frame", FRAMES)
def test_geometric_jacobian_finite_differences(nao, rng, frame):
    q = random_q(rng, nao)
    J = kin.geometric_jacobian(nao.model, nao.data, q, frame)
    assert J.shape == (6, 28)
    np.testing.assert_allclose(J, fd_geometric(nao, q, frame, OnManifold(nao.model)), atol=ATOL)


def test_geometric_jacobian_joint_columns_eq_2_26(nao, rng):
    # column of joint k: (Z_k × (p_c - p_k); Z_k), Z_k the joint axis in world (eq. 2.23)
    model, data = nao.model, nao.data
    q = random_q(rng, nao)
    J = kin.geometric_jacobian(model, data, q, "l_sole")
    kin.forward_kinematics(model, data, q)
    p_c = kin.frame_pose(model, data, "l_sole").translation
    chain = ["LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll"]
    for b in nao.params.bodies[1:]:
        col = J[:, nao.v_index(b.joint)]
        if b.joint not in chain:
            np.testing.assert_array_equal(col, 0.0)
            continue
        M = data.oMi[model.getJointId(b.joint)]
        Z = M.rotation @ b.axis
        np.testing.assert_allclose(
            col, np.concatenate([np.cross(Z, p_c - M.translation), Z]), atol=1e-14
        )


@pytest.mark.parametrize("frame", FRAMES)
def test_analytical_jacobian_finite_differences(nao, rng, frame):
    q = random_q(rng, nao)
    J = kin.analytical_jacobian(nao.model, nao.data, q, frame)
    np.testing.assert_allclose(J, fd_analytical(nao, q, frame, OnManifold(nao.model)), atol=1e-7)


@pytest.mark.parametrize("frame", FRAMES)
def test_mobile_base_geometric_jacobian_finite_differences(nao, rng, frame):
    q_mm = random_q_mm(rng, nao)
    q = q_from_mm(q_mm)
    J = kin.mobile_base_geometric_jacobian(nao.model, nao.data, q, frame)
    assert J.shape == (6, 28)
    np.testing.assert_allclose(J, fd_geometric(nao, q_mm, frame, OnEuler()), atol=ATOL)
    # eq. 2.46 block structure: J_vB = I, J_ωB = B(α_B), -[p_c - p_B]^ J_ωB
    p_c, _ = pose(nao, q, frame)
    B = np.column_stack(
        [
            [0, 0, 1],
            Rz(q_mm[3]) @ [0, 1, 0],  # eq. 2.34
            Rz(q_mm[3]) @ Ry(q_mm[4]) @ Rx(q_mm[5]) @ [1, 0, 0],
        ]
    )
    np.testing.assert_allclose(J[:3, :3], np.eye(3), atol=1e-14)
    np.testing.assert_allclose(J[3:, :3], 0.0, atol=1e-14)
    np.testing.assert_allclose(J[3:, 3:6], B, atol=1e-14)
    r = p_c - q_mm[:3]
    np.testing.assert_allclose(J[:3, 3:6], -np.cross(r, B.T).T, atol=1e-14)


@pytest.mark.parametrize("frame", FRAMES)
def test_mobile_base_analytical_jacobian_finite_differences(nao, rng, frame):
    q_mm = random_q_mm(rng, nao)
    J = kin.mobile_base_analytical_jacobian(nao.model, nao.data, q_from_mm(q_mm), frame)
    np.testing.assert_allclose(J, fd_analytical(nao, q_mm, frame, OnEuler()), atol=1e-7)
    if frame == "base":  # the base's own Euler rates are the q_mm entries themselves
        np.testing.assert_allclose(J[:, :6], np.eye(6), atol=1e-12)


def test_q_mm_conversions(nao, rng):
    for _ in range(10):
        q_mm = random_q_mm(rng, nao)
        q = q_from_mm(q_mm)
        np.testing.assert_allclose(kin.q_mm_from_configuration(q), q_mm, atol=1e-12)
        np.testing.assert_allclose(
            pin.difference(nao.model, kin.configuration_from_q_mm(q_mm), q), 0.0, atol=1e-12
        )


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_analytical_jacobian_raises_at_gimbal_lock(nao, rng, sign):
    q_mm = random_q_mm(rng, nao)
    q_mm[4] = sign * np.pi / 2  # base pitch θ = ±π/2
    q = q_from_mm(q_mm)
    for fn in (kin.analytical_jacobian, kin.mobile_base_analytical_jacobian):
        with pytest.raises(kin.SingularityError, match="theta"):
            fn(nao.model, nao.data, q, "base")
    assert issubclass(kin.SingularityError, ValueError)
    q_mm[4] = sign * (np.pi / 2 - 1e-3)  # near, |cos θ| ~ 1e-3: fine by default ...
    q = q_from_mm(q_mm)
    assert np.all(np.isfinite(kin.analytical_jacobian(nao.model, nao.data, q, "base")))
    with pytest.raises(kin.SingularityError):  # ... but not with a wider tolerance
        kin.analytical_jacobian(nao.model, nao.data, q, "base", tol=1e-2)
    # the geometric ones do not care
    assert np.all(
        np.isfinite(
            kin.mobile_base_geometric_jacobian(nao.model, nao.data, q_from_mm(q_mm), "base")
        )
    )


def test_frames_by_name_or_id(nao, rng):
    q = random_q(rng, nao)
    fid = nao.model.getFrameId("head")
    np.testing.assert_array_equal(
        kin.geometric_jacobian(nao.model, nao.data, q, fid),
        kin.geometric_jacobian(nao.model, nao.data, q, "head"),
    )
    kin.forward_kinematics(nao.model, nao.data, q)
    assert kin.frame_pose(nao.model, nao.data, fid).isApprox(
        kin.frame_pose(nao.model, nao.data, "head")
    )
    with pytest.raises(ValueError, match="unknown frame"):
        kin.geometric_jacobian(nao.model, nao.data, q, "no_such_frame")


# -- centre of mass and momentum ------------------------------------------------------------
def test_com_jacobian_finite_differences(nao, rng):
    model, data = nao.model, nao.data
    q = random_q(rng, nao)
    step = OnManifold(model)
    fd = fd_columns(lambda i, h: kin.com(model, data, step(q, i, h)), model.nv)
    np.testing.assert_allclose(kin.com_jacobian(model, data, q), fd, atol=ATOL)
    q_mm = random_q_mm(rng, nao)
    fd = fd_columns(lambda i, h: kin.com(model, data, q_from_mm(q_mm + h * np.eye(28)[i])), 28)
    np.testing.assert_allclose(
        kin.mobile_base_com_jacobian(model, data, q_from_mm(q_mm)), fd, atol=ATOL
    )


def body_states(nao, q):
    """[(m_j, c_j, R_j, Ī_j)] from the body frames (eq. 2.15) and the YAML parameters."""
    pin.framesForwardKinematics(nao.model, nao.data, q)
    out = []
    for b in nao.params.bodies:
        M = nao.data.oMf[nao.model.getFrameId("base" if b.joint is None else b.name)]
        out.append((b.mass, M.translation + M.rotation @ b.com, M.rotation.copy(), b.inertia))
    return out


def test_momentum_of_a_rigid_motion(nao, rng):
    model, data = nao.model, nao.data
    for _ in range(5):
        q = random_q(rng, nao)
        v = np.concatenate([rng.normal(size=6), np.zeros(22)])  # joints fixed, base twist
        R_B = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        p_dot, omega = R_B @ v[:3], R_B @ v[3:6]  # world velocity of the base
        bodies = body_states(nao, q)
        M = sum(m for m, *_ in bodies)
        c = sum(m * cj for m, cj, *_ in bodies) / M
        v_com = p_dot + np.cross(omega, c - q[:3])
        I_total = sum(
            R @ I @ R.T
            + m * (np.dot(cj - c, cj - c) * np.eye(3) - np.outer(cj - c, cj - c))  # parallel axes
            for m, cj, R, I in bodies
        )
        P, L = kin.momentum(model, data, q, v)
        np.testing.assert_allclose(P, M * v_com, atol=1e-12)
        np.testing.assert_allclose(L - np.cross(c, P), I_total @ omega, atol=1e-12)  # about CoM


def test_momentum_eq_2_84_to_2_86(nao, rng):
    # general motion: ċ_j and ω_j by central differences along q ⊕ t v, then the seed's sums
    model, data = nao.model, nao.data
    q = random_q(rng, nao)
    v = rng.normal(size=model.nv)
    plus = body_states(nao, pin.integrate(model, q, H * v))
    minus = body_states(nao, pin.integrate(model, q, -H * v))
    P = np.zeros(3)
    L = np.zeros(3)
    for (m, c1, R1, I), (_, c0, R0, _), (_, c, R, _) in zip(plus, minus, body_states(nao, q)):
        c_dot = (c1 - c0) / (2 * H)
        omega = pin.log3(R1 @ R0.T) / (2 * H)
        P += m * c_dot  # eq. 2.84
        L += np.cross(c, m * c_dot) + R @ I @ R.T @ omega  # eq. 2.85-2.86
    P_got, L_got = kin.momentum(model, data, q, v)
    np.testing.assert_allclose(P_got, P, atol=1e-8)
    np.testing.assert_allclose(L_got, L, atol=1e-8)


def test_mobile_base_velocity_map(nao, rng):
    # v = T q̇_mm: pinocchio's v of the curve q(q_mm + t q̇_mm) by central differences
    for _ in range(5):
        q_mm, rate = random_q_mm(rng, nao), rng.normal(size=28)
        v = pin.difference(nao.model, q_from_mm(q_mm - H * rate), q_from_mm(q_mm + H * rate))
        T = kin.mobile_base_velocity_map(nao.model, q_from_mm(q_mm))
        np.testing.assert_allclose(T @ rate, v / (2 * H), atol=ATOL)
        np.testing.assert_array_equal(T[6:, 6:], np.eye(22))
