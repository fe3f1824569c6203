"""foxglove_bridge: the suite live in the Foxglove app, over the Foxglove WebSocket protocol.

A ``foxglove-sdk`` WebSocket server (``ws://HOST:PORT``, subprotocol ``foxglove.sdk.v1``: the SDK
refuses a client that offers only the older ``foxglove.websocket.v1``)
with one channel per topic, each ``cdr`` with its ros2msg schema (the text ``ros2 bag record``
stores, :func:`wpg_msgs_py.schemas.msg_definition`), so a Foxglove layout made for a
``run.mcap`` (``docs/foxglove/wpg_layout.json``) shows the live run alike:

* forwarded as received (the raw CDR bytes, nothing re-serialized): :data:`FORWARD`, the joint,
  base, ZMP and CoM streams and the latched plan, landmark and obstacles;
* computed here, as the recorder's :class:`~wpg_ros.recording.visual.LiveVisual` computes them
  for ``run.mcap``: ``/robot_description``, ``/tf_static``, ``/tf`` (``world`` -> ``base`` and
  every link from the joint command and base pose of one sample; ``base_measured``),
  ``/wpg/markers/plan`` and ``/wpg/markers``.

Streams are throttled per channel to ``max_rate_hz`` (wall clock; the last message of a channel
is sent when its period is up, later ones dropped until the next period), /tf to the same rate
at its input (the configuration of one sample in ``1 / max_rate_hz`` is turned into frames), so
the bridge takes little CPU from the 100 Hz chain (0.7 ms per tick in real time). Latched
channels are sent whenever a client subscribes to them.

Run: ``python -m wpg_ros.nodes.foxglove_bridge`` or ``wpg demo --foxglove [--foxglove-port N]``;
parameters
in ``params/nodes.yaml`` (``foxglove_bridge``).
"""

from __future__ import annotations

import threading
import time

from wpg_msgs_py import cdr, schemas
from wpg_msgs_py.pipeline import sample_index
from wpg_msgs_py.tf import TF_STATIC_TOPIC, TF_TYPE
from wpg_msgs_py.topics import BY_NAME, LATCHED, PLAN_MARKERS, ROBOT_DESCRIPTION, Topic
from wpg_ros.recording.visual import FEEDS, LiveVisual
from wpg_ros.runtime.node_base import WpgNode

#: topics forwarded as received
FORWARD = (
    "/joint_commands",
    "/joint_states",
    "/wpg/base_pose",
    "/wpg/base_pose/measured",
    "/wpg/zmp/reference",
    "/wpg/zmp/preview",
    "/wpg/zmp/real",
    "/wpg/zmp/measured",
    "/wpg/com/reference",
    "/wpg/com/corrected",
    "/wpg/footsteps",
    "/landmark",
    "/wpg/obstacles",
    "/diagnostics",
)
#: what is sent again to each new subscriber
LATCHED_TOPICS = frozenset(
    {ROBOT_DESCRIPTION.name, TF_STATIC_TOPIC, PLAN_MARKERS.name}
    | {name for name in FORWARD if BY_NAME[name].qos == LATCHED}
)
#: the /tf inputs: one sample of both is turned into frames per period
_CONFIGURATION = ("/joint_commands", "/wpg/base_pose")


class FoxgloveSink:
    """The channels of one Foxglove server: ``add_topic`` / ``write`` / ``write_raw`` as a
    :class:`~wpg_ros.recording.mcap_io.McapRosWriter` (what :class:`LiveVisual` writes to),
    with the per-channel throttle and the latched messages kept for new subscribers."""

    def __init__(self, context, min_period_s: float):
        self.context, self.min_period = context, float(min_period_s)
        self.channels: dict[str, object] = {}
        self.latched: dict[str, tuple[bytes, int]] = {}
        self.last_sent: dict[str, float] = {}
        self.sent: dict[str, int] = {}
        self.lock = threading.Lock()

    def add_topic(self, topic: str, msg_type, qos=None) -> None:
        import foxglove

        if topic in self.channels:
            return
        tname = msg_type if isinstance(msg_type, str) else BY_NAME[topic].type_name
        schema = foxglove.Schema(
            name=tname, encoding="ros2msg", data=schemas.msg_definition(tname).encode("utf-8")
        )
        self.channels[topic] = foxglove.Channel(
            topic, schema=schema, message_encoding="cdr", context=self.context
        )

    def write(self, topic: str, msg, log_time_ns: int) -> None:
        from rclpy.serialization import serialize_message

        self.write_raw(topic, serialize_message(msg), log_time_ns)

    def write_raw(self, topic: str, data: bytes, log_time_ns: int, throttle: bool = False) -> None:
        """Send ``data`` on ``topic`` (``throttle``: unless its channel sent less than one period
        ago). Log time: now (the wall clock), what the Foxglove app orders live data by."""
        now = time.monotonic()
        if topic in LATCHED_TOPICS:
            with self.lock:
                self.latched[topic] = (bytes(data), log_time_ns)
        elif throttle and now - self.last_sent.get(topic, -1e9) < self.min_period:
            return
        self.last_sent[topic] = now
        self.sent[topic] = self.sent.get(topic, 0) + 1
        self.channels[topic].log(bytes(data), log_time=time.time_ns())  # type: ignore[attr-defined]

    def resend_latched(self, topic: str) -> None:
        with self.lock:
            got = self.latched.get(topic)
        if got is not None and topic in self.channels:
            self.channels[topic].log(got[0], log_time=time.time_ns())  # type: ignore[attr-defined]


class _Listener:
    """foxglove ServerListener: a new subscriber to a latched channel gets its last message."""

    def __init__(self, node: FoxgloveBridge):
        self.node = node

    def on_subscribe(self, client, channel) -> None:
        if channel.topic in LATCHED_TOPICS:
            self.node.pending_latched.add(channel.topic)


class FoxgloveBridge(WpgNode):
    """The node (see the module docstring)."""

    NAME = "foxglove_bridge"

    def __init__(self, node_name: str | None = None, **kwargs):
        import foxglove

        super().__init__(node_name, hardware_id="foxglove", **kwargs)
        rate = float(self.params["max_rate_hz"])
        self.period = 1.0 / rate
        self.fox_context = foxglove.Context()
        self.sink = FoxgloveSink(self.fox_context, self.period)
        self.pending_latched: set[str] = set()
        for name in FORWARD:
            self.sink.add_topic(name, BY_NAME[name].type_name)
        self.sink.add_topic("/tf", TF_TYPE)
        self.visual = LiveVisual(self.sink, self.nao, self.t_ns)  # /robot_description, /tf_static
        self._configuration: dict[str, dict[int, bytes]] = {t: {} for t in _CONFIGURATION}
        self._last_tf = {"base": -1e9, "base_measured": -1e9}
        self.server = foxglove.start_server(
            name="wpg",
            host=str(self.params["host"]),
            port=int(self.params["port"]),
            server_listener=_Listener(self),
            context=self.fox_context,
        )
        for name in FORWARD:
            topic: Topic = BY_NAME[name]
            self.subscription(topic, self._callback(name), raw=True)
        # new subscribers' latched messages, from the executor's thread
        self.create_timer(0.1, self._resend)
        self.diagnostics.update(
            "OK", f"serving ws://{self.params['host']}:{self.server.port} at {rate:g} Hz"
        )
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{self.params['host']}:{self.server.port}"
        )

    @property
    def port(self) -> int:
        return int(self.server.port)

    def _callback(self, name: str):
        visual_feed = name in FEEDS

        def on_message(data: bytes) -> None:
            self.sink.write_raw(name, data, 0, throttle=True)
            if not visual_feed:
                return
            if name in _CONFIGURATION:
                self._configuration_in(name, data)
            elif name == "/wpg/base_pose/measured":
                if self._due("base_measured"):
                    self.visual.feed(name, data, 0)
            else:
                self.visual.feed(name, data, 0)

        return on_message

    def _due(self, key: str) -> bool:
        now = time.monotonic()
        if now - self._last_tf[key] < self.period:
            return False
        self._last_tf[key] = now
        return True

    def _configuration_in(self, name: str, data: bytes) -> None:
        """Keep the last few joint commands and base poses by sample; when both of a sample
        are in and /tf is due, turn them into frames (LiveVisual)."""
        k = sample_index(cdr.header_of(data)[0], self.t_ns)
        mine, other_name = self._configuration[name], _CONFIGURATION[1 - _CONFIGURATION.index(name)]
        other = self._configuration[other_name]
        mine[k] = data
        if len(mine) > 16:
            del mine[min(mine)]
        if k in other and self._due("base"):
            self.visual.feed(name, data, 0)
            self.visual.feed(other_name, other[k], 0)

    def _resend(self) -> None:
        while self.pending_latched:
            self.sink.resend_latched(self.pending_latched.pop())

    def close(self) -> None:
        self.server.stop()


def main(args: list[str] | None = None) -> int:
    return FoxgloveBridge.main(args)


if __name__ == "__main__":
    raise SystemExit(main())
