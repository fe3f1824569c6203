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
Before the rename, :meth:`McapRosWriter.close` reads the finished file back (:func:`check_file`)
and compares what it holds, channel by channel, with what the writer counted; a file that
differs stays ``<path>.tmp`` and close raises :class:`McapError`. A ``<path>.tmp`` left by a
killed writer becomes a valid file of its whole messages with :func:`recover`
(``wpg bag recover``).
"""

from __future__ import annotations

import dataclasses
import functools
import os
import re
import struct
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.exceptions import McapError as McapReadError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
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
    __slots__ = ("id", "topic", "type_name", "qos", "count", "type_hash", "qos_dicts")

    def __init__(
        self, cid: int, topic: str, tname: str, qos: QoSProfile | None, thash: str, qos_dicts=None
    ):
        self.id, self.topic, self.type_name, self.qos = cid, topic, tname, qos
        self.type_hash = thash
        self.qos_dicts = qos_dicts  # the rosbag2 QoS dicts when there is no QoSProfile (recover)
        self.count = 0

    def offered_qos(self) -> list[dict]:
        return [wqos.qos_to_dict(self.qos)] if self.qos is not None else list(self.qos_dicts or [])


class McapRosWriter:
    """Write ROS 2 messages to an MCAP file readable by rosbag2, Foxglove and ``rosbags``.

    >>> with McapRosWriter("run.mcap") as w:
    ...     w.write("/wpg/zmp/reference", point_stamped([0, 0.05, 0], 0.0), 0)

    Topics of the contract (``wpg_msgs_py.topics``) are registered on first use with their
    type and QoS; other topics take the message's type and ``qos`` (default: rclpy's default
    profile), or call :meth:`add_topic` first.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        compression: str = "none",
        chunk_size: int = 1024 * 1024,
        tmp_suffix: str = ".tmp",
    ):
        if compression not in _COMPRESSION:
            raise ValueError(
                f"compression must be one of {sorted(_COMPRESSION)}, got {compression!r}"
            )
        self.path = Path(path)
        self.tmp_path = self.path.with_name(self.path.name + tmp_suffix)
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

    def _register_raw(self, channel: Channel, schema: Schema) -> _Channel:
        """Register a channel read from another file as is (schema, metadata: recover)."""
        self._check_open()
        existing = self._channels.get(channel.topic)
        if existing is not None:
            return existing
        sid = self._schemas.get(schema.name)
        if sid is None:
            sid = self._writer.register_schema(
                name=schema.name, encoding=schema.encoding, data=schema.data
            )
            self._schemas[schema.name] = sid
        meta = dict(channel.metadata)
        try:
            qos_dicts = yaml.safe_load(meta.get("offered_qos_profiles", "[]")) or []
        except yaml.YAMLError:
            qos_dicts = []
        cid = self._writer.register_channel(
            topic=channel.topic,
            message_encoding=channel.message_encoding,
            schema_id=sid,
            metadata=meta,
        )
        ch = _Channel(
            cid, channel.topic, schema.name, None, meta.get("topic_type_hash", ""), qos_dicts
        )
        self._channels[channel.topic] = ch
        return ch

    # ------------------------------------------------------------------ writing

    def write(self, topic: str, msg, stamp_ns: int, publish_time_ns: int | None = None) -> None:
        """Serialise the rclpy message ``msg``, write it on ``topic`` at log time ``stamp_ns``."""
        ch = self._channels.get(topic)
        if ch is None:
            self.add_topic(topic, type(msg))
            ch = self._channels[topic]
        self._add(ch, serialize(msg), stamp_ns, publish_time_ns)

    def copy_message(self, schema: Schema, channel: Channel, message: Message) -> None:
        """Write a message read from another MCAP file with its channel as is (schema, QoS
        metadata, type hash): recover, and rewriting a bag (scripts/record_bags.py)."""
        ch = self._register_raw(channel, schema)
        self._add(ch, message.data, message.log_time, message.publish_time)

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
                        "offered_qos_profiles": ch.offered_qos(),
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

    def channel_counts(self) -> dict[str, int]:
        """``{topic: messages written}`` (every registered topic, zeros included)."""
        return {ch.topic: ch.count for ch in self._channels.values()}

    def close(self) -> Path:
        """Write the metadata and summary, check the file (:func:`check_file`: it must hold, per
        channel, exactly the messages written), then atomically rename ``<path>.tmp`` to
        ``path``. A file that fails the check stays ``<path>.tmp`` (:func:`recover`) and
        :class:`McapError` says what differs."""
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
        except BaseException:
            self.abort()
            raise
        self._closed = True
        check = check_file(self.tmp_path)
        problems = list(check.problems)
        expected = self.channel_counts()
        for topic in sorted(set(expected) | set(check.stored)):
            want, got = expected.get(topic, 0), check.stored.get(topic, 0)
            if want != got:
                problems.append(f"{topic}: wrote {want} messages, the file holds {got}")
        if problems:
            raise McapError(
                f"{self.tmp_path}: the recording does not hold what was written ("
                + "; ".join(problems[:5])
                + f"); left as {self.tmp_path.name} (wpg bag recover)"
            )
        os.replace(self.tmp_path, self.path)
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


# --------------------------------------------------------------------------- checking, recovery


@dataclass
class FileCheck:
    """What :func:`check_file` found: ``stored`` (read through the index, per topic),
    ``statistics`` (the summary's counts, per topic), ``sequential`` (read record by record),
    and ``problems`` (empty for a sound file)."""

    path: Path
    stored: dict[str, int] = dataclasses.field(default_factory=dict)
    statistics: dict[str, int] = dataclasses.field(default_factory=dict)
    sequential: dict[str, int] = dataclasses.field(default_factory=dict)
    problems: list[str] = dataclasses.field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def message_count(self) -> int:
        return sum(self.stored.values())


def check_file(path: str | os.PathLike) -> FileCheck:
    """Read an MCAP file twice, through its summary and index and record by record, and
    compare: the statistics, the messages the index reaches and the messages in the data
    section, per channel, must agree (a half-written record, a chunk missing from the index,
    statistics that count a message not stored all show here)."""
    out = FileCheck(Path(path))
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                out.problems.append("no summary section")
                return out
            if summary.statistics is None:
                out.problems.append("no statistics")
            topic_of = {cid: ch.topic for cid, ch in summary.channels.items()}
            for cid, n in (
                summary.statistics.channel_message_counts if summary.statistics else {}
            ).items():
                out.statistics[topic_of.get(cid, f"channel {cid}")] = n
            stored: Counter[str] = Counter()
            for _, channel, _ in reader.iter_messages(log_time_order=False):
                stored[channel.topic] += 1
            out.stored = dict(stored)
            if summary.statistics is not None and summary.statistics.message_count != sum(
                stored.values()
            ):
                out.problems.append(
                    f"statistics count {summary.statistics.message_count} messages, "
                    f"the index reaches {sum(stored.values())}"
                )
    except Exception as exc:
        out.problems.append(f"unreadable through its index ({type(exc).__name__}: {exc})")
        return out
    try:
        seq: Counter[str] = Counter()
        channels: dict[int, str] = {}
        with open(path, "rb") as f:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    seq[channels.get(record.channel_id, f"channel {record.channel_id}")] += 1
        out.sequential = dict(seq)
    except Exception as exc:
        out.problems.append(f"unreadable record by record ({type(exc).__name__}: {exc})")
        return out
    for topic in sorted(set(out.stored) | set(out.statistics) | set(out.sequential)):
        n_stat, n_idx = out.statistics.get(topic, 0), out.stored.get(topic, 0)
        n_seq = out.sequential.get(topic, 0)
        if not n_stat == n_idx == n_seq:
            out.problems.append(
                f"{topic}: statistics {n_stat}, index {n_idx}, data section {n_seq}"
            )
    return out


@dataclass
class Recovery:
    """What :func:`recover` kept: messages per topic, and why it stopped reading."""

    out: Path
    kept: dict[str, int]
    stopped: str  # '' when the input ended cleanly (a complete file)

    @property
    def message_count(self) -> int:
        return sum(self.kept.values())


def recover(src: str | os.PathLike, dst: str | os.PathLike) -> Recovery:
    """Rewrite the MCAP (or the ``.tmp`` of a killed writer) ``src`` as a valid ``dst``: read
    its records in order (as ``ros2 bag reindex`` does for rosbag2), stop at the first
    truncated or corrupt one, keep the schemas and channels (metadata, QoS) and every whole
    message, and write them with a fresh summary, index and ``rosbag2`` metadata. ``dst`` is
    then checked like any recording (:meth:`McapRosWriter.close`)."""
    schemas_by_id: dict[int, Schema] = {}
    # not <dst>.tmp: that is usually ``src`` itself (recover run.mcap.tmp into run.mcap)
    dst = Path(dst)
    if Path(src).resolve() in (dst.resolve(), (dst.parent / (dst.name + ".recovering")).resolve()):
        raise McapError(f"cannot recover {src} into {dst}: the same file")
    w = McapRosWriter(dst, tmp_suffix=".recovering")
    ids: dict[int, _Channel] = {}
    kept: Counter[str] = Counter()
    stopped = ""
    try:
        with open(src, "rb") as f:
            try:
                for record in StreamReader(f, validate_crcs=True).records:
                    if isinstance(record, Schema):
                        schemas_by_id[record.id] = record
                    elif isinstance(record, Channel):
                        schema = schemas_by_id.get(record.schema_id)
                        if schema is None:
                            raise McapError(f"channel {record.topic} before its schema")
                        ids[record.id] = w._register_raw(record, schema)
                    elif isinstance(record, Message):
                        ch = ids.get(record.channel_id)
                        if ch is None:
                            raise McapError(f"message on unknown channel {record.channel_id}")
                        w._add(ch, record.data, record.log_time, record.publish_time)
                        kept[ch.topic] += 1
            except (
                McapReadError,
                McapError,
                struct.error,
                ValueError,
                EOFError,
                IndexError,
            ) as exc:
                # a truncated (EndOfFile) or corrupt record: keep what came before it
                stopped = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        path = w.close()
    except BaseException:
        w.abort()
        raise
    return Recovery(path, dict(kept), stopped)


def read_messages(
    path: str | os.PathLike,
    topics: Iterable[str] | None = None,
) -> Iterator[tuple[str, int, object]]:
    """Yield ``(topic, log_time_ns, message)`` in log-time order, messages as rclpy objects.

    The type of each channel comes from its schema name (``pkg/msg/Type``). Without ``topics``,
    the channels of a type with no Python class here (``/tf``: tf2_msgs has no wheel; read
    those with :mod:`wpg_msgs_py.tf` or ``rosbags``) are passed over.
    """
    wanted = None if topics is None else list(topics)
    classes: dict[int, type | None] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(topics=wanted, log_time_order=True):
            if channel.id in classes and classes[channel.id] is None:
                continue  # no Python class (passed over, see above)
            cls = classes.get(channel.id)
            if cls is None:
                if schema is None:
                    raise McapError(f"{path}: channel {channel.topic} has no schema")
                if channel.message_encoding != "cdr":
                    raise McapError(
                        f"{path}: channel {channel.topic} is {channel.message_encoding!r}, not cdr"
                    )
                try:
                    cls = classes[channel.id] = schemas.msg_class(schema.name)
                except schemas.SchemaError:
                    if wanted is not None:
                        raise
                    classes[channel.id] = None
                    continue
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
