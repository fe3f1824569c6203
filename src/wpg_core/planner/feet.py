"""Sole and stance geometry of the search: a sole's centre and its covering disks, a rotation of
one vector by many angles, the mid-stance frame (CONTRACT.md) and the feet standing at one."""

from __future__ import annotations

import math

import numpy as np

from ..footsteps import SIDES, Footstep, wrap_angle


def rotate(theta, v):
    """v (2,) rotated by angles theta (K,): (K, 2)."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty((len(c), 2))
    out[:, 0] = c * v[0] - s * v[1]
    out[:, 1] = s * v[0] + c * v[1]
    return out


def mirror(v, sgn):
    """(x, sgn·y) of a 2-vector."""
    return np.array([v[0], sgn * v[1]])


def sole_centre(sole, side: str) -> np.ndarray:
    """The centre of the sole rectangle of ``side`` in its sole frame."""
    y = 0.5 * (sole.outer - sole.inner)
    return np.array([0.5 * (sole.front - sole.back), y if side == "left" else -y])


# The swing sweep's hull: the sole's corners at the old pose (0–3, counter-clockwise) and at the
# new one (4–7). Its edges join two of these points; all pairs but the two rectangles' own
# diagonals (never a hull edge: the other two corners lie on either side of one), so that
# :func:`~.distance.hull_clear_of_point` and :func:`~.distance.hull_clear_of_polygon` are exact
# (the rectangles' own edges first: they are tried first).
SWEEP_PAIRS = np.array(
    [(i, (i + 1) % 4) for i in range(4)]
    + [(4 + i, 4 + (i + 1) % 4) for i in range(4)]
    + [(i, 4 + j) for i in range(4) for j in range(4)]
)


class SoleGeometry:
    """The sole's corners, centre, half width and circumradius per side, and ``disks`` disks
    along its length that cover it (radius ``disk_radius``: the floor grid's clearance test).

    The swing sweep (:meth:`sweep_points`, :meth:`sweep_turn_sq`). ``wpg_core.swing``
    (feet_trajectories) moves x, y and yaw of the swing sole frame with one blend b(u) (cubic
    3u² − 2u³ or linear) from the old pose to the new, the yaw by the shortest angle φ =
    wrap(θ1 − θ0): in the horizontal plane the sole at s = b(u) ∈ [0, 1] has its origin at
    o(s) = (1 − s)·o0 + s·o1 and yaw θ0 + s·φ, a sole point q (sole frame) at
    o(s) + R(θ0 + sφ)·q. Write R(θ0 + sφ)·q = (1 − s)·R(θ0)q + s·R(θ1)q + e(s): e is the error
    of the linear interpolation, at s = 0 and 1, of F(s) = R(θ0 + sφ)q, so
    e(s) = −∫₀¹ G(s, σ) F''(σ) dσ with Green's function G ≥ 0, ∫ G dσ = s(1 − s)/2 and
    |F''| = φ²|q|: |e(s)| ≤ s(1 − s)·φ²|q|/2 ≤ φ²|q|/8 (the sagitta |q|(1 − cos(φ/2)), reached
    at s = ½, is ≤ φ²|q|/8 and within 0.3 % of it for |φ| ≤ 1 rad). Hence the point lies within
    ρφ²/8 of (1 − s)·P0 + s·P1 — P0, P1 the point at the two poses, its straight interpolation
    — a point of conv(A ∪ B), the hull of the sole rectangles A, B at the two poses; ρ = the
    largest |q| over the sole (its farthest corner from the sole origin, the point that moves
    straight; 12.1 cm for NAO). The swept sole is within conv(A ∪ B) ⊕ disk(ρφ²/8): a sweep is
    clear when that hull is ≥ margin + ρφ²/8 from every obstacle. The hull holds both soles (the
    landing sole is checked with it) and the convex hull of the disks of half the sole width
    about both centres, so a sole centre stays ≥ half the width + margin away (the floor grid's
    premise). A disk of the sole (centre d in the sole frame) moves the same way: its centre
    stays within |d|φ²/8 of the segment between its two positions (the grid test)."""

    def __init__(self, sole, disks: int):
        self.corners = {s: sole.corners(s) for s in SIDES}
        # the sweep's ρ: the farthest sole point from the sole origin (a corner)
        self.corner_reach = max(float(np.max(np.hypot(*c.T))) for c in self.corners.values())
        self.centre = {s: sole_centre(sole, s) for s in SIDES}
        self.half_width = 0.5 * (sole.inner + sole.outer)
        self.radius = 0.5 * math.hypot(sole.front + sole.back, sole.inner + sole.outer)
        length = sole.front + sole.back
        self.disk_radius = math.hypot(0.5 * length / disks, self.half_width)
        self.disks = {
            s: np.array(
                [[-sole.back + (i + 0.5) * length / disks, self.centre[s][1]] for i in range(disks)]
            )
            for s in SIDES
        }
        # |d| of each disk centre and of the sole centre (the same for both sides: mirror
        # images), and the radius of the disk about each disk centre that the sole holds
        self.disk_reach = np.hypot(*self.disks["left"].T)
        self.centre_reach = float(np.hypot(*self.centre["left"]))
        self.disk_inside = min(self.half_width, 0.5 * length / disks)

    def sweep_points(self, side, old_pose, poses):
        """The sole's corners at ``old_pose`` (3,) and at each of ``poses`` (K, 3) of ``side``:
        (K, 8, 2), rows whose hull (edges among :data:`SWEEP_PAIRS`) bounds the swing sweep."""
        K = len(poses)
        out = np.empty((K, 8, 2))
        corners = self.corners[side]
        c0, s0 = math.cos(old_pose[2]), math.sin(old_pose[2])
        out[:, :4, 0] = old_pose[0] + c0 * corners[:, 0] - s0 * corners[:, 1]
        out[:, :4, 1] = old_pose[1] + s0 * corners[:, 0] + c0 * corners[:, 1]
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        out[:, 4:, 0] = poses[:, :1] + c * corners[:, 0] - s * corners[:, 1]
        out[:, 4:, 1] = poses[:, 1:2] + s * corners[:, 0] + c * corners[:, 1]
        return out

    @staticmethod
    def sweep_turn_sq(old_theta, thetas):
        """φ²/8 (K,) of the swing from yaw ``old_theta`` to ``thetas`` (K,), φ the shortest
        angle (the class docstring): times |q| the farthest q's sweep beyond the hull."""
        phi = wrap_angle(np.asarray(thetas, float) - old_theta)
        return 0.125 * phi * phi

    def centres(self, side, poses):
        """The sole centres (K, 2) of poses (K, 3) of ``side``."""
        return poses[:, :2] + rotate(poses[:, 2], self.centre[side])

    def disk_centres(self, side, poses):
        """The sole disks' centres (n, K, 2) of poses (K, 3) of ``side``."""
        return np.stack([poses[:, :2] + rotate(poses[:, 2], c) for c in self.disks[side]])


def mid_stance(stance: dict[str, Footstep]) -> tuple[np.ndarray, float]:
    """Mid-stance frame (x, y), yaw of two soles (CONTRACT.md)."""
    left, right = stance["left"], stance["right"]
    yaw = right.theta + 0.5 * float(wrap_angle(left.theta - right.theta))
    return 0.5 * (left.position + right.position), yaw


def foot_at_mid_stance(side: str, mid, yaw: float, separation: float) -> Footstep:
    """The foot of ``side`` standing ``separation`` / 2 beside the mid-stance point ``mid``."""
    lat = 0.5 * separation if side == "left" else -0.5 * separation
    return Footstep(
        side, float(mid[0] - math.sin(yaw) * lat), float(mid[1] + math.cos(yaw) * lat), float(yaw)
    )


def pose_of(foot: Footstep) -> np.ndarray:
    """(x, y, θ) of a footstep."""
    return np.array([foot.x, foot.y, foot.theta])
