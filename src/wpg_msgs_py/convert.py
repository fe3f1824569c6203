"""numpy / pinocchio <-> message conversions for the wpg topics.

Times: a ``stamp`` argument is a ``builtin_interfaces/Time``, an ``rclpy.time.Time`` or a number
of **seconds** (float or int); use :func:`time_from_ns` for integer nanoseconds.

Every function checks its input and raises ``ValueError`` naming the bad field
(e.g. ``JointState.position[3] (RKneePitch) is nan``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped, Pose, PoseArray, PoseStamped, Quaternion
from sensor_msgs.msg import JointState

from wpg_core.joints import JOINT_NAMES

from . import cdr
from .topics import FRAME_WORLD

#: what a ``raw=True`` subscription hands its callback (``isinstance`` form of cdr.Buffer)
RAW = (bytes, bytearray, memoryview)


_NS = 1_000_000_000


# --------------------------------------------------------------------------- time


def time_from_ns(ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds (nanosec always in [0, 1e9))."""
    sec, nsec = divmod(int(ns), _NS)
    if not -(2**31) <= sec < 2**31:
        raise ValueError(f"time {ns} ns does not fit builtin_interfaces/Time.sec (int32)")
    return Time(sec=sec, nanosec=nsec)


def time_from_sec(t: float) -> Time:
    """builtin_interfaces/Time from seconds, rounded to the nanosecond."""
    t = float(t)
    if not math.isfinite(t):
        raise ValueError(f"time must be finite, got {t}")
    return time_from_ns(round(t * _NS))


def time_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def to_time(stamp) -> Time:
    """Accept Time, rclpy.time.Time or seconds; return a builtin_interfaces/Time."""
    if isinstance(stamp, Time):
        return stamp
    if hasattr(stamp, "nanoseconds") and hasattr(stamp, "to_msg"):  # rclpy.time.Time
        return stamp.to_msg()
    if isinstance(stamp, (int, float, np.floating, np.integer)) and not isinstance(stamp, bool):
        return time_from_sec(float(stamp))
    raise TypeError(
        f"stamp must be builtin_interfaces/Time, rclpy Time or seconds, got {type(stamp).__name__}"
    )


# --------------------------------------------------------------------------- checks


def _finite_vector(values, n: int | None, what: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be numbers, got {values!r}") from None
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        want = f"{n} numbers" if n is not None else "a flat list of numbers"
        raise ValueError(f"{what} must be {want}, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{what}[{i}] is {arr[i]} (must be finite)")
    return arr


# --------------------------------------------------------------------------- points


def point_stamped(p, stamp=0.0, frame_id: str = FRAME_WORLD) -> PointStamped:
    """PointStamped from a (3,) array."""
    x, y, z = _finite_vector(p, 3, "point")
    msg = PointStamped()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = frame_id
    msg.point = Point(x=float(x), y=float(y), z=float(z))
    return msg


def point_stamped_cdr(p, stamp_ns: int, frame_id: str = FRAME_WORLD) -> bytes:
    """:func:`point_stamped` serialized (CDR bytes for ``Publisher.publish``, wpg_msgs_py.cdr)."""
    return cdr.point_stamped(stamp_ns, frame_id, _finite_vector(p, 3, "point"))


def point_from_msg(msg: PointStamped | Point) -> np.ndarray:
    """(3,) array of a PointStamped or Point (checked finite)."""
    p = msg.point if isinstance(msg, PointStamped) else msg
    return _finite_vector([p.x, p.y, p.z], 3, "point")


# --------------------------------------------------------------------------- poses


def yaw_quaternion(theta: float) -> Quaternion:
    """Quaternion of a rotation ``theta`` (rad) about z."""
    h = 0.5 * float(theta)
    return Quaternion(x=0.0, y=0.0, z=math.sin(h), w=math.cos(h))


def quaternion_yaw(q: Quaternion) -> float:
    """Yaw (rad, in (-pi, pi]) of a quaternion: the heading of its x axis in the xy plane."""
    _finite_vector([q.x, q.y, q.z, q.w], 4, "orientation")
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if norm < 1e-9:
        raise ValueError("orientation is a zero quaternion")
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_from_xytheta(x: float, y: float, theta: float, z: float = 0.0) -> Pose:
    x, y, theta, z = _finite_vector([x, y, theta, z], 4, "pose (x, y, theta, z)")
    return Pose(
        position=Point(x=float(x), y=float(y), z=float(z)), orientation=yaw_quaternion(theta)
    )


def xytheta_from_pose(pose: Pose | PoseStamped) -> np.ndarray:
    """(x, y, theta) of a Pose or PoseStamped."""
    p = pose.pose if isinstance(pose, PoseStamped) else pose
    x, y = _finite_vector([p.position.x, p.position.y], 2, "position")
    return np.array([x, y, quaternion_yaw(p.orientation)])


def pose_stamped_from_xytheta(
    x: float, y: float, theta: float, stamp=0.0, frame_id: str = FRAME_WORLD, z: float = 0.0
) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = frame_id
    msg.pose = pose_from_xytheta(x, y, theta, z)
    return msg


def pose_from_se3(M) -> Pose:
    """Pose of a ``pinocchio.SE3``."""
    import pinocchio as pin

    t = _finite_vector(M.translation, 3, "SE3.translation")
    R = np.asarray(M.rotation, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError("SE3.rotation must be a finite 3x3 matrix")
    q = pin.Quaternion(R)
    q.normalize()
    return Pose(
        position=Point(x=float(t[0]), y=float(t[1]), z=float(t[2])),
        orientation=Quaternion(x=float(q.x), y=float(q.y), z=float(q.z), w=float(q.w)),
    )


def se3_from_pose(pose: Pose | PoseStamped):
    """``pinocchio.SE3`` of a Pose or PoseStamped (the quaternion is normalised)."""
    import pinocchio as pin

    p = pose.pose if isinstance(pose, PoseStamped) else pose
    t = _finite_vector([p.position.x, p.position.y, p.position.z], 3, "position")
    o = p.orientation
    qv = _finite_vector([o.x, o.y, o.z, o.w], 4, "orientation")
    n = np.linalg.norm(qv)
    if n < 1e-9:
        raise ValueError("orientation is a zero quaternion")
    qv = qv / n
    q = pin.Quaternion(qv[3], qv[0], qv[1], qv[2])  # (w, x, y, z)
    return pin.SE3(q.matrix(), t)


def pose_stamped_from_se3(M, stamp=0.0, frame_id: str = FRAME_WORLD) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = frame_id
    msg.pose = pose_from_se3(M)
    return msg


def pose_array_from_soles(
    soles: Iterable[Sequence[float]], stamp=0.0, frame_id: str = FRAME_WORLD
) -> PoseArray:
    """PoseArray of sole poses given as (x, y, theta) rows (z = 0, on the floor)."""
    msg = PoseArray()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = frame_id
    poses = []
    for i, row in enumerate(soles):
        x, y, th = _finite_vector(row, 3, f"soles[{i}] (x, y, theta)")
        poses.append(pose_from_xytheta(x, y, th))
    msg.poses = poses
    return msg


def soles_from_pose_array(msg: PoseArray) -> np.ndarray:
    """(n, 3) array of (x, y, theta) rows of a PoseArray."""
    out = np.zeros((len(msg.poses), 3))
    for i, p in enumerate(msg.poses):
        try:
            out[i] = xytheta_from_pose(p)
        except ValueError as exc:
            raise ValueError(f"PoseArray.poses[{i}]: {exc}") from None
    return out


# --------------------------------------------------------------------------- joints


def joint_state(
    positions, stamp=0.0, names: Sequence[str] = JOINT_NAMES, velocities=None, frame_id: str = ""
) -> JointState:
    """JointState from positions in ``names`` order (default: the contract's 22 joints)."""
    names = tuple(names)
    pos = _finite_vector(positions, len(names), "JointState.position")
    msg = JointState()
    msg.header.stamp = to_time(stamp)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = pos.tolist()
    if velocities is not None:
        msg.velocity = _finite_vector(velocities, len(names), "JointState.velocity").tolist()
    return msg


def joint_state_cdr(
    positions,
    stamp_ns: int,
    names: Sequence[str] = JOINT_NAMES,
    velocities=None,
    frame_id: str = "",
) -> bytes:
    """:func:`joint_state` serialized (CDR bytes for ``Publisher.publish``, wpg_msgs_py.cdr)."""
    names = tuple(names)
    pos = _finite_vector(positions, len(names), "JointState.position")
    vel = (
        () if velocities is None else _finite_vector(velocities, len(names), "JointState.velocity")
    )
    return cdr.joint_state(stamp_ns, names, pos, vel, (), frame_id)


def joint_positions(msg: JointState | bytes, names: Sequence[str] = JOINT_NAMES) -> np.ndarray:
    """Positions of ``msg`` (a JointState or its CDR bytes) reordered into ``names`` order
    (default: the contract's order).

    Every name in ``names`` must be present exactly once, no other name may appear, the
    position array must be as long as the name array, and every position must be finite.
    """
    if isinstance(msg, RAW):
        _stamp, _frame, got, pos, _v, _e = cdr.joint_state_from(msg, tuple(names))
    else:
        got, pos = list(msg.name), np.asarray(msg.position, dtype=float)
    names = tuple(names)
    if tuple(got) == names and len(pos) == len(names):  # the usual case: our own order
        bad = np.flatnonzero(~np.isfinite(pos))
        if bad.size:
            k = int(bad[0])
            raise ValueError(f"JointState.position[{k}] ({names[k]}) is {pos[k]} (must be finite)")
        return np.array(pos, dtype=float)
    index = {n: i for i, n in enumerate(names)}
    if len(pos) != len(got):
        raise ValueError(f"JointState.position has {len(pos)} values for {len(got)} names")
    seen: dict[str, int] = {}
    for k, n in enumerate(got):
        if n not in index:
            raise ValueError(
                f"JointState.name[{k}] {n!r} is not a known joint "
                f"(expected the {len(names)} contract joints)"
            )
        if n in seen:
            raise ValueError(f"JointState.name[{k}] {n!r} is repeated (first at [{seen[n]}])")
        seen[n] = k
    missing = [n for n in names if n not in seen]
    if missing:
        raise ValueError(
            f"JointState.name is missing {len(missing)} joint(s): {', '.join(missing)}"
        )
    out = np.empty(len(names))
    for n, k in seen.items():
        v = pos[k]
        if not math.isfinite(v):
            raise ValueError(f"JointState.position[{k}] ({n}) is {v} (must be finite)")
        out[index[n]] = v
    return out


# --------------------------------------------------------------------------- velocity


def twist_msg(vx: float = 0.0, vy: float = 0.0, wz: float = 0.0):
    """geometry_msgs/Twist of a walk: linear.x forward, linear.y left, angular.z yaw rate."""
    from geometry_msgs.msg import Twist

    msg = Twist()
    msg.linear.x, msg.linear.y, msg.angular.z = float(vx), float(vy), float(wz)
    return msg


def twist_from_msg(msg) -> np.ndarray:
    """(v_x, v_y, ω_z) of a geometry_msgs/Twist (the mid-stance frame walks on the floor:
    linear.z and angular.x/y must be 0)."""
    v = _finite_vector(
        [msg.linear.x, msg.linear.y, msg.angular.z], 3, "Twist (linear.x, linear.y, angular.z)"
    )
    for name, value in (
        ("linear.z", msg.linear.z),
        ("angular.x", msg.angular.x),
        ("angular.y", msg.angular.y),
    ):
        if value != 0.0:
            raise ValueError(
                f"Twist.{name} = {value}: a walk on the floor has only "
                "linear.x, linear.y and angular.z"
            )
    return v


# --------------------------------------------------------------------------- obstacles
# /wpg/obstacles is a visualization_msgs/MarkerArray (RViz and Foxglove draw it as it is):
# a CYLINDER marker is a circle (pose.position = centre, scale.x = scale.y = diameter), a
# LINE_STRIP marker a convex polygon (points = vertices, x, y); DELETEALL clears the set.


def obstacle_markers(obstacles, stamp=0.0, frame_id: str = FRAME_WORLD, height: float = 0.3):
    """MarkerArray of obstacles in the contract's file form
    (``[{circle: {center: [x, y], radius: r}}, {polygon: [[x, y], ...]}]``)."""
    from visualization_msgs.msg import Marker, MarkerArray

    out = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    out.markers.append(clear)
    for i, item in enumerate(obstacles):
        m = Marker(ns="obstacles", id=i, action=Marker.ADD)
        m.header.stamp = to_time(stamp)
        m.header.frame_id = frame_id
        m.color.r, m.color.a = 0.8, 0.6
        m.pose.orientation.w = 1.0
        if "circle" in item:
            cx, cy = _finite_vector(item["circle"]["center"], 2, f"obstacle {i} center")
            r = float(item["circle"]["radius"])
            m.type = Marker.CYLINDER
            m.pose.position = Point(x=float(cx), y=float(cy), z=0.5 * height)
            m.scale.x = m.scale.y = 2.0 * r
            m.scale.z = height
        else:
            v = np.asarray(item["polygon"], dtype=float)
            m.type = Marker.LINE_STRIP
            m.scale.x = 0.01
            m.points = [
                Point(x=float(x), y=float(y))
                for x, y in _finite_vector(v.ravel(), None, f"obstacle {i} polygon").reshape(-1, 2)
            ]
            m.points.append(m.points[0])  # closed outline
        out.markers.append(m)
    return out


def obstacles_from_markers(msg) -> list[dict]:
    """The obstacles of a MarkerArray in the contract's file form (see :func:`obstacle_markers`).

    Markers are applied in order: DELETEALL clears, ADD of a CYLINDER or a LINE_STRIP
    adds or replaces (ns, id), DELETE removes (ns, id). Other marker types are refused.
    """
    from visualization_msgs.msg import Marker

    shapes: dict[tuple[str, int], dict] = {}
    for k, m in enumerate(msg.markers):
        where = f"MarkerArray.markers[{k}]"
        if m.header.frame_id not in ("", FRAME_WORLD):
            raise ValueError(f"{where}: frame_id {m.header.frame_id!r} is not 'world'")
        key = (m.ns, m.id)
        if m.action == Marker.DELETEALL:
            shapes.clear()
        elif m.action == Marker.DELETE:
            shapes.pop(key, None)
        elif m.type == Marker.CYLINDER:
            c = _finite_vector([m.pose.position.x, m.pose.position.y], 2, f"{where}.pose")
            d = _finite_vector([m.scale.x, m.scale.y], 2, f"{where}.scale")
            if not d[0] > 0.0 or abs(d[0] - d[1]) > 1e-9:
                raise ValueError(f"{where}: a circle needs scale.x = scale.y > 0, got {d.tolist()}")
            shapes[key] = {"circle": {"center": c.tolist(), "radius": 0.5 * float(d[0])}}
        elif m.type == Marker.LINE_STRIP:
            v = _finite_vector(
                [c for p in m.points for c in (p.x, p.y)], None, f"{where}.points"
            ).reshape(-1, 2)
            if len(v) > 3 and np.allclose(v[0], v[-1]):
                v = v[:-1]  # a closed outline repeats the first vertex
            shapes[key] = {"polygon": v.tolist()}
        else:
            raise ValueError(
                f"{where}: type {m.type} is not an obstacle "
                "(CYLINDER for a circle, LINE_STRIP for a polygon)"
            )
    return list(shapes.values())
