"""The linear inverted pendulum (LIPM), its divergent component of motion (DCM) and the
capture point (Englsberger et al., Pratt et al.): the math of :mod:`wpg_core.stabilizer`.

A CoM c (horizontal, 2-D) at constant height z_c above the floor with the ZMP p obeys

    c̈ = ω² (c − p),        ω = √(g / z_c).

For a constant p the solution from (c0, ċ0) is

    c(t) = p + (c0 − p) cosh ωt + (ċ0 / ω) sinh ωt,
    ċ(t) = ω (c0 − p) sinh ωt + ċ0 cosh ωt.

The DCM (the instantaneous capture point) ξ = c + ċ / ω splits the dynamics into a stable part,
ċ = ω (ξ − c), and an unstable one,

    ξ̇ = ω (ξ − p),    i.e.  ξ(t) = p + (ξ0 − p) e^{ωt} for a constant p,

so ξ stays where it is iff ξ = p (then c converges to it: the robot comes to rest over p), and
a ZMP held at p ≠ ξ lets ξ run away from p exponentially. Feedback: with the ZMP command

    p_cmd = p_ref + k (ξ − ξ_ref),                           (k > 1)

and a reference that obeys ξ̇_ref = ω (ξ_ref − p_ref), the error e = ξ − ξ_ref obeys
ė = ω (e − (p_cmd − p_ref)) = ω (1 − k) e: it decays with rate ω (k − 1), hence k > 1.
"""

from __future__ import annotations

import numpy as np


def omega(z_c: float, g: float = 9.81) -> float:
    """ω = √(g / z_c) (1/s) of a LIPM of height ``z_c`` (m)."""
    if not z_c > 0.0 or not g > 0.0:
        raise ValueError(f"the LIPM needs z_c > 0 and g > 0, got z_c = {z_c}, g = {g}")
    return float(np.sqrt(g / z_c))


def dcm(c, c_dot, w: float) -> np.ndarray:
    """ξ = c + ċ / ω."""
    return np.asarray(c, dtype=float) + np.asarray(c_dot, dtype=float) / w


def dcm_rate(xi, p, w: float) -> np.ndarray:
    """ξ̇ = ω (ξ − p)."""
    return w * (np.asarray(xi, dtype=float) - np.asarray(p, dtype=float))


def lipm_state(c0, c_dot0, p, w: float, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(c(t), ċ(t)) of the LIPM from (c0, ċ0) with the ZMP held at p (closed form)."""
    c0, v0, p = (np.asarray(a, dtype=float) for a in (c0, c_dot0, p))
    ch, sh = np.cosh(w * t), np.sinh(w * t)
    return p + (c0 - p) * ch + v0 / w * sh, w * (c0 - p) * sh + v0 * ch


def capture_point(c, c_dot, w: float) -> np.ndarray:
    """Where the ZMP must be put (and held) for the LIPM to come to rest: the DCM ξ, the
    instantaneous capture point (c(t) → ξ0 when p = ξ0)."""
    return dcm(c, c_dot, w)


def time_to_reach(xi0, p, distance: float, w: float) -> float:
    """Time (s) for the DCM to move ``distance`` further from a fixed ZMP p (inf if ξ0 = p)."""
    d0 = float(np.linalg.norm(np.asarray(xi0, dtype=float) - np.asarray(p, dtype=float)))
    if d0 == 0.0:
        return float("inf")
    return float(np.log((d0 + distance) / d0) / w)


def zmp_command(p_ref, xi, xi_ref, gain: float) -> np.ndarray:
    """p_cmd = p_ref + k (ξ − ξ_ref) (the DCM feedback, k = ``gain`` > 1)."""
    return np.asarray(p_ref, dtype=float) + gain * (
        np.asarray(xi, dtype=float) - np.asarray(xi_ref, dtype=float)
    )
