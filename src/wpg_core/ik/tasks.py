"""Kinematic tasks of the walking stack (seed sec. 3.2, Table 4-2) as linear systems in the step.

Every task is linearised at the current configuration ``q`` in the velocity space of pinocchio
(nv = 28: base twist in the base frame, then the 22 joint rates), eq. 2.53:

    A_i x = b_i,        b_i = e_i(q) = X_des,i - X_i(q)      (eqs. 2.49, 3.1, 3.2)

where x is the articular correction of one iteration (q <- integrate(q, gain * x), eq. 2.50).

Levels, highest priority first (Table 4-2, plus our posture level):

1. CoM position (3 rows): A = J_CoM, eq. 3.13 (mobile-base version, footnote 11);
   inequalities: static balance, eq. 3.12 generalised to the edge half-planes of the support
   polygon shrunk by ``balance_margin``:   n_k^T J_CoM,xy x <= h_k - margin - n_k^T c_xy.
   (Joint limits, eq. 3.5, are kept *hard* from level 0 on: see ``qp.py``.)
2. support foot pose (6 rows): A = J_sole (local-world-aligned), e = (p_des - p, log3(R_des R^T));
   inequalities: self-collision avoidance, eq. 3.9 (``collision.py``).
3. floating foot pose (6 rows), same form.
4. head orientation (2 rows), eq. 3.19: the ZYX yaw psi and pitch theta of the head frame, with
   the analytical-Jacobian rows  [psi_dot, theta_dot] = E^-1(psi, theta)[:2] omega,
   psi_dot = (cos psi omega_x + sin psi omega_y) tan theta + omega_z,
   theta_dot = -sin psi omega_x + cos psi omega_y.
5. posture (22 rows, ours): x_joints = posture_gain (q_ref - q), so that the redundant DoF
   (arms, torso attitude) do not drift.

The SO(3) log error is used for the feet (robust for any error size); for small errors
log3(R_des R^T) is the world angular velocity that closes the gap in one unit step, which is what
the local-world-aligned Jacobian maps x to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from wpg_core.joints import SOLE_FRAME

from ..config import IKParams
from ..model import NaoModel

if TYPE_CHECKING:
    from . import IKTargets

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
SIDES = ("left", "right")


def yaw_pitch(R: np.ndarray) -> tuple[float, float]:
    """ZYX yaw psi and pitch theta of a rotation matrix, R = Rz(psi) Ry(theta) Rx(phi)."""
    return (
        float(np.arctan2(R[1, 0], R[0, 0])),
        float(np.arctan2(-R[2, 0], np.hypot(R[2, 1], R[2, 2]))),
    )


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (N, 2) points."""
    pts = sorted(map(tuple, np.round(points, 12).tolist()))  # floats: fast arithmetic
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while (
                len(out) >= 2
                and (
                    (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                    - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
                )
                <= 0
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def support_polygon(
    nao: NaoModel, feet: dict[str, pin.SE3], contact_height: float, margin: float, min_feet: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Half-planes N c_xy <= h of the support polygon shrunk by ``margin`` (eq. 3.10 generalised).

    The polygon is the hull of the soles whose target height is within ``contact_height`` of
    the floor (z = 0). Returns (N (k, 2) outward unit normals, h (k,)); k = 0 (no rows) when
    fewer than ``min_feet`` soles are down.
    """
    corners = []
    for side in SIDES:
        pose = feet[side]
        if abs(pose.translation[2]) <= contact_height:
            local = nao.sole.corners(side)  # (4, 2) sole frame
            R = pose.rotation
            corners.append(local @ R[:2, :2].T + pose.translation[:2])  # flat-foot projection
    if not corners or len(corners) < min_feet:
        return np.zeros((0, 2)), np.zeros(0)
    hull = convex_hull(np.vstack(corners)).tolist()
    normals, h = [], []
    for (x0, y0), (x1, y1) in zip(hull, hull[1:] + hull[:1]):
        nx, ny = y1 - y0, -(x1 - x0)  # outward for CCW
        norm = math.sqrt(nx * nx + ny * ny)
        nx, ny = nx / norm, ny / norm
        normals.append((nx, ny))
        h.append(nx * x0 + ny * y0 - margin)
    return np.array(normals), np.array(h)


@dataclass
class Level:
    """One priority level: equalities A x = b, and its own (soft) inequalities C x <= d."""

    name: str
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray | None = None
    d: np.ndarray | None = None


#: the equality task levels of Table 4-2 (plus the torso's), highest priority first, and their
#: rows in ``TaskStack.A`` / ``TaskStack.e``
LEVEL_ROWS = (("com", 3), ("support", 6), ("floating", 6), ("torso", 2), ("gaze", 2))
ROWS: dict[str, slice] = {}
for _name, _n in LEVEL_ROWS:
    _start = sum(r.stop - r.start for r in ROWS.values())
    ROWS[_name] = slice(_start, _start + _n)
N_TASK_ROWS = sum(n for _, n in LEVEL_ROWS)
#: the error groups (squared norms ``TaskStack._sq``): name, first row, level
_GROUPS = []
for _name, _ in LEVEL_ROWS:
    _r = ROWS[_name]
    if _r.stop - _r.start == 6:  # a foot: position, then orientation
        _GROUPS += [(f"{_name}_position", _r.start), (f"{_name}_orientation", _r.start + 3)]
    else:
        _GROUPS.append((_name, _r.start))
_NORM_GROUPS = np.array([start for _, start in _GROUPS])
ERROR_NAMES = tuple(name for name, _ in _GROUPS)
#: the level (index in ``LEVEL_ROWS``) of every error group
GROUP_LEVEL = np.array(
    [next(i for i, (n, _) in enumerate(LEVEL_ROWS) if g.startswith(n)) for g, _ in _GROUPS]
)


class TaskStack:
    """Evaluates the five levels (and the joint-limit box) at a configuration.

    ``update(q, gain)`` runs the kinematics once per new q (``_kinematics``: one pinocchio
    ``computeJointJacobians`` pass, the 3 task frames, the CoM Jacobian, the collision
    distances) and fills the stacked task Jacobian ``A`` (19 x nv: CoM, support foot, floating
    foot, torso, gaze) with its errors ``e`` and the posture error ``e_post``; ``box`` (the
    joint-limit bounds on the joint part of x, eq. 3.5, divided by the integration gain so that
    q + gain x stays inside) and ``total_error`` are made on first use. The inequality rows
    (balance, collision) are computed on demand by ``inequalities()``, only by the solver that
    uses them.
    """

    _fk_data: pin.Data  # made on first use by frame_translation

    def __init__(self, nao: NaoModel, params: IKParams, collision=None):
        self.nao = nao
        self.params = params
        self.model = nao.model
        self.data = nao.model.createData()
        self.nv = nao.model.nv
        self.nj = nao.n_joints
        self.collision = collision
        self.fid = {side: nao.frame_id[SOLE_FRAME[side]] for side in SIDES}
        self.fid_head = nao.frame_id["head"]
        self.A = np.zeros((N_TASK_ROWS, self.nv))
        self.e = np.zeros(N_TASK_ROWS)
        self.A_post = np.zeros((self.nj, self.nv))
        self.A_post[:, 6:] = np.eye(self.nj)
        self.e_post = np.zeros(self.nj)
        p = params
        tol_of = {
            "com": p.tol_position,
            "support_position": p.tol_position,
            "support_orientation": p.tol_orientation,
            "floating_position": p.tol_position,
            "floating_orientation": p.tol_orientation,
            "torso": p.tol_torso,
            "gaze": p.tol_gaze,
        }
        tol = np.array([tol_of[name] for name in ERROR_NAMES])
        self._torso_des = (p.torso_roll, p.torso_pitch)
        r = ROWS
        self._r_sup, self._r_flo = r["support"], r["floating"]
        self._r_torso, self._r_gaze = r["torso"], r["gaze"]
        self._tol2 = tol * tol
        self._tol2_scaled: dict[float, np.ndarray] = {}
        self._reach: dict[float, np.ndarray] = {}  # joint reach per velocity_dt (set_start)
        self.q_ref: np.ndarray | None = None
        self.targets: IKTargets | None = None
        self._polygon_key: list[str | bytes] | None = None
        self.bounds = (nao.lower, nao.upper)
        self._q_kin: bytes | None = None  # q of the last kinematics, as bytes
        self._J: dict[str, np.ndarray] = {}
        self._pose: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._E = np.zeros((2, 3))  # E^-1[:2] of the head, eq. 3.19
        self._E[0, 2] = 1.0
        self._E_torso = np.zeros((2, 3))  # the torso's roll/pitch rows on omega (world)
        self._e2 = np.zeros(N_TASK_ROWS)
        self._kin_pass = 0  # count of kinematics passes
        # side -> ((pass, R_des bytes), log3 error)
        self._log: dict[str, tuple[tuple[int, bytes], np.ndarray]] = {}
        self._box: tuple[np.ndarray, np.ndarray] | None = None
        self.min_distance = np.inf
        self.polygon = (np.zeros((0, 2)), np.zeros(0))

    def set_start(self, q0: np.ndarray, velocity_dt: float) -> None:
        """Joint bounds of this sample: the limits, and if ``velocity_dt`` > 0 the velocity
        limits over it: |q - q0| <= velocity_limit * velocity_dt (per joint)."""
        lo, hi = self.nao.lower, self.nao.upper
        if velocity_dt > 0.0:
            reach = self._reach.get(velocity_dt)
            if reach is None:
                reach = self._reach[velocity_dt] = (
                    self.nao.velocity_limit * velocity_dt * (1.0 - 1e-9)
                )  # float margin
            j0 = q0[7:]
            lo, hi = np.maximum(lo, j0 - reach), np.minimum(hi, j0 + reach)
        self.bounds = (lo, hi)

    def set_targets(self, targets: IKTargets) -> None:
        """New targets for the next ``update`` calls (support polygon cached per contact set)."""
        if targets.support_side not in SIDES:
            raise ValueError(
                f"support_side must be 'left' or 'right', got {targets.support_side!r}"
            )
        self.targets = targets
        self.floating_side = "left" if targets.support_side == "right" else "right"
        f = targets.feet
        self._des = [
            (np.asarray(targets.com, dtype=float), None),
            (f[targets.support_side].translation, f[targets.support_side].rotation),
            (f[self.floating_side].translation, f[self.floating_side].rotation),
        ]
        h = self.params.contact_height
        key: list[str | bytes] = []  # the feet in contact only
        for side in SIDES:
            pose = f[side]
            if abs(pose.translation[2]) <= h:
                key += (side, pose.homogeneous.tobytes())
        if key != self._polygon_key:
            self._polygon_key = key
            # Static balance (eq. 3.12) is a quasi-static criterion: while walking, the CoM
            # projection leaves the single-support sole (Fig. 2.34b; at lift-off it sits on the
            # sole's inner edge) and the dynamic criterion, the ZMP, is the preview's job.
            # Bounding the CoM by the single sole made the level-1 CoM task kink at every
            # lift-off (a 5 cm multibody-ZMP spike), so it applies in double support only
            # unless ``static_balance_single_support`` is set.
            self.polygon = support_polygon(
                self.nao,
                f,
                self.params.contact_height,
                self.params.balance_margin,
                min_feet=1 if self.params.static_balance_single_support else 2,
            )

    def update(self, q: np.ndarray, gain: float) -> None:
        """Kinematics, Jacobians and errors of every level at ``q`` (targets already set).

        The kinematics are reused when ``q`` is the configuration of the previous call (the
        warm start of a sample is the last configuration evaluated in the sample before).
        """
        targets = self.targets
        assert targets is not None, "set_targets comes before update"
        if q.tobytes() != self._q_kin:
            self._kinematics(q)
        A, e = self.A, self.e
        A[self._r_sup] = self._J[targets.support_side]  # feet in priority order
        A[self._r_flo] = self._J[self.floating_side]
        np.subtract(self._des[0][0], self._com, out=e[0:3])
        for row, side, (p_des, R_des) in (
            (self._r_sup.start, targets.support_side, self._des[1]),
            (self._r_flo.start, self.floating_side, self._des[2]),
        ):
            p, R = self._pose[side]
            np.subtract(p_des, p, out=e[row : row + 3])  # eq. 3.2, position
            key = (self._kin_pass, R_des.tobytes())  # same R and R_des: the same log
            cached = self._log.get(side)
            if cached is None or cached[0] != key:
                cached = self._log[side] = (key, pin.log3(R_des @ R.T))  # orientation, SO(3) log
            e[row + 3 : row + 6] = cached[1]
        psi, theta = self._head
        gaze = targets.gaze
        g = self._r_gaze.start
        e[g] = (gaze[0] - psi + math.pi) % (2.0 * math.pi) - math.pi
        e[g + 1] = gaze[1] - theta
        phi, theta_b = self._torso
        t = self._r_torso.start
        des = self._torso_des if targets.torso is None else targets.torso
        e[t] = des[0] - phi
        e[t + 1] = des[1] - theta_b
        if self.q_ref is not None:
            np.subtract(self.q_ref, q[7:], out=self.e_post)
            self.e_post *= self.params.posture_gain
        else:
            self.e_post[:] = 0.0
        self._gain = gain
        self._box = None
        self.q = q
        np.multiply(e, e, out=self._e2)
        self._sq = np.add.reduceat(self._e2, _NORM_GROUPS)

    def _kinematics(self, q: np.ndarray) -> None:
        """One pass of pinocchio at ``q``: FK + joint Jacobians, the 3 frames, CoM and its
        Jacobian, the head's yaw/pitch rows and the collision distances."""
        model, data, A = self.model, self.data, self.A
        self._kin_pass += 1
        pin.computeJointJacobians(model, data, q)  # FK + joint Jacobians
        A[0:3] = pin.jacobianCenterOfMass(model, data, False)  # eq. 3.13
        self._com = data.com[0]
        for side, fid in self.fid.items():  # the 3 task frames only
            M = pin.updateFramePlacement(model, data, fid)
            self._pose[side] = (M.translation, M.rotation)
            self._J[side] = pin.getFrameJacobian(model, data, fid, LWA)
        M = pin.updateFramePlacement(model, data, self.fid_head)
        (r11, _, _), (r21, _, _), (r31, r32, r33) = M.rotation.tolist()
        psi = math.atan2(r21, r11)
        theta = math.atan2(-r31, math.hypot(r32, r33))
        self._head = (psi, theta)
        # Head: eq. 3.19, yaw/pitch of the head frame with the analytical-Jacobian rows
        # E^-1(psi, theta)[:2] = [[c t, s t, 1], [-s, c, 0]] (module docstring)
        c, s, t = float(np.cos(psi)), float(np.sin(psi)), float(np.tan(theta))
        E = self._E
        E[0, 0], E[0, 1], E[1, 0], E[1, 1] = c * t, s * t, -s, c
        np.dot(E, pin.getFrameJacobian(model, data, self.fid_head, LWA)[3:], out=A[self._r_gaze])
        # Torso: the base's ZYX roll phi and pitch theta, R_b = Rz(psi) Ry(theta) Rx(phi), with
        # the analytical-Jacobian rows on the world angular velocity omega = R_b v[3:6]
        # (pinocchio's free-flyer twist is in the base frame):
        # phi_dot = (c_psi omega_x + s_psi omega_y) / c_theta, theta_dot = -s_psi omega_x +
        # c_psi omega_y. Independent of the yaw, which no task holds.
        Rb = data.oMi[1].rotation
        (b11, _, _), (b21, _, _), (b31, b32, b33) = Rb.tolist()
        psi_b = math.atan2(b21, b11)
        theta_b = math.atan2(-b31, math.hypot(b32, b33))
        self._torso = (math.atan2(b32, b33), theta_b)
        cb, sb, ct = math.cos(psi_b), math.sin(psi_b), math.cos(theta_b)
        Et = self._E_torso
        Et[0, 0], Et[0, 1], Et[1, 0], Et[1, 1] = cb / ct, sb / ct, -sb, cb
        A[self._r_torso, 3:6] = Et @ Rb
        if self.collision is not None:
            self.min_distance = self.collision.update(data)  # all pairs, coal
        self._q_kin = q.tobytes()

    @property
    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint-limit bounds on the joint part of x (eq. 3.5) at the last ``update``, divided
        by its gain (computed on first use)."""
        if self._box is None:
            lo, hi = self.bounds
            joints = self.q[7:]
            if self._gain == 1.0:  # (x / 1.0 == x: the same numbers)
                self._box = (lo - joints, hi - joints)
            else:
                self._box = ((lo - joints) / self._gain, (hi - joints) / self._gain)
        return self._box

    @property
    def total_error(self) -> float:
        """Norm of the stacked task error at the last ``update`` (Alg. 2.4 line 3; posture
        excluded)."""
        return math.sqrt(self._sq.sum())

    def frame_translation(self, q: np.ndarray, fid: int) -> np.ndarray:
        """World position of frame ``fid`` at ``q``: from the last kinematics if they were at
        ``q`` (the previous sample's solution, always, along a walk), else by FK."""
        if q.tobytes() != self._q_kin:
            data = self.model.createData() if not hasattr(self, "_fk_data") else self._fk_data
            self._fk_data = data
            pin.framesForwardKinematics(self.model, data, q)
            return data.oMf[fid].translation.copy()
        return pin.updateFramePlacement(self.model, self.data, fid).translation.copy()

    @property
    def levels(self) -> list[Level]:
        """The five levels as (A, b) views (the balance/collision rows are not included)."""
        A, e = self.A, self.e
        return [Level(name, A[rows], e[rows]) for name, rows in ROWS.items()] + [
            Level("posture", self.A_post, self.e_post)
        ]

    def inequalities(self):
        """(C_balance, d_balance, C_collision, d_collision) at the last ``update`` (or Nones)."""
        C_bal = d_bal = None
        N, h = self.polygon
        if len(h):
            C_bal = N @ self.A[0:2]  # eq. 3.12 (per edge)
            d_bal = h - N @ self._com[:2]
        C_col = d_col = None
        if self.collision is not None:
            C_col, d_col = self.collision.rows(self.data, compute=False)  # eq. 3.9
        return C_bal, d_bal, C_col, d_col

    def converged(self, scale: float = 1.0) -> bool:
        """Every task of Table 4-2 within ``scale`` times its own tolerance (IKParams.tol_*)."""
        tol2 = self._tol2_scaled.get(scale)
        if tol2 is None:
            tol2 = self._tol2_scaled[scale] = (scale * scale) * self._tol2
        return np.count_nonzero(self._sq <= tol2) == len(tol2)

    @property
    def errors(self) -> dict[str, float]:
        """Per-task error norms at the last ``update`` (m, rad)."""
        return error_dict(self._sq, self.q_ref, self.q)


def error_dict(sq: np.ndarray, q_ref: np.ndarray | None, q: np.ndarray) -> dict[str, float]:
    """Per-task error norms (m, rad) from the squared norms ``sq`` (``ERROR_NAMES`` order) and
    the posture error |q_ref - joints| (0 without a reference)."""
    out = dict(zip(ERROR_NAMES, np.sqrt(sq).tolist()))
    ref = q_ref if q_ref is not None else q[7:]
    out["posture"] = float(np.linalg.norm(ref - q[7:]))
    return out
