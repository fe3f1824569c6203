"""The two-stage generator of Fig. 3.6 run sample by sample, as the ROS nodes run it online.

The thesis ran offline (sec. 5.2 names an online generator as future work). Online, sample k of
the final joint motion needs (Fig. 3.6):

    stage-2 preview at k     <- Δp(k ... k + N_L) = ZMP_pc − ZMP_real1
    ZMP_real1(j)             <- q_1(j − 1), q_1(j), q_1(j + 1)   (central differences)
    q_1(j)                   <- CoM_1(j)   <- stage-1 preview at j <- ZMP_ref(j ... j + N_L)

so stage 1 runs N_L + 1 samples ahead of stage 2, and the ZMP reference must be known
2 N_L + 1 samples ahead of the joint command: the "2 N_L − 1 future samples" of sec. 3.3, plus
the two samples the central difference and the one-sample step of eq. 2.136 add.

:class:`WalkSchedule` says what is asked at every sample: standing on a stance, or walking a
:class:`~wpg_core.footsteps.FootstepPlan` that starts at a given sample. A new plan replaces the
current one only if both agree on every sample already handed to stage 1 (the footstep planner
keeps the walked prefix and replans from the next footstep boundary), so CoM and feet stay
continuous. :class:`OnlinePattern` holds the two preview controllers and the buffers between
them; the PIK and the multibody ZMP are the nodes' business (:class:`wpg_core.pattern.PikStream`
and :func:`wpg_core.zmp_estimation.multibody_zmp_trajectory`).

Why an online run equals ``wpg generate`` on the same plan: a plan starts with ``start_hold``
= N_L T of stillness (params/pattern.yaml), so every preview window that reaches into the plan
before its start sees only the standing ZMP, exactly as the offline run, which starts from rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import PatternParams
from .footsteps import Footstep, FootstepPlan
from .preview import (
    PreviewController,
    PreviewGains,
    preview_gains,
    preview_gains_from,
    rest_error_sum,
)
from .swing import feet_trajectories
from .zmp_reference import build_timeline, phase_kinds, support_sides, zmp_reference

SIDES = ("right", "left")


class ScheduleError(ValueError):
    """A plan that cannot replace the current one (one line)."""


@dataclass(frozen=True)
class SampleTargets:
    """What the walk asks at one sample."""

    k: int
    zmp_ref: np.ndarray  # (2,)
    support: str  # 'left' | 'right' (priority-2 foot)
    phase: str  # 'single' | 'double'
    feet: dict[str, np.ndarray]  # side -> (4,) [x, y, z, yaw] sole target


@dataclass
class _Walk:
    start: int
    plan: FootstepPlan
    zmp: np.ndarray
    support: np.ndarray
    phase: np.ndarray
    feet: dict[str, np.ndarray]

    @property
    def end(self) -> int:  # first sample after the walk
        return self.start + len(self.zmp)


def _stance_mid(stance: dict[str, Footstep]) -> np.ndarray:
    return 0.5 * (stance["left"].position + stance["right"].position)


def _stance_sample(k: int, stance: dict[str, Footstep], support: str) -> SampleTargets:
    mid = _stance_mid(stance)
    feet = {s: np.array([stance[s].x, stance[s].y, 0.0, stance[s].theta]) for s in SIDES}
    return SampleTargets(k, mid, support, "double", feet)


class WalkSchedule:
    """Standing, or walking a plan from a start sample; plans replaced at footstep boundaries."""

    def __init__(self, params: PatternParams, stance: dict[str, Footstep]):
        self.params = params
        self.stance = dict(stance)  # where the robot stands when no walk is active
        self.walk: _Walk | None = None

    def _arrays(self, plan: FootstepPlan, start: int) -> _Walk:
        p = self.params
        tl = build_timeline(plan, p.timing, p.sample_time)
        feet = feet_trajectories(tl, p.swing.elevation_ratio * p.com_height, p.swing.profile)
        return _Walk(start, plan, zmp_reference(tl), support_sides(tl), phase_kinds(tl), feet)

    def set_plan(self, plan: FootstepPlan, start: int, frontier: int) -> None:
        """Walk ``plan`` from sample ``start``; samples before ``frontier`` are already used.

        Idle: the plan must start at or after the frontier, from the current stance. Walking: the
        new plan must start at the same sample and agree with the current one on every sample up
        to the frontier (same walked prefix).
        """
        new = self._arrays(plan, start)
        old = self.walk if self.walk is not None and self.walk.end > frontier else None
        if old is None and self.walk is not None:  # a finished walk: it left the robot here
            self.stance = self._final_stance(self.walk)
            self.walk = None
        if old is None:
            if start < frontier:
                raise ScheduleError(
                    f"plan starts at sample {start}, before the frontier "
                    f"{frontier} already computed"
                )
            for side in SIDES:
                if np.linalg.norm(plan.initial[side].position - self.stance[side].position) > 1e-6:
                    raise ScheduleError(
                        f"plan starts from a {side} sole at "
                        f"{plan.initial[side].position.round(4).tolist()}, the "
                        f"robot stands at "
                        f"{self.stance[side].position.round(4).tolist()}"
                    )
        else:
            if start != old.start:
                raise ScheduleError(
                    f"replan must keep the walk's start sample {old.start}, got {start}"
                )
            n = frontier - old.start
            if n > len(new.zmp) or not (
                np.allclose(new.zmp[:n], old.zmp[:n], atol=1e-12)
                and all(np.allclose(new.feet[s][:n], old.feet[s][:n], atol=1e-12) for s in SIDES)
            ):
                raise ScheduleError(
                    "replan changes samples already computed (it must keep the "
                    "walked footsteps and change only after the next boundary)"
                )
        self.walk = new

    @staticmethod
    def _final_stance(walk: _Walk) -> dict[str, Footstep]:
        soles = walk.plan.soles()
        last = {soles[-1].side: soles[-1], soles[-2].side: soles[-2]}
        return {s: last[s] for s in SIDES}

    def sample(self, k: int) -> SampleTargets:
        w = self.walk
        if w is None or k < w.start:
            return _stance_sample(k, self.stance, "right")
        if k >= w.end:
            final = self._final_stance(w)
            return _stance_sample(k, final, str(w.support[-1]))
        i = k - w.start
        return SampleTargets(
            k, w.zmp[i], str(w.support[i]), str(w.phase[i]), {s: w.feet[s][i] for s in SIDES}
        )

    def zmp_window(self, k: int, n: int) -> np.ndarray:
        """(n, 2) ZMP reference of samples k ... k + n − 1 (the ``zmp_ref`` of :meth:`sample`,
        sliced from the walk's arrays: this runs every tick over N_L + 1 samples)."""
        w = self.walk
        if w is None:
            return np.tile(_stance_mid(self.stance), (n, 1))
        out = np.empty((n, 2))
        a = min(max(w.start - k, 0), n)  # samples before the walk
        b = min(max(w.end - k, a), n)  # ... and in it
        out[:a] = _stance_mid(self.stance)
        out[a:b] = w.zmp[k + a - w.start : k + b - w.start]
        if b < n:
            out[b:] = _stance_mid(self._final_stance(w))
        return out

    def walking(self, k: int) -> bool:
        return self.walk is not None and self.walk.start <= k < self.walk.end


@dataclass(frozen=True)
class Stage1Sample:
    """Targets of the first PIK at sample k, and the preview figures of that sample."""

    targets: SampleTargets
    zmp_pc: np.ndarray  # (2,) cart-table ZMP C x(k)
    com: np.ndarray  # (3,) CoM_1


@dataclass(frozen=True)
class Stage2Sample:
    targets: SampleTargets
    com: np.ndarray  # (3,) CoM_2 = CoM_1 + ΔCoM
    com_reference: np.ndarray  # (3,) CoM_1


class OnlinePattern:
    """The two preview stages of Fig. 3.6, sample by sample, and the buffers between them."""

    def __init__(self, params: PatternParams, gravity: float, stance: dict[str, Footstep]):
        self.params = params
        self.schedule = WalkSchedule(params, stance)
        self.gains = preview_gains_from(params, gravity)
        self.gains2 = correction_gains(params, gravity)
        self.horizon = params.preview.horizon
        state = np.zeros((3, 2))
        state[0] = self.schedule.sample(0).zmp_ref
        self.stage1 = PreviewController(self.gains, state, rest_error_sum(self.gains, state[0]))
        self.stage2: PreviewController | None = None  # made at rest on the first Δp
        self.k1 = 0  # next stage-1 sample
        self.k2 = 0  # next stage-2 sample
        self._stage1: dict[int, Stage1Sample] = {}
        self._zmp_real1: dict[int, np.ndarray] = {}

    @property
    def lead(self) -> int:
        """How many samples stage 1 runs ahead of stage 2."""
        return self.horizon + 1

    def next_stage1(self) -> Stage1Sample:
        """CoM_1 and targets of sample k1 (eq. 2.138 applied with ZMP_ref(k1 ... k1 + N_L))."""
        k = self.k1
        window = self.schedule.zmp_window(k, self.horizon + 1)
        zmp_pc = self.stage1.zmp
        com = np.append(self.stage1.state[0], self.params.com_height)
        self.stage1.step(window)
        sample = Stage1Sample(self.schedule.sample(k), zmp_pc, com)
        self._stage1[k] = sample
        self.k1 += 1
        return sample

    def add_zmp_real1(self, k: int, zmp: np.ndarray) -> None:
        """The multibody ZMP of the stage-1 motion at sample k (from the estimator)."""
        zmp = np.asarray(zmp, dtype=float)
        if zmp.shape != (2,) or not np.all(np.isfinite(zmp)):
            raise ValueError(f"ZMP_real1 of sample {k} must be 2 finite numbers, got {zmp}")
        self._zmp_real1[k] = zmp

    def stage2_ready(self) -> bool:
        return all(j in self._zmp_real1 for j in (self.k2, self.k2 + self.horizon))

    def next_stage2(self) -> Stage2Sample:
        """CoM_2 of sample k2: the second preview on Δp(k2 ... k2 + N_L) (Fig. 3.6)."""
        k = self.k2
        ks = range(k, k + self.horizon + 1)
        missing = [j for j in ks if j not in self._zmp_real1]
        if missing:
            raise RuntimeError(f"stage 2 at sample {k} needs ZMP_real1 of samples {missing[0]}…")
        delta = np.array([self._stage1[j].zmp_pc - self._zmp_real1[j] for j in ks])
        if self.stage2 is None:
            self.stage2 = rest_controller(self.gains2, delta[0])
        correction = self.stage2.state[0]
        self.stage2.step(delta)
        s1 = self._stage1.pop(k)
        self._zmp_real1.pop(k)
        self.k2 += 1
        com = s1.com.copy()
        com[:2] += correction
        return Stage2Sample(s1.targets, com, s1.com)


def correction_gains(params: PatternParams, gravity: float) -> PreviewGains:
    """Gains of the second preview controller (stage 2, on the ZMP deviation): the first
    one's (eqs. 2.139–2.145) with R = ``preview.r_correction`` and the cart-table height
    z_c (1 + κ), κ = ``preview.correction_inertia`` (the CoM correction's share of centroidal
    angular momentum, eq. 2.120; params/pattern.yaml, pinned in test_pattern.py)."""
    p = params.preview
    return preview_gains(
        params.sample_time,
        (params.com_height - params.zmp_height) * (1.0 + p.correction_inertia),
        gravity,
        p.q_e,
        p.q_x,
        p.r_correction,
        p.horizon,
    )


def rest_controller(gains, zmp) -> PreviewController:
    """A preview controller at rest on the constant reference ``zmp`` (2,): x = (zmp, 0, 0)
    and the error sum that keeps it there (:func:`wpg_core.preview.rest_error_sum`).

    Stage 2 starts so on its first input Δp(0): the model error of the still stance (the
    multibody ZMP of a standing robot is off its cart-table ZMP by the IK tolerance, ~0.1 µm),
    as if the robot had stood still forever; the offline generator starts the same way.
    """
    state = np.zeros((3, 2))
    state[0] = zmp
    return PreviewController(gains, state, rest_error_sum(gains, state[0]))


#: the last ticks of a start delay run at the normal frontier: the stage-1 chain then has its
#: usual slack when the first commands are made
PREROLL_SETTLE_TICKS = 10


def stage1_frontier(k: int, lead: int, start_delay: int) -> int:
    """Last stage-1 sample due at tick k (sample k of stage 2): k + lead, and during a start
    delay (k < 0, k >= -start_delay) the pre-roll of samples 0 ... lead spread evenly over its
    first ticks (all but PREROLL_SETTLE_TICKS). Never beyond k + lead: the footstep planner
    takes tick + lead as the frontier."""
    if k >= 0 or start_delay <= 0:
        return k + lead
    spread = start_delay - min(start_delay - 1, PREROLL_SETTLE_TICKS)
    return min(k + lead, (lead + 1) * (start_delay + k + 1) // spread - 1)
