"""ZMP reference: the footstep plan as a discrete-time ZMP trajectory (seed Fig. 3.3) plus a start
and an end.

With p_0 the initial sole of the foot that does not move first and p_n = steps[n−1] (n ≥ 1), the
timeline is a list of segments:

    start_hold   double   ZMP at ½(initial left + initial right)
    start_shift  double   ZMP linear ½(…) → p_0
    for n = 0 … N−1:
      single t_ss   ZMP at p_n (support foot); the other foot swings from its previous sole
                    (its initial sole for n = 0, else p_{n−1}) to p_{n+1}
      double t_ds   ZMP linear p_n → p_{n+1}                      (n < N−1)
    end_shift    double   ZMP linear p_{N−1} → ½(p_{N−1} + p_N)      (instead of the last t_ds)
    end_hold     double   ZMP at ½(p_{N−1} + p_N)

The ZMP reference point of a footstep is its sole origin, as in the seed (Table 3-2: p_n^ref per
footstep). Sample k is at t = kT, k = 0 … K−1 with K = round(duration / T) + 1; a sample on a
segment boundary belongs to the later segment (the ZMP is continuous there). Segments of zero
duration (e.g. t_ds = 0) are left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .footsteps import Footstep, FootstepPlan

#: Boundary tolerance (s): a sample within it of a segment start belongs to that segment.
TIME_TOL = 1e-9


@dataclass(frozen=True)
class Segment:
    """One phase of the walk on [t0, t1): kind 'double'|'single'; support: the support foot in
    single support, in double support the side that supports next (the last support at the
    end); the swing side and its soles (single support only); the ZMP moves linearly zmp0 → zmp1;
    ``stance``: the soles in contact with the floor (one in single, two in double support)."""

    t0: float
    t1: float
    kind: str
    support: str | None
    swing_side: str | None
    swing_from: Footstep | None
    swing_to: Footstep | None
    zmp0: np.ndarray
    zmp1: np.ndarray
    stance: tuple[Footstep, ...] = field(default=())
    name: str = ""

    @property
    def duration(self) -> float:
        return self.t1 - self.t0


@dataclass
class Timeline:
    """The segments of a walk, sampled every ``sample_time``."""

    segments: list[Segment]
    sample_time: float
    plan: FootstepPlan

    @property
    def duration(self) -> float:
        return self.segments[-1].t1 - self.segments[0].t0

    @property
    def n_samples(self) -> int:
        return int(round(self.duration / self.sample_time)) + 1

    def times(self) -> np.ndarray:
        return np.arange(self.n_samples) * self.sample_time

    @cached_property
    def segment_index(self) -> np.ndarray:
        """(K,) index of the segment each sample falls in."""
        starts = np.array([s.t0 for s in self.segments])
        idx = np.searchsorted(starts, self.times() + TIME_TOL, side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def segment_at(self, k: int) -> Segment:
        return self.segments[int(self.segment_index[k])]

    def phase(self) -> np.ndarray:
        """(K,) in [0, 1]: how far each sample is through its segment."""
        t = self.times()
        seg = self.segment_index
        t0 = np.array([s.t0 for s in self.segments])[seg]
        dt = np.array([s.duration for s in self.segments])[seg]
        return np.clip((t - t0) / dt, 0.0, 1.0)


def build_timeline(plan: FootstepPlan, timing, sample_time: float) -> Timeline:
    """Segments of ``plan`` with the durations of ``timing`` (a TimingParams)."""
    if not sample_time > 0.0:
        raise ValueError(f"sample_time = {sample_time} must be positive")
    if not plan.steps:
        raise ValueError("the plan has no steps")
    for name in ("t_ss", "t_ds", "start_hold", "start_shift", "end_shift", "end_hold"):
        if not getattr(timing, name) >= 0.0:
            raise ValueError(f"timing.{name} = {getattr(timing, name)} must not be negative")
    if not timing.t_ss > 0.0:
        raise ValueError(f"timing.t_ss = {timing.t_ss} must be positive")
    segments: list[Segment] = []
    t = 0.0

    def add(duration, kind, support, zmp0, zmp1, stance, name, swing=(None, None, None)):
        nonlocal t
        if duration > 0.0:
            segments.append(
                Segment(
                    t,
                    t + duration,
                    kind,
                    support,
                    *swing,
                    np.asarray(zmp0, float),
                    np.asarray(zmp1, float),
                    tuple(stance),
                    name,
                )
            )
            t += duration

    soles = plan.soles()  # p_0 … p_N
    feet = dict(plan.initial)
    mid0 = 0.5 * (feet["left"].position + feet["right"].position)
    first = soles[0]
    add(
        timing.start_hold,
        "double",
        first.side,
        mid0,
        mid0,
        (feet["right"], feet["left"]),
        "start_hold",
    )
    add(
        timing.start_shift,
        "double",
        first.side,
        mid0,
        first.position,
        (feet["right"], feet["left"]),
        "start_shift",
    )
    n_steps = len(plan.steps)
    for n in range(n_steps):
        p_n, p_next = soles[n], soles[n + 1]
        swing_from = feet[p_next.side]
        add(
            timing.t_ss,
            "single",
            p_n.side,
            p_n.position,
            p_n.position,
            (p_n,),
            f"single {n}",
            (p_next.side, swing_from, p_next),
        )
        feet[p_next.side] = p_next
        if n < n_steps - 1:
            add(
                timing.t_ds,
                "double",
                p_next.side,
                p_n.position,
                p_next.position,
                (p_n, p_next),
                f"double {n}",
            )
    last, landed = soles[n_steps - 1], soles[n_steps]
    mid = 0.5 * (last.position + landed.position)
    add(timing.end_shift, "double", last.side, last.position, mid, (last, landed), "end_shift")
    add(timing.end_hold, "double", last.side, mid, mid, (last, landed), "end_hold")
    return Timeline(segments=segments, sample_time=float(sample_time), plan=plan)


def zmp_reference(timeline: Timeline) -> np.ndarray:
    """(K, 2) ZMP reference p_ref(k): each segment's linear zmp0 → zmp1 at t = kT."""
    seg = timeline.segment_index
    z0 = np.array([s.zmp0 for s in timeline.segments])[seg]
    z1 = np.array([s.zmp1 for s in timeline.segments])[seg]
    a = timeline.phase()[:, None]
    return z0 + a * (z1 - z0)


def support_sides(timeline: Timeline) -> np.ndarray:
    """(K,) 'left'/'right': the support foot of each sample (as Segment.support)."""
    return np.array([s.support for s in timeline.segments])[timeline.segment_index]


def phase_kinds(timeline: Timeline) -> np.ndarray:
    """(K,) 'double'/'single' per sample."""
    return np.array([s.kind for s in timeline.segments])[timeline.segment_index]


def _cross(u, v) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (M, 2) of points (P, 2) (Andrew's monotone chain)."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(pts) <= 2:
        return pts

    def chain(seq):
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-1] - out[-2], p - out[-2]) <= 0.0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(chain(pts) + chain(pts[::-1]))


def support_polygon(timeline: Timeline, k: int, nao) -> np.ndarray:
    """(M, 2) counter-clockwise convex support polygon in ``world`` at sample k: the support
    sole rectangle in single support, the convex hull of both soles in double support."""
    seg = timeline.segment_at(k)
    corners = [foot.to_world(nao.sole.corners(foot.side)) for foot in seg.stance]
    return convex_hull(np.vstack(corners))


def signed_distance_to_polygon(point, polygon: np.ndarray) -> float:
    """Signed distance (m, positive inside) from ``point`` to the edge of a counter-clockwise
    convex ``polygon``."""
    p = np.asarray(point, dtype=float)
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    dist = np.min(np.linalg.norm(a + s[:, None] * e - p, axis=1))
    inside = np.all(e[:, 0] * (p[1] - a[:, 1]) - e[:, 1] * (p[0] - a[:, 0]) >= 0.0)
    return float(dist if inside else -dist)


__all__ = [
    "Segment",
    "Timeline",
    "build_timeline",
    "zmp_reference",
    "support_sides",
    "phase_kinds",
    "support_polygon",
    "convex_hull",
    "signed_distance_to_polygon",
]
