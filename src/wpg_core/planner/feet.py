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


class SoleGeometry:
    """The sole's corners, centre, half width and circumradius per side, and ``disks`` disks
    along its length that cover it (radius ``disk_radius``: the floor grid's clearance test)."""

    def __init__(self, sole, disks: int):
        self.corners = {s: sole.corners(s) for s in SIDES}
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
