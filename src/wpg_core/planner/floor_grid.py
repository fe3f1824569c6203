"""The floor grid: clearance (distance to the nearest obstacle) of every cell, and the shortest
16-connected way (scipy Dijkstra) from every cell to each goal sole centre."""

from __future__ import annotations

import math

import numpy as np

from .distance import distance_to_obstacle

# a 16-connected grid path over-estimates a length by at most this (worst between two moves)
K16 = 1.0 / math.cos(0.5 * math.atan2(1.0, 2.0))
WAY_LOOKAHEAD = 6  # cells along the grid path that set its direction
ARRIVAL_DISTANCE = 0.3  # m before the goal where the grid path's arrival direction is taken

# the columns of :meth:`FloorGrid.lookup`
DIST_LEFT, DIST_RIGHT, CLEAR_LOW, WAY, ARRIVAL, CLEAR_HIGH = range(6)


class FloorGrid:
    """The floor around start, goal and obstacles on a square grid: exact clearance (distance to
    the nearest obstacle) at every cell, and per goal sole centre the shortest 16-connected
    distance to it (16-connected Dijkstra, scipy) over the cells a sole centre may cross.

    Soundness: a sole centre never comes closer than half the sole width + margin to an
    obstacle (the swing sweep check; a landed sole is ≥ margin away, so its centre is ≥ margin +
    half its width). A cell is blocked only if its clearance is below that minus half a cell
    diagonal, so every path a sole centre can take crosses free, 8-adjacent cells: an infinite
    grid distance proves the goal unreachable, and (D − res) / K16 bounds the path length below
    (K16 = 1/cos(atan(1/2)/2), the 16-connected grid's worst length ratio).

    ``points``: what the grid must hold besides the obstacles; ``need``: the clearance a sole
    centre keeps; ``goal_centres``: the left and right goal sole centres; ``res``, ``pad``: cell
    size and the margin around everything (m); ``arrival``: :data:`ARRIVAL_DISTANCE`."""

    def __init__(self, points, obstacles, need, goal_centres, res, pad, arrival):
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        pts = [np.asarray(p, float) for p in points]
        for o in obstacles:
            pts += [o.center - o.bound, o.center + o.bound]
        pts = np.array(pts)
        self.lo = pts.min(axis=0) - pad
        self.res, self.pad = res, pad
        n = np.ceil((pts.max(axis=0) + pad - self.lo) / res).astype(int) + 1
        self.n = n
        gx = self.lo[0] + res * np.arange(n[0])
        gy = self.lo[1] + res * np.arange(n[1])
        cells = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 1, 2)
        clear = np.full(len(cells), np.inf)
        for o in obstacles:
            clear = np.minimum(clear, distance_to_obstacle(cells, o))
        self.clearance = clear.reshape(n)
        free = clear >= need - res / math.sqrt(2.0)
        index = np.arange(len(cells)).reshape(n)
        free_ij = free.reshape(n)
        rows, cols, lengths = [], [], []
        # 16-connected (king and knight moves; a knight move needs both cells it passes free)
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)):
            i0, i1 = max(0, -dx), n[0] - max(0, dx)
            j0, j1 = max(0, -dy), n[1] - max(0, dy)
            a = index[i0:i1, j0:j1]
            keep = free_ij[i0:i1, j0:j1] & free_ij[i0 + dx : i1 + dx, j0 + dy : j1 + dy]
            if abs(dx) + abs(dy) == 3:
                sx, sy = (dx // 2, 0) if abs(dx) == 2 else (0, dy // 2)
                keep = (
                    keep
                    & free_ij[i0 + sx : i1 + sx, j0 + sy : j1 + sy]
                    & free_ij[i0 + dx - sx : i1 + dx - sx, j0 + dy - sy : j1 + dy - sy]
                )
            b = index[i0 + dx : i1 + dx, j0 + dy : j1 + dy]
            rows.append(a[keep])
            cols.append(b[keep])
            lengths.append(np.full(int(keep.sum()), res * math.hypot(dx, dy)))
        graph = coo_matrix(
            (np.concatenate(lengths), (np.concatenate(rows), np.concatenate(cols))),
            shape=(len(cells), len(cells)),
        ).tocsr()
        # the goal centres' cells (within the grid: it holds them with pad to spare)
        src = [
            int(i) * n[1] + int(j)
            for i, j in np.rint((np.asarray(goal_centres) - self.lo) / res).astype(int)
        ]
        D, pred = dijkstra(graph, directed=False, indices=src, return_predecessors=True)
        D[:, ~free] = np.inf
        for k, s in enumerate(src):
            D[k, s] = 0.0
        self.goal_distance = [np.maximum(0.0, (d.reshape(n) - res) / K16) for d in D]
        # the way to the goal at each cell: towards the cell `WAY_LOOKAHEAD` cells on along the
        # shortest path (the predecessors of the first goal centre's search)
        p = pred[0].copy()
        p[p < 0] = src[0]
        ahead = np.arange(len(cells))
        for _ in range(WAY_LOOKAHEAD):
            ahead = p[ahead]
        cxy = cells[:, 0]
        v = cxy[ahead] - cxy
        v[ahead == np.arange(len(cells))] = (goal_centres[0] - cxy)[ahead == np.arange(len(cells))]
        way = np.arctan2(v[:, 1], v[:, 0])
        self.way = way.reshape(n)
        # the arrival direction: the way at the first cell within `arrival` m of the goal along
        # the path (binary lifting over the predecessor chain, along which D falls)
        Df = np.where(np.isfinite(D[0]), D[0], 0.0)
        jumps = [p]
        while len(jumps) < 12:
            jumps.append(jumps[-1][jumps[-1]])
        cur = np.arange(len(cells))
        for J in reversed(jumps):
            cand = J[cur]
            cur = np.where(Df[cand] > arrival, cand, cur)
        cur = np.where(Df[cur] > arrival, p[cur], cur)
        self.arrival = way[cur].reshape(n)
        # one lookup table, a row per cell: [D to goal centre 0, to 1, clearance lower bound,
        # way, arrival, clearance upper bound], framed by a border of off-grid rows
        # [0, 0, pad, nan, nan, inf]
        table = np.empty((n[0] + 2, n[1] + 2, 6))
        table[...] = (0.0, 0.0, pad, np.nan, np.nan, np.inf)
        e = res / math.sqrt(2.0)
        table[1:-1, 1:-1] = np.stack(
            [
                self.goal_distance[0],
                self.goal_distance[1],
                self.clearance - e,
                self.way,
                self.arrival,
                self.clearance + e,
            ],
            axis=-1,
        )
        self.table = table.reshape(-1, 6)
        self.stride = n[1] + 2
        self.inv_res = 1.0 / res

    def lookup(self, xy) -> np.ndarray:
        """Rows [D_0, D_1, clearance, way, arrival, clearance⁺] (K, 6) at points (K, 2), from the
        nearest cell (a point is within res/√2 of it: D's and the clearances' error terms cover
        that): D_k a lower bound (m) of the path length to goal centre k, the clearance one of the
        distance to every obstacle (clearance⁺ an upper bound), way the direction (rad) of the
        shortest way to the goal there, arrival the one it arrives in. Beyond half a cell off the
        grid: 0, 0, pad, nan, nan, inf (every obstacle is more than pad away). The columns:
        :data:`DIST_LEFT`, :data:`DIST_RIGHT`, :data:`CLEAR_LOW`, :data:`WAY`, :data:`ARRIVAL`,
        :data:`CLEAR_HIGH`."""
        ij = np.rint((xy - self.lo) * self.inv_res).astype(np.intp)
        np.clip(ij, -1, self.n, out=ij)
        return self.table[ij[:, 0] * self.stride + ij[:, 1] + (self.stride + 1)]
