"""MCAP files in the ROS 2 profile, written and read without rosbag2.

What :class:`McapRosWriter` writes is what ``ros2 bag record -s mcap`` writes (Jazzy,
``rosbag2_storage_mcap``):

* header profile ``ros2``;
* one Schema per type: name ``pkg/msg/Type``, encoding ``ros2msg``, data = the concatenated
  ``.msg`` text (:mod:`wpg_msgs_py.schemas`);
* one Channel per topic: message encoding ``cdr``, metadata ``offered_qos_profiles`` (the
  rosbag2 YAML of the topic's QoS, :mod:`wpg_msgs_py.qos`) and ``topic_type_hash`` (RIHS01);
* Messages: CDR bytes from ``rclpy.serialization.serialize_message`` (trimmed to the exact
  CDR length, see :func:`serialize`), logTime = the given
  stamp (offline: the sample time; recorder: the receive time), publishTime = the same unless
  given;
* a Metadata record ``rosbag2`` with ``serialized_metadata`` (the bag's metadata, version 9),
  which rosbag2 needs to decode the string QoS enums.

The file is written to ``<path>.tmp`` and renamed to ``path`` by :meth:`McapRosWriter.close`,
so no half-written file survives an error (used as a context manager, an exception aborts).
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Iterable, Iterator
from pathlib import Path

import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message

from wpg_msgs_py import qos as wqos
from wpg_msgs_py import schemas
from wpg_msgs_py.topics import BY_NAME, type_name

LIBRARY = "wpg mcap_io (python mcap)"
ROSBAG2_METADATA_VERSION = 9
ROS_DISTRO = "jazzy"

_COMPRESSION = {
    "none": CompressionType.NONE,
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
}


# --------------------------------------------------------------------------- CDR length
#
# rclpy.serialization.serialize_message returns the buffer rmw_fastrtps sized with its
# *estimated* CDR size: for types with sequences of primitives (JointState) that is up to 8
# bytes longer than the message, the tail uninitialised. rclpy/Fast DDS ignore the tail, but
# strict readers (rosbags: "CDR message size mismatch") reject it, and rosbag2 never records
# it (it stores wire payloads). So the writer trims each buffer to the exact CDR length
# computed below (XCDR1 little endian: alignment to the primitive size, counted from the end
# of the 4-byte encapsulation header; strings are uint32 length + bytes + NUL).

_PRIM_SIZE = {
    "boolean": 1,
    "octet": 1,
    "char": 1,
    "uint8": 1,
    "int8": 1,
    "uint16": 2,
    "int16": 2,
    "uint32": 4,
    "int32": 4,
    "float": 4,
    "uint64": 8,
    "int64": 8,
    "double": 8,
}
_SEQ_RE = re.compile(r"^sequence<(.+?)(?:, ?\d+)?>$")
_ARR_RE = re.compile(r"^(.+)\[(\d+)\]$")


def _prim_end(size: int):
    mask = ~(size - 1)
    return lambda pos, n: ((pos + size - 1) & mask) + size * n if n else pos


@functools.cache
def _sizer(cls):
    """A function (msg, pos) -> end position of ``msg`` serialised from body offset ``pos``."""
    steps = []
    fixed = True
    for field, t in cls._fields_and_field_types.items():
        m_seq, m_arr = _SEQ_RE.match(t), _ARR_RE.match(t)
        elem = m_seq.group(1) if m_seq else m_arr.group(1) if m_arr else t
        count = int(m_arr.group(2)) if m_arr else 1
        if m_seq:
            fixed = False
        if elem in _PRIM_SIZE:
            kind, arg = "p", _prim_end(_PRIM_SIZE[elem])
        elif elem == "string" or elem.startswith("string<="):
            kind, arg = "s", None
            fixed = False
        elif "/" in elem:
            sub = schemas.msg_class(elem.replace("/", "/msg/", 1) if elem.count("/") == 1 else elem)
            kind, arg = "m", _sizer(sub)
            fixed = fixed and getattr(arg, "fixed", False)
        else:
            raise McapError(f"cannot size CDR field {cls.__name__}.{field} of type {t!r}")
        steps.append((field, bool(m_seq), count, kind, arg))

    def size(msg, pos: int) -> int:
        for field, is_seq, count, kind, arg in steps:
            v = getattr(msg, field)
            if is_seq:
                pos = ((pos + 3) & ~3) + 4
                count = len(v)
            elif count == 1:
                v = (v,)
            if kind == "p":
                pos = arg(pos, count)
            elif kind == "s":
                for x in v:
                    pos = ((pos + 3) & -4) + 5 + (len(x) if x.isascii() else len(x.encode()))
            else:
                for x in v:
                    pos = arg(x, pos)
        return pos

    if fixed:  # no strings or sequences: the size only depends on the start offset mod 8
        proto = cls()
        table = [size(proto, r) - r for r in range(8)]

        def fixed_size(msg, pos: int) -> int:
            return pos + table[pos & 7]

        fixed_size.fixed = True
        return fixed_size
    size.fixed = False
    return size


def cdr_length(msg) -> int:
    """Exact length in bytes of ``msg`` in CDR (encapsulation header included)."""
    return 4 + _sizer(type(msg))(msg, 0)


def serialize(msg) -> bytes:
    """``rclpy.serialization.serialize_message`` trimmed to the exact CDR length."""
    data = serialize_message(msg)
    n = cdr_length(msg)
    if n > len(data):  # never seen; keep rclpy's bytes rather than cut a message
        return data
    return data[:n] if n < len(data) else data


class McapError(RuntimeError):
    """A topic/type mismatch or a misuse of the writer."""


class _Channel:
    __slots__ = ("id", "topic", "type_name", "qos", "count", "type_hash")

    def __init__(self, cid: int, topic: str, tname: str, qos: QoSProfile, thash: str):
        self.id, self.topic, self.type_name, self.qos = cid, topic, tname, qos
        self.type_hash = thash
        self.count = 0


class McapRosWriter:
    """Write ROS 2 messages to an MCAP file readable by rosbag2, Foxglove and ``rosbags``.

    >>> with McapRosWriter("run.mcap") as w:
    ...     w.write("/wpg/zmp/reference", point_stamped([0, 0.05, 0], 0.0), 0)

    Topics of the contract (``wpg_msgs_py.topics``) are registered on first use with their
    type and QoS; other topics take the message's type and ``qos`` (default: rclpy's default
    profile), or call :meth:`add_topic` first.
    """

    def __init__(
        self, path: str | os.PathLike, *, compression: str = "none", chunk_size: int = 1024 * 1024
    ):
        if compression not in _COMPRESSION:
            raise ValueError(
                f"compression must be one of {sorted(_COMPRESSION)}, got {compression!r}"
            )
        self.path = Path(path)
        self.tmp_path = self.path.with_name(self.path.name + ".tmp")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.tmp_path, "wb")
        self._writer = Writer(
            self._file, chunk_size=chunk_size, compression=_COMPRESSION[compression]
        )
        self._writer.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, _Channel] = {}
        self._t_min: int | None = None
        self._t_max = 0
        self._count = 0
        self._closed = False

    # ------------------------------------------------------------------ registration

    def add_topic(self, topic: str, msg_type, qos: QoSProfile | None = None) -> None:
        """Register ``topic`` with ``msg_type`` (class, instance or ``pkg/msg/Type``) and QoS."""
        self._check_open()
        tname = msg_type if isinstance(msg_type, str) else type_name(msg_type)
        known = BY_NAME.get(topic)
        if known is not None and known.type_name != tname:
            raise McapError(f"topic {topic} carries {known.type_name}, not {tname}")
        if qos is None:
            qos = known.qos if known is not None else QoSProfile(depth=10)
        existing = self._channels.get(topic)
        if existing is not None:
            if existing.type_name != tname:
                raise McapError(
                    f"topic {topic} already registered as {existing.type_name}, "
                    f"cannot write {tname}"
                )
            return
        sid = self._schemas.get(tname)
        if sid is None:
            sid = self._writer.register_schema(
                name=tname, encoding="ros2msg", data=schemas.msg_definition(tname).encode("utf-8")
            )
            self._schemas[tname] = sid
        thash = schemas.type_hash(tname)
        meta = {
            "offered_qos_profiles": wqos.offered_qos_profiles_yaml(qos),
            "topic_type_hash": thash,
        }
        cid = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=sid, metadata=meta
        )
        self._channels[topic] = _Channel(cid, topic, tname, qos, thash)

    # ------------------------------------------------------------------ writing

    def write(self, topic: str, msg, stamp_ns: int, publish_time_ns: int | None = None) -> None:
        """Serialise the rclpy message ``msg``, write it on ``topic`` at log time ``stamp_ns``."""
        ch = self._channels.get(topic)
        if ch is None:
            self.add_topic(topic, type(msg))
            ch = self._channels[topic]
        self._add(ch, serialize(msg), stamp_ns, publish_time_ns)

    def write_raw(
        self,
        topic: str,
        data: bytes,
        stamp_ns: int,
        publish_time_ns: int | None = None,
        msg_type=None,
        qos: QoSProfile | None = None,
    ) -> None:
        """Write already-serialised CDR ``data`` (e.g. from a ``raw=True`` subscription).

        Unknown (non-contract) topics need ``msg_type`` on their first write.
        """
        ch = self._channels.get(topic)
        if ch is None:
            if msg_type is None:
                known = BY_NAME.get(topic)
                if known is None:
                    raise McapError(f"write_raw on unregistered topic {topic}: pass msg_type")
                msg_type = known.type
            self.add_topic(topic, msg_type, qos)
            ch = self._channels[topic]
        self._add(ch, bytes(data), stamp_ns, publish_time_ns)

    def _add(self, ch: _Channel, data: bytes, stamp_ns: int, publish_ns: int | None) -> None:
        if self._closed:
            raise McapError(f"{self.path}: writer already closed")
        t = int(stamp_ns)
        if t < 0:
            raise McapError(f"log time must be >= 0 ns, got {t} on {ch.topic}")
        self._writer.add_message(
            ch.id, t, data, t if publish_ns is None else int(publish_ns), ch.count
        )
        ch.count += 1
        self._count += 1
        if t > self._t_max:
            self._t_max = t
        if self._t_min is None or t < self._t_min:
            self._t_min = t

    # ------------------------------------------------------------------ finishing

    def _check_open(self) -> None:
        if self._closed:
            raise McapError(f"{self.path}: writer already closed")

    @property
    def message_count(self) -> int:
        return self._count

    def rosbag2_metadata(self) -> dict:
        """The bag metadata (rosbag2 ``BagMetadata``, version 9) of what was written so far."""
        start = self._t_min or 0
        duration = max(0, self._t_max - start)
        return {
            "version": ROSBAG2_METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self._count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": ch.topic,
                        "type": ch.type_name,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": [wqos.qos_to_dict(ch.qos)],
                        "type_description_hash": ch.type_hash,
                    },
                    "message_count": ch.count,
                }
                for ch in self._channels.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.path.name],
            "files": [
                {
                    "path": self.path.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": self._count,
                }
            ],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }

    def close(self) -> Path:
        """Write the metadata and summary, then atomically rename ``<path>.tmp`` to ``path``."""
        if self._closed:
            return self.path
        try:
            meta = yaml.safe_dump(
                self.rosbag2_metadata(), sort_keys=False, default_flow_style=False
            ).strip()
            self._writer.add_metadata("rosbag2", {"serialized_metadata": meta})
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            os.replace(self.tmp_path, self.path)
        except BaseException:
            self.abort()
            raise
        self._closed = True
        return self.path

    def abort(self) -> None:
        """Drop the file being written (nothing is left at ``path`` or ``<path>.tmp``)."""
        self._closed = True
        try:
            self._file.close()
        finally:
            try:
                self.tmp_path.unlink()
            except FileNotFoundError:
                pass

    def __enter__(self) -> McapRosWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def read_messages(
    path: str | os.PathLike,
    topics: Iterable[str] | None = None,
) -> Iterator[tuple[str, int, object]]:
    """Yield ``(topic, log_time_ns, message)`` in log-time order, messages as rclpy objects.

    The type of each channel comes from its schema name (``pkg/msg/Type``).
    """
    wanted = None if topics is None else list(topics)
    classes: dict[int, type] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(topics=wanted, log_time_order=True):
            cls = classes.get(channel.id)
            if cls is None:
                if schema is None:
                    raise McapError(f"{path}: channel {channel.topic} has no schema")
                if channel.message_encoding != "cdr":
                    raise McapError(
                        f"{path}: channel {channel.topic} is {channel.message_encoding!r}, not cdr"
                    )
                cls = classes[channel.id] = schemas.msg_class(schema.name)
            yield channel.topic, message.log_time, deserialize_message(message.data, cls)


def channel_info(path: str | os.PathLike) -> dict[str, dict]:
    """``{topic: {type, encoding, metadata, count}}`` of an MCAP file (from its summary)."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None:
        raise McapError(f"{path}: no summary section")
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = {}
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        out[ch.topic] = {
            "type": schema.name if schema else "",
            "encoding": ch.message_encoding,
            "schema_encoding": schema.encoding if schema else "",
            "metadata": dict(ch.metadata),
            "count": counts.get(cid, 0),
        }
    return out
