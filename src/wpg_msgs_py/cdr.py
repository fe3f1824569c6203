"""The per-tick stream messages in CDR, the ROS 2 wire format, written and read by hand.

rclpy turns a Python message into its C struct field by field, through the generated property
setters, and back on receipt: ~25–60 % of a wpg node's CPU per tick (bench/ros.py, cProfile).
The streams here are published as serialized bytes (``Publisher.publish(bytes)``) and taken
with ``raw=True``: the same bytes on the wire, so every other subscriber (RViz, Foxglove, the
recorder, rosbag2) sees ordinary messages.

Format (OMG XCDR1, "plain CDR", what rmw_fastrtps writes): a 4-byte encapsulation header
(``00 01 00 00`` little endian, ``00 00 00 00`` big endian), then the fields in order, each
primitive aligned to its size counted from the end of that header; a string is a uint32 length
including the terminating NUL, the bytes and the NUL; a sequence is a uint32 count then its
elements (an empty one has no alignment padding). Padding is written as zeros.
``test/msgs/test_cdr.py`` checks that rclpy's ``deserialize_message`` reads every writer's bytes
back into the message, that they equal ``serialize_message``'s outside its padding (which rclpy
leaves uninitialised, and its buffer may be longer than the message), and every reader against
``serialize_message``.

Types: builtin_interfaces/Time inside std_msgs/Header, geometry_msgs/PointStamped,
geometry_msgs/PoseStamped, geometry_msgs/PoseArray, sensor_msgs/JointState, rosgraph_msgs/Clock,
trajectory_msgs/MultiDOFJointTrajectory (the task stack: one point, no velocities).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

_NS = 1_000_000_000
_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")


class CdrError(ValueError):
    """Bytes that are not the expected message (one line)."""


# --------------------------------------------------------------------------- writing


class _Writer:
    __slots__ = ("b",)

    def __init__(self) -> None:
        self.b = bytearray(_LE)

    def pad(self, n: int) -> None:
        r = (len(self.b) - 4) % n
        if r:
            self.b += bytes(n - r)

    def u32(self, v: int) -> None:
        self.pad(4)
        self.b += _U32.pack(v)

    def time(self, ns: int) -> None:
        sec, nsec = divmod(int(ns), _NS)
        if not -(2**31) <= sec < 2**31:
            raise CdrError(f"time {ns} ns does not fit builtin_interfaces/Time.sec (int32)")
        self.pad(4)
        self.b += _TIME.pack(sec, nsec)

    def string(self, s: str) -> None:
        raw = s.encode("utf-8")
        self.u32(len(raw) + 1)
        self.b += raw
        self.b += b"\x00"

    def strings(self, names: Sequence[str]) -> None:
        self.pad(4)
        self.b += _strings_blob(tuple(names))

    def f64(self, values: np.ndarray) -> None:
        """Doubles in a row (a fixed-size struct: Point, Quaternion, Transform...)."""
        self.pad(8)
        self.b += np.ascontiguousarray(values, dtype="<f8").tobytes()

    def f64_seq(self, values) -> None:
        a = np.ascontiguousarray(values, dtype="<f8").ravel()
        self.u32(a.size)
        if a.size:  # an empty array has no alignment padding (Fast CDR)
            self.f64(a)

    def header(self, stamp_ns: int, frame_id: str) -> None:
        self.time(stamp_ns)
        self.string(frame_id)

    def bytes(self) -> bytes:
        return bytes(self.b)


@lru_cache(maxsize=64)
def _strings_blob(names: tuple[str, ...]) -> bytes:
    """A sequence<string> starting 4-aligned (alignment inside it is then the message's)."""
    w = _Writer()
    w.u32(len(names))
    for n in names:
        w.string(n)
    return bytes(w.b[4:])


def point_stamped(stamp_ns: int, frame_id: str, xyz) -> bytes:
    """geometry_msgs/PointStamped."""
    w = _Writer()
    w.header(stamp_ns, frame_id)
    w.f64(np.asarray(xyz, dtype=float).reshape(3))
    return w.bytes()


def pose_stamped(stamp_ns: int, frame_id: str, xyz, quat_xyzw) -> bytes:
    """geometry_msgs/PoseStamped: position (3,), orientation (x, y, z, w)."""
    w = _Writer()
    w.header(stamp_ns, frame_id)
    w.f64(np.concatenate([np.reshape(xyz, 3), np.reshape(quat_xyzw, 4)]))
    return w.bytes()


def pose_array(stamp_ns: int, frame_id: str, poses) -> bytes:
    """geometry_msgs/PoseArray: ``poses`` (n, 7) rows (x, y, z, qx, qy, qz, qw)."""
    rows = np.asarray(poses, dtype=float).reshape(-1, 7)
    w = _Writer()
    w.header(stamp_ns, frame_id)
    w.u32(len(rows))
    if len(rows):
        w.f64(rows)
    return w.bytes()


def joint_state(
    stamp_ns: int, names: Sequence[str], position, velocity=(), effort=(), frame_id: str = ""
) -> bytes:
    """sensor_msgs/JointState."""
    w = _Writer()
    w.header(stamp_ns, frame_id)
    w.strings(names)
    w.f64_seq(position)
    w.f64_seq(velocity)
    w.f64_seq(effort)
    return w.bytes()


def clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    w = _Writer()
    w.time(stamp_ns)
    return w.bytes()


def multi_dof_trajectory(
    stamp_ns: int, frame_id: str, joint_names: Sequence[str], transforms
) -> bytes:
    """trajectory_msgs/MultiDOFJointTrajectory of one point: ``transforms`` (n, 7) rows
    (tx, ty, tz, qx, qy, qz, qw), no velocities or accelerations, time_from_start 0."""
    t = np.asarray(transforms, dtype=float).reshape(-1, 7)
    w = _Writer()
    w.header(stamp_ns, frame_id)
    w.strings(joint_names)
    w.u32(1)  # points
    w.u32(len(t))  # transforms
    if len(t):
        w.f64(t)
    w.u32(0)  # velocities
    w.u32(0)  # accelerations
    w.time(0)  # time_from_start (builtin_interfaces/Duration: int32, uint32)
    return w.bytes()


# --------------------------------------------------------------------------- reading

_STRUCTS = {e: (struct.Struct(e + "I"), struct.Struct(e + "iI")) for e in "<>"}


#: what a ``raw=True`` subscription hands its callback
Buffer = bytes | bytearray | memoryview


class _Reader:
    __slots__ = ("d", "o", "e", "what", "_u32", "_time")

    def __init__(self, data: Buffer, what: str) -> None:
        self.d, self.what = data, what
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise CdrError(
                f"{what}: not a plain CDR message (encapsulation "
                f"{bytes(data[:4]).hex() or 'missing'})"
            )
        self.e = "<" if data[1] == 1 else ">"
        self._u32, self._time = _STRUCTS[self.e]
        self.o = 4

    def _need(self, n: int) -> None:
        if self.o + n > len(self.d):
            raise CdrError(f"{self.what}: truncated message ({len(self.d)} bytes)")

    def align(self, n: int) -> None:
        self.o += (-(self.o - 4)) % n

    def u32(self) -> int:
        self.o += (-self.o) % 4  # (4-alignment from the header's end = from 0)
        try:
            (v,) = self._u32.unpack_from(self.d, self.o)
        except struct.error:
            raise CdrError(f"{self.what}: truncated message ({len(self.d)} bytes)") from None
        self.o += 4
        return v

    def time(self) -> int:
        self.o += (-self.o) % 4
        try:
            sec, nsec = self._time.unpack_from(self.d, self.o)
        except struct.error:
            raise CdrError(f"{self.what}: truncated message ({len(self.d)} bytes)") from None
        self.o += 8
        return sec * _NS + nsec

    def string(self) -> str:
        n = self.u32()
        if n == 0:  # some writers send an empty string as length 0
            return ""
        self._need(n)
        s = bytes(self.d[self.o : self.o + n - 1]).decode("utf-8", "replace")
        self.o += n
        return s

    def strings(self, expect: tuple[str, ...] | None = None) -> list[str]:
        """A sequence<string>; ``expect``: names it usually is (compared as bytes, one step)."""
        if expect is not None and self.e == "<":
            self.o += (-self.o) % 4
            blob = _strings_blob(expect)
            if self.d[self.o : self.o + len(blob)] == blob:
                self.o += len(blob)
                return list(expect)
        return [self.string() for _ in range(self.count(1))]

    def count(self, min_size: int) -> int:
        n = self.u32()
        if n * min_size > len(self.d) - self.o:
            raise CdrError(f"{self.what}: sequence of {n} elements in a {len(self.d)}-byte message")
        return n

    def f64(self, n: int) -> np.ndarray:
        if n == 0:
            return np.zeros(0)
        self.align(8)
        self._need(8 * n)
        a = np.frombuffer(self.d, dtype=self.e + "f8", count=n, offset=self.o).astype(float)
        self.o += 8 * n
        return a

    def f64_seq(self) -> np.ndarray:
        return self.f64(self.count(8))

    def header(self) -> tuple[int, str]:
        return self.time(), self.string()


def header_of(data: Buffer) -> tuple[int, str]:
    """(stamp ns, frame_id) of any message starting with a std_msgs/Header."""
    return _Reader(data, "header").header()


def point_stamped_from(data: Buffer) -> tuple[int, str, np.ndarray]:
    """(stamp ns, frame_id, xyz (3,)) of a geometry_msgs/PointStamped."""
    r = _Reader(data, "PointStamped")
    stamp, frame = r.header()
    return stamp, frame, r.f64(3)


def pose_stamped_from(data: Buffer) -> tuple[int, str, np.ndarray]:
    """(stamp ns, frame_id, (x, y, z, qx, qy, qz, qw)) of a geometry_msgs/PoseStamped."""
    r = _Reader(data, "PoseStamped")
    stamp, frame = r.header()
    return stamp, frame, r.f64(7)


def pose_array_from(data: Buffer) -> tuple[int, str, np.ndarray]:
    """(stamp ns, frame_id, poses (n, 7): x, y, z, qx, qy, qz, qw) of a geometry_msgs/PoseArray."""
    r = _Reader(data, "PoseArray")
    stamp, frame = r.header()
    return stamp, frame, r.f64(7 * r.count(56)).reshape(-1, 7)


def joint_state_from(
    data: Buffer, expect_names: tuple[str, ...] | None = None
) -> tuple[int, str, list[str], np.ndarray, np.ndarray, np.ndarray]:
    """(stamp ns, frame_id, names, position, velocity, effort) of a sensor_msgs/JointState;
    ``expect_names``: the names it usually carries (then they are compared, not parsed)."""
    r = _Reader(data, "JointState")
    stamp, frame = r.header()
    names = r.strings(expect_names)
    return stamp, frame, names, r.f64_seq(), r.f64_seq(), r.f64_seq()


def multi_dof_trajectory_from(data: Buffer) -> tuple[int, str, list[str], list[np.ndarray]]:
    """(stamp ns, frame_id, joint_names, [transforms (n, 7) of each point]) of a
    trajectory_msgs/MultiDOFJointTrajectory (velocities, accelerations, times skipped)."""
    r = _Reader(data, "MultiDOFJointTrajectory")
    stamp, frame = r.header()
    names = r.strings()
    points = []
    for _ in range(r.count(12)):
        points.append(r.f64(7 * r.count(56)).reshape(-1, 7))
        for _twists in range(2):  # velocities, accelerations (Twist)
            r.f64(6 * r.count(48))
        r.time()  # time_from_start
    return stamp, frame, names, points
