"""visualization_msgs/MarkerArray of a walk, for Foxglove and RViz: the plan and the state of
each sample, in ``world``.

Every marker has a fixed (namespace, id), so a viewer updates it in place: the plan's markers
(:func:`plan_markers`: footsteps, landmark, obstacles) are sent once or when the plan changes,
the sample's markers (:func:`sample_markers`: support polygon, ZMPs, CoMs, gaze ray) every
sample. Lifetime 0 (until replaced), action ADD; a shorter replanned footstep list DELETEs the
ids it no longer has (``previous_count``).

=========================  ===========  =====================================================
namespace                  type         what
=========================  ===========  =====================================================
``footsteps``              CUBE         sole rectangle of footstep n (id n), 2 mm thick,
                                        translucent, coloured by side (:data:`SIDE_COLORS`)
``footstep_outlines``      LINE_STRIP   its closed outline (the 4 corners + the first)
``landmark``               SPHERE       the landmark
``obstacles``              CYLINDER /   ``wpg_msgs_py.convert.obstacle_markers`` (without its
                           LINE_STRIP   DELETEALL)
``support_polygon``        LINE_STRIP   the support polygon, closed, on the floor
``zmp/reference`` …        SPHERE       a point: :data:`POINT_STYLES` (ZMP reference,
                                        preview, real, measured; CoM reference, corrected)
``gaze``                   ARROW        from the head frame to the landmark
=========================  ===========  =====================================================
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .convert import obstacle_markers, time_from_ns, yaw_quaternion
from .topics import FRAME_WORLD

Rgba = tuple[float, float, float, float]

#: footstep colours by side (the URDF's link colours)
SIDE_COLORS: dict[str, Rgba] = {"right": (0.85, 0.35, 0.30, 1.0), "left": (0.30, 0.50, 0.85, 1.0)}
#: namespace: (colour, diameter (m)) of the point markers (the plots' colours)
POINT_STYLES: dict[str, tuple[Rgba, float]] = {
    "zmp/reference": ((0.2, 0.2, 0.2, 1.0), 0.018),
    "zmp/preview": ((0.12, 0.47, 0.71, 1.0), 0.018),
    "zmp/real": ((0.17, 0.63, 0.17, 1.0), 0.018),
    "zmp/measured": ((0.84, 0.15, 0.16, 1.0), 0.018),
    "com/reference": ((1.0, 0.5, 0.05, 1.0), 0.03),
    "com/corrected": ((0.58, 0.40, 0.74, 1.0), 0.03),
}
LANDMARK_COLOR: Rgba = (0.55, 0.1, 0.75, 1.0)
GAZE_COLOR: Rgba = (0.55, 0.1, 0.75, 0.8)
SUPPORT_COLOR: Rgba = (0.1, 0.6, 0.1, 1.0)
FILL_ALPHA = 0.35
SOLE_THICKNESS = 0.002
LINE_WIDTH = 0.004


def _color(rgba) -> ColorRGBA:
    """ColorRGBA of values rounded to float32 (the wire's), so a message round-trips equal."""
    r, g, b, a = (float(c) for c in np.asarray(rgba, dtype=np.float32))
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _marker(ns: str, mid: int, mtype: int, stamp: Time, frame_id: str, rgba: Rgba) -> Marker:
    m = Marker(ns=ns, id=mid, type=mtype, action=Marker.ADD)
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.pose.orientation.w = 1.0
    m.color = _color(rgba)
    return m


def _point(p) -> Point:
    p = np.asarray(p, dtype=float).ravel()
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]) if p.size > 2 else 0.0)


def _closed_strip(ns: str, mid: int, corners, z: float, stamp, frame_id, rgba) -> Marker:
    m = _marker(ns, mid, Marker.LINE_STRIP, stamp, frame_id, rgba)
    m.scale.x = LINE_WIDTH
    pts = [_point((x, y, z)) for x, y in np.asarray(corners, dtype=float).reshape(-1, 2)]
    m.points = [*pts, pts[0]] if pts else []
    return m


def delete_marker(ns: str, mid: int, stamp: Time | None = None, frame_id: str = FRAME_WORLD):
    """A DELETE of (ns, id)."""
    m = Marker(ns=ns, id=mid, action=Marker.DELETE)
    m.header.frame_id = frame_id
    if stamp is not None:
        m.header.stamp = stamp
    return m


def footstep_markers(
    footsteps: Sequence,
    sole,
    stamp_ns: int = 0,
    frame_id: str = FRAME_WORLD,
    previous_count: int = 0,
) -> list[Marker]:
    """A CUBE and an outline per footstep (id = its index). ``footsteps``: objects with
    ``side``, ``x``, ``y``, ``theta`` (:class:`wpg_core.footsteps.Footstep`); ``sole``: the
    :class:`wpg_core.model.SoleRectangle`. Ids ``len(footsteps) .. previous_count - 1`` are
    deleted."""
    stamp = time_from_ns(stamp_ns)
    out = []
    for n, f in enumerate(footsteps):
        rgba = SIDE_COLORS[f.side]
        corners_local = sole.corners(f.side)
        c, s = np.cos(f.theta), np.sin(f.theta)
        rot = np.array([[c, -s], [s, c]])
        corners = corners_local @ rot.T + np.array([f.x, f.y])
        center_local = 0.5 * (corners_local.min(axis=0) + corners_local.max(axis=0))
        center = rot @ center_local + np.array([f.x, f.y])
        box = _marker("footsteps", n, Marker.CUBE, stamp, frame_id, (*rgba[:3], FILL_ALPHA))
        box.pose.position = _point((center[0], center[1], 0.5 * SOLE_THICKNESS))
        box.pose.orientation = yaw_quaternion(float(f.theta))
        box.scale.x = float(sole.front + sole.back)
        box.scale.y = float(sole.inner + sole.outer)
        box.scale.z = SOLE_THICKNESS
        out.append(box)
        out.append(
            _closed_strip("footstep_outlines", n, corners, SOLE_THICKNESS, stamp, frame_id, rgba)
        )
    for n in range(len(footsteps), previous_count):
        out += [delete_marker("footsteps", n, stamp), delete_marker("footstep_outlines", n, stamp)]
    return out


def landmark_marker(landmark, stamp_ns: int = 0, frame_id: str = FRAME_WORLD, diameter=0.06):
    """The landmark as a sphere."""
    m = _marker("landmark", 0, Marker.SPHERE, time_from_ns(stamp_ns), frame_id, LANDMARK_COLOR)
    m.pose.position = _point(landmark)
    m.scale.x = m.scale.y = m.scale.z = float(diameter)
    return m


def plan_markers(
    footsteps: Sequence = (),
    sole=None,
    landmark=None,
    obstacles: Iterable[Mapping] = (),
    stamp_ns: int = 0,
    frame_id: str = FRAME_WORLD,
    previous_count: int = 0,
) -> MarkerArray:
    """The plan's markers: footsteps (needs ``sole``), the landmark, the obstacles (the
    contract's obstacle-file form, ``[{circle: …} | {polygon: …}]``)."""
    out = MarkerArray()
    if len(footsteps) or previous_count:
        if sole is None:
            raise ValueError("footstep markers need the sole rectangle")
        out.markers += footstep_markers(footsteps, sole, stamp_ns, frame_id, previous_count)
    if landmark is not None:
        out.markers.append(landmark_marker(landmark, stamp_ns, frame_id))
    obstacles = list(obstacles)
    if obstacles:
        got = obstacle_markers(obstacles, time_from_ns(stamp_ns), frame_id)
        for m in got.markers:
            if m.action != Marker.DELETEALL:
                m.color = _color((m.color.r, m.color.g, m.color.b, m.color.a))
                out.markers.append(m)
    return out


def point_marker(ns: str, p, stamp_ns: int = 0, frame_id: str = FRAME_WORLD) -> Marker:
    """A sphere of :data:`POINT_STYLES` ``ns`` at ``p`` ((2,) on the floor, or (3,))."""
    rgba, d = POINT_STYLES[ns]
    m = _marker(ns, 0, Marker.SPHERE, time_from_ns(stamp_ns), frame_id, rgba)
    m.pose.position = _point(p)
    m.scale.x = m.scale.y = m.scale.z = d
    return m


def support_polygon_marker(polygon, stamp_ns: int = 0, frame_id: str = FRAME_WORLD) -> Marker:
    """The support polygon ((M, 2) in ``world``) as a closed line on the floor."""
    return _closed_strip(
        "support_polygon", 0, polygon, 0.003, time_from_ns(stamp_ns), frame_id, SUPPORT_COLOR
    )


def gaze_marker(head, target, stamp_ns: int = 0, frame_id: str = FRAME_WORLD) -> Marker:
    """The gaze ray: an arrow from the head frame's origin ``head`` (3,) to ``target`` (3,)."""
    m = _marker("gaze", 0, Marker.ARROW, time_from_ns(stamp_ns), frame_id, GAZE_COLOR)
    m.points = [_point(head), _point(target)]
    m.scale.x, m.scale.y, m.scale.z = 0.006, 0.015, 0.03  # shaft and head diameters, head length
    return m


def sample_markers(
    stamp_ns: int,
    points: Mapping[str, object] | None = None,
    support_polygon=None,
    head=None,
    landmark=None,
    frame_id: str = FRAME_WORLD,
) -> MarkerArray:
    """One sample's markers: ``points`` {namespace of :data:`POINT_STYLES`: (2,) or (3,)}
    (non-finite points are skipped), the support polygon, the gaze ray (``head`` and
    ``landmark``)."""
    out = MarkerArray()
    for ns, p in (points or {}).items():
        if p is not None and np.all(np.isfinite(np.asarray(p, dtype=float))):
            out.markers.append(point_marker(ns, p, stamp_ns, frame_id))
    if support_polygon is not None and len(support_polygon):
        out.markers.append(support_polygon_marker(support_polygon, stamp_ns, frame_id))
    if head is not None and landmark is not None:
        out.markers.append(gaze_marker(head, landmark, stamp_ns, frame_id))
    return out
