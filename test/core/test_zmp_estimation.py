"""ZMP from the motion (eq. 2.120-2.121) and from force sensors (eq. 2.112-2.115)."""

import numpy as np
import pinocchio as pin
import pytest

from wpg_core import kinematics as kin
from wpg_core import zmp_estimation as zmp

G = 9.81


def random_q(rng, nao, z=0.3):
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return np.concatenate(
        [[rng.uniform(-1, 1), rng.uniform(-1, 1), z], quat, rng.uniform(nao.lower, nao.upper)]
    )


def base_rotation(q):
    return pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()


# -- from the motion -----------------------------------------------------------------------
@pytest.mark.parametrize("p_z", [0.0, 0.07])
def test_static_zmp_is_the_com_ground_projection(nao, rng, p_z):
    for _ in range(5):
        q = random_q(rng, nao)
        zero = np.zeros(nao.model.nv)
        c = pin.centerOfMass(nao.model, nao.model.createData(), q)
        for fn in (zmp.multibody_zmp, zmp.multibody_zmp_rnea):
            np.testing.assert_allclose(
                fn(nao.model, nao.data, q, zero, zero, p_z), c[:2], atol=1e-12
            )


@pytest.mark.parametrize("p_z", [0.0, -0.05])
def test_pure_translation_is_the_cart_table(nao, rng, p_z):
    # joints fixed, base translating horizontally with no rotation: the CoM keeps its height
    # z_c above the floor and the ZMP is the cart-table's p = c - (z_c / g) c̈ (eq. 2.132-2.133)
    for _ in range(5):
        q = random_q(rng, nao)
        R_B = base_rotation(q)
        p_dot = np.array([*rng.normal(size=2), 0.0])
        p_ddot = np.array([*rng.normal(size=2), 0.0])
        v = np.concatenate([R_B.T @ p_dot, np.zeros(3), np.zeros(22)])  # pinocchio's v
        a = np.concatenate([R_B.T @ p_ddot, np.zeros(3), np.zeros(22)])  # ω = 0: a = d/dt v
        c = pin.centerOfMass(nao.model, nao.model.createData(), q)
        expected = c[:2] - (c[2] - p_z) / G * p_ddot[:2]
        for fn in (zmp.multibody_zmp, zmp.multibody_zmp_rnea):
            np.testing.assert_allclose(fn(nao.model, nao.data, q, v, a, p_z), expected, atol=1e-9)


def test_centroidal_and_rnea_agree(nao, rng):
    for _ in range(20):
        q = random_q(rng, nao)
        v = rng.normal(size=nao.model.nv)
        a = 0.5 * rng.normal(size=nao.model.nv)
        p_z = rng.uniform(-0.1, 0.1)
        np.testing.assert_allclose(
            zmp.multibody_zmp(nao.model, nao.data, q, v, a, p_z),
            zmp.multibody_zmp_rnea(nao.model, nao.data, q, v, a, p_z),
            atol=1e-9,
        )


def test_free_fall_has_no_zmp(nao, rng):
    q = random_q(rng, nao)
    v = np.zeros(nao.model.nv)
    a = np.concatenate([base_rotation(q).T @ [0.0, 0.0, -G], np.zeros(25)])  # whole robot falls
    for fn in (zmp.multibody_zmp, zmp.multibody_zmp_rnea):
        with pytest.raises(ValueError, match="not positive"):
            fn(nao.model, nao.data, q, v, a)


class Walkish:
    """A smooth analytic motion with exact pinocchio v and a.

    p_B(t) = p0 + A sin(w t); R_B(t) = R0 exp(θ(t) û) with θ = 0.3 sin(w t), so the base twist in
    the base frame is (R_Bᵀ ṗ_B, θ̇ u) and its derivative (R_Bᵀ p̈_B - θ̇ u × R_Bᵀ ṗ_B, θ̈ u);
    joints q0 + b sin(w t + φ).
    """

    def __init__(self, rng, nao):
        self.p0 = np.array([0.0, 0.05, 0.31])
        self.A = np.array([0.04, 0.03, 0.005])
        self.R0 = pin.rpy.rpyToMatrix(0.05, -0.1, 0.3)
        u = rng.normal(size=3)
        self.u = u / np.linalg.norm(u)
        mid = 0.5 * (nao.lower + nao.upper)
        self.q0 = mid
        self.b = 0.2 * (nao.upper - nao.lower) / 2
        self.phase = rng.uniform(0, 2 * np.pi, 22)
        self.w = 2.0

    def state(self, t):
        w = self.w
        s, c = np.sin(w * t), np.cos(w * t)
        p, pd, pdd = self.p0 + self.A * s, self.A * w * c, -self.A * w * w * s
        th, thd, thdd = 0.3 * s, 0.3 * w * c, -0.3 * w * w * s
        R = self.R0 @ pin.exp3(th * self.u)
        sj, cj = np.sin(w * t + self.phase), np.cos(w * t + self.phase)
        j, jd, jdd = self.q0 + self.b * sj, self.b * w * cj, -self.b * w * w * sj
        quat = pin.Quaternion(R)
        q = np.concatenate([p, [quat.x, quat.y, quat.z, quat.w], j])
        v_lin, omega = R.T @ pd, thd * self.u
        v = np.concatenate([v_lin, omega, jd])
        a = np.concatenate([R.T @ pdd - np.cross(omega, v_lin), thdd * self.u, jdd])
        return q, v, a


def test_multibody_zmp_from_the_momentum_rates(nao, rng):
    # Ṗ and L̇ (about the origin) by central differences of eq. 2.84-2.86 (kinematics.momentum)
    # along the exact motion, then eq. 2.120-2.121 written out here
    motion = Walkish(rng, nao)
    M = pin.computeTotalMass(nao.model)
    h = 1e-5
    for t in (0.1, 0.7, 1.3):
        P1, L1 = kin.momentum(nao.model, nao.data, *motion.state(t + h)[:2])
        P0, L0 = kin.momentum(nao.model, nao.data, *motion.state(t - h)[:2])
        dP, dL = (P1 - P0) / (2 * h), (L1 - L0) / (2 * h)
        q, v, a = motion.state(t)
        x, y, _ = pin.centerOfMass(nao.model, nao.model.createData(), q)
        p_z = 0.02
        expected = [
            (M * G * x + p_z * dP[0] - dL[1]) / (M * G + dP[2]),
            (M * G * y + p_z * dP[1] + dL[0]) / (M * G + dP[2]),
        ]
        np.testing.assert_allclose(
            zmp.multibody_zmp(nao.model, nao.data, q, v, a, p_z), expected, atol=1e-8
        )


def test_trajectory_converges_as_t_squared(nao, rng):
    motion = Walkish(rng, nao)
    errors = []
    for T in (0.01, 0.005):
        ts = np.arange(0.0, 1.5 + 1e-12, T)
        states = [motion.state(t) for t in ts]
        qs = np.array([s[0] for s in states])
        exact = np.array([zmp.multibody_zmp(nao.model, nao.data, *s) for s in states])
        got = zmp.multibody_zmp_trajectory(nao.model, nao.data, qs, T)
        assert got.shape == (len(ts), 2)
        errors.append(np.abs(got - exact).max())
        # the velocities themselves
        v_fd, a_fd = zmp.finite_difference_velocities(nao.model, qs, T)
        # observed: 0.81 T² (v), 6.1 T² (a)
        assert np.abs(v_fd - np.array([s[1] for s in states])).max() < 2 * T**2
        assert np.abs(a_fd - np.array([s[2] for s in states])).max() < 15 * T**2
    assert errors[0] < 1e-5  # O(T²): 1.2e-6 m observed at T = 10 ms
    assert 3.0 < errors[0] / errors[1] < 5.0  # halving T quarters the error


def test_central_sample_equals_the_trajectory_inner_samples(nao, rng):
    # the online estimator's one-sample form against the batch form it stands for, and both
    # against the exact ZMP of the motion (O(T²))
    motion = Walkish(rng, nao)
    T = 0.01
    ts = np.arange(0.0, 0.3 + 1e-12, T)
    states = [motion.state(t) for t in ts]
    qs = np.array([s[0] for s in states])
    batch = zmp.multibody_zmp_trajectory(nao.model, nao.data, qs, T, 0.01)
    for k in range(1, len(ts) - 1):
        one = zmp.multibody_zmp_central(nao.model, nao.data, qs[k - 1], qs[k], qs[k + 1], T, 0.01)
        np.testing.assert_allclose(one, batch[k], rtol=0, atol=1e-12)
        exact = zmp.multibody_zmp(nao.model, nao.data, *states[k], 0.01)
        assert np.abs(one - exact).max() < 1e-5


def test_trajectory_input_checks(nao):
    qs = np.tile(pin.neutral(nao.model), (2, 1))
    with pytest.raises(ValueError, match="at least 3"):
        zmp.multibody_zmp_trajectory(nao.model, nao.data, qs, 0.01)
    with pytest.raises(ValueError, match="shape"):
        zmp.multibody_zmp_trajectory(nao.model, nao.data, np.zeros((5, 28)), 0.01)
    with pytest.raises(ValueError, match="sample_time"):
        zmp.multibody_zmp_trajectory(nao.model, nao.data, np.tile(qs[0], (5, 1)), 0.0)
    still = zmp.multibody_zmp_trajectory(nao.model, nao.data, np.tile(qs[0], (3, 1)), 0.01)
    c = pin.centerOfMass(nao.model, nao.model.createData(), qs[0])
    np.testing.assert_allclose(still, np.tile(c[:2], (3, 1)), atol=1e-12)


# -- from force sensors --------------------------------------------------------------------
def test_sensors_hand_example_vertical_forces():
    # four sensors on the floor, vertical forces 10, 20, 30, 40 N (sum 100 N):
    # p_x = (0.1*10 + 0.1*20 - 0.05*30 - 0.05*40) / 100 = (1 + 2 - 1.5 - 2) / 100 = -0.005
    # p_y = (0.05*10 - 0.05*20 + 0.05*30 - 0.05*40) / 100 = (0.5 - 1 + 1.5 - 2) / 100 = -0.01
    positions = [[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.05, 0.05, 0], [-0.05, -0.05, 0]]
    forces = [[0, 0, 10], [0, 0, 20], [0, 0, 30], [0, 0, 40]]
    p, fz = zmp.zmp_from_sensors(positions, forces)
    np.testing.assert_allclose(p, [-0.005, -0.01], atol=1e-15)
    assert fz == 100.0


def test_sensors_hand_example_full_wrench():
    # one 6-axis sensor at (0.1, 0.2, 0.02), f = (1, 2, 50) N, τ = (0.3, -0.4, 0.1) N m, p_z = 0:
    # eq. 2.112: p_x = (-τ_y - (p_jz - p_z) f_x + p_jx f_z) / f_z = (0.4 - 0.02 + 5) / 50 = 0.1076
    # eq. 2.113: p_y = ( τ_x - (p_jz - p_z) f_y + p_jy f_z) / f_z = (0.3 - 0.04 + 10) / 50 = 0.2052
    p, fz = zmp.zmp_from_sensors([[0.1, 0.2, 0.02]], [[1, 2, 50]], [[0.3, -0.4, 0.1]])
    np.testing.assert_allclose(p, [0.1076, 0.2052], atol=1e-15)
    assert fz == 50.0
    # with the floor at p_z = 0.02 the sensor height drops out: (0.4 + 5) / 50, (0.3 + 10) / 50
    p, _ = zmp.zmp_from_sensors([[0.1, 0.2, 0.02]], [[1, 2, 50]], [[0.3, -0.4, 0.1]], p_z=0.02)
    np.testing.assert_allclose(p, [0.108, 0.206], atol=1e-15)


def test_sensors_zero_horizontal_moment_eq_2_111(rng):
    # at the returned point the x, y moment of eq. 2.111 vanishes
    positions = rng.normal(size=(6, 3)) * 0.1
    forces = rng.normal(size=(6, 3)) + [0, 0, 20]
    torques = rng.normal(size=(6, 3))
    p_z = 0.01
    p, _ = zmp.zmp_from_sensors(positions, forces, torques, p_z)
    point = np.array([p[0], p[1], p_z])
    tau = sum(np.cross(pj - point, fj) + tj for pj, fj, tj in zip(positions, forces, torques))
    np.testing.assert_allclose(tau[:2], 0.0, atol=1e-12)


def test_sensors_without_load_raise():
    with pytest.raises(ValueError, match="no foot is loaded"):
        zmp.zmp_from_sensors([[0, 0, 0]], [[1, 0, 0]])


def test_double_support_hand_example():
    # right (0, -0.05) with 30 N, left (0.02, 0.05) with 10 N:
    # p_x = (0*30 + 0.02*10) / 40 = 0.005, p_y = (-0.05*30 + 0.05*10) / 40 = -0.025
    p, fz = zmp.zmp_double_support([0.0, -0.05], 30.0, [0.02, 0.05], 10.0)
    np.testing.assert_allclose(p, [0.005, -0.025], atol=1e-15)
    assert fz == 40.0
    p, fz = zmp.zmp_double_support([0.0, -0.05], 30.0, [np.nan, np.nan], 0.0)  # left lifted
    np.testing.assert_allclose(p, [0.0, -0.05])
    with pytest.raises(ValueError, match="no foot is loaded"):
        zmp.zmp_double_support([0, 0], 0.0, [0, 0], 0.0)


def test_fsr_standing_load(nao):
    # initial stance (contract): right sole at (0, 0, 0), left at (0, 0.1, 0), both level;
    # the robot's weight spread evenly over the 8 FSRs. Mean of the right FSRs (params/nao.yaml):
    # x = (0.07025 + 0.07025 - 0.03025 - 0.02965) / 4 = 0.02015,
    # y = (0.0231 - 0.0299 + 0.0191 - 0.0299) / 4 = -0.0044; left: x 0.02015, y 0.1 + 0.0044
    # -> both feet: (0.02015, (-0.0044 + 0.1044) / 2 = 0.05)
    weight = 4.69824 * G
    poses = {"right": pin.SE3.Identity(), "left": pin.SE3(np.eye(3), np.array([0, 0.1, 0]))}
    even = np.full(4, weight / 8)
    p, fz = zmp.zmp_from_fsr(nao, poses, {"right": even, "left": even})
    np.testing.assert_allclose(p, [0.02015, 0.05], atol=1e-15)
    assert fz == pytest.approx(weight, rel=1e-15)
    # all the weight on the right foot, left foot lifted
    p, fz = zmp.zmp_from_fsr(nao, poses, {"right": 2 * even, "left": np.zeros(4)})
    np.testing.assert_allclose(p, [0.02015, -0.0044], atol=1e-15)
    assert fz == pytest.approx(weight, rel=1e-15)
    with pytest.raises(ValueError, match="no foot is loaded"):
        zmp.zmp_from_fsr(nao, poses, {"right": np.zeros(4), "left": np.zeros(4)})
    with pytest.raises(ValueError, match="readings"):
        zmp.zmp_from_fsr(nao, poses, {"right": [1, 2, 3, -1], "left": even})


def test_fsr_turned_sole(nao):
    # right sole at (0.1, 0.2, 0) turned 90 deg left: local (x, y) -> world (0.1 - y, 0.2 + x).
    # only FL (local (0.07025, 0.0231)) loaded -> ZMP at (0.1 - 0.0231, 0.2 + 0.07025)
    pose = pin.SE3(pin.rpy.rpyToMatrix(0, 0, np.pi / 2), np.array([0.1, 0.2, 0.0]))
    p, fz = zmp.zmp_from_fsr(nao, {"right": pose}, {"right": [12.0, 0, 0, 0]})
    np.testing.assert_allclose(p, [0.0769, 0.27025], atol=1e-15)
    assert fz == pytest.approx(12.0)
