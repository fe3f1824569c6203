"""Prioritized inverse kinematics of the walking stack (seed sec. 2.5.6 and 3.2, Table 4-2).

    ik = PrioritizedIK(nao, params)            # solver: params.solver ('qp' | 'nullspace')
    res = ik.solve(q_prev, IKTargets(com, support_side, feet, gaze))

Iteration (Alg. 2.3/2.4): measure every task error, stop when each is within its tolerance
(``tol_position``, ``tol_orientation``, ``tol_gaze``), or when the total error changes by less
than ``cvd_tol``, or after ``try_max`` steps; otherwise q <- integrate(q, gain * x), with x one
step of the chosen solver (``nullspace.py``: Alg. 2.4; ``qp.py``: Alg. 2.5).

Stall: the seed stops when the total error changes by less than cvdTol; we also stop when
``STALL_AFTER`` steps in a row bring no new lowest error (by ``cvd_rel``, 0.1 %): that ends the
iterations of a sample whose targets are out of reach within its bounds (joint velocity,
limits, collision), which could otherwise cycle up to Try_max.

Tolerances: the seed's cvTol = 0.01 bounds the norm of the whole error vector (metres and
radians mixed), i.e. it accepts a 1 cm foot error. Our accuracy targets are feet <= 1 mm and
0.5 deg, CoM <= 1 mm, gaze <= 1 deg; each task is checked on its own, 10x tighter than the target
(0.1 mm, 1 mrad = 0.06 deg for positions/orientations), so a sample always meets them.

Gain: the seed's cvG = 0.5 halves the error per iteration (linear convergence: 2 mm -> 0.1 mm
takes 5 iterations). Warm-started from the previous sample, the targets move 1-2 mm, well inside
the region where the linearisation holds, so a full Newton step (``warm_gain`` = 1.0) converges
quadratically in 1-2 iterations; joint limits stay exact because the joint box is divided by the
gain. ``initial_configuration`` (large errors, many iterations) keeps the seed's 0.5.

A sample takes at least one step unless its total error is below ``step_tolerance`` (1e-7):
stopping at zero steps whenever the error is merely below the accuracy tolerance would leave the
motion lagging by up to 0.1 mm one sample and catching up the next, a saw-tooth that second
differences (the multibody ZMP, eqs. 2.120-2.121, uses q_ddot) turn into centimetres. After one
Newton step the residual is a smooth O(|target motion|^2) function of the targets. A sample with
0 iterations is thus a fixed point of the stack (up to 1e-7).

Fixed steps along a walk (ours; departs from Alg. 2.3/2.4's stop at cvTol): a walk sample
(``solve(..., steps=params.sample_iterations)``, what :class:`wpg_core.pattern.PikStream` does)
takes exactly that many full Newton steps (1), with no tolerance test, from the previous
sample's solution. A loop that stops when the error is within tolerance leaves a residual that
jumps whenever a sample needs one step more (0.1 mm at 1e-4 m tolerance); the multibody ZMP
differentiates q twice at T = 0.01 s, so that is up to 1 m/s^2 of acceleration noise, ~10 mm of
ZMP spikes (seen in stage 2 of the forward walk), and online = offline would hinge on a
floating-point tolerance test. One step leaves the Newton residual O(|target motion|^2), a
smooth function of the targets (<= 0.2 mm, 0.5 mrad along the seed's walks). Only if a task
is then beyond ``sample_tolerance_scale`` x its tolerance (never along those walks: a far
target) does the loop below go on.

Joint velocity limits (ours, not in the seed): a warm-started sample may move each joint by at
most velocity_limit * ``velocity_dt`` (the sample time), a hard bound like the joint limits. The
min-norm CoM step otherwise flicks the arms when the support leg is nearly straight (z_c = 0.27
is at the straight-leg CoM height of this model), faster than NAO's motors and with large
multibody-ZMP spikes.

Collision step control: eq. 3.9 is a velocity damper linearised at the start of a step and only
for the pairs already within d_i; a long step (a far target from a cold start) can jump over it.
If a step takes the closest pair below d_s (and closer than before), it is halved, up to
``BACKTRACK`` times. Along a walk the steps are millimetres and this never triggers.

Bounds (no loop of the IK can hang): a ``solve`` takes at most max(``try_max``, ``steps``)
steps, each at most ``BACKTRACK`` integrations; a QP level at most proxsuite's ``max_iter`` x
``max_iter_in`` iterations (``qp.py``); and a ``deadline`` (``time.perf_counter()`` value)
stops a ``solve`` between steps and between QP levels with :class:`IKTimeoutError` (the offline
generator's time limits, ``wpg_core.pattern``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from ..config import IKParams
from ..model import NaoModel
from .collision import SelfCollision
from .errors import IKError, IKTimeoutError
from .nullspace import NullspaceSolver
from .qp import CascadeQPSolver
from .tasks import TaskStack, error_dict, support_polygon, yaw_pitch  # noqa: F401 (re-export)

STALL_AFTER = 8  # steps in a row without a new lowest error: stalled
BACKTRACK = 6  # step halvings at most when a step would enter the security distance

__all__ = [
    "IKError",
    "IKTimeoutError",
    "IKTargets",
    "IKResult",
    "PrioritizedIK",
    "initial_configuration",
    "crouched_guess",
    "yaw_pitch",
    "support_polygon",
]


@dataclass
class IKTargets:
    """Targets of one sample (world frame)."""

    com: np.ndarray  # (3,) whole-body CoM
    support_side: str  # 'left' | 'right': priority-2 foot (Table 4-2)
    feet: dict[str, pin.SE3]  # sole poses, 'left' and 'right'
    gaze: tuple[float, float]  # head-frame ZYX (yaw, pitch), eq. 3.19
    #: the base's ZYX (roll, pitch); None: ``IKParams.torso_roll`` and ``torso_pitch``
    torso: tuple[float, float] | None = None


@dataclass
class IKResult:
    q: np.ndarray
    iterations: int
    converged: bool
    task_errors_sq: np.ndarray | None = None  # squared task error norms (tasks.ERROR_NAMES)
    posture_ref: np.ndarray | None = None  # the posture reference of the solve

    @cached_property
    def errors(self) -> dict[str, float]:
        """Per-task error norms at ``q`` (m, rad), made on first use."""
        assert self.task_errors_sq is not None, "IKResult without its task errors"
        return error_dict(self.task_errors_sq, self.posture_ref, self.q)


class PrioritizedIK:
    """The stack of Table 4-2 (plus posture) on the free-flyer model, two solvers."""

    def __init__(
        self,
        nao: NaoModel,
        params: IKParams | None = None,
        solver: str | None = None,
        posture: np.ndarray | None = None,
    ):
        self.nao = nao
        self.params = params if params is not None else IKParams()
        p = self.params
        self.solver_name = solver or p.solver
        nv, nj = nao.model.nv, nao.n_joints
        coupled = nao.couple_hip_yaw_pitch
        self.collision: SelfCollision | None
        self.solver: CascadeQPSolver | NullspaceSolver
        if self.solver_name == "qp":
            self.collision = SelfCollision(
                nao, p.collision_security, p.collision_influence, p.collision_gain
            )
            n_soft = max(8, self.collision.n_pairs)
            self.solver = CascadeQPSolver(
                nv,
                nj,
                p.regularization,
                nao.hip_coupling_row[None] if coupled else None,
                max_soft=n_soft,
                max_hard=8 + self.collision.n_pairs,
                adaptive=p.adaptive_damping,
            )
        elif self.solver_name == "nullspace":
            self.collision = None
            self.solver = NullspaceSolver(
                nv,
                nj,
                p.damping * p.damping_scale,
                (nao.v_index("RHipYawPitch"), nao.v_index("LHipYawPitch")) if coupled else None,
                adaptive=p.adaptive_damping,
            )
        else:
            raise ValueError(f"solver must be 'qp' or 'nullspace', got {self.solver_name!r}")
        self.stack = TaskStack(nao, p, self.collision)
        self._hips = (nao.q_index("RHipYawPitch"), nao.q_index("LHipYawPitch"))
        self._hips_v = (nao.v_index("RHipYawPitch"), nao.v_index("LHipYawPitch"))
        if posture is not None:
            self.set_posture(posture)

    def set_posture(self, q_ref: np.ndarray) -> None:
        """Reference of the posture level: a full q (29) or the 22 joint angles."""
        q_ref = np.asarray(q_ref, dtype=float)
        self.stack.q_ref = (q_ref[7:] if q_ref.shape == (self.nao.model.nq,) else q_ref).copy()

    def solve(
        self,
        q0: np.ndarray,
        targets: IKTargets,
        gain: float | None = None,
        try_max: int | None = None,
        velocity_dt: float | None = None,
        steps: int = 0,
        deadline: float | None = None,
    ) -> IKResult:
        """Iterate the stack from ``q0`` (warm start: the previous sample's solution).

        ``velocity_dt`` (default ``params.velocity_dt``): the joints move at most
        velocity_limit * velocity_dt from q0 in this call (0: no velocity bound, e.g. for a
        target far from q0).

        ``steps`` > 0 (a walk's samples, :class:`wpg_core.pattern.PikStream`): exactly that
        many steps, no tolerance test; then the seed's loop below goes on only if a task is
        still beyond ``sample_tolerance_scale`` times its tolerance (see the module docstring:
        fixed steps). ``converged`` is then: within that scaled tolerance.

        ``deadline`` (a ``time.perf_counter()`` value, default none): :class:`IKTimeoutError` if a
        step or a QP level would start after it.
        """
        p, nao, stack = self.params, self.nao, self.stack
        gain = p.warm_gain if gain is None else gain
        velocity_dt = p.velocity_dt if velocity_dt is None else velocity_dt
        try_max = p.try_max if try_max is None else try_max
        scale = p.sample_tolerance_scale if steps > 0 else 1.0
        model = nao.model
        q = np.array(q0, dtype=float)
        joints = q[7:]
        np.minimum(np.maximum(joints, nao.lower, out=joints), nao.upper, out=joints)
        stack.set_targets(targets)
        stack.set_start(q, velocity_dt)
        coupled = nao.couple_hip_yaw_pitch
        best = np.inf
        prev_sq = None  # squared errors before the last step (norm: if tested)
        since_best = 0
        k = 0
        stack.update(q, gain)
        while True:
            if k < steps:
                pass  # fixed steps: no branch on the error
            elif stack.converged(scale) and (k > 0 or stack.total_error <= p.step_tolerance):
                converged = True
                break
            else:
                E = stack.total_error
                if E < best * (1.0 - p.cvd_rel):
                    best, since_best = E, 0
                else:
                    since_best += 1
                prev = np.inf if prev_sq is None else math.sqrt(prev_sq.sum())
                if (
                    k >= max(try_max, steps)
                    or abs(prev - E) < p.cvd_tol  # seed's cvdTol
                    or since_best >= STALL_AFTER
                ):  # no progress
                    converged = False
                    break
            prev_sq = stack._sq
            if deadline is not None and time.perf_counter() > deadline:
                raise IKTimeoutError(f"the IK ran past its time limit after {k} steps")
            if isinstance(self.solver, CascadeQPSolver):
                self.solver.deadline = deadline
            x = self.solver.step(stack)
            if np.count_nonzero(np.isfinite(x)) != len(x):
                converged = False
                break
            if coupled:  # level 0, to the last bit: same rate, same angle
                r, l = self._hips_v
                x[r] = x[l] = 0.5 * (x[r] + x[l])
            d_prev = stack.min_distance
            alpha = gain
            lo, hi = stack.bounds  # QP round-off (1e-9) only
            for _ in range(BACKTRACK):
                q_new = pin.integrate(model, q, x if alpha == 1.0 else alpha * x)  # eq. 2.50
                joints = q_new[7:]
                np.minimum(np.maximum(joints, lo, out=joints), hi, out=joints)
                if coupled:
                    q_new[self._hips[1]] = q_new[self._hips[0]]
                stack.update(q_new, gain)
                d = stack.min_distance
                if d >= p.collision_security or d >= d_prev:
                    break
                alpha *= 0.5  # the step jumped into d_s: shorten it (see docstring)
            q = q_new
            k += 1
        return IKResult(
            q=q,
            iterations=k,
            converged=converged,
            task_errors_sq=stack._sq,
            posture_ref=stack.q_ref,
        )


def crouched_guess(nao: NaoModel, feet: dict[str, pin.SE3] | None = None) -> np.ndarray:
    """A crouched q: knees 1.0 rad, hip and ankle pitch -0.5 (torso upright, near the stance at
    z_c = 0.26 m), arms down and 0.6 rad out, elbows bent. (It is the posture reference of a
    walk: with the arms closer in, the swing thigh of an upright walk closes on the forearm
    within eq. 3.9's influence distance.)

    With ``feet``, the base is placed so that the soles' midpoint lies above the targets'
    midpoint, with their mean yaw, the soles on z = 0.
    """
    joints = np.zeros(nao.n_joints)
    for side in "RL":
        joints[nao.joint_index[f"{side}HipPitch"]] = -0.5
        joints[nao.joint_index[f"{side}KneePitch"]] = 1.0
        joints[nao.joint_index[f"{side}AnklePitch"]] = -0.5
    s = {"R": -1.0, "L": 1.0}
    for side in "RL":
        joints[nao.joint_index[f"{side}ShoulderPitch"]] = 1.4
        joints[nao.joint_index[f"{side}ShoulderRoll"]] = 0.6 * s[side]
        joints[nao.joint_index[f"{side}ElbowYaw"]] = -1.4 * s[side]
        joints[nao.joint_index[f"{side}ElbowRoll"]] = -0.5 * s[side]
    joints = np.clip(joints, nao.lower, nao.upper)
    q = nao.configuration(pin.SE3.Identity(), joints)
    if feet is None:
        return q
    data = nao.model.createData()
    pin.framesForwardKinematics(nao.model, data, q)
    soles = [data.oMf[nao.frame_id[f]].translation for f in ("l_sole", "r_sole")]
    mid = 0.5 * (soles[0] + soles[1])
    yaw = np.arctan2(
        *np.sum(
            [[feet[s].rotation[1, 0], feet[s].rotation[0, 0]] for s in ("left", "right")], axis=0
        )
    )
    target_mid = 0.5 * (feet["left"].translation + feet["right"].translation)
    R = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    base = pin.SE3(R, target_mid - R @ mid)
    return nao.configuration(base, joints)


def initial_configuration(
    nao: NaoModel,
    com_height: float,
    feet: dict[str, pin.SE3],
    gaze: tuple[float, float] | None = None,
    params: IKParams | None = None,
    solver: str | None = None,
) -> np.ndarray:
    """Initial stance: both soles on their targets, CoM at (feet midpoint xy, com_height).

    From ``crouched_guess``, with the seed's gain cvG and up to ``try_max`` iterations; the
    guess itself is the posture reference. Raises RuntimeError if it does not converge.
    """
    params = params if params is not None else IKParams()
    q = crouched_guess(nao, feet)
    ik = PrioritizedIK(nao, params, solver=solver, posture=q)
    mid = 0.5 * (feet["left"].translation + feet["right"].translation)
    yaw = np.arctan2(
        *np.sum(
            [[feet[s].rotation[1, 0], feet[s].rotation[0, 0]] for s in ("left", "right")], axis=0
        )
    )
    targets = IKTargets(
        com=np.array([mid[0], mid[1], com_height]),
        support_side="right",
        feet=feet,
        gaze=gaze if gaze is not None else (float(yaw), 0.0),
    )
    res = ik.solve(
        q, targets, gain=params.cv_gain, try_max=max(params.try_max, 200), velocity_dt=0.0
    )
    if not res.converged:
        errors = ", ".join(f"{name} {float(v):.3g}" for name, v in res.errors.items())
        raise IKError(f"initial_configuration did not converge ({errors})")
    return res.q
