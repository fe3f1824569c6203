"""Kajita's preview control of the ZMP (seed sec. 2.7.3, eqs. 2.134–2.145; Katayama et al. 1985).

Cart-table model per horizontal axis (eq. 2.135): state x = (c, ċ, c̈), input the jerk u, output
the ZMP p = c − (z_c / g) c̈. Sampled with a zero-order hold on u every T (eq. 2.136):

    x(k+1) = A x(k) + B u(k),   p(k) = C x(k),
    A = [[1, T, T²/2], [0, 1, T], [0, 0, 1]],  B = (T³/6, T²/2, T),  C = (1, 0, −z_c/g).

With e(k) = p(k) − p_ref(k), Δx(k) = x(k) − x(k−1), Δu(k) = u(k) − u(k−1), the augmented state
x̃ = (e, Δx) evolves as x̃(k+1) = Ã x̃(k) + B̃ Δu(k) − Ĩ Δp_ref(k+1) with (eq. 2.142)

    B̃ = [CB; B],  Ĩ = [1; 0; 0; 0],  F̃ = [CA; A],  Ã = [Ĩ F̃],  Q̃ = diag(Q_e, Q_x).

K̃ solves the DARE K̃ = ÃᵀK̃Ã − ÃᵀK̃B̃ (R + B̃ᵀK̃B̃)⁻¹ B̃ᵀK̃Ã + Q̃ (eq. 2.145; scipy's
``solve_discrete_are``, a Schur-vector method like the seed's Appendix D). With
M = R + B̃ᵀK̃B̃ (eqs. 2.139–2.144):

    G_I = M⁻¹ B̃ᵀK̃Ĩ,   G_x = M⁻¹ B̃ᵀK̃F̃,
    Ã_c = Ã − B̃ M⁻¹ B̃ᵀK̃Ã,
    X̃(1) = −Ã_cᵀ K̃ Ĩ,   X̃(l) = Ã_cᵀ X̃(l−1),
    G_d(1) = −G_I,   G_d(l) = M⁻¹ B̃ᵀ X̃(l−1),  l = 2 … N_L,

and the control law (eq. 2.138), the sum of the optimal Δu over time, is

    u(k) = −G_I Σ_{i=0}^{k} e(i) − G_x x(k) − Σ_{j=1}^{N_L} G_d(j) p_ref(k+j).

Derivation check (ours): the optimal Δu of the LQ problem with the known future disturbance
w(i) = −Ĩ Δp_ref(i+1) is Δu(k) = −M⁻¹B̃ᵀ[K̃Ã x̃(k) + Σ_{j≥0} (Ã_cᵀ)ʲ K̃ w(k+j)]; its first part
is −G_I e(k) − G_x Δx(k) and its second Σ_{j≥1} −G_d(j) Δp_ref(k+j) with
G_d(j) = −M⁻¹B̃ᵀ(Ã_cᵀ)^{j−1}K̃Ĩ, which is the recursion above. Summing over time gives eq. 2.138.

Both axes share the gains; arrays of states are (3, 2): rows (pos, vel, acc), columns (x, y).

Implementation: :class:`PreviewController` and :func:`preview_batch` share one kernel,
:func:`_closed_loop`. Eq. 2.138 substituted into eq. 2.136, with the running error sum
σ(k) = Σ_{i<k} e(i) as a fourth state, is the linear recurrence

    z(k+1) = Φ z(k) + Γ_p p_ref(k) + Γ_f f(k),   z = (x, σ),  f(k) = Σ_j G_d(j) p_ref(k+j),
    Φ = [[A − B(G_I C + G_x), −B G_I], [C, 1]],  Γ_p = (B G_I, −1),  Γ_f = (−B, 0),

which the batch runs over all samples and the streaming step over one (the batch unrolls it
by blocks, so the two agree to rounding, ~1e-13 relative, not bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg

#: Samples per block of the closed-loop scan (see _closed_loop).
SCAN_BLOCK = 40


@dataclass(frozen=True)
class PreviewGains:
    """Discretised cart-table model and preview gains (eqs. 2.136, 2.139–2.141)."""

    A: np.ndarray  # (3, 3)
    B: np.ndarray  # (3,)
    C: np.ndarray  # (3,)
    G_I: float
    G_x: np.ndarray  # (3,)
    G_d: np.ndarray  # (N_L,), G_d[j − 1] = G_d(j)
    sample_time: float
    com_height: float
    gravity: float
    K: np.ndarray | None = None  # (4, 4) K̃ of eq. 2.145

    @property
    def horizon(self) -> int:
        return len(self.G_d)

    @cached_property
    def closed_loop(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Φ (4, 4), Γ_p (4,), Γ_f (4,)) of the recurrence in the module docstring."""
        A, B, C = self.A, self.B, self.C
        phi = np.zeros((4, 4))
        phi[:3, :3] = A - np.outer(B, self.G_I * C + self.G_x)
        phi[:3, 3] = -B * self.G_I
        phi[3, :3] = C
        phi[3, 3] = 1.0
        gamma_p = np.append(B * self.G_I, -1.0)
        gamma_f = np.append(-B, 0.0)
        return phi, gamma_p, gamma_f

    @cached_property
    def scan(self) -> tuple[np.ndarray, np.ndarray]:
        """Block-scan matrices of :func:`_closed_loop` for blocks of m = SCAN_BLOCK samples:
        powers (4m, 4) = [Φ; Φ²; …; Φᵐ] and the block lower-triangular Toeplitz (4m, 4m) with
        block (i, l) = Φ^{i−l} for l ≤ i (0-based), zero above."""
        phi = self.closed_loop[0]
        m = SCAN_BLOCK
        pw = np.empty((m + 1, 4, 4))
        pw[0] = np.eye(4)
        for k in range(1, m + 1):
            pw[k] = phi @ pw[k - 1]
        i, l = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
        blocks = np.where((l <= i)[..., None, None], pw[np.clip(i - l, 0, m)], 0.0)
        toeplitz = blocks.transpose(0, 2, 1, 3).reshape(4 * m, 4 * m)
        return pw[1:].reshape(4 * m, 4), toeplitz


def cart_table(
    sample_time: float, com_height: float, gravity: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (3, 3), B (3,), C (3,) of eq. 2.136."""
    T = float(sample_time)
    A = np.array(
        [
            [1.0, T, T * T / 2.0],
            [0.0, 1.0, T],
            [0.0, 0.0, 1.0],
        ]
    )
    # seed eq. 2.136 prints B = (T^3/3, T^2/2, T): with a jerk u held constant over [kT, (k+1)T]
    # the position gains ∫∫∫ u = u T^3/6 (the first entry of ∫_0^T e^{A_c s} b ds), so T^3/6.
    B = np.array([T**3 / 6.0, T * T / 2.0, T])
    C = np.array([1.0, 0.0, -com_height / gravity])
    return A, B, C


def preview_gains(
    sample_time: float,
    com_height: float,
    gravity: float,
    q_e: float,
    q_x: float | np.ndarray,
    r: float,
    horizon: int,
) -> PreviewGains:
    """Gains of eqs. 2.139–2.145 for N_L = ``horizon`` previewed samples.

    ``q_x``: a scalar (Q_x = q_x I₃) or a 3×3 matrix. G_I and G_x do not depend on N_L.
    """
    if not (sample_time > 0.0 and com_height > 0.0 and gravity > 0.0):
        raise ValueError("sample_time, com_height and gravity must be positive")
    if not (q_e > 0.0 and r > 0.0):
        raise ValueError(f"Q_e = {q_e} and R = {r} must be positive (eq. 2.137)")
    if int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon = {horizon} must be a positive integer")
    A, B, C = cart_table(sample_time, com_height, gravity)
    Qx = np.asarray(q_x, dtype=float) * (np.eye(3) if np.ndim(q_x) == 0 else 1.0)
    # eq. 2.142
    B_t = np.concatenate([[C @ B], B])[:, None]  # (4, 1)
    I_t = np.array([1.0, 0.0, 0.0, 0.0])[:, None]  # (4, 1)
    F_t = np.vstack([C @ A, A])  # (4, 3)
    A_t = np.hstack([I_t, F_t])  # (4, 4)
    Q_t = scipy.linalg.block_diag([[q_e]], Qx)  # (4, 4)
    R = np.array([[float(r)]])
    # eq. 2.145 (scipy: AᵀXA − X − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q = 0, the same equation)
    K = scipy.linalg.solve_discrete_are(A_t, B_t, Q_t, R)
    K = 0.5 * (K + K.T)
    M = float(R[0, 0] + (B_t.T @ K @ B_t)[0, 0])  # R + B̃ᵀK̃B̃
    G_I = float((B_t.T @ K @ I_t)[0, 0]) / M  # eq. 2.139
    G_x = (B_t.T @ K @ F_t).ravel() / M  # eq. 2.140
    # eq. 2.144 prints Ã_c = Ã − B [...]⁻¹ B̃ᵀK̃Ã: it must be B̃ (4×1), B (3×1) does not conform.
    A_c = A_t - B_t @ (B_t.T @ K @ A_t) / M
    G_d = np.empty(int(horizon))
    G_d[0] = -G_I  # eq. 2.141 (prints "−G_l")
    X = -A_c.T @ K @ I_t  # eq. 2.143, X̃(1)
    for l in range(2, int(horizon) + 1):
        G_d[l - 1] = float((B_t.T @ X)[0, 0]) / M  # eq. 2.141
        X = A_c.T @ X  # eq. 2.143
    return PreviewGains(
        A=A,
        B=B,
        C=C,
        G_I=G_I,
        G_x=G_x,
        G_d=G_d,
        sample_time=float(sample_time),
        com_height=float(com_height),
        gravity=float(gravity),
        K=K,
    )


def preview_gains_from(params, gravity: float) -> PreviewGains:
    """:func:`preview_gains` for a PatternParams: z_c above the ZMP plane is
    com_height − zmp_height (eq. 2.132 measures heights from the ZMP's plane; p_z = 0 in ch. 4)."""
    p = params.preview
    return preview_gains(
        params.sample_time,
        params.com_height - params.zmp_height,
        gravity,
        p.q_e,
        p.q_x,
        p.r,
        p.horizon,
    )


def _feedforward(gains: PreviewGains, future: np.ndarray) -> np.ndarray:
    """f(k) = Σ_{j=1}^{N_L} G_d(j) p_ref(k+j) for k = 0 … K−1 (the preview term of eq. 2.138),
    from ``future`` (K + N_L − 1, 2), row i = p_ref(i + 1) -> (K, 2). A correlation per axis."""
    return np.column_stack(
        [np.correlate(future[:, c], gains.G_d, mode="valid") for c in range(future.shape[1])]
    )


def _closed_loop(
    gains: PreviewGains, z0: np.ndarray, p_now: np.ndarray, f: np.ndarray
) -> np.ndarray:
    """The one kernel of eq. 2.138 + 2.136: z(k+1) = Φ z(k) + Γ_p p_ref(k) + Γ_f f(k).

    z0 (4, 2) = (x(k0), σ(k0)); p_now (K, 2) = p_ref(k0 + i); f (K, 2) feed-forward.
    Returns (K + 1, 4, 2): z(k0), …, z(k0 + K).

    Evaluated by blocks of m samples, the recurrence unrolled (:attr:`PreviewGains.scan`):
    z(k0+i) = Φⁱ z(k0) + Σ_{l<i} Φ^{i−1−l} d(k0+l), i = 1 … m — two small matrix products per
    block instead of one per sample. For one sample (the streaming step) it is Φ z + d."""
    phi, gamma_p, gamma_f = gains.closed_loop
    drive = gamma_p[None, :, None] * p_now[:, None, :] + gamma_f[None, :, None] * f[:, None, :]
    powers, toeplitz = gains.scan
    m = len(powers) // 4
    K = len(drive)
    out = np.empty((K + 1, 4, 2))
    out[0] = z = z0
    for s in range(0, K, m):
        n = min(m, K - s)
        block = powers[: 4 * n] @ z + toeplitz[: 4 * n, : 4 * n] @ drive[s : s + n].reshape(
            4 * n, 2
        )
        out[s + 1 : s + n + 1] = block.reshape(n, 4, 2)
        z = out[s + n]
    return out


def _check_state(state0) -> np.ndarray:
    x0 = np.array(state0, dtype=float)
    if x0.shape != (3, 2) or not np.all(np.isfinite(x0)):
        raise ValueError(
            f"state0 must be a finite (3, 2) array [pos, vel, acc] x [x, y], got shape {x0.shape}"
        )
    return x0


def rest_error_sum(gains: PreviewGains, zmp) -> np.ndarray:
    """σ (2,) that makes x = (p, 0, 0) an equilibrium for a constant reference p (2,).

    With a finite horizon Σ_{j≤N_L} G_d(j) ≠ −G_x[0] (the truncated tail), so from σ = 0 a
    robot standing on a constant reference would drift (≈1 µm over the first second). At rest
    u = 0 in the control law u = −G_I σ − G_x x − Σ_j G_d(j) p_ref(k+j) (eq. 2.138) needs
    G_I σ + (G_x[0] + Σ G_d) p = 0. Offline and online runs start "from rest" with
    this σ, so an online walk that stood still before its plan equals the offline run.
    """
    p = np.asarray(zmp, dtype=float)
    return -(gains.G_x[0] + gains.G_d.sum()) * p / gains.G_I


class PreviewController:
    """Streaming preview controller: one call of :meth:`step` per sample (eq. 2.138)."""

    def __init__(self, gains: PreviewGains, state0, error_sum=None):
        self.gains = gains
        self._z = np.zeros((4, 2))
        self._z[:3] = _check_state(state0)
        if error_sum is not None:
            self._z[3] = np.asarray(error_sum, dtype=float)
        self.k = 0

    @property
    def state(self) -> np.ndarray:
        """x(k) (3, 2): [pos, vel, acc] x [x, y]."""
        return self._z[:3].copy()

    @property
    def error_sum(self) -> np.ndarray:
        """σ(k) = Σ_{i<k} e(i), (2,)."""
        return self._z[3].copy()

    @property
    def zmp(self) -> np.ndarray:
        """C x(k) (2,): ZMP of the cart-table model."""
        return self.gains.C @ self._z[:3]

    def step(self, zmp_window) -> np.ndarray:
        """Apply u(k) for p_ref(k), …, p_ref(k + N_L) ((N_L + 1, 2)); return x(k+1) (3, 2)."""
        w = self._window(zmp_window)
        f = _feedforward(self.gains, w[1:])
        self._z = _closed_loop(self.gains, self._z, w[:1], f)[1]
        self.k += 1
        return self.state

    def _window(self, zmp_window) -> np.ndarray:
        w = np.asarray(zmp_window, dtype=float)
        if w.shape != (self.gains.horizon + 1, 2):
            raise ValueError(
                f"zmp_window must be (N_L + 1, 2) = ({self.gains.horizon + 1}, 2), got {w.shape}"
            )
        return w


@dataclass(frozen=True)
class PreviewResult:
    """Row k: the cart-table state x(k) at t = kT and its ZMP C x(k)."""

    com: np.ndarray  # (K, 2)
    com_velocity: np.ndarray  # (K, 2)
    com_acceleration: np.ndarray  # (K, 2)
    zmp: np.ndarray  # (K, 2)


def preview_batch(gains: PreviewGains, zmp_ref, state0, error_sum=None) -> PreviewResult:
    """Run the preview controller over a whole reference (K, 2), padded with its last sample
    beyond K, from x(0) = ``state0`` and σ(0) = ``error_sum`` (default 0); returns x(0) …
    x(K−1)."""
    p = np.asarray(zmp_ref, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"zmp_ref must be a finite (K, 2) array, got shape {p.shape}")
    n_l, K = gains.horizon, len(p)
    padded = np.vstack([p, np.repeat(p[-1:], n_l, axis=0)])
    f = _feedforward(gains, padded[1 : K + n_l])  # f(k), k = 0 … K−1
    z0 = np.zeros((4, 2))
    z0[:3] = _check_state(state0)
    if error_sum is not None:
        z0[3] = np.asarray(error_sum, dtype=float)
    # only x(0) … x(K−1) are returned: the last sample needs no control
    z = _closed_loop(gains, z0, p[: K - 1], f[: K - 1])
    x = z[:, :3]
    return PreviewResult(
        com=x[:, 0].copy(),
        com_velocity=x[:, 1].copy(),
        com_acceleration=x[:, 2].copy(),
        zmp=np.einsum("j,kjc->kc", gains.C, x),
    )
