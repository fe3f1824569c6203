"""wpg_core.dcm against a hand-worked LIPM case (closed form) and a numerical integration."""

import numpy as np
import pytest

from wpg_core import dcm


def test_omega_of_nao_height():
    # z_c = 0.25 m, g = 9.81: ω = √39.24 = 6.2642 1/s (the issue's ≈ 6.3)
    assert dcm.omega(0.25, 9.81) == pytest.approx(6.264184, abs=1e-6)
    with pytest.raises(ValueError):
        dcm.omega(0.0)


def test_hand_worked_lipm_case():
    # ω = 2 (z_c = g / 4), p = 0, c0 = 0.01 m, ċ0 = 0: c(t) = 0.01 cosh 2t, ċ = 0.02 sinh 2t
    g, w = 9.81, 2.0
    assert dcm.omega(g / 4.0, g) == pytest.approx(w)
    c, v = dcm.lipm_state([0.01, 0.0], [0.0, 0.0], [0.0, 0.0], w, 0.5)
    assert c[0] == pytest.approx(0.01 * np.cosh(1.0), abs=1e-15)  # 0.0154308
    assert v[0] == pytest.approx(0.02 * np.sinh(1.0), abs=1e-15)  # 0.0235040
    # ξ = c + ċ/ω = 0.01 (cosh 1 + sinh 1) = 0.01 e: ξ(t) = ξ0 e^{ωt}, ξ0 = 0.01
    xi = dcm.dcm(c, v, w)
    assert xi[0] == pytest.approx(0.01 * np.e, abs=1e-15)
    assert dcm.dcm_rate(xi, [0, 0], w)[0] == pytest.approx(2 * 0.01 * np.e)


def test_closed_form_satisfies_the_lipm_ode():
    w, p = 6.26, np.array([0.02, -0.01])
    c0, v0 = np.array([0.0, 0.03]), np.array([0.1, -0.05])
    h = 1e-4
    for t in (0.0, 0.1, 0.37):
        c, v = dcm.lipm_state(c0, v0, p, w, t)
        cp, _ = dcm.lipm_state(c0, v0, p, w, t + h)
        cm, _ = dcm.lipm_state(c0, v0, p, w, t - h)
        np.testing.assert_allclose((cp - 2 * c + cm) / h**2, w**2 * (c - p), rtol=1e-5)
        np.testing.assert_allclose((cp - cm) / (2 * h), v, rtol=1e-7)


def test_dcm_constant_iff_it_is_on_the_zmp():
    w, p = 5.0, np.array([0.03, 0.0])
    # ξ0 = p: ċ0 = ω (p − c0) -> ξ stays at p and c converges to it (captured)
    c0 = np.array([0.0, 0.01])
    v0 = w * (p - c0)
    for t in (0.2, 1.0, 3.0):
        c, v = dcm.lipm_state(c0, v0, p, w, t)
        np.testing.assert_allclose(dcm.dcm(c, v, w), p, atol=1e-12)
    c, _ = dcm.lipm_state(c0, v0, p, w, 2.0)  # c − p = (c0 − p) e^{−ωt}
    np.testing.assert_allclose(c, p + (c0 - p) * np.exp(-w * 2.0), atol=1e-9)
    assert dcm.capture_point(c0, v0, w) == pytest.approx(p)
    # ξ0 ≠ p: ξ(t) − p = (ξ0 − p) e^{ωt}
    v1 = v0 + 0.05
    xi0 = dcm.dcm(c0, v1, w)
    c, v = dcm.lipm_state(c0, v1, p, w, 0.4)
    np.testing.assert_allclose(dcm.dcm(c, v, w) - p, (xi0 - p) * np.exp(w * 0.4), rtol=1e-12)
    assert dcm.time_to_reach(xi0, p, 0.1, w) == pytest.approx(
        np.log((np.linalg.norm(xi0 - p) + 0.1) / np.linalg.norm(xi0 - p)) / w
    )


def test_dcm_feedback_with_gain_above_one_converges():
    # ė = ω (1 − k) e: Euler-integrate the LIPM under p_cmd = p_ref + k (ξ − ξ_ref), p_ref = 0
    w, T = 6.26, 1e-4
    for k, converges in ((2.0, True), (0.5, False)):
        c, v = np.array([0.0]), np.array([0.05])  # a push: ξ − ξ_ref = 0.05 / ω
        for _ in range(int(1.0 / T)):
            xi = dcm.dcm(c, v, w)
            p = dcm.zmp_command([0.0], xi, [0.0], k)
            v = v + T * w**2 * (c - p)
            c = c + T * v
        e = abs(dcm.dcm(c, v, w)[0])
        e0 = 0.05 / w
        if converges:
            assert e < e0 * np.exp(-w * (k - 1) * 1.0) * 1.1
        else:
            assert e > e0
