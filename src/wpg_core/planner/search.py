"""The footstep search: weighted A* over the step lattice (states, successors, closing steps)."""

from __future__ import annotations

import heapq
import math
from typing import NamedTuple

import numpy as np

from ..footsteps import MAX_TURN, SIDES, Footstep, FootstepError, _check_pair, other, wrap_angle
from .errors import PlannerError
from .feet import SoleGeometry, foot_at_mid_stance, pose_of
from .floor_grid import CLEAR_HIGH, CLEAR_LOW
from .head_yaw import HeadYawCost, head_yaw_limit
from .heuristic import Heuristic
from .lattice import step_lattice
from .obstacle_field import ObstacleField

# closed-set key of a (side, x, y, θ) cell: x + 2^20 (21 bits), y + 2^20 (21), θ + 2^8 (9), side
_KEY_MULT = np.array([1 << 31, 1 << 10, 1 << 1], dtype=np.int64)
_KEY_OFFSET = (1 << 20 << 31) + (1 << 20 << 10) + (1 << 8 << 1)


class _Expanded(NamedTuple):
    """An expanded state: ``foot`` (3,) of ``side`` placed last, ``other_foot`` (3,) beside it."""

    side: str
    foot: np.ndarray
    other_foot: np.ndarray
    parent: int  # index of the expanded state it came from (-1: the start)
    cost: float  # g
    closing: list | None  # for a goal entry: the closing steps (Footsteps)


class _Batch(NamedTuple):
    """The successors of one expansion (or a start state), in (f, h) order."""

    side: str  # of the feet placed
    poses: np.ndarray  # (K, 3)
    other_foot: np.ndarray  # (3,) the support foot they stand beside
    parent: int
    g: list
    f: list
    h: list
    keys: list


class FootstepSearch:
    """Weighted A* from ``stance`` to the goal pose (``goal_xy``, ``goal_yaw``) of the mid-stance
    frame: the last placed foot and the one beside it are a state, a step of the other foot an
    action (:class:`~.lattice.StepLattice`); :class:`~.obstacle_field.ObstacleField` keeps the
    steps clear, :class:`~.heuristic.Heuristic` and :class:`~.head_yaw.HeadYawCost` guide and
    charge them."""

    def __init__(self, stance, goal_xy, goal_yaw, params, nao, cfg, obstacles, landmark):
        self.nao, self.cfg = nao, cfg
        self.lattice = step_lattice(cfg, nao, params.com_height)
        self.stance = stance
        self.goal_xy, self.goal_yaw = goal_xy, goal_yaw
        self.goal_feet = {
            s: foot_at_mid_stance(s, goal_xy, goal_yaw, cfg.separation) for s in SIDES
        }
        self.head_yaw = HeadYawCost(
            landmark, head_yaw_limit(cfg, nao), goal_xy, goal_yaw, cfg.costs.head_yaw
        )
        self.sole = SoleGeometry(nao.sole, cfg.grid.sole_disks)
        self._action_tables()
        self.field = ObstacleField(obstacles, self.sole, cfg, stance, self.goal_feet)
        self.heuristic = Heuristic(
            self.lattice, goal_xy, goal_yaw, cfg.estimate_weight, self.field.grid, self.sole
        )

    def _action_tables(self):
        """Per swing side, the points an expansion needs in the support sole's frame, stacked so
        that one product with the support's rotation places them all: the swing soles' centres
        (K), the mid-stance points (K), the support sole's centre, n spare rows (the old swing
        sole's n disk centres go there), the swing soles' disk centres (n·K) and the landing sole
        origins (K)."""
        self.action_points = {}
        for mover in SIDES:
            actions = self.lattice.side_actions[mover]
            centres = self.sole.centres(mover, actions)
            disks = self.sole.disk_centres(mover, actions).reshape(-1, 2)
            self.action_points[mover] = np.vstack(
                [
                    centres,
                    0.5 * actions[:, :2],
                    self.sole.centre[other(mover)][None],
                    np.zeros((len(self.sole.disks[mover]), 2)),
                    disks,
                    actions[:, :2],
                ]
            )

    def cell_keys(self, side, poses) -> list:
        """Closed-set keys (one int each) of the cells of poses (K, 3) of ``side``."""
        q = np.array(poses, dtype=float)
        q[:, 2] = wrap_angle(q[:, 2])
        k = np.rint(q / self.cfg.resolution).astype(np.int64)
        return (k @ _KEY_MULT + (_KEY_OFFSET + (side == "left"))).tolist()

    def expand(self, side, foot, other_foot, g):
        """The successors of (last placed ``foot`` of ``side``, ``other_foot``) reached at cost
        g: their poses (K, 3) for every action, costs g + step (K,), heuristics (K,), closed-set
        keys and which of them are clear of obstacles (K,) — one pass of a few numpy calls over
        the action table."""
        mover = other(side)
        lat = self.lattice
        K = len(lat.actions)
        cf, sf = math.cos(foot[2]), math.sin(foot[2])
        Q = self.action_points[mover] @ np.array([[cf, sf], [-sf, cf]]) + foot[:2]
        mid = Q[K : 2 * K]
        n = len(self.sole.disks[mover])
        support_row, old_row, disks_row = 2 * K, 2 * K + 1, 2 * K + 1 + n
        poses = np.empty((K, 3))
        poses[:, :2] = Q[-K:]
        np.add(foot[2], lat.side_actions[mover][:, 2], out=poses[:, 2])
        yaw = foot[2] + lat.mid_yaw_change[mover]
        step_costs = lat.costs
        g_new = g + step_costs + self.head_yaw.at(mid, yaw)
        if self.field.grid is None:
            ok = np.ones(K, dtype=bool)
            h_new = self.heuristic(mid, yaw, step_costs)
        else:
            # the swing foot's old disk centres into the spare rows: one lookup for everything
            co, so = math.cos(other_foot[2]), math.sin(other_foot[2])
            d = self.sole.disks[mover]
            Q[old_row:disks_row, 0] = other_foot[0] + co * d[:, 0] - so * d[:, 1]
            Q[old_row:disks_row, 1] = other_foot[1] + so * d[:, 0] + co * d[:, 1]
            look = self.field.grid.lookup(Q[: (2 + n) * K + 1 + n])
            ok = self.field.steps_clear(
                mover,
                other_foot,
                poses,
                look[:K, CLEAR_HIGH],
                Q[disks_row : disks_row + n * K].reshape(n, K, 2),
                look[disks_row:, CLEAR_LOW].reshape(n, K),
                Q[old_row:disks_row],
                look[old_row:disks_row, CLEAR_LOW],
                look[disks_row:, CLEAR_HIGH].reshape(n, K),
            )
            k = 0 if mover == "left" else 1  # the grid distance column of the mover's goal
            h_new = self.heuristic(
                mid, yaw, step_costs, look[:K, k] + look[support_row, 1 - k], look[K : 2 * K]
            )
        return poses, g_new, h_new, self.cell_keys(mover, poses), ok

    # -- finishing
    def _within_box(self, support: Footstep, foot: Footstep):
        """foot's pose in support's frame (left-swing convention) if within the lattice's box."""
        dx, dy = foot.x - support.x, foot.y - support.y
        c, s = math.cos(support.theta), math.sin(support.theta)
        sgn = 1.0 if foot.side == "left" else -1.0
        r = (
            c * dx + s * dy,
            sgn * (c * dy - s * dx),
            sgn * math.remainder(foot.theta - support.theta, 2.0 * math.pi),
        )
        lo, hi = self.lattice.box
        if all(lo[i] - 1e-9 <= r[i] <= hi[i] + 1e-9 for i in range(3)):
            return np.array(r)
        return None

    def closing_steps(self, side, foot, other_foot):
        """(steps, cost) that close the feet at the goal from (last placed ``foot`` of ``side``,
        ``other_foot``): the other foot to its goal and, if needed, this one beside it; or None."""
        lat, other_side = self.lattice, other(side)
        goal_other, goal_this = self.goal_feet[other_side], self.goal_feet[side]
        # cheap test first: the other foot's goal within one step of the foot
        turn = lambda a, b: abs(math.remainder(a - b, 2.0 * math.pi))  # noqa: E731
        if (
            math.hypot(goal_other.x - foot[0], goal_other.y - foot[1]) > lat.reach_distance
            or turn(goal_other.theta, foot[2]) > lat.reach_turn
        ):
            return None
        placed = Footstep(side, *map(float, foot))
        moved = (
            abs(other_foot[0] - goal_other.x)
            + abs(other_foot[1] - goal_other.y)
            + turn(other_foot[2], goal_other.theta)
        )
        this_done = (
            abs(placed.x - goal_this.x)
            + abs(placed.y - goal_this.y)
            + turn(placed.theta, goal_this.theta)
            < 1e-9
        )
        if moved < 1e-9 and this_done:
            return [], 0.0
        rel = self._within_box(placed, goal_other)
        if rel is None:
            return None
        try:
            _check_pair("close", goal_other, placed, self.nao, MAX_TURN)
        except FootstepError:
            return None
        go = pose_of(goal_other)
        if not self.field.goal_step_clear(other_side, other_foot):
            return None
        steps = [goal_other]
        cost = float(
            lat.cost_of(rel[None])[0] + self.head_yaw.of_step(foot[:2], foot[2], go[:2], go[2])
        )
        if not this_done:
            gt = pose_of(goal_this)
            if not self.field.goal_step_clear(side, foot):
                return None
            steps.append(goal_this)
            cost += float(
                lat.cost_of(np.array([[0.0, self.cfg.separation, 0.0]]))[0]
                + self.head_yaw.of_step(go[:2], go[2], gt[:2], gt[2])
            )
        return steps, cost

    def run(self, first):
        """Weighted A* (f = g + ε·h): (steps, cost, expansions); ``first`` the foot to move first
        (None: either). An expansion's successors are sorted by (f, h) once and enter the open
        list one at a time: popping one pushes the next of its batch, so the pops come in the
        order of pushing them all, without a heap entry (or a Python loop pass) for the many
        that are never reached. A state's key closes at its first pop; an entry is dropped when
        popped if its key is closed or a cheaper entry (g) of it has been found."""
        eps = self.cfg.heuristic_weight
        expanded: list[_Expanded] = []
        batches: list[_Batch] = []
        open_heap = []  # (f, h, tie, batch index (-1: a goal entry), position in it)
        least_g = {}  # key -> least g of any entry
        tie = 0
        for mover in [first] if first else ["left", "right"]:
            sup = other(mover)
            f = pose_of(self.stance[sup])
            o = pose_of(self.stance[mover])
            h0 = float(self.heuristic.of_states(mover, o[None], f, self.cfg.costs.step)[0])
            batches.append(
                _Batch(sup, f[None], o, -1, [0.0], [eps * h0], [h0], self.cell_keys(sup, f[None]))
            )
            heapq.heappush(open_heap, (eps * h0, h0, tie, len(batches) - 1, 0))
            tie += 1
        closed = set()
        expansions = 0
        while open_heap:
            _, _, _, b, pos = heapq.heappop(open_heap)
            if b < 0:  # a goal entry
                return self._unwind(expanded, pos), expanded[pos].cost, expansions
            side, poses, o, parent, gs, fs, hs, keys = batches[b]
            if pos + 1 < len(fs):
                heapq.heappush(open_heap, (fs[pos + 1], hs[pos + 1], tie, b, pos + 1))
                tie += 1
            k, g = keys[pos], gs[pos]
            if k in closed or least_g.get(k, g) < g:
                continue
            closed.add(k)
            expansions += 1
            if expansions > self.cfg.max_expansions:
                break
            f = poses[pos]
            expanded.append(_Expanded(side, f, o, parent, g, None))
            idx = len(expanded) - 1
            done = self.closing_steps(side, f, o)
            if done is not None:
                steps, c = done
                expanded.append(_Expanded(side, f, o, idx, g + c, steps))
                heapq.heappush(open_heap, (g + c, -1.0, tie, -1, len(expanded) - 1))
                tie += 1
            poses, g_new, h_new, keys, ok = self.expand(side, f, o, g)
            f_new = g_new + eps * h_new
            n_ok = int(np.count_nonzero(ok))
            if n_ok == 0:
                continue
            order = np.lexsort((h_new, f_new, ~ok))[:n_ok]  # the clear ones, by (f, h)
            keys = [keys[j] for j in order.tolist()]
            g_list = g_new[order].tolist()
            for kn, gj in zip(keys, g_list):
                if least_g.get(kn, math.inf) > gj:
                    least_g[kn] = gj
            batches.append(
                _Batch(
                    other(side),
                    poses[order],
                    f,
                    idx,
                    g_list,
                    f_new[order].tolist(),
                    h_new[order].tolist(),
                    keys,
                )
            )
            heapq.heappush(
                open_heap,
                (float(f_new[order[0]]), float(h_new[order[0]]), tie, len(batches) - 1, 0),
            )
            tie += 1
        raise PlannerError(
            f"no plan found within {expansions} expansions: the goal "
            f"({self.goal_xy[0]:.3f}, {self.goal_xy[1]:.3f}) may be unreachable"
        )

    @staticmethod
    def _unwind(expanded, idx):
        """The footsteps from the start to the goal entry ``idx``."""
        closing, idx = expanded[idx].closing, expanded[idx].parent
        chain = []
        while idx >= 0:
            node = expanded[idx]
            if node.parent >= 0:
                chain.append(
                    Footstep(
                        node.side, float(node.foot[0]), float(node.foot[1]), float(node.foot[2])
                    )
                )
            idx = node.parent
        return chain[::-1] + list(closing)
