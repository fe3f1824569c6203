"""Prioritized IK by null-space projection with clamping (seed Alg. 2.4, eqs. 2.61-2.73).

One step, for levels i = 1..p with Jacobians J_i and errors e_i (Alg. 2.4 lines 5-18):

    x_1 = 0 (or the clamped values of blocked joints),  P_1 = I (minus blocked joints)
    J^_i = J_i P_i
    x_{i+1} = x_i + J^_i^{#lambda} (e_i - J_i x_i)                            (eq. 2.71)
    P_{i+1} = P_i - J^_i^{#lambda} J^_i                                       (eq. 2.65)

with the damped pseudo-inverse of eq. 2.61, J^{#lambda} = sum_i sigma_i / (sigma_i^2 + lambda^2)
v_i u_i^T (from the SVD). Clamping (lines 19-28): if the step takes a free joint past a limit,
the joint is blocked at the limit (its step fixed, its diagonal term of P_1 zeroed) and the
levels are solved again; at most one pass per joint.

Damping: the seed's lambda = 0.5 is meant for Jacobians with entries ~1; NAO's leg Jacobians
have singular values ~0.02-0.3 m/rad, and sigma / (sigma^2 + 0.25) would cut such a step by
10-600x. We use lambda = damping * damping_scale (0.5 * 0.01 = 0.005), which leaves a direction
with sigma = 0.05 at 99 % of its undamped step and still bounds the step near a straight knee
(sigma -> 0) by 1 / (2 lambda).

Projector: line 16 is applied with the *undamped* J^# J^ = V_r V_r^T (the rank-r row space of
J^), not with the damped one: P - J^{#lambda} J^ leaves lambda^2 / (sigma^2 + lambda^2) of every
direction of level i in P, and the next levels' pseudo-inverses would amplify those spurious
singular values. With the exact projector a lower level never disturbs a higher one at all
(strict priority), damping only shortens each level's own step.

Adaptive damping (``IKParams.adaptive_damping``): lambda_i^2 = lambda^2 + ||e_i||^2 per level
(Levenberg-Marquardt after Sugihara 2011), the same as the QP solver's (see ``qp.py``).

The hip yaw-pitch coupling is a hard equality of level 0: P_1 starts as the projector onto
{x : x_LHYP = x_RHYP}; the two hips are blocked together.

Balance and collision inequalities do not exist in this solver (equalities only), as in the seed.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

SV_TOL = 1.0e-9  # singular values below this are zero (the rank r of eq. 2.59)


def damped_pinv(J: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """Damped pseudo-inverse of eq. 2.61 and the row-space basis V_r^T, via the SVD."""
    u, s, vt, info = lapack.dgesdd(J, compute_uv=1, full_matrices=0)
    if info != 0 or not np.all(np.isfinite(s)):
        u, s, vt = np.linalg.svd(J, full_matrices=False)
    r = int(np.count_nonzero(s > SV_TOL))
    u, s, vt = u[:, :r], s[:r], vt[:r]
    return (vt.T * (s / (s * s + lam * lam))) @ u.T, vt


class NullspaceSolver:
    """Alg. 2.4 step on a ``TaskStack`` (equality levels and the joint box only)."""

    name = "nullspace"

    def __init__(
        self,
        nv: int,
        n_joints: int,
        damping: float,
        coupled: tuple[int, int] | None,
        adaptive: bool = True,
    ):
        self.nv, self.nj = nv, n_joints
        self.lam = damping
        self.adaptive = 1.0 if adaptive else 0.0
        self.coupled = coupled  # (v index of RHipYawPitch, of LHipYawPitch) or None

    def _first_projector(self, free: np.ndarray) -> np.ndarray:
        """P_1: projector onto {x_blocked = 0} (and x_L = x_R if the hips are coupled)."""
        P = np.diag(free.astype(float))
        if self.coupled is not None and free[self.coupled[0]]:
            r, l = self.coupled
            P[r, r] = P[l, l] = 0.5
            P[r, l] = P[l, r] = 0.5
        return P

    def step(self, stack) -> np.ndarray:
        lo, hi = stack.box
        free = np.ones(self.nv, dtype=bool)
        x_fixed = np.zeros(self.nv)
        for _ in range(self.nj + 1):
            P = self._first_projector(free)
            x = x_fixed.copy()
            for level in stack.levels:  # Alg. 2.4 lines 10-17
                Jh = level.A @ P
                lam = np.sqrt(self.lam**2 + self.adaptive * (level.b @ level.b))
                Jp, Vr = damped_pinv(Jh, lam)
                x += Jp @ (level.b - level.A @ x)
                P -= Vr.T @ Vr  # exact J^# J^ (see module docstring)
            xj = x[6:]
            over = free[6:] & ((xj > hi) | (xj < lo))  # lines 21-22
            if not over.any():
                return x
            if self.coupled is not None:
                r, l = self.coupled[0] - 6, self.coupled[1] - 6
                if over[r] or over[l]:
                    over[r] = over[l] = True
                    xj[l] = xj[r] = 0.5 * (xj[l] + xj[r])
            x_fixed[6:][over] = np.clip(xj, lo, hi)[over]  # line 24
            free[6:][over] = False  # lines 25-26
        return x
