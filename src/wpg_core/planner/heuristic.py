"""The search's heuristic h = max(L, κ·E): the lattice's turn-and-walk lower bound L, with
obstacles the floor grid's path bound, and the sustained-gait estimate E (see the package
docstring)."""

from __future__ import annotations

import math

import numpy as np

from ..footsteps import other, wrap_angle
from .feet import SoleGeometry
from .floor_grid import ARRIVAL, WAY, FloorGrid
from .lattice import StepLattice


def abs_wrap(x):
    """|wrap_angle(x)| of an array: |x − 2π·round(x / 2π)| (in place)."""
    y = x * (0.5 / math.pi)
    np.rint(y, out=y)
    y *= -2.0 * math.pi
    y += x
    return np.abs(y, out=y)


class Heuristic:
    """Cost-to-goal of states for the goal pose (``goal_xy``, ``goal_yaw``) of the mid-stance
    frame; ``estimate_weight`` is κ, ``grid`` the floor grid (None without obstacles)."""

    def __init__(
        self,
        lattice: StepLattice,
        goal_xy,
        goal_yaw: float,
        estimate_weight: float,
        grid: FloorGrid | None,
        sole: SoleGeometry,
    ):
        self.lattice = lattice
        self.goal_xy, self.goal_yaw = goal_xy, goal_yaw
        self.estimate_weight = estimate_weight
        self.grid = grid
        self.sole = sole
        # the last step's own turn, where the pointwise relaxation is a step late (docstring)
        self.end_slack = float(np.max(np.abs(lattice.actions[:, 2])))

    def of_states(self, side, poses, other_pose, last_cost):
        """h of the states 'last placed poses (K, 3) of ``side``, the other foot at
        ``other_pose`` (3,)', their last steps' costs ``last_cost`` (K,): see :meth:`__call__`."""
        mid = 0.5 * (poses[:, :2] + other_pose[:2])
        yaw = other_pose[2] + 0.5 * wrap_angle(poses[:, 2] - other_pose[2])
        if self.grid is None:
            return self(mid, yaw, last_cost)
        centres = self.sole.centres(side, poses)
        other_centre = self.sole.centres(other(side), other_pose[None])
        k = 0 if side == "left" else 1
        look = self.grid.lookup(np.vstack([centres, mid, other_centre]))
        K = len(poses)
        return self(mid, yaw, last_cost, look[:K, k] + look[2 * K, 1 - k], look[K : 2 * K])

    def __call__(self, mid, yaw, last_cost, path=None, grid_at_mid=None):
        """The larger of the turn-and-walk bound and the grid bound (package docstring) from
        mid-stance points (K, 2) and yaws (K,) whose last steps cost ``last_cost`` (K,); with
        obstacles ``path``, the sum of both sole centres' grid distances to their goal centres,
        and ``grid_at_mid``, the grid rows at the mid-stance points."""
        lat = self.lattice
        dxy = self.goal_xy - mid
        d = np.hypot(dxy[:, 0], dxy[:, 1])
        bearing = np.arctan2(dxy[:, 1], dxy[:, 0])
        follow_way = path is not None and self.estimate_weight > 0.0
        ang = np.empty((6 if follow_way else 3, len(d)))  # the angles, wrapped at once
        np.subtract(bearing, yaw, out=ang[0])
        np.subtract(bearing, self.goal_yaw, out=ang[1])
        np.subtract(self.goal_yaw, yaw, out=ang[2])
        if follow_way:
            way, arrival = grid_at_mid[:, WAY], grid_at_mid[:, ARRIVAL]
            np.subtract(way, yaw, out=ang[3])
            np.subtract(way, arrival, out=ang[4])
            np.subtract(arrival, self.goal_yaw, out=ang[5])
        ang = abs_wrap(ang)
        a, b0, dpsi = ang[0], ang[1], ang[2]
        b = np.maximum(0.0, b0 - self.end_slack)
        h = lat.cost_lower_bound(d, a, b, dpsi)
        if path is None:
            if self.estimate_weight > 0.0:
                h = np.maximum(h, self.estimate_weight * lat.cost_estimate(d, a, b0, dpsi))
        else:
            h = np.maximum(h, 0.5 * path / lat.centre_rate)
            if follow_way:
                on = np.isfinite(way) & np.isfinite(path)
                a_w = np.where(on, ang[3], a)
                bend = np.where(on, ang[4], 0.0)
                b_w = np.where(on, ang[5], b0)
                est = (
                    lat.cost_estimate(np.where(on, 0.5 * path, d), a_w, b_w, dpsi)
                    + bend / lat.turn_rate
                )
                h = np.maximum(h, self.estimate_weight * est)
        return np.maximum(0.0, h - 0.5 * last_cost)
