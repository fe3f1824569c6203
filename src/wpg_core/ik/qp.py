"""Prioritized IK as a cascade of QPs with equalities and inequalities (seed Alg. 2.5, eq. 2.79).

At level i (highest priority first) eq. 2.79 reads

    min_{x, w}  1/2 ||A_i x - b_i||^2 + 1/2 ||w||^2 + 1/2 lambda ||x||^2
    s.t.        Abar x = bbar                  (higher levels, kept exactly; eq. 2.80)
                Cbar x <= dbar                 (satisfied inequalities of higher levels)
                C_i x - w <= d_i               (this level's inequalities, with slack w)
                lo <= x_joints <= hi           (joint limits, eq. 3.5)

and after it (Alg. 2.5 lines 5-13) A_i x = A_i x_i* joins the equalities, this level's satisfied
inequalities join Cbar and its violated ones join the equalities at their reached value.

How it is solved here (fast, and robust to redundant equalities):

* Null-space basis instead of stacked equalities. Abar x = bbar is kept as x = x_prev + Z z,
  with Z an orthonormal basis of null(Abar) (x_prev: the previous level's solution). After each
  level Z <- Z null([A_i; C_viol] Z), the null space from a rank-revealing (column-pivoted)
  Householder QR of (A_i Z)^T. Numerically redundant rows (a straight knee, the posture rows
  against the few DoF left) simply add no constraint, so no level can become infeasible
  through its equalities. Level 0 is the hip yaw-pitch coupling (Z_0 = null(c)).
* One pass when nothing binds (``_fast_step``, the usual case along a walk): a single
  Householder QR of [c; A_1; ...; A_4]^T gives all the levels' null spaces at once (the columns
  of Q after a level's rows), the four damped level solves become one block-triangular linear
  system, the posture one small Cholesky; the result equals the level-by-level cascade (tested
  to 1e-10) whenever every level has full row rank and every intermediate x_i satisfies every
  inequality, which is checked; otherwise the level-by-level path below runs.
* Inactive inequalities cost nothing. The level is first solved without its inequalities:
  the damped least squares in z (an m x m or r x r Cholesky, whichever is smaller). The problem is
  convex, so if that point satisfies every inequality it *is* the QP optimum (with w = 0). Only
  otherwise is the level's persistent ``proxsuite.proxqp.dense.QP`` (built once with the maximum
  sizes, warm-started from its previous result) updated and solved, in the variables (z, w):
  Z is zero-padded to nv columns and unused inequality rows are +/-1e20, so the sizes never
  change. Along a walk no inequality binds in almost every sample: no QP is solved at all.
* Joint limits are hard from level 0 on instead of soft at level 1: q lies within its limits, so
  x = 0 always satisfies them and they never make a level infeasible; with a slack (eq. 2.79) a
  CoM target could buy a small limit violation, and we want none, ever.
* Every level is regularised by lambda_i = lambda + ||e_i||^2 (``IKParams.regularization``, and
  the Levenberg-Marquardt term of Sugihara 2011 if ``adaptive_damping``): near a solution (errors
  of millimetres) it is Gauss-Newton, but a level whose target cannot be reached (a foot beyond a
  straight leg) gets steps that shrink in its singular directions instead of swinging the leg
  from limit to limit, which would also disturb the higher levels through the nonlinearity.
  The null-space solver damps with the same lambda_i.
"""

from __future__ import annotations

import time

import numpy as np
import proxsuite
from scipy.linalg import lapack

from .errors import IKTimeoutError

INF = 1.0e20
SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
FEAS_TOL = 1.0e-9  # inequality violation accepted in the unconstrained shortcut
RANK_TOL = 1.0e-9  # |R_kk| below this: a row adds no constraint (redundant)
FAST_RANK_TOL = 1.0e-6  # one-pass QR only if every task row is this far from dependent


def damped_least_squares(B: np.ndarray, r: np.ndarray, lam: float) -> np.ndarray:
    """argmin_u 1/2 ||B u - r||^2 + 1/2 lam ||u||^2, through the smaller Gram matrix."""
    m, n = B.shape
    if m <= n:
        y, info = lapack.dposv(B @ B.T + lam * np.eye(m), r)[1:]
        if info == 0:
            return B.T @ y
    else:
        u, info = lapack.dposv(B.T @ B + lam * np.eye(n), B.T @ r)[1:]
        if info == 0:
            return u
    return np.linalg.lstsq(
        np.vstack([B, np.sqrt(lam) * np.eye(n)]), np.concatenate([r, np.zeros(n)]), rcond=None
    )[0]


def null_basis(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n, n - rank) of null(M) for M (m, n), by pivoted QR of M^T."""
    m, n = M.shape
    if m == 0:
        return np.eye(n)
    qr, _, tau, _, info = lapack.dgeqp3(np.asfortranarray(M.T))
    k = min(m, n)
    diag = np.abs(np.diag(qr[:k, :k]))
    rank = int(np.count_nonzero(diag > RANK_TOL))
    Q = np.zeros((n, n), order="F")
    Q[:, :k] = qr[:, :k]
    Q = lapack.dorgqr(Q, tau)[0]
    return Q[:, rank:]


class CascadeQPSolver:
    """Alg. 2.5 step on a ``TaskStack``; one persistent proxsuite QP per level."""

    name = "qp"

    def __init__(
        self,
        nv: int,
        n_joints: int,
        regularization: float,
        coupling: np.ndarray | None,
        max_soft: int,
        max_hard: int,
        eps: float = 1.0e-9,
        adaptive: bool = True,
    ):
        self.nv, self.nj = nv, n_joints
        self.lam = regularization
        self.adaptive = 1.0 if adaptive else 0.0  # lambda_i = lambda + ||e_i||^2
        self.Z0 = null_basis(coupling) if coupling is not None else np.eye(nv)  # level 0
        self.S = max_soft  # slack variables of one level at most
        self.R = max_hard + max_soft  # general inequality rows at most
        self.n = nv + self.S
        self.n_in = n_joints + self.R
        self.eps = eps
        self._qps: dict[int, proxsuite.proxqp.dense.QP] = {}
        self._H = np.zeros((self.n, self.n))
        self._H[nv:, nv:] = np.eye(self.S)
        self._g = np.zeros(self.n)
        self._C = np.zeros((self.n_in, self.n))
        self._l = np.full(self.n_in, -INF)
        self._u = np.full(self.n_in, INF)
        self.qp_solves = 0  # statistics: how often a QP was needed
        #: time.perf_counter() after which no further QP is started (IKTimeoutError); None: none.
        #: Set by PrioritizedIK.solve. One QP is bounded by its max_iter x max_iter_in.
        self.deadline: float | None = None
        # one-pass path: [coupling rows; the 17 task rows] in a C buffer (M.T is Fortran), and
        # every work array of ``_fast_step`` with its views made once
        from .tasks import GROUP_LEVEL, N_TASK_ROWS, ROWS

        self.k0 = k0 = 0 if coupling is None else len(coupling)
        nt = N_TASK_ROWS
        self.m = m = k0 + nt
        self._M = np.zeros((m, nv), order="C")
        if coupling is not None:
            self._M[:k0] = coupling / np.linalg.norm(coupling, axis=1, keepdims=True)
        self._MT = self._M.T
        blockdiag = np.zeros((nt, nt))
        for r in ROWS.values():
            blockdiag[r, r] = 1.0
        # R_ii^T blocks of L = R^T on the diagonal: upper triangle of R, level blocks only
        self._upper = np.triu(np.ones((nt, nt)))
        self._block_upper = self._upper * blockdiag
        nl = len(ROWS)  # task levels
        groups = np.eye(nl)[GROUP_LEVEL]  # error group -> its level
        row_level = np.concatenate(
            [np.full(r.stop - r.start, b) for b, r in enumerate(ROWS.values())]
        )
        # lambda_i of every task row from the squared error norms (com, sup p, sup R, ...)
        self._sq_to_rows = self.adaptive * groups[:, row_level]
        self._lam_rows = np.zeros(nt)
        self._K = np.zeros((nt, nt))
        self._K_diag = self._K.reshape(-1)[:: nt + 1]
        self._Lt = np.zeros((nt, nt))
        self._LbdT = np.zeros((nt, nt), order="F")
        self._rhs = np.zeros(nt)
        self._y = np.zeros((m, 1))
        self._mask = np.zeros((m, nl))
        for c, r in enumerate(ROWS.values()):
            self._mask[: k0 + r.stop, c] = 1.0
        self._my = np.zeros((m, nl))
        self._Q = np.zeros((nv, nv), order="F")
        self._Q_task = self._Q[:, :m]  # range of M^T
        self._Q_null = self._Q[:, m:]  # null(M): the posture level's space
        self._B = self._Q_null[6:]  # posture rows A = [0 I] times Q_null
        self._BT = self._B.T
        self._G = np.zeros((nv - m, nv - m), order="F")
        self._G_diag = self._G.reshape(-1, order="F")[:: nv - m + 1]
        self._X = np.zeros((nv, nl + 1), order="F")  # x after each task level and posture
        self._X4 = self._X[:, :nl]
        self._x4 = self._X[:, nl - 1]
        self._x4_joints = self._x4[6:]
        self._x = self._X[:, nl]
        self._X_joints = self._X[6:]
        self._X_below = self._X[:, 1:]  # after levels 2.. (collision: level 2)
        self._r_post = np.zeros(n_joints)
        self._rhs_post = np.zeros(nv - m)

    def _qp(self, level: int):
        qp = self._qps.get(level)
        if qp is None:
            qp = proxsuite.proxqp.dense.QP(self.n, 0, self.n_in)
            qp.settings.eps_abs = self.eps
            qp.settings.eps_rel = 0.0
            qp.settings.verbose = False
            qp.settings.max_iter = 200  # warm-started levels take 2-40 iterations
            qp.settings.max_iter_in = 20  # per outer: 4200 in all (~0.15 s); more never solved one
            qp.settings.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
            qp.init(self._H, self._g, None, None, self._C, self._l, self._u)
            self._qps[level] = qp
        return qp

    def _solve_qp(self, i, A, b, x, Z, box, Ch, dh, Cs, ds, lam):
        """Eq. 2.79 in (z, w), x = x_prev + Z z, with proxsuite."""
        nv, nj = self.nv, self.nj
        r = Z.shape[1]
        Zp = np.zeros((nv, nv))
        Zp[:, :r] = Z
        Bp = A @ Zp
        H, g, C, l, u = self._H, self._g, self._C, self._l, self._u
        H[:nv, :nv] = Bp.T @ Bp
        H[np.arange(nv), np.arange(nv)] += lam
        g[:nv] = lam * (Zp.T @ x) - Bp.T @ (b - A @ x)
        C[:] = 0.0
        l[:] = -INF
        u[:] = INF
        C[:nj, :nv] = Zp[6:]  # eq. 3.5
        l[:nj] = np.minimum(box[0] - x[6:], 0.0)  # x_prev itself always feasible
        u[:nj] = np.maximum(box[1] - x[6:], 0.0)
        row = nj
        if Ch is not None:
            k = len(dh)
            C[row : row + k, :nv] = Ch @ Zp  # Cbar x <= dbar
            u[row : row + k] = np.maximum(dh - Ch @ x, 0.0)
            row += k
        if Cs is not None:
            k = len(ds)
            C[row : row + k, :nv] = Cs @ Zp  # C_i x - w <= d_i
            C[row : row + k, nv : nv + k] = -np.eye(k)
            u[row : row + k] = ds - Cs @ x
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise IKTimeoutError(f"the QP of level {i} ran past the IK's time limit")
        qp = self._qp(i)
        qp.update(H=H, g=g, C=C, l=l, u=u)
        qp.solve()
        self.qp_solves += 1
        z = qp.results.x[:nv]
        if qp.results.info.status != SOLVED or not np.all(np.isfinite(z)):
            return x  # keep the previous level's point (feasible for Cbar)
        return x + Zp @ z

    def step(self, stack, fast: bool = True) -> np.ndarray:
        """One articular correction x (nv) for the stack at its last ``update``."""
        ineq = stack.inequalities()
        if fast:
            x = self._fast_step(stack, *ineq)
            if x is not None:
                return x
        C_bal, d_bal, C_col, d_col = ineq
        levels = stack.levels
        levels[0].C, levels[0].d = C_bal, d_bal  # balance: level 1 (eq. 3.12)
        levels[1].C, levels[1].d = C_col, d_col  # self-collision: level 2 (eq. 3.9)
        return self._cascade(levels, stack.box)

    def _fast_step(self, stack, C_bal, d_bal, C_col, d_col):
        """The cascade in one pass when it is equivalent to it, else None (then: ``_cascade``).

        One Householder QR of M^T, M = [c; A] (the coupling row(s) c of level 0, then the four
        task levels stacked in priority order): M^T = Q R gives M Q = L = R^T, lower
        block-triangular, so in y = Q^T x level i only sees y_0..y_i, and the columns of Q after
        its rows span exactly the null space of the levels above it (the same null spaces the
        cascade builds, as long as every level has full row rank: |R_kk| > FAST_RANK_TOL).
        Level 0 is y_0 = 0; level i is the damped least squares L_ii y_i = e_i - L_i,<i y_<i;
        the posture level a damped least squares in the last columns. Valid only if no level
        meets an inequality: every intermediate x_i is checked against the joint box, the
        balance and the collision rows (one vectorised test each).
        """
        M, k0, m = self._M, self.k0, self.m
        M[k0:] = stack.A
        qr, tau, _, info = lapack.dgeqrf(self._MT)
        R = qr[:m, :m]
        if np.abs(R.diagonal()).min() <= FAST_RANK_TOL:
            return None
        # Levels 1..4 at once. Level i is y_i = (L_ii^T L_ii + lam_i I)^-1 L_ii^T (e_i - L_i,<i
        # y_<i); multiplied out, all four are one block lower-triangular system
        #     (Lbd^T L + Lambda) y = Lbd^T e,     Lbd = blockdiag(L_ii),  Lambda = diag(lam_i),
        # solved by one LAPACK call (L = R^T on the task rows: Lbd^T = blockdiag(R_ii)).
        Rt = R[k0:, k0:]
        Lt, LbdT, K = self._Lt, self._LbdT, self._K
        np.multiply(Rt, self._upper, out=Lt)  # L^T
        np.multiply(Rt, self._block_upper, out=LbdT)
        np.matmul(LbdT, Lt.T, out=K)
        np.dot(stack._sq, self._sq_to_rows, out=self._lam_rows)  # ||e_i||^2 per row
        self._lam_rows += self.lam
        self._K_diag += self._lam_rows
        np.matmul(LbdT, stack.e, out=self._rhs)
        y, info = lapack.dgesv(K, self._rhs, overwrite_a=1, overwrite_b=1)[2:]
        if info != 0:
            return None
        self._y[k0:, 0] = y
        Q = self._Q
        self._Q_task[:] = qr
        W, _, info = lapack.dorgqr(Q, tau, overwrite_a=1)  # nv x nv, orthonormal
        if info != 0:
            return None
        if W is not Q:  # (in place on a Fortran buffer; else copy it back)
            Q[:] = W
        np.multiply(self._mask, self._y, out=self._my)
        np.matmul(self._Q_task, self._my, out=self._X4)  # x after levels 1..4
        e_post = stack.e_post  # posture: A = [0 I]
        G = self._G
        np.matmul(self._BT, self._B, out=G)
        self._G_diag += self.lam + self.adaptive * float(e_post @ e_post)
        np.subtract(e_post, self._x4_joints, out=self._r_post)
        np.matmul(self._BT, self._r_post, out=self._rhs_post)
        u, info = lapack.dposv(G, self._rhs_post, overwrite_a=1, overwrite_b=1)[1:]
        if info != 0:
            return None
        x = self._x
        np.matmul(self._Q_null, u, out=x)
        x += self._x4
        X = self._X
        lo, hi = stack.box
        J = self._X_joints
        n = J.size  # (count_nonzero == size: .all() without its wrapper)
        if (
            np.count_nonzero(J >= lo[:, None] - FEAS_TOL) != n
            or np.count_nonzero(J <= hi[:, None] + FEAS_TOL) != n
        ):
            return None
        if C_bal is not None and (
            np.count_nonzero(C_bal @ X <= d_bal[:, None] + FEAS_TOL) != len(d_bal) * X.shape[1]
        ):
            return None
        if C_col is not None and (
            np.count_nonzero(C_col @ self._X_below <= d_col[:, None] + FEAS_TOL)
            != len(d_col) * (X.shape[1] - 1)
        ):
            return None
        return x.copy()

    def _cascade(self, levels, box) -> np.ndarray:
        """Alg. 2.5 level by level (the general path)."""
        nv = self.nv
        lo, hi = box
        x = np.zeros(nv)
        Z = self.Z0
        orthogonal = True  # x is orthogonal to range(Z) (no QP changed the min-norm x)
        Ch = dh = None  # Cbar, dbar
        last = len(levels) - 1
        for i, level in enumerate(levels):
            if Z.shape[1] == 0:
                break
            A, b, Cs, ds = level.A, level.b, level.C, level.d
            lam = self.lam + self.adaptive * (b @ b)  # Levenberg-Marquardt (docstring)
            B = A @ Z
            rhs = b - A @ x
            if orthogonal:
                z = damped_least_squares(B, rhs, lam)
            else:  # 1/2 lam ||x_prev + Z z||^2 term
                s = Z.T @ x
                z = damped_least_squares(B, rhs + B @ s, lam) - s
            x_new = x + Z @ z
            xj = x_new[6:]
            ok = bool(np.all(xj >= lo - FEAS_TOL) and np.all(xj <= hi + FEAS_TOL))
            if ok and Ch is not None and dh is not None:  # (set together)
                ok = bool(np.all(Ch @ x_new <= dh + FEAS_TOL))
            if ok and Cs is not None:
                ok = bool(np.all(Cs @ x_new <= ds + FEAS_TOL))
            if not ok:  # an inequality binds: eq. 2.79 by proxsuite
                x_new = self._solve_qp(i, A, b, x, Z, (lo, hi), Ch, dh, Cs, ds, lam)
                orthogonal = False
            x = x_new
            M = A
            if Cs is not None:  # Alg. 2.5 lines 7-13
                sat = Cs @ x <= ds + 1.0e-7
                if sat.any():
                    Ch = Cs[sat] if Ch is None else np.vstack([Ch, Cs[sat]])
                    dh = ds[sat] if dh is None else np.concatenate([dh, ds[sat]])
                if not sat.all():
                    M = np.vstack([A, Cs[~sat]])  # violated: kept at their reached value
            if i < last:
                Z = Z @ null_basis(M @ Z)  # eq. 2.80 as a null-space basis
        return x
