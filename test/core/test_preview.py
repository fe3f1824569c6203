"""Preview control of the ZMP: the gains against independent computations and published values,
the discretisation against the matrix exponential, and the tracking of a ZMP reference."""

import numpy as np
import pytest
import scipy.linalg

from wpg_core.config import PatternParams, TimingParams
from wpg_core.footsteps import load_footstep_table, plan_from_table, scenario_path
from wpg_core.preview import PreviewController, preview_batch, preview_gains, preview_gains_from
from wpg_core.zmp_reference import build_timeline, phase_kinds, zmp_reference

T, ZC, G = 0.01, 0.27, 9.81


@pytest.fixture(scope="module")
def gains():
    return preview_gains(T, ZC, G, q_e=1.0, q_x=0.0, r=1e-6, horizon=160)


def _augmented(T, zc, g):
    """Ã, B̃, Ĩ of eq. 2.142 written out from the continuous triple integrator (independent)."""
    A = np.array([[1, T, T**2 / 2], [0, 1, T], [0, 0, 1]])
    B = np.array([[T**3 / 6], [T**2 / 2], [T]])
    C = np.array([[1, 0, -zc / g]])
    At = np.block([[np.eye(1), C @ A], [np.zeros((3, 1)), A]])
    Bt = np.vstack([C @ B, B])
    It = np.array([[1.0], [0], [0], [0]])
    return At, Bt, It


def test_discretisation_is_the_matrix_exponential(gains):
    # ẋ = A_c x + b u with u held over a sample: exp([[A_c, b], [0, 0]] T) = [[A, B], [0, 1]]
    M = np.zeros((4, 4))
    M[0, 1] = M[1, 2] = M[2, 3] = 1.0
    E = scipy.linalg.expm(M * T)
    np.testing.assert_allclose(gains.A, E[:3, :3], rtol=1e-14, atol=1e-18)
    np.testing.assert_allclose(gains.B, E[:3, 3], rtol=1e-12, atol=1e-20)
    assert gains.B[0] == pytest.approx(T**3 / 6, rel=1e-12)  # not the seed's T^3/3
    np.testing.assert_allclose(gains.C, [1.0, 0.0, -ZC / G])


def test_jrl_walkgen_published_gains():
    # jrl-walkgen's preview-control test data: T = 5 ms, z_c = 0.814 m, g = 9.8,
    # Q_e = 1, Q_x = 0, R = 1e-6
    g = preview_gains(0.005, 0.814, 9.8, q_e=1.0, q_x=0.0, r=1e-6, horizon=320)
    assert g.G_I == pytest.approx(618.556, rel=1e-4)
    np.testing.assert_allclose(g.G_x, [72738.07, 21565.61, 177.089], rtol=1e-4)
    assert g.G_d[0] == pytest.approx(-g.G_I)


def test_horizon_does_not_change_feedback_gains():
    short = preview_gains(T, ZC, G, 1.0, 0.0, 1e-6, horizon=5)
    long = preview_gains(T, ZC, G, 1.0, 0.0, 1e-6, horizon=300)
    assert short.G_I == long.G_I
    np.testing.assert_array_equal(short.G_x, long.G_x)
    np.testing.assert_array_equal(short.G_d, long.G_d[:5])


def test_gains_against_riccati_recursion(gains):
    At, Bt, It = _augmented(T, ZC, G)
    Q = np.diag([1.0, 0.0, 0.0, 0.0])
    R = 1e-6
    # value iteration of eq. 2.145 from K = Q until it stops changing
    K = Q.copy()
    for _ in range(100000):
        S = R + Bt.T @ K @ Bt
        K_next = At.T @ K @ At - At.T @ K @ Bt @ np.linalg.solve(S, Bt.T @ K @ At) + Q
        if np.max(np.abs(K_next - K)) <= 1e-13 * np.max(np.abs(K_next)):
            K = K_next
            break
        K = K_next
    else:
        pytest.fail("Riccati recursion did not converge")
    np.testing.assert_allclose(gains.K, K, rtol=1e-7, atol=1e-9 * np.abs(K).max())
    S = (R + Bt.T @ K @ Bt).item()
    G_I = (Bt.T @ K @ It).item() / S
    G_x = (Bt.T @ K @ At[:, 1:]).ravel() / S  # F̃ = the last three columns of Ã
    assert gains.G_I == pytest.approx(G_I, rel=1e-7)
    np.testing.assert_allclose(gains.G_x, G_x, rtol=1e-7)
    # G_d(j) = -S⁻¹ B̃ᵀ (Ã_cᵀ)^(j-1) K Ĩ, with Ã_c = Ã - B̃ S⁻¹ B̃ᵀ K Ã (our derivation)
    Ac = At - Bt @ (Bt.T @ K @ At) / S
    G_d = np.array(
        [-(Bt.T @ np.linalg.matrix_power(Ac.T, j - 1) @ K @ It).item() / S for j in range(1, 161)]
    )
    np.testing.assert_allclose(gains.G_d, G_d, rtol=1e-6, atol=1e-6 * abs(G_d[0]))


def test_riccati_by_laub_schur_method(gains):
    """Appendix D: X = U21 U11⁻¹ from the ordered real Schur form of the symplectic matrix."""
    F, G1, _ = _augmented(T, ZC, G)
    H = np.diag([1.0, 0.0, 0.0, 0.0])
    Gm = G1 @ G1.T / 1e-6
    Fit = np.linalg.inv(F).T
    Z = np.block([[F + Gm @ Fit @ H, -Gm @ Fit], [-Fit @ H, Fit]])
    _, U, sdim = scipy.linalg.schur(Z, sort="iuc")
    assert sdim == 4
    X = U[4:, :4] @ np.linalg.inv(U[:4, :4])
    np.testing.assert_allclose(gains.K, X, rtol=1e-6, atol=1e-8 * np.abs(X).max())


def test_gains_from_params():
    g = preview_gains_from(PatternParams(com_height=0.27), 9.81)
    assert g.horizon == 160 and g.sample_time == 0.01 and g.com_height == 0.27
    assert g.G_I == pytest.approx(preview_gains(T, ZC, G, 1.0, 0.0, 1e-6, 160).G_I)


def _long_forward_reference():
    """The forward walk with a start and an end long enough for the preview (1.6 s)."""
    timing = TimingParams(start_hold=1.6, start_shift=0.6, end_shift=0.6, end_hold=3.0)
    plan = plan_from_table(load_footstep_table(scenario_path("forward")))
    return build_timeline(plan, timing, T)


def test_tracks_a_footstep_reference(gains):
    tl = _long_forward_reference()
    ref = zmp_reference(tl)
    x0 = np.zeros((3, 2))
    x0[0] = ref[0]
    res = preview_batch(gains, ref, x0)
    err = np.linalg.norm(res.zmp - ref, axis=1)
    kinds = phase_kinds(tl)
    u = tl.phase()
    # preview lag: small errors around the support changes only; a ZMP error of 1.5 cm is well
    # inside the 3.9 cm from a sole origin to its inner edge
    assert err.max() < 0.015
    middle = (kinds == "single") & (u > 0.25) & (u < 0.75)
    assert err[middle].max() < 0.003
    # zero steady-state error (integral action) and the CoM at rest on the final ZMP
    assert err[-1] < 1e-6
    np.testing.assert_allclose(res.com[-1], ref[-1], atol=1e-6)
    assert np.abs(res.com_velocity[-1]).max() < 1e-5
    # the cart-table relation: zmp = c - z_c/g c̈
    np.testing.assert_allclose(res.zmp, res.com - ZC / G * res.com_acceleration, atol=1e-15)


def test_anticipates_a_step(gains):
    """Fig. 2.42: a ZMP step at 1.5 s; the CoM must start moving before it."""
    K = 600
    t = np.arange(K) * T
    ref = np.zeros((K, 2))
    ref[t >= 1.5, 0] = 0.1
    res = preview_batch(gains, ref, np.zeros((3, 2)))
    k_step = int(round(1.5 / T))
    assert res.com[k_step, 0] > 0.01  # already well on its way at the step
    assert 0.02 < res.com[k_step, 0] < 0.08  # ... but not past the middle: ~ symmetric
    assert abs(res.zmp[-1, 0] - 0.1) < 1e-4
    assert np.all(np.abs(res.com[:, 1]) == 0.0)  # y untouched


def test_stream_and_batch_agree(gains, rng):
    K, n_l = 300, gains.horizon
    ref = np.cumsum(rng.normal(0.0, 0.002, (K, 2)), axis=0)
    x0 = np.array([[0.01, 0.05], [0.02, 0.0], [0.0, -0.1]])
    res = preview_batch(gains, ref, x0)
    ctrl = PreviewController(gains, x0)
    padded = np.vstack([ref, np.repeat(ref[-1:], n_l, axis=0)])
    states = [ctrl.state]
    zmps = [ctrl.zmp]
    for k in range(K - 1):
        states.append(ctrl.step(padded[k : k + n_l + 1]))
        zmps.append(ctrl.zmp)
    states = np.array(states)
    # the batch runs the same kernel by blocks: agreement to rounding
    np.testing.assert_allclose(states[:, 0], res.com, rtol=0, atol=1e-13)
    np.testing.assert_allclose(states[:, 1], res.com_velocity, rtol=0, atol=1e-12)
    np.testing.assert_allclose(states[:, 2], res.com_acceleration, rtol=0, atol=1e-10)
    np.testing.assert_allclose(np.array(zmps), res.zmp, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res.com[0], x0[0])


def test_step_is_eq_2_138(gains, rng):
    """One step by hand: u(k) = -G_I Σ e - G_x x(k) - Σ G_d(j) p_ref(k+j), x(k+1) = A x + B u."""
    n_l = gains.horizon
    x = np.array([[0.01, 0.05], [0.02, 0.0], [0.0, -0.1]])
    ctrl = PreviewController(gains, x)
    windows = rng.normal(0.0, 0.02, (3, n_l + 1, 2))
    err_sum = np.zeros(2)
    for w in windows:
        err_sum += gains.C @ x - w[0]
        u = -gains.G_I * err_sum - gains.G_x @ x - gains.G_d @ w[1:]
        x = gains.A @ x + np.outer(gains.B, u)
        np.testing.assert_allclose(ctrl.step(w), x, rtol=1e-12, atol=1e-14)


def test_bad_inputs(gains):
    with pytest.raises(ValueError, match="zmp_window"):
        PreviewController(gains, np.zeros((3, 2))).step(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="state0"):
        preview_batch(gains, np.zeros((5, 2)), np.zeros(3))
    with pytest.raises(ValueError, match="R = 0"):
        preview_gains(T, ZC, G, 1.0, 0.0, 0.0, 10)
