"""Distances between convex shapes (points, segments, convex polygons) and obstacles (circles,
convex polygons), vectorised over many shapes: the exact geometry behind every clearance test."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .obstacles import Obstacle


def point_segment_distance(p, a, b):
    """Distance from points p (..., 2) to segments a-b (..., 2) (broadcast)."""
    ab = b - a
    L2 = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def cross(u, v):
    """The z of the cross product of 2-vectors (broadcast)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segment_distance(p0, p1, q0, q1):
    """Distance between segments p0-p1 and q0-q1 (..., 2), 0 where they cross."""
    d = np.minimum(
        np.minimum(point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1)),
        np.minimum(point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)),
    )
    r, s = p1 - p0, q1 - q0
    o1, o2 = cross(r, q0 - p0), cross(r, q1 - p0)
    o3, o4 = cross(s, p0 - q0), cross(s, p1 - q0)
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    return np.where(crossing, 0.0, d)


def distance_to_obstacle(shapes: np.ndarray, obstacle: Obstacle) -> np.ndarray:
    """Distance from each shape (K, m, 2) — a convex polygon (m ≥ 3, CCW), a segment (m = 2) or a
    point (m = 1) — to an obstacle; ≤ 0 when they touch or overlap."""
    K, m, _ = shapes.shape
    v = obstacle.vertices
    if m == 1:  # points (the floor grid's cells): |p - c| - r, or the distance to the outline
        px, py = shapes[:, 0, 0], shapes[:, 0, 1]
        if obstacle.kind == "circle":
            return np.hypot(px - v[0, 0], py - v[0, 1]) - obstacle.radius
        d2 = np.full(K, np.inf)
        inside = np.ones(K, dtype=bool)
        for (ax, ay), (bx, by) in zip(v.tolist(), np.roll(v, -1, axis=0).tolist()):
            ex, ey = bx - ax, by - ay  # one edge at a time over flat coordinates (fast)
            ux, uy = px - ax, py - ay
            t = np.clip((ux * ex + uy * ey) / (ex * ex + ey * ey), 0.0, 1.0)
            np.minimum(d2, (ux - t * ex) ** 2 + (uy - t * ey) ** 2, out=d2)
            inside &= ex * uy - ey * ux >= 0.0
        return np.where(inside, 0.0, np.sqrt(d2))
    a = shapes
    b = np.roll(shapes, -1, axis=1) if m > 2 else shapes[:, ::-1]
    if obstacle.kind == "circle":
        d = point_segment_distance(v[0][None, None, :], a, b).min(axis=1) - obstacle.radius
        if m > 2:  # centre inside the polygon
            inside = np.all(cross(b - a, v[0] - a) >= 0.0, axis=1)
            d = np.where(inside, -obstacle.radius, d)
        return d
    w = np.roll(v, -1, axis=0)
    d = segment_distance(
        a[:, :, None, :], b[:, :, None, :], v[None, None, :, :], w[None, None, :, :]
    ).min(axis=(1, 2))
    # a shape vertex inside the obstacle
    inside = np.all(
        cross((w - v)[None, None], a[:, :, None, :] - v[None, None]) >= 0.0, axis=2
    ).any(axis=1)
    if m > 2:  # an obstacle vertex inside the shape
        inside |= np.all(
            cross((b - a)[:, :, None, :], v[None, None] - a[:, :, None, :]) >= 0.0, axis=1
        ).any(axis=1)
    return np.where(inside, 0.0, d)


class PolygonAxes(NamedTuple):
    """A convex polygon's vertices (x, y), edges (ex, ey), their squared lengths and its extent
    along its outward edge normals (ey, −ex): what :func:`clear_of_polygon` needs of it."""

    x: np.ndarray
    y: np.ndarray
    edge_x: np.ndarray
    edge_y: np.ndarray
    edge_sq: np.ndarray
    extent_lo: np.ndarray
    extent_hi: np.ndarray


def polygon_axes(obstacle: Obstacle) -> PolygonAxes:
    """:class:`PolygonAxes` of a polygon obstacle."""
    qx, qy = obstacle.vertices[:, 0], obstacle.vertices[:, 1]
    ex, ey = np.roll(qx, -1) - qx, np.roll(qy, -1) - qy
    pro = qx[:, None] * ey - qy[:, None] * ex  # (vertex, axis)
    return PolygonAxes(qx, qy, ex, ey, ex * ex + ey * ey, pro.min(axis=0), pro.max(axis=0))


def clear_of_polygon(shapes: np.ndarray, axes: PolygonAxes, need: float) -> np.ndarray:
    """Whether each convex shape (K, m, 2) — a polygon (m ≥ 3, CCW) or a segment (m = 2) — is at
    least ``need`` > 0 from a convex polygon (``axes``: its :func:`polygon_axes`): disjoint (a
    separating axis among the edge normals of both) and every vertex at least ``need`` from
    the other's edges (for disjoint convex shapes the nearest pair has a vertex in it)."""
    qx, qy, ex, ey, e2, q_lo, q_hi = axes
    m = shapes.shape[1]
    px, py = shapes[..., 0], shapes[..., 1]  # (K, m)
    nxt = (np.arange(m) + 1) % m
    fx, fy = px[:, nxt] - px, py[:, nxt] - py  # shape edges (K, m)
    # separating axes: the obstacle's edge normals, then the shape's
    pro_p = px[:, :, None] * ey - py[:, :, None] * ex  # (K, m, n)
    sep = np.any((pro_p.min(axis=1) > q_hi) | (pro_p.max(axis=1) < q_lo), axis=1)
    gp = px[:, :, None] * fy[:, None, :] - py[:, :, None] * fx[:, None, :]  # (K, m, m)
    gq = qx[None, :, None] * fy[:, None, :] - qy[None, :, None] * fx[:, None, :]  # (K, n, m)
    sep |= np.any((gp.min(axis=1) > gq.max(axis=1)) | (gp.max(axis=1) < gq.min(axis=1)), axis=1)
    # shape vertices to obstacle edges
    ux, uy = px[:, :, None] - qx, py[:, :, None] - qy  # (K, m, n)
    t = np.clip((ux * ex + uy * ey) / e2, 0.0, 1.0)
    d2 = ((ux - t * ex) ** 2 + (uy - t * ey) ** 2).min(axis=(1, 2))
    # obstacle vertices to shape edges
    vx, vy = -ux, -uy
    fx, fy = fx[:, :, None], fy[:, :, None]
    t = np.clip((vx * fx + vy * fy) / np.maximum(fx * fx + fy * fy, 1e-300), 0.0, 1.0)
    d2 = np.minimum(d2, ((vx - t * fx) ** 2 + (vy - t * fy) ** 2).min(axis=(1, 2)))
    return sep & (d2 >= need * need)


# -- the swing sweep: the convex hull of the sole at its two poses --------------------------------
#
# The functions below bound the distance from conv(points) — the convex hull of each row of
# ``points`` (K, m, 2), given as a point set, not as a polygon — by support functions: for any
# unit direction n and any point p of the hull and w of the obstacle, |w − p| ≥ n·w − n·p, so
#
#     dist(conv(P), O) ≥ gap(n) = min_{w ∈ O} n·w − max_{p ∈ P} n·p         (weak duality)
#
# whatever n is: the max of gap over any set of directions is a lower bound (sound by
# construction; a direction of length < 1 scales a positive gap down, which stays a bound),
# and one gap ≥ the clearance needed settles a row (the cheap directions are tried first).
# It is the exact distance when the set holds the direction of a nearest pair of points, which
# is either vertex–vertex (the directions between the vertices of both, included) or crosses an
# edge interior of one of them at right angles (that edge's normal: the obstacle's edges; the
# hull's edges join two of its points, so the normals of ``pairs`` hold them when ``pairs``
# holds every pair of points that can be a hull edge). Overlapping shapes: every gap ≤ 0.


def _pair_normals(px, py, pairs):
    """Unit normals (nx, ny) (K, E) of the segments ``pairs`` (E, 2) between points (K, m)."""
    i, j = pairs[:, 0], pairs[:, 1]
    ex, ey = px[:, j] - px[:, i], py[:, j] - py[:, i]
    inv = 1.0 / np.sqrt(np.maximum(ex * ex + ey * ey, 1e-30))  # a zero pair: n = 0, gap 0
    return ey * inv, -ex * inv


def _staged(K, stages, need):
    """Run ``stages`` (functions of the indices still open, returning their gaps) on rows
    0..K−1 until each row has a gap ≥ need (clear) or the stages run out (not clear): any gap
    is a lower bound, so stopping at the first that suffices gives the max's verdict."""
    ok = np.zeros(K, dtype=bool)
    todo = np.arange(K)
    for stage in stages:
        hit = stage(todo) >= need[todo]
        ok[todo[hit]] = True
        todo = todo[~hit]
        if len(todo) == 0:
            break
    return ok


def hull_clear_of_point(points: np.ndarray, pairs: np.ndarray, c, need, first=0) -> np.ndarray:
    """Whether conv(points) (K, m, 2) is ≥ ``need`` (K,) > 0 from the point ``c`` (2,): a gap
    that large over the normals of ``pairs`` (either sign) or the directions from each point to
    c. Exact (the gaps' max is the distance) when ``pairs`` holds the hull's edges. The first
    ``first`` pairs (the likeliest hull edges) are tried first, the rest only if needed."""
    px, py = points[..., 0], points[..., 1]
    cx, cy = float(c[0]), float(c[1])

    def normals(sel):
        def stage(todo):
            x, y = px[todo], py[todo]
            nx, ny = _pair_normals(x, y, sel)
            pro = nx[:, :, None] * x[:, None, :] + ny[:, :, None] * y[:, None, :]  # (k, E, m)
            pc = nx * cx + ny * cy
            return np.maximum(pc - pro.max(axis=2), pro.min(axis=2) - pc).max(axis=1)

        return stage

    def towards(todo):  # from each point to c
        x, y = px[todo], py[todo]
        ux, uy = cx - x, cy - y
        pro = ux[:, :, None] * x[:, None, :] + uy[:, :, None] * y[:, None, :]  # (k, m, m)
        g = (ux * cx + uy * cy - pro.max(axis=2)) / np.maximum(np.hypot(ux, uy), 1e-300)
        return g.max(axis=1)

    stages = [normals(pairs[:first]), towards, normals(pairs[first:])]
    return _staged(len(points), stages if first else stages[1:], np.asarray(need))


def hull_clear_of_polygon(
    points: np.ndarray, pairs: np.ndarray, axes: PolygonAxes, need, first=0
) -> np.ndarray:
    """Whether conv(points) (K, m, 2) is ≥ ``need`` (K,) > 0 from a convex polygon (``axes``:
    its :func:`polygon_axes`): a gap that large over the polygon's outward edge normals, the
    normals of ``pairs`` (either sign) or the directions between their vertices. Exact (the
    gaps' max is the distance of disjoint shapes) when ``pairs`` holds the hull's edges. The
    first ``first`` pairs are tried first, the rest only if needed."""
    qx, qy, ex, ey, e2, q_lo, q_hi = axes
    px, py = points[..., 0], points[..., 1]
    inv = 1.0 / np.sqrt(e2)

    def outward(todo):  # the polygon's edge normals (ey, −ex) / |e|
        pro = px[todo][:, :, None] * ey - py[todo][:, :, None] * ex  # (k, m, n)
        return ((pro.min(axis=1) - q_hi) * inv).max(axis=1)

    def normals(sel):
        def stage(todo):
            x, y = px[todo], py[todo]
            nx, ny = _pair_normals(x, y, sel)
            pro_p = nx[:, :, None] * x[:, None, :] + ny[:, :, None] * y[:, None, :]  # (k, E, m)
            pro_q = nx[:, :, None] * qx + ny[:, :, None] * qy  # (k, E, n)
            return np.maximum(
                pro_q.min(axis=2) - pro_p.max(axis=2), pro_p.min(axis=2) - pro_q.max(axis=2)
            ).max(axis=1)

        return stage

    def vertices(todo):  # u = q_k − p_i: (min_w u·w − max_p u·p) / |u|
        x, y = px[todo], py[todo]
        ux, uy = qx - x[:, :, None], qy - y[:, :, None]  # (k, m, n)
        uw = ux[..., None] * qx + uy[..., None] * qy  # (k, m, n, n)
        up = ux[..., None] * x[:, None, None, :] + uy[..., None] * y[:, None, None, :]
        g = (uw.min(axis=3) - up.max(axis=3)) / np.maximum(np.hypot(ux, uy), 1e-300)
        return g.max(axis=(1, 2))

    stages = [outward, normals(pairs[:first]), normals(pairs[first:]), vertices]
    return _staged(len(points), stages if first else stages[:1] + stages[2:], np.asarray(need))
