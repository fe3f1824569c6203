"""Feet trajectories (seed sec. 3.4.1): the support foot stays flat on its sole, the floating
foot travels from its previous sole p_{n−1} to the next one p_{n+1} during the single support
[t_i, t_f], T_ss = t_f − t_i, t_m = (t_i + t_f) / 2, lifted to z_elev at t_m.

Cubic (eqs. 3.17, 3.18; the default), τ = t − t_i, Δ = p_{n+1} − p_{n−1}:

    s(τ) = p_{n−1} + (3Δ / T_ss²) τ² − (2Δ / T_ss³) τ³
    z(τ) = 3 z_elev (τ / (T_ss/2))² − 2 z_elev (τ / (T_ss/2))³,           t_i ≤ t < t_m
    z(τ) = z_elev − 3 z_elev (τ' / (T_ss/2))² + 2 z_elev (τ' / (T_ss/2))³,  τ' = t − t_m ≥ 0

zero velocity at t_i, t_m (vertical) and t_f; these are the seed's formulas unchanged.

Linear (eqs. 3.15, 3.16), corrected:

    s(τ) = p_{n−1} + (Δ / T_ss) τ
    z(τ) = z_elev τ / (T_ss/2)               for t < t_m,
    z(τ) = z_elev − z_elev τ' / (T_ss/2)     for t ≥ t_m.

The seed's eq. 3.15 prints Δ/T_ss (t − t_m) + p_n^ref, which passes through the *support* foot
p_n at t_m; its own boundary conditions (p_{n−1} at t_i, p_{n+1} at t_f) give the midpoint
½(p_{n−1} + p_{n+1}) at t_m, i.e. the line above. Its eq. 3.16 divides z_elev by T_ss: the first
branch then reaches only z_elev/2 at t_m, the second starts at z_elev (a jump) and ends at
z_elev/2 ≠ 0 at t_f; the apex z_elev at t_m needs the slope z_elev / (T_ss/2).

The sole yaw follows the same profile from the old to the new sθ along the shortest angle; it is
kept continuous (unwrapped), so it equals the footstep's θ modulo 2π (exactly, for plans whose
consecutive headings of a foot differ by less than π, as plan_from_table's).
Everything is vectorised over the samples of a :class:`~wpg_core.zmp_reference.Timeline`.
"""

from __future__ import annotations

import numpy as np

from .footsteps import wrap_angle
from .zmp_reference import Timeline

PROFILES = ("cubic", "linear")


def _tau(t, t_i, t_ss):
    """Normalised time through the single support, clipped to [0, 1]."""
    return np.clip((np.asarray(t, dtype=float) - t_i) / t_ss, 0.0, 1.0)


def cubic_blend(u):
    """3u² − 2u³: 0 → 1 with zero slope at both ends (eq. 3.17 normalised)."""
    u = np.asarray(u, dtype=float)
    return u * u * (3.0 - 2.0 * u)


def cubic_swing(s0, s1, t, t_i, t_ss):
    """Eq. 3.17: horizontal coordinate from s0 at t_i to s1 at t_i + t_ss (clipped outside)."""
    return s0 + (s1 - s0) * cubic_blend(_tau(t, t_i, t_ss))


def _rise(u):
    """τ/(T_ss/2) before t_m, (T_ss − τ)/(T_ss/2) after: 0 → 1 → 0 over u = τ/T_ss ∈ [0, 1]."""
    u = np.asarray(u, dtype=float)
    return np.where(u < 0.5, 2.0 * u, 2.0 - 2.0 * u)


def cubic_height(t, t_i, t_ss, z_elev):
    """Eq. 3.18: 0 at t_i, z_elev at t_m = t_i + t_ss/2, 0 at t_i + t_ss, zero vertical
    velocity at all three; 0 outside [t_i, t_i + t_ss]."""
    # second branch: z_elev − 3z(τ'/h)² + 2z(τ'/h)³ = z_elev·(3v² − 2v³), v = 1 − τ'/h, h = T_ss/2
    return z_elev * cubic_blend(_rise(_tau(t, t_i, t_ss)))


def linear_swing(s0, s1, t, t_i, t_ss):
    """Eq. 3.15 corrected: s0 + (s1 − s0)/T_ss · (t − t_i), through ½(s0 + s1) at t_m (the seed
    prints "+ p_n^ref", the support foot, instead)."""
    return s0 + (s1 - s0) * _tau(t, t_i, t_ss)


def linear_height(t, t_i, t_ss, z_elev):
    """Eq. 3.16 corrected: slopes ±z_elev/(T_ss/2) (the seed prints z_elev/T_ss, which reaches
    only z_elev/2 at t_m and jumps there)."""
    return z_elev * _rise(_tau(t, t_i, t_ss))


def feet_trajectories(
    timeline: Timeline, z_elev: float, profile: str = "cubic"
) -> dict[str, np.ndarray]:
    """Sole trajectories {'left', 'right'} -> (K, 4) rows [x, y, z, yaw] in ``world``.

    A foot that is not swinging is flat (z = 0) on its current sole; the floating foot of each
    single support follows ``profile`` ('cubic': eqs. 3.17–3.18, 'linear': corrected
    3.15–3.16) from ``Segment.swing_from`` to ``Segment.swing_to`` over [t0, t1]."""
    if profile not in PROFILES:
        raise ValueError(f"profile = {profile!r} is not one of {', '.join(PROFILES)}")
    if not (np.isfinite(z_elev) and z_elev >= 0.0):
        raise ValueError(f"z_elev = {z_elev} must be a finite non-negative number")
    blend = cubic_blend if profile == "cubic" else (lambda u: np.asarray(u, dtype=float))
    t = timeline.times()
    seg_of = timeline.segment_index
    segs = timeline.segments
    out = {}
    for side in ("left", "right"):
        # per segment: start pose (x, y, yaw), end pose, and whether this foot swings
        start = np.empty((len(segs), 3))
        end = np.empty((len(segs), 3))
        swings = np.zeros(len(segs), dtype=bool)
        pose = timeline.plan.initial[side]
        yaw = pose.theta  # continuous (unwrapped) yaw of this foot
        for i, seg in enumerate(segs):
            start[i] = end[i] = (pose.x, pose.y, yaw)
            if seg.kind == "single" and seg.swing_side == side:
                a, b = seg.swing_from, seg.swing_to
                assert a is not None and b is not None  # a single-support segment has both
                turn = float(wrap_angle(b.theta - a.theta))  # shortest angle
                start[i] = (a.x, a.y, yaw)
                end[i] = (b.x, b.y, yaw + turn)
                swings[i] = True
                pose, yaw = b, yaw + turn
        t0 = np.array([s.t0 for s in segs])[seg_of]
        dt = np.array([s.duration for s in segs])[seg_of]
        u = np.where(swings[seg_of], np.clip((t - t0) / dt, 0.0, 1.0), 0.0)
        p0, p1 = start[seg_of], end[seg_of]
        xyyaw = p0 + (p1 - p0) * blend(u)[:, None]  # eq. 3.17 / 3.15
        z = z_elev * blend(_rise(u)) * swings[seg_of]  # eq. 3.18 / 3.16
        # a foot at rest has p0 = p1: it stays on its footstep
        out[side] = np.column_stack([xyyaw[:, 0], xyyaw[:, 1], z, xyyaw[:, 2]])
    return out
