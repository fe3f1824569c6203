"""tf2_msgs/msg/TFMessage (``/tf``, ``/tf_static``) in CDR, written and read by hand.

tf2_msgs has no wheel on PyPI, so there is no rclpy class to serialise: the bytes are written
here from its ROS 2 definition (``geometry_msgs/TransformStamped[] transforms``; the schema
text and type hash are :mod:`wpg_msgs_py.schemas`'s, ``schemas.msg_definition(TF_TYPE)``).
XCDR1 little endian as :mod:`wpg_msgs_py.cdr`: a uint32 count, then per transform the header
(int32 sec, uint32 nanosec, string frame_id), string child_frame_id and 7 float64 (translation
x y z, rotation x y z w), each primitive aligned to its size from the end of the 4-byte
encapsulation header. ``test/msgs/test_tf_markers.py`` decodes them with ``rosbags``.

    bag.write_raw(TF_TOPIC, tf_message(stamp_ns, tree.dynamic(q)), stamp_ns,
                  msg_type=TF_TYPE, qos=TF_QOS)
    bag.write_raw(TF_STATIC_TOPIC, tf_message(0, tree.static()), 0,
                  msg_type=TF_TYPE, qos=TF_STATIC_QOS)

Transforms are anything unpacking as ``(parent, child, translation (3,), rotation (x, y, z,
w))``: :class:`wpg_core.tf_tree.Transform`.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from functools import lru_cache

import numpy as np

from .cdr import Buffer, CdrError
from .qos import LATCHED, STREAM, deep

TF_TYPE = "tf2_msgs/msg/TFMessage"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"

#: tf2_ros's DynamicBroadcasterQoS: reliable, volatile, keep-last 100.
TF_QOS = deep(STREAM, 100)
#: tf2_ros's StaticBroadcasterQoS: reliable, transient local, keep-last 1 (latched).
TF_STATIC_QOS = LATCHED

_NS = 1_000_000_000
_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_SEVEN = struct.Struct("<7d")


@lru_cache(maxsize=256)
def _string(s: str) -> bytes:
    raw = s.encode("utf-8")
    return _U32.pack(len(raw) + 1) + raw + b"\x00"


def _pad(b: bytearray, n: int) -> None:
    r = (len(b) - 4) % n
    if r:
        b += bytes(n - r)


def tf_message(stamp_ns: int, transforms: Iterable) -> bytes:
    """CDR of a TFMessage: every transform stamped ``stamp_ns`` (ns), header.frame_id = its
    parent, child_frame_id = its child."""
    sec, nsec = divmod(int(stamp_ns), _NS)
    if not -(2**31) <= sec < 2**31:
        raise CdrError(f"time {stamp_ns} ns does not fit builtin_interfaces/Time.sec (int32)")
    stamp = _TIME.pack(sec, nsec)
    items = list(transforms)
    b = bytearray(_LE)
    b += _U32.pack(len(items))
    for parent, child, translation, rotation in items:
        _pad(b, 4)
        b += stamp
        b += _string(parent)
        _pad(b, 4)
        b += _string(child)
        _pad(b, 8)
        t = np.asarray(translation, dtype=float).reshape(3)
        r = np.asarray(rotation, dtype=float).reshape(4)
        b += _SEVEN.pack(t[0], t[1], t[2], r[0], r[1], r[2], r[3])
    return bytes(b)


def tf_message_from(data: Buffer) -> list[tuple[int, str, str, np.ndarray, np.ndarray]]:
    """The transforms of TFMessage CDR bytes: ``(stamp_ns, parent, child, translation (3,),
    rotation (x, y, z, w))`` each (either endianness)."""
    buf = memoryview(data).cast("B")
    if len(buf) < 8 or buf[0] != 0 or buf[1] not in (0, 1):
        raise CdrError("not a CDR message (bad encapsulation header)")
    e = "<" if buf[1] == 1 else ">"
    u32, time, seven = struct.Struct(e + "I"), struct.Struct(e + "iI"), struct.Struct(e + "7d")
    pos = 4

    def align(n: int) -> None:
        nonlocal pos
        pos += (-(pos - 4)) % n

    def take(s: struct.Struct) -> tuple:
        nonlocal pos
        if pos + s.size > len(buf):
            raise CdrError("TFMessage: truncated")
        v = s.unpack_from(buf, pos)
        pos += s.size
        return v

    def string() -> str:
        nonlocal pos
        align(4)
        (n,) = take(u32)
        if n < 1 or pos + n > len(buf) or buf[pos + n - 1] != 0:
            raise CdrError("TFMessage: bad string")
        s = bytes(buf[pos : pos + n - 1]).decode("utf-8")
        pos += n
        return s

    align(4)
    (count,) = take(u32)
    out = []
    for _ in range(count):
        align(4)
        sec, nsec = take(time)
        parent = string()
        child = string()
        align(8)
        v = np.array(take(seven))
        out.append((sec * _NS + nsec, parent, child, v[:3], v[3:]))
    return out
