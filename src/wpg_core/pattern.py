"""The two-stage walking pattern generator of the seed's Fig. 3.6 (sec. 3.3).

    footsteps ──► ZMP_ref ──► preview control #1 ──► CoM_1 ─┐
                                  │ ZMP_pc                   ├─► PIK #1 ──► q_1 ──► ZMP_real1
    feet swing, head gaze ────────┼──────────────────────────┘                      │
                                  ▼                                                  ▼
              Δp = ZMP_pc − ZMP_real1 ──► preview control #2 ──► ΔCoM ──► CoM_2 = CoM_1 + ΔCoM
                                                                      └─► PIK #2 ─► q_2 ─► ZMP_real2

Stage 1 makes the cart-table model's ZMP (``ZMP_pc``) follow ``ZMP_ref``; the multibody ZMP of
the resulting joint motion (eqs. 2.120–2.121) differs from it because the real robot is not one
point mass at constant height. Stage 2 (Kajita et al. 2003, sec. 3.3 of the seed) feeds that
deviation to a second, identical preview controller whose output is a CoM correction.

Departure from the seed: the seed writes the stage-2 input as ``p_ref − p_real``; we use
``ZMP_pc − ZMP_real1``. The cart-table ZMP of the corrected CoM is ZMP_pc + ZMP_pc(ΔCoM), and the
multibody ZMP is that plus the model error d = ZMP_real1 − ZMP_pc; cancelling d needs
ZMP_pc(ΔCoM) = ZMP_pc − ZMP_real1. With ``p_ref`` instead, stage 2 would also try to cancel the
preview lag of stage 1, which is not a model error. The two differ by ZMP_pc − ZMP_ref (mm).

Departure from the seed (same controller twice): the second preview controller has its own R
(``preview.r_correction`` = 1e-9 instead of 1e-6) and cart-table height z_c (1 + κ)
(``preview.correction_inertia`` κ = 0.30), see params/pattern.yaml. The model error jumps by
~30 mm within 1–2 samples at every lift-off and touch-down (the cubic swing's acceleration
steps, eqs. 3.17–3.18, carried by the swing leg's angular momentum); R = 1e-6 spreads the
correction over ~10 samples. And the PIK realises a CoM correction partly by rotating the
limbs, whose centroidal angular momentum L_G ≈ κ M z_c ċ moves the multibody ZMP by another κ
(eq. 2.120); with κ = 0 stage 2 overshoots by ~30 %.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .config import IKParams, PatternParams
from .footsteps import FootstepPlan, FootstepTable, initial_stance, plan_from_table, validate_plan
from .gaze import gaze_angles
from .gaze_tracking import aim_points, head_ranges, stance_heading
from .ik import IKError, IKTargets, PrioritizedIK, initial_configuration
from .model import NaoModel
from .online import correction_gains
from .preview import PreviewGains, preview_batch, preview_gains_from, rest_error_sum
from .swing import feet_trajectories
from .zmp_estimation import multibody_zmp_trajectory
from .zmp_reference import Timeline, build_timeline, phase_kinds, support_sides, zmp_reference

SIDES = ("right", "left")
FIXED_POINT = 1.0e-12  # a standing sample that moves no coordinate by more is the still stance
#: ... or, below this, one that moves them no less than the ROUND_OFF_SAMPLES before it: the
#: round-off floor of a stance far from the posture reference (a head turned to its limit)
ROUND_OFF = 1.0e-10
ROUND_OFF_SAMPLES = 3
#: wall-clock limits (s) of the offline IK: the standing stance settles in ~13 samples (~5 ms),
#: a walk sample takes ~0.2 ms; beyond these something is wrong (an IKError, not a hang)
SETTLE_TIME_LIMIT = 5.0
SAMPLE_TIME_LIMIT = 2.0

#: progress(stage_label, done, total)
Progress = Callable[[str, int, int], None]


@dataclass
class StageResult:
    """One pass of PIK over the whole walk."""

    com: np.ndarray  # (K, 3) CoM targets given to the PIK
    q: np.ndarray  # (K, nq) joint motion
    zmp_real: np.ndarray  # (K, 2) multibody ZMP of q (eqs. 2.120–2.121)
    iterations: np.ndarray  # (K,) PIK iterations per sample
    converged: np.ndarray  # (K,) bool
    compute_time: float  # s, PIK + multibody ZMP
    solved: int = 0  # PIK samples solved (the stage's samples plus its run-up and
    # run-out, see generate); 0 = unknown (then len(q))


@dataclass
class WalkResult:
    """Everything the pattern generator produced for one walk (all arrays sampled at T)."""

    timeline: Timeline
    landmark: np.ndarray
    times: np.ndarray  # (K,)
    zmp_ref: np.ndarray  # (K, 2) ZMP_ref
    zmp_pc: np.ndarray  # (K, 2) ZMP of the cart-table model, stage 1
    feet: dict[str, np.ndarray]  # side -> (K, 4) [x, y, z, yaw] sole targets
    support: np.ndarray  # (K,) support side given to the PIK
    phase: np.ndarray  # (K,) 'single' | 'double'
    stages: list[StageResult] = field(default_factory=list)
    compute_time: float = 0.0
    #: (K, 3) the head's aim per sample when the landmark is out of its reach from some stance
    #: (wpg_core.gaze_tracking.aim_points), else None (the aim is the landmark)
    aims: np.ndarray | None = None
    gaze_warning: str | None = None  # the first such stance's warning (one line)

    @property
    def final(self) -> StageResult:
        return self.stages[-1]


def sole_pose(row: np.ndarray) -> pin.SE3:
    """Sole pose from a feet-trajectory row [x, y, z, yaw] (the soles stay flat: R = Rz(yaw))."""
    x, y, z, yaw = row.tolist() if isinstance(row, np.ndarray) else row
    c, s = math.cos(yaw), math.sin(yaw)
    return pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, z]))


def torso_target(params: IKParams, com: np.ndarray, feet) -> tuple[float, float]:
    """The base's planned ZYX (roll, pitch): upright (``torso_roll``, ``torso_pitch``) leaning
    ``torso_roll_lean`` rad per metre of the CoM target's lateral offset from the soles' midpoint
    (in the frame of their mean heading) towards the side the CoM is on, i.e. the support foot.

    Ours (the seed has no torso task): with the torso held exactly upright, the pelvis alone
    carries the CoM over the support foot (the seed's walks put it ~4.7 cm of the 5.6 cm there)
    and the swing leg's ankle roll needs 26.7 degrees at its widest, beyond its 25 degree limit;
    leaning the torso ~2.5 degrees over the support foot moves part of the CoM and lifts the swing
    hip (23 degrees, 2 to spare). The offset is a smooth function of the targets, as the CoM and
    feet targets are.
    """
    if params.torso_roll_lean == 0.0:
        return params.torso_roll, params.torso_pitch
    right, left = feet["right"], feet["left"]
    heading = math.atan2(
        math.sin(right[3]) + math.sin(left[3]), math.cos(right[3]) + math.cos(left[3])
    )
    dx, dy = com[0] - 0.5 * (right[0] + left[0]), com[1] - 0.5 * (right[1] + left[1])
    lateral = -math.sin(heading) * dx + math.cos(heading) * dy
    return params.torso_roll - params.torso_roll_lean * lateral, params.torso_pitch


class PikStream:
    """One PIK stage driven sample by sample: warm start from the previous solution, the gaze
    target (eq. 3.20) from the head position of that previous solution. The offline generator
    and the ``pik_solver`` node both run this, so they give the same joint motion."""

    def __init__(self, nao: NaoModel, ik: PrioritizedIK, q_start: np.ndarray):
        self.nao, self.ik = nao, ik
        self.q = np.array(q_start, dtype=float)
        self.q_before = self.q.copy()
        self._head = nao.frame_id["head"]
        # side -> (row bytes, its sole_pose): a foot that stays (the support foot) keeps its SE3
        self._soles: dict[str, tuple[bytes, pin.SE3]] = {}

    def _sole(self, side: str, row) -> pin.SE3:
        key = np.asarray(row, dtype=float).tobytes()
        hit = self._soles.get(side)
        if hit is None or hit[0] != key:
            hit = self._soles[side] = (key, sole_pose(row))
        return hit[1]

    def solve(
        self,
        com: np.ndarray,
        support: str,
        feet: dict[str, np.ndarray],
        landmark: np.ndarray,
        deadline: float | None = None,
    ):
        head = self.ik.stack.frame_translation(self.q, self._head)
        yaw, pitch = gaze_angles(head, landmark)
        com = np.asarray(com, dtype=float)
        targets = IKTargets(
            com=com,
            support_side=support,
            feet={side: self._sole(side, feet[side]) for side in SIDES},
            gaze=(float(yaw), float(pitch)),
            torso=torso_target(self.ik.params, com, feet),
        )
        res = self.ik.solve(
            self.q, targets, steps=self.ik.params.sample_iterations, deadline=deadline
        )
        self.q_before = self.q
        self.q = res.q
        return res


def walk_zmp(nao: NaoModel, qs: np.ndarray, sample_time: float, p_z: float) -> np.ndarray:
    """Multibody ZMP (eqs. 2.120–2.121) of a walk that starts and ends at rest: the robot stood
    still before the first sample and after the last, so the central differences use q(−1) =
    q(0) and q(K) = q(K−1) (online, the estimator sees exactly these standing samples)."""
    padded = np.vstack([qs[:1], qs, qs[-1:]])
    data = nao.model.createData()
    return multibody_zmp_trajectory(nao.model, data, padded, sample_time, p_z)[1:-1]


def start_configuration(
    nao: NaoModel,
    ik: PrioritizedIK,
    params: PatternParams,
    feet: dict[str, np.ndarray],
    landmark,
    max_samples: int = 1000,
    time_limit: float = SETTLE_TIME_LIMIT,
) -> np.ndarray:
    """The still stance a walk starts from: :func:`initial_configuration` on the soles ``feet``
    (side -> [x, y, z, yaw]), then standing PIK samples (CoM above the soles' midpoint, gaze at
    ``landmark``) until one needs no iteration, i.e. a fixed point of :class:`PikStream`.

    Sets ``ik``'s posture reference to the initial configuration. Offline and online (both
    ``pik_solver`` stages) start from this q, so the standing samples before a walk leave it
    unchanged and the online walk equals the offline one (wpg_core.online).

    :class:`IKError` (one line) if it does not settle within ``max_samples`` samples per PIK or
    ``time_limit`` s of wall clock in all.
    """
    soles = {s: sole_pose(np.asarray(feet[s], dtype=float)) for s in SIDES}
    q0 = initial_configuration(nao, params.com_height, soles, params=params.ik)
    ik.set_posture(q0)
    mid = 0.5 * (
        np.asarray(feet["left"], dtype=float)[:2] + np.asarray(feet["right"], dtype=float)[:2]
    )
    com = np.array([mid[0], mid[1], params.com_height])
    # The fixed point (every task met, the posture error orthogonal to the tasks' null space)
    # depends neither on posture_gain nor on the levels' damping, only the rate does: a first
    # PIK gets close fast, then ``ik`` itself settles it (1 sample). That first PIK takes full
    # posture steps (gain 1) without the Levenberg-Marquardt term: the head's posture error
    # (~0.7 rad of yaw that the gaze holds) would put lambda ~ 0.5 on the whole posture level
    # and slow it to ~0.5 per sample (13 samples instead of 45 to 1e-12).
    # It also drops the joint-velocity bound: the settling is offline (the robot is put in the
    # result before it walks), and with the bound most of its samples left the one-pass QP for
    # the full cascade (~1 ms each, ~0.25 s per walk); the fixed point does not depend on it.
    fast = PrioritizedIK(
        nao,
        dataclasses.replace(params.ik, posture_gain=1.0, velocity_dt=0.0, adaptive_damping=False),
        solver=ik.solver_name,
        posture=q0,
    )
    q = q0
    deadline = time.perf_counter() + time_limit
    for stage_ik in (fast, ik):
        stream = PikStream(nao, stage_ik, q)
        moves: list[float] = []
        for _ in range(max_samples):
            try:
                res = stream.solve(com, "right", feet, landmark, deadline=deadline)
            except IKError:
                raise IKError(
                    f"the standing stance did not settle within {time_limit:g} s"
                ) from None
            move = float(np.abs(stream.q - stream.q_before).max())
            if res.iterations == 0 or move <= FIXED_POINT:
                break
            moves.append(move)
            last = moves[-ROUND_OFF_SAMPLES - 1 :]
            if (
                len(last) > ROUND_OFF_SAMPLES
                and max(last) <= ROUND_OFF
                and last[-1] >= min(last[:-1])
            ):
                break
        else:
            raise IKError(f"the standing stance did not settle in {max_samples} PIK samples")
        q = stream.q
    return q


def standing_configuration(nao: NaoModel, ik: PrioritizedIK, params: PatternParams) -> np.ndarray:
    """:func:`start_configuration` on the interface's initial stance, gaze at the default
    landmark (``params.landmark``): where the node suite's robot and both PIK stages start."""
    stance = initial_stance()
    feet = {s: np.array([stance[s].x, stance[s].y, 0.0, stance[s].theta]) for s in SIDES}
    return start_configuration(nao, ik, params, feet, np.asarray(params.landmark, dtype=float))


class PatternGenerator:
    """Offline two-stage pattern generator over one NAO model (reused across walks)."""

    def __init__(self, nao: NaoModel, params: PatternParams, solver: str | None = None):
        self.nao = nao
        self.params = params
        self.ik = PrioritizedIK(nao, params.ik, solver=solver)
        self.gains: PreviewGains = preview_gains_from(params, nao.gravity)
        self.gains2: PreviewGains = correction_gains(params, nao.gravity)
        #: set by the caller's landmark check (wpg_core.gaze_tracking.check_landmark)
        self.landmark_warning: str | None = None

    # -- stages ---------------------------------------------------------------------------
    def plan(self, table: FootstepTable) -> FootstepPlan:
        plan = plan_from_table(table)
        validate_plan(plan, self.nao, self.params.com_height)
        return plan

    def _pik_stage(
        self,
        label: str,
        ik: PrioritizedIK,
        com_xy: np.ndarray,
        feet,
        support,
        landmark,
        q_start,
        progress: Progress | None,
    ) -> StageResult:
        """PIK over every sample, each warm-started from the previous one (Fig. 3.5).

        ``landmark``: (3,), or (n, 3) an aim per sample. :class:`IKError` (one line) if a
        sample takes more than ``SAMPLE_TIME_LIMIT`` s.
        """
        n = len(com_xy)
        aims = landmark if np.ndim(landmark) == 2 else None
        com = np.column_stack([com_xy, np.full(n, self.params.com_height)])
        stream = PikStream(self.nao, ik, q_start)
        qs = np.empty((n, self.nao.model.nq))
        iterations = np.zeros(n, dtype=int)
        converged = np.zeros(n, dtype=bool)
        t0 = time.perf_counter()
        step = max(1, n // 50)
        for k in range(n):
            try:
                res = stream.solve(
                    com[k],
                    str(support[k]),
                    {s: feet[s][k] for s in SIDES},
                    landmark if aims is None else aims[k],
                    deadline=time.perf_counter() + SAMPLE_TIME_LIMIT,
                )
            except IKError:
                raise IKError(
                    f"{label}: the PIK of sample {k + 1} of {n} took more than "
                    f"{SAMPLE_TIME_LIMIT:g} s"
                ) from None
            qs[k], iterations[k], converged[k] = res.q, res.iterations, res.converged
            if progress is not None and (k % step == 0 or k == n - 1):
                progress(label, k + 1, n)
        zmp_real = walk_zmp(self.nao, qs, self.params.sample_time, self.params.zmp_height)
        return StageResult(
            com=com,
            q=qs,
            zmp_real=zmp_real,
            iterations=iterations,
            converged=converged,
            compute_time=time.perf_counter() - t0,
            solved=n,
        )

    def generate(
        self, table: FootstepTable, landmark=None, stages: int = 2, progress: Progress | None = None
    ) -> WalkResult:
        """Run the whole generator on a footstep table (already validated or not)."""
        if stages not in (1, 2):
            raise ValueError(f"stages must be 1 or 2, got {stages!r}")
        t_start = time.perf_counter()
        p = self.params
        plan = self.plan(table)
        if landmark is None:
            landmark = table.landmark if table.landmark is not None else p.landmark
        landmark = np.asarray(landmark, dtype=float)
        timeline = build_timeline(plan, p.timing, p.sample_time)
        zmp_ref = zmp_reference(timeline)
        times = timeline.times()
        support = support_sides(timeline)
        feet = feet_trajectories(timeline, p.swing.elevation_ratio * p.com_height, p.swing.profile)

        # Stage 1: preview control of the cart-table model from rest at the first ZMP sample.
        # The robot keeps standing after the walk: stage 1 and its PIK run E = N_L + 1 samples
        # past the end, so that ZMP_real1 of the last samples and the stage-2 preview windows
        # see that standing motion, exactly as online (wpg_core.online), not a padded copy.
        n, extra = len(zmp_ref), self.gains.horizon + 1
        zmp_ext = np.vstack([zmp_ref, np.repeat(zmp_ref[-1:], extra, axis=0)])
        feet_ext = {s: np.vstack([feet[s], np.repeat(feet[s][-1:], extra, axis=0)]) for s in SIDES}
        support_ext = np.concatenate([support, np.repeat(support[-1:], extra)])
        state0 = np.zeros((3, 2))
        state0[0] = zmp_ref[0]
        first = preview_batch(self.gains, zmp_ext, state0, rest_error_sum(self.gains, zmp_ref[0]))

        # The head's aim: the landmark, or where the head can face it from (gaze_tracking, as
        # the head_tracker node aims online), from the stage-1 CoM and the soles' headings.
        headings = stance_heading(feet_ext["right"][:, 3], feet_ext["left"][:, 3])
        aims, gaze_warning = aim_points(
            landmark,
            first.com,
            headings,
            p.sample_time,
            p.gaze,
            head_ranges(self.nao, 0.0),
        )
        aim0 = landmark if aims is None else aims[0]
        qp_solves = getattr(self.ik.solver, "qp_solves", 0)
        q0 = start_configuration(self.nao, self.ik, p, {s: feet[s][0] for s in SIDES}, aim0)
        # the settling solved no QP: it used no solver state, so a fresh PIK settles to the
        # same stance bit for bit (stage 2 below reuses it)
        stance_is_stateless = getattr(self.ik.solver, "qp_solves", 0) == qp_solves
        result = WalkResult(
            timeline=timeline,
            landmark=landmark,
            times=times,
            zmp_ref=zmp_ref,
            zmp_pc=first.zmp[:n],
            feet=feet,
            support=support,
            phase=phase_kinds(timeline),
            aims=None if aims is None else aims[:n],
            gaze_warning=gaze_warning,
        )
        s1 = self._pik_stage(
            "stage 1",
            self.ik,
            first.com,
            feet_ext,
            support_ext,
            landmark if aims is None else aims,
            q0,
            progress,
        )
        if stages == 2:
            # Stage 2: preview control of the ZMP deviation (Fig. 3.6). The robot stood still
            # before sample 0: stage 2 starts N_L samples earlier, at rest on the still
            # stance's model error Δp(0) (wpg_core.online.rest_controller), so that it
            # previews the first samples of the walk as the online generator does (the CoM_1
            # of stage 1 already moves during start_hold, so Δp is not constant there).
            delta = first.zmp - s1.zmp_real
            h = self.gains.horizon
            rest = np.zeros((3, 2))
            rest[0] = delta[0]
            correction = preview_batch(
                self.gains2,
                np.vstack([np.repeat(delta[:1], h, axis=0), delta]),
                rest,
                rest_error_sum(self.gains2, delta[0]),
            )
            correction_com = correction.com[h : h + n + 1]
        result.stages.append(_truncate(s1, n))

        if stages == 2:
            # a PIK of its own, prepared like stage 1's: the QP levels are warm-started from
            # their previous solution, so each stage starts from the same solver state (as the
            # two pik_solver nodes do) and not from where stage 1 left it
            ik2 = PrioritizedIK(self.nao, p.ik, solver=self.ik.solver_name)
            if stance_is_stateless:
                assert self.ik.stack.q_ref is not None  # set by start_configuration
                ik2.set_posture(self.ik.stack.q_ref)
                q0_2 = q0
            else:
                q0_2 = start_configuration(self.nao, ik2, p, {s: feet[s][0] for s in SIDES}, aim0)
            # The stage-2 CoM already moves (by < 1 mm) during the N_L samples before sample 0,
            # where stage 2 previews the walk's first corrections: the PIK tracks it there too,
            # standing on the first soles (support 'right', as wpg_core.online stands), exactly
            # as the pik_stage2 node does; those samples are dropped from the result.
            pre_com = first.com[:1] + correction.com[:h]
            # It also runs one sample past the end (the robot keeps standing, as online), so
            # that the central difference of ZMP_real2 at the last sample sees the real next
            # configuration, not a padded copy (which would fake a stop: up to 12 mm).
            feet_pre = {
                s: np.vstack([np.repeat(feet[s][:1], h, axis=0), feet_ext[s][: n + 1]])
                for s in SIDES
            }
            support_pre = np.concatenate(
                [np.repeat(np.array(["right"], dtype=support.dtype), h), support_ext[: n + 1]]
            )
            s2 = self._pik_stage(
                "stage 2",
                ik2,
                np.vstack([pre_com, first.com[: n + 1] + correction_com]),
                feet_pre,
                support_pre,
                landmark
                if aims is None
                else np.vstack([np.repeat(aims[:1], h, axis=0), aims[: n + 1]]),
                q0_2,
                progress,
            )
            s2 = _truncate(_drop_first(s2, h), n)
            result.stages.append(s2)
        result.compute_time = time.perf_counter() - t_start
        return result


def _truncate(stage: StageResult, n: int) -> StageResult:
    """The first n samples of a stage (stage 1 runs past the walk's end, see generate)."""
    return StageResult(
        com=stage.com[:n],
        q=stage.q[:n],
        zmp_real=stage.zmp_real[:n],
        iterations=stage.iterations[:n],
        converged=stage.converged[:n],
        compute_time=stage.compute_time,
        solved=stage.solved,
    )


def _drop_first(stage: StageResult, h: int) -> StageResult:
    """A stage without its first h samples. Its multibody ZMP is the stage's own from sample h
    on: eqs. 2.120-2.121 at sample k use q(k-1), q(k), q(k+1) only (central differences), so
    sample h keeps the last dropped sample as q(-1) (the motion really was there)."""
    return StageResult(
        com=stage.com[h:],
        q=stage.q[h:],
        zmp_real=stage.zmp_real[h:],
        iterations=stage.iterations[h:],
        converged=stage.converged[h:],
        compute_time=stage.compute_time,
        solved=stage.solved,
    )
