"""The obstacle field: the obstacles, the floor grid around them and every clearance test of a
footstep against them (landing sole, swing sweep, goal soles, start and goal stances)."""

from __future__ import annotations

import numpy as np

from ..footsteps import SIDES, Footstep
from .config import PlannerConfig
from .distance import clear_of_polygon, polygon_axes
from .errors import PlannerError
from .feet import SoleGeometry, pose_of
from .floor_grid import ARRIVAL_DISTANCE, CLEAR_HIGH, CLEAR_LOW, FloorGrid


class ObstacleField:
    """Obstacles (none: every test passes, no grid) seen by a sole of ``sole`` geometry: a step
    is clear when its landing sole is ≥ ``margin`` from every obstacle and its swing sweep (the
    segment between the old and new sole centres) ≥ half the sole width + margin.

    The floor grid (:class:`FloorGrid`, around the ``stance``, the goal soles ``goal_feet`` and
    the obstacles) passes the clearly clear steps and fails the clearly blocked ones; the rest
    get the exact test (a circle in closed form, a polygon by separating axes and vertex–edge
    distances)."""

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
        # the goal soles' grid clearances (every closing step lands there): at the centre, its
        # upper bound, and the least over the sole's disks
        self.goal_clearance = {}
        for side, g in goal_feet.items():
            pose = pose_of(g)[None]
            look = self.grid.lookup(
                np.vstack(
                    [self.goal_centre[side][None], sole.disk_centres(side, pose).reshape(-1, 2)]
                )
            )
            self.goal_clearance[side] = (
                look[:1, CLEAR_LOW],
                look[:1, CLEAR_HIGH],
                look[1:, CLEAR_LOW].min()[None],
            )

    def steps_clear(
        self, side, poses, centres, old_centre, clear, clear_high, clear_disks, clear_old
    ) -> np.ndarray:
        """Whether the steps of the ``side`` foot from its sole centre ``old_centre`` (2,) to the
        landing poses (K, 3) are clear (see the class). The grid's values, known to the caller:
        ``centres`` (K, 2) the landing sole centres, ``clear`` and ``clear_high`` (K,) the lower
        and upper bounds of the clearance there, ``clear_disks`` (K,) the least lower bound over
        each sole's disks, ``clear_old`` the lower bound at the old centre.

        The grid test: clearance c is 1-Lipschitz, so along a sweep of length L between centres
        of clearance c0, c1 it is ≥ max(c0 − t, c1 − (L − t)) ≥ (c0 + c1 − L) / 2; a sole lies
        within ``disk_radius`` of one of its disk centres. A sweep ends at the new centre: an
        upper bound there below half the width + margin fails it."""
        ok = np.ones(len(poses), dtype=bool)
        if self.grid is None:
            return ok
        m, sole = self.margin, self.sole
        half_len = 0.5 * np.hypot(centres[:, 0] - old_centre[0], centres[:, 1] - old_centre[1])
        sure = (clear_disks >= m + sole.disk_radius) & (
            0.5 * (clear + clear_old) - half_len >= sole.half_width + m
        )
        blocked = clear_high < sole.half_width + m
        ok[blocked] = False
        undecided = np.flatnonzero(~(sure | blocked))
        if len(undecided) == 0:
            return ok
        reach = float(np.max(half_len[undecided])) * 2.0 + sole.radius + m
        near = np.flatnonzero(
            np.hypot(self.centres[:, 0] - old_centre[0], self.centres[:, 1] - old_centre[1])
            < self.bounds + reach
        )
        if len(near):
            ok[undecided] = self.exact_clear(
                side, poses[undecided], old_centre, near.tolist(), centres[undecided]
            )
        return ok

    def goal_step_clear(self, side, old_pose) -> bool:
        """:meth:`steps_clear` of the step of ``side`` from its pose ``old_pose`` (3,) to its
        goal sole."""
        if self.grid is None:
            return True
        old_centre = self.sole.centres(side, np.asarray(old_pose, float)[None])
        clear, clear_high, clear_disks = self.goal_clearance[side]
        return bool(
            self.steps_clear(
                side,
                pose_of(self.goal_feet[side])[None],
                self.goal_centre[side][None],
                old_centre[0],
                clear,
                clear_high,
                clear_disks,
                self.grid.lookup(old_centre)[0, CLEAR_LOW],
            )[0]
        )

    def exact_clear(self, side, poses, old_centre, which, centres=None) -> np.ndarray:
        """The exact test of :meth:`steps_clear` against obstacles ``which`` (indices);
        ``centres``: the poses' sole centres if already known. A circle: its centre's distance
        to the sole rectangle (in the sole frame) and to the sweep segment, less the radius; a
        polygon: :func:`~.distance.clear_of_polygon`."""
        m, sole = self.margin, self.sole
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        if centres is None:
            centres = sole.centres(side, poses)
        ab = centres - old_centre  # the sweeps
        ab2 = np.maximum(np.einsum("ki,ki->k", ab, ab), 1e-300)
        (x0, y0), (x1, y1) = sole.corners[side].min(axis=0), sole.corners[side].max(axis=0)
        ok = np.ones(len(poses), dtype=bool)
        soles = sweeps = None
        for n in which:
            o = self.obstacles[n]
            if o.kind == "circle":
                q = o.vertices[0]
                dx, dy = q[0] - poses[:, 0], q[1] - poses[:, 1]
                u, v = c * dx + s * dy, c * dy - s * dx  # the centre in the sole frame
                ex = np.maximum(np.maximum(x0 - u, u - x1), 0.0)
                ey = np.maximum(np.maximum(y0 - v, v - y1), 0.0)
                ok &= np.hypot(ex, ey) - o.radius >= m
                w = q - old_centre
                t = np.clip((ab @ w) / ab2, 0.0, 1.0)
                ok &= (
                    np.hypot(w[0] - t * ab[:, 0], w[1] - t * ab[:, 1]) - o.radius
                    >= sole.half_width + m
                )
                continue
            if soles is None or sweeps is None:  # the first polygon: build them once
                R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (k, 2, 2)
                soles = np.einsum("kij,mj->kmi", R, sole.corners[side]) + poses[:, None, :2]
                sweeps = np.stack([np.broadcast_to(old_centre, (len(poses), 2)), centres], axis=1)
            ok &= clear_of_polygon(soles, self.axes[n], m)
            ok &= clear_of_polygon(sweeps, self.axes[n], sole.half_width + m)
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
                    if self.exact_clear(side, pose, centre, [n])[0]:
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
