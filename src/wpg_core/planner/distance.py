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
