"""The obstacle field: the obstacles, the floor grid around them and every clearance test of a
footstep against them (landing sole, swing sweep, goal soles, start and goal stances)."""

from __future__ import annotations

import numpy as np

from ..footsteps import SIDES, Footstep
from .config import PlannerConfig
from .distance import clear_of_polygon, hull_clear_of_point, hull_clear_of_polygon, polygon_axes
from .errors import PlannerError
from .feet import SWEEP_PAIRS, SoleGeometry, pose_of
from .floor_grid import ARRIVAL_DISTANCE, CLEAR_HIGH, CLEAR_LOW, FloorGrid


class ObstacleField:
    """Obstacles (none: every test passes, no grid) seen by a sole of ``sole`` geometry: a step
    is clear when its swing sweep — the sole rectangle moving from its old pose to the landing
    pose as ``wpg_core.swing`` moves it, landing sole included — is ≥ ``margin`` from every
    obstacle. The sweep is bounded by the hull of the sole at both poses, inflated by the extra
    sweep of the turn, ρφ²/8 (:class:`~.feet.SoleGeometry`, where it is derived).

    The floor grid (:class:`FloorGrid`, around the ``stance``, the goal soles ``goal_feet`` and
    the obstacles) passes the clearly clear steps and fails the clearly blocked ones; the rest
    get the exact test of the bound (the hull's distance to a circle or a polygon by support
    functions, :func:`~.distance.hull_clear_of_point`, :func:`~.distance.hull_clear_of_polygon`)."""

    def __init__(
        self,
        obstacles,
        sole: SoleGeometry,
        cfg: PlannerConfig,
        stance: dict[str, Footstep],
        goal_feet: dict[str, Footstep],
    ):
        self.obstacles = list(obstacles)
        self.sole = sole
        self.margin = cfg.margin
        self.goal_feet = goal_feet
        self.goal_centre = {s: sole.centres(s, pose_of(g)[None])[0] for s, g in goal_feet.items()}
        self.grid = None
        if not self.obstacles:
            return
        points = [stance[s].position for s in stance] + [self.goal_centre[s] for s in stance]
        self.grid = FloorGrid(
            points,
            self.obstacles,
            sole.half_width + cfg.margin,
            [self.goal_centre["left"], self.goal_centre["right"]],
            cfg.grid.resolution,
            cfg.grid.pad,
            ARRIVAL_DISTANCE,
        )
        self.centres = np.array([o.center for o in self.obstacles])
        self.bounds = np.array([o.bound for o in self.obstacles])
        self.axes = {
            n: polygon_axes(o) for n, o in enumerate(self.obstacles) if o.kind == "polygon"
        }
        # the goal soles' grid values (every closing step lands there): the clearance's upper
        # bound at the centre, the sole's disk centres (n, 1, 2) and their lower bounds (n, 1)
        self.goal_clearance = {}
        for side, g in goal_feet.items():
            disks = sole.disk_centres(side, pose_of(g)[None])
            look = self.grid.lookup(np.vstack([self.goal_centre[side][None], disks[:, 0]]))
            self.goal_clearance[side] = (look[:1, CLEAR_HIGH], disks, look[1:, CLEAR_LOW, None])

    def steps_clear(
        self,
        side,
        old_pose,
        poses,
        clear_high,
        disks,
        clear_disks,
        old_disks,
        clear_old,
        disks_high=None,
    ) -> np.ndarray:
        """Whether the steps of the ``side`` foot from its pose ``old_pose`` (3,) to the landing
        poses (K, 3) are clear (see the class). The grid's values, known to the caller:
        ``clear_high`` (K,) the upper bound of the clearance at the landing sole centres,
        ``disks`` (n, K, 2) the landing soles' disk centres and ``clear_disks`` (n, K) the lower
        bounds there, ``old_disks`` (n, 2) and ``clear_old`` (n,) the same at the old pose,
        ``disks_high`` (n, K) the upper bounds at the landing disk centres if known.

        The grid test: clearance c is 1-Lipschitz, so along the segment of length L between a
        disk's centres at both poses, of clearance c0, c1, it is ≥ max(c0 − t, c1 − (L − t)) ≥
        (c0 + c1 − L) / 2; the disk's centre stays within |d|φ²/8 of that segment
        (:class:`~.feet.SoleGeometry`) and the disks cover the sole all along: every disk's
        (c0 + c1 − L)/2 − |d|φ²/8 ≥ disk_radius + margin passes the step. Upper bounds fail
        it: the landing sole holds the disk of half its width about its centre and one of
        ``disk_inside`` about each disk centre (below that + margin there fails it); the sole
        centre half way (s = ½) is within |c|φ²/8 of the midpoint of the segment between the
        centres (the mean of the disk centres) and must be ≥ half the width + margin away, so
        an upper bound there below half the width + margin − |c|φ²/8 fails it."""
        ok = np.ones(len(poses), dtype=bool)
        if self.grid is None:
            return ok
        m, sole = self.margin, self.sole
        turn = sole.sweep_turn_sq(old_pose[2], poses[:, 2])  # φ²/8
        L = np.hypot(disks[..., 0] - old_disks[:, None, 0], disks[..., 1] - old_disks[:, None, 1])
        worst = 0.5 * (clear_disks + clear_old[:, None] - L) - sole.disk_reach[:, None] * turn
        sure = worst.min(axis=0) >= sole.disk_radius + m
        blocked = clear_high < sole.half_width + m
        if not np.all(sure | blocked):
            halfway = 0.5 * (disks.mean(axis=0) + old_disks.mean(axis=0))
            blocked |= (
                self.grid.lookup(halfway)[:, CLEAR_HIGH]
                < sole.half_width + m - sole.centre_reach * turn
            )
            if disks_high is not None:
                blocked |= disks_high.min(axis=0) < sole.disk_inside + m
        ok[blocked] = False
        undecided = np.flatnonzero(~(sure | blocked))
        if len(undecided) == 0:
            return ok
        # the hull's points are within |o1 − o0| + ρ of the old sole origin o0 (its corners are
        # within ρ of their pose's origin), its inflation ρφ²/8 on top
        rho = sole.corner_reach
        move = np.hypot(poses[undecided, 0] - old_pose[0], poses[undecided, 1] - old_pose[1])
        reach = float(np.max(move + rho * turn[undecided])) + rho + m
        near = np.flatnonzero(
            np.hypot(self.centres[:, 0] - old_pose[0], self.centres[:, 1] - old_pose[1])
            < self.bounds + reach
        )
        if len(near):
            ok[undecided] = self.exact_clear(
                side, poses[undecided], near.tolist(), old_pose, turn[undecided]
            )
        return ok

    def goal_step_clear(self, side, old_pose) -> bool:
        """:meth:`steps_clear` of the step of ``side`` from its pose ``old_pose`` (3,) to its
        goal sole."""
        if self.grid is None:
            return True
        old_pose = np.asarray(old_pose, float)
        old_disks = self.sole.disk_centres(side, old_pose[None])[:, 0]
        clear_high, disks, clear_disks = self.goal_clearance[side]
        return bool(
            self.steps_clear(
                side,
                old_pose,
                pose_of(self.goal_feet[side])[None],
                clear_high,
                disks,
                clear_disks,
                old_disks,
                self.grid.lookup(old_disks)[:, CLEAR_LOW],
            )[0]
        )

    def exact_clear(self, side, poses, which, old_pose=None, turn=None) -> np.ndarray:
        """The exact test of :meth:`steps_clear` against obstacles ``which`` (indices): with
        ``old_pose`` (3,), of the sweeps from there to ``poses`` (K, 3) (``turn``: their φ²/8 if
        known), whose bound is the hull of both soles ≥ margin + ρφ²/8 away; without, of the
        soles at ``poses`` alone (≥ margin: a circle's centre in the sole frame, a polygon by
        :func:`~.distance.clear_of_polygon`)."""
        m, sole = self.margin, self.sole
        ok = np.ones(len(poses), dtype=bool)
        if old_pose is not None:
            if turn is None:
                turn = sole.sweep_turn_sq(old_pose[2], poses[:, 2])
            points = sole.sweep_points(side, old_pose, poses)
            need = m + sole.corner_reach * turn
            # first the stadium about the sole centres' segment that holds the hull (its corners
            # are within the circumradius of their centre) against the obstacle's bound circle
            a = sole.centres(side, np.asarray(old_pose, float)[None])[0]
            ab = sole.centres(side, poses) - a
            ab2 = np.maximum(np.einsum("ki,ki->k", ab, ab), 1e-300)
            for n in which:
                o = self.obstacles[n]
                w = o.center - a
                t = np.clip((ab @ w) / ab2, 0.0, 1.0)
                far = np.hypot(w[0] - t * ab[:, 0], w[1] - t * ab[:, 1]) - o.bound - sole.radius
                test = np.flatnonzero(ok & (far < need))
                if len(test) == 0:
                    continue
                if o.kind == "circle":
                    ok[test] = hull_clear_of_point(
                        points[test], SWEEP_PAIRS, o.vertices[0], need[test] + o.radius, 8
                    )
                else:
                    ok[test] = hull_clear_of_polygon(
                        points[test], SWEEP_PAIRS, self.axes[n], need[test], 8
                    )
            return ok
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        (x0, y0), (x1, y1) = sole.corners[side].min(axis=0), sole.corners[side].max(axis=0)
        soles = None
        for n in which:
            o = self.obstacles[n]
            if o.kind == "circle":
                q = o.vertices[0]
                dx, dy = q[0] - poses[:, 0], q[1] - poses[:, 1]
                u, v = c * dx + s * dy, c * dy - s * dx  # the centre in the sole frame
                ex = np.maximum(np.maximum(x0 - u, u - x1), 0.0)
                ey = np.maximum(np.maximum(y0 - v, v - y1), 0.0)
                ok &= np.hypot(ex, ey) - o.radius >= m
                continue
            if soles is None:  # the first polygon: build them once
                R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (k, 2, 2)
                soles = np.einsum("kij,mj->kmi", R, sole.corners[side]) + poses[:, None, :2]
            ok &= clear_of_polygon(soles, self.axes[n], m)
        return ok

    def check_goal_and_start(self, goal_xy, stance: dict[str, Footstep]) -> None:
        """PlannerError (one line) if the goal point is inside an obstacle or a goal or start
        sole is closer than the margin to one."""
        for n, o in enumerate(self.obstacles, start=1):
            if o.contains(goal_xy):
                raise PlannerError(
                    f"goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) is inside obstacle {n}"
                )
        if not self.obstacles:
            return
        reach = self.sole.radius + self.margin  # nearer than this: the exact test
        for where, feet in (("goal", self.goal_feet), ("start", stance)):
            for side, foot in feet.items():
                pose = pose_of(foot)[None]
                centre = self.sole.centres(side, pose)[0]
                near = np.hypot(*(self.centres - centre).T) < self.bounds + reach
                for n in np.flatnonzero(near).tolist():
                    if self.exact_clear(side, pose, [n])[0]:
                        continue
                    if where == "goal":
                        raise PlannerError(
                            f"goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}): the {side} sole would "
                            f"be closer than {self.margin} m to obstacle {n + 1}"
                        )
                    raise PlannerError(
                        f"the {side} sole of the start stance is closer than "
                        f"{self.margin} m to obstacle {n + 1}"
                    )

    def goal_reachable(self, stance: dict[str, Footstep]) -> bool:
        """Whether the grid finds a way from each start sole centre to its goal centre (without
        obstacles: True)."""
        if self.grid is None:
            return True
        return all(
            np.isfinite(self.grid.lookup(self.sole.centres(s, pose_of(stance[s])[None]))[0, k])
            for k, s in enumerate(SIDES)
        )
