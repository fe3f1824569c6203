"""A container: several suite nodes in one process, on one executor, with an in-process bus.

``python -m wpg_ros.runtime.container --nodes nao_hal preview_controller ... [--params-json
'{"nao_hal": {"mode": "lockstep"}}'] [--no-bus] [--ros-args --params-file F]`` builds the
named nodes of :data:`wpg_ros.runtime.launch.NODES` in this process (one rclpy context, so one
DDS participant; ``enable_rosout=False``) and spins them all on one
:class:`ContainerExecutor`, as a ROS 2 component container does (``wpg demo
--single-process``; bench/ros.py ``--single-process`` measures it).

The in-process bus (:class:`InProcessBus`, what rclcpp's intra-process manager does for C++
nodes; rclpy has none): a message published by a node of the container on a topic that nodes
of the container subscribe is handed to their callbacks directly, as the same CDR bytes
(``raw=True`` subscriptions get them as they are; a message subscription gets its own
deserialized copy), without DDS. The publisher still publishes on DDS whenever a subscriber
outside the container is matched (the recorder, RViz, a probe), so the graph looks the same
from outside; a shallow transient-local topic (``/wpg/footsteps``) always, for a viewer that
subscribes later. (A per-sample pipeline stream is transient local with depth 1000: an outside
reader matched after a sample went out does not get it from the container.) Deliveries are
queued and run by the executor after the callback that published them (never nested inside
it), in publication order. Transient-local publishers keep their last
``depth`` messages for a local subscription made later, as DDS would. The reliable volatile
writers get a deep DDS history (:data:`DEEP_WRITER`): the container runs lock-step several
times faster than the process suite, and a recorder falling more than 10 samples behind lost
samples of the depth-10 streams.

On a topic that a node of the container publishes, its nodes' subscriptions take the
container's messages from the bus. Their DDS readers stay on the graph; the executor waits on
one (and its QoS events: nao_hal's ``matched`` callback, its one-commander check) only while a
publisher outside the container is matched with it (looked for every :data:`COLD_PERIOD_S`:
its matched publishers outnumber the container's own), and then takes that publisher's
messages, dropping the container's own that come back over DDS (the bytes it sent there,
:class:`_Echoes`). Topics that no container node publishes (the inputs: /goal_pose, /landmark,
/cmd_vel, ...) come over DDS as usual.

The executor (:class:`ContainerExecutor`): the bus's deliveries run for
:data:`DRAIN_BUDGET_S` at most between two looks at DDS and the timers, and the nodes'
services and QoS events are in one wait every :data:`COLD_PERIOD_S` only (a parameter service
answers within that; :attr:`LeanExecutor.cold_period`): of ~140 entities only the ~20 timers,
waited readers and guard conditions are in the other waits (~200 -> ~40 us a wait).

Per-node parameters are given as JSON (``--params-json``): ``--ros-args -p`` would set them
for every node of the process.
"""

from __future__ import annotations

import argparse
import collections
import gc
import importlib
import json
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription

from wpg_msgs_py.qos import deep
from wpg_ros.runtime.executor import LeanExecutor, StopSignals

_MESSAGE_ONLY = Subscription.CallbackType.MessageOnly
#: a transient-local publisher this shallow is a state topic: always published on DDS too
LATCHED_DEPTH = 10
#: the DDS history of the container's reliable volatile writers (see _deep_volatile)
DEEP_WRITER = 1000
#: ContainerExecutor: the services and QoS events of the nodes (~120 entities, ~150 us a wait)
#: are in one wait every COLD_PERIOD_S only; outside publishers are looked for as often
COLD_PERIOD_S = 0.1
#: ContainerExecutor: the bus's deliveries run for this long at most before DDS and the timers
#: get a look (lock-step's chain never ends on the bus); a wait costs ~40-200 us
DRAIN_BUDGET_S = 0.002


class _Echoes:
    """The CDR bytes the container sent on DDS on a topic, as one of its own readers of that
    topic will take them back (bounded by the reader's depth: older ones left its history)."""

    __slots__ = ("count", "order", "order_max")

    def __init__(self, depth: int) -> None:
        self.count: dict[bytes, int] = {}
        self.order: collections.deque = collections.deque()
        self.order_max = max(depth, 1)

    def add(self, data: bytes) -> None:
        if len(self.order) >= self.order_max:
            self._forget(self.order.popleft())
        self.order.append(data)
        self.count[data] = self.count.get(data, 0) + 1

    def take(self, data: bytes) -> bool:
        """True if ``data`` is one of ours (and it is counted off)."""
        if data not in self.count:
            return False
        self._forget(data)
        return True

    def _forget(self, data: bytes) -> None:
        n = self.count.get(data, 0) - 1
        if n > 0:
            self.count[data] = n
        else:
            self.count.pop(data, None)


class InProcessBus:
    """Topic -> the container's subscriptions; publications handed over as CDR bytes (see
    the module docstring). Thread-safe to publish into (the planner's search thread)."""

    def __init__(self) -> None:
        self.publishers: dict[str, list] = collections.defaultdict(list)
        self.subscriptions: dict[str, list] = collections.defaultdict(list)
        self._latched: dict[str, collections.deque] = {}
        self._queue: collections.deque = collections.deque()
        self._owner = threading.get_ident()  # the executor's thread
        self._wake: Callable[[], None] | None = None
        #: id(sub) -> what the container sent on DDS that this local reader will see again
        self._echoes: dict[int, _Echoes] = {}
        #: ids of the local subscriptions with a publisher outside the container: their DDS
        #: readers are waited on too (:meth:`refresh_outside`)
        self.open: set[int] = set()
        #: opened at the last look: their data waits until their QoS events (nao_hal's
        #: `matched`) have run, as a process's reader matched at discovery would have them
        self.fresh: set[int] = set()
        self.delivered = 0
        self.dds_published = 0
        self.outside_taken = 0

    # -- the nodes' entities (called by BusNode) ---------------------------------------------
    def add_publisher(self, pub) -> None:
        topic = pub.topic_name
        self.publishers[topic].append(pub)
        qos = pub.qos_profile
        latched = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        if latched:
            self._latched.setdefault(topic, collections.deque(maxlen=max(qos.depth, 1)))
        # a state topic (/wpg/footsteps, transient local, shallow) always goes on DDS too, for
        # a viewer that subscribes later; a deep one (the per-sample pipeline streams) only
        # when someone outside listens
        always = latched and qos.depth <= LATCHED_DEPTH
        dds_publish = pub.publish  # the bound method of rclpy's Publisher

        def publish(msg) -> None:
            self.publish(pub, topic, dds_publish, msg, latched, always)

        pub.publish = publish  # (an instance attribute: every caller goes through the bus)

    def add_subscription(self, sub) -> None:
        topic = sub.topic_name
        self.subscriptions[topic].append(sub)
        self._echoes[id(sub)] = _Echoes(sub.qos_profile.depth)
        latched = self._latched.get(topic)
        if latched and sub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            self._queue.extend((sub, data) for data in latched)

    def remove_subscription(self, sub) -> None:
        for subs in self.subscriptions.values():
            if sub in subs:
                subs.remove(sub)
        self._echoes.pop(id(sub), None)
        self.open.discard(id(sub))
        self.fresh.discard(id(sub))

    def is_local(self, sub) -> bool:
        """True if ``sub`` takes its messages from the bus (a container node publishes its
        topic): its DDS reader is waited on only while a publisher outside is matched."""
        return bool(self.publishers.get(sub.topic_name))

    def waited(self, sub) -> bool:
        """Whether the executor waits on the DDS reader of ``sub``."""
        return id(sub) in self.open or not self.is_local(sub)

    def refresh_outside(self) -> bool:
        """Open the local subscriptions matched with a publisher outside the container (its
        own publishers of the topic are matched too), close the others. True if that changed
        which readers are waited on."""
        now = set()
        for topic, subs in self.subscriptions.items():
            own = len(self.publishers.get(topic, ()))
            if own:
                now.update(id(s) for s in subs if s.get_publisher_count() > own)
        changed = now != self.open
        self.fresh |= now - self.open
        self.open = now
        return changed

    def take(self, sub):
        """(message, info) of a local subscription's DDS reader: a message from outside, or
        None (nothing, or the container's own message coming back)."""
        if id(sub) in self.fresh:
            return None  # (ContainerExecutor: after its events)
        taken = sub.handle.take_message(sub.msg_type, True)
        if taken is None:
            return None
        data, info = taken
        echoes = self._echoes.get(id(sub))
        if echoes is not None and echoes.take(data):
            return None
        self.outside_taken += 1
        return (data if sub.raw else deserialize_message(data, sub.msg_type)), info

    # -- publishing -------------------------------------------------------------------------------
    def publish(self, pub, topic: str, dds_publish, msg, latched: bool, always: bool) -> None:
        subs = self.subscriptions.get(topic)
        data = None
        if subs or latched:
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            if latched:
                self._latched[topic].append(data)
            if subs:
                self._queue.extend((sub, data) for sub in subs)
                if self._wake is not None and threading.get_ident() != self._owner:
                    self._wake()
        # on DDS when someone outside the container listens (the container's own readers of the
        # topic are matched too, and each takes the message back: an echo, dropped)
        if always or pub.get_subscription_count() > len(subs or ()):
            if subs:
                echoes = self._echoes
                for sub in subs:
                    echoes[id(sub)].add(data)
            dds_publish(msg)
            self.dds_published += 1

    @property
    def pending(self) -> bool:
        return bool(self._queue)

    def drain(self, stopped: Callable[[], bool], budget_s: float = 0.0) -> None:
        """Run the deliveries queued, round by round (FIFO: a round runs those queued before
        it, the next those it queued), for ``budget_s`` at most (at least one round); the
        rest waits for a look at DDS and the timers (lock-step, the tick's chain never ends on
        the bus alone: a drain to empty would never take a /goal_pose)."""
        queue = self._queue
        end = time.monotonic() + budget_s
        while queue:
            for _ in range(len(queue)):
                if stopped():
                    return
                sub, data = queue.popleft()
                if sub.handle.pointer == 0:  # pragma: no cover - destroyed meanwhile
                    continue
                msg = data if sub.raw else deserialize_message(data, sub.msg_type)
                self.delivered += 1
                if sub._callback_type is _MESSAGE_ONLY:
                    sub.callback(msg)
                else:
                    sub.callback(msg, {})
            if time.monotonic() >= end:
                return


def _deep_volatile(args: tuple, kwargs: dict) -> tuple[tuple, dict]:
    """create_publisher's arguments with a reliable volatile keep-last QoS made deep
    (wpg_msgs_py.qos.deep): the container runs lock-step several times faster than the process
    suite, and an outside reader (the recorder) behind by more than a depth-10 writer holds
    lost samples. (A volatile writer's depth is not replayed to late readers, nor part of QoS
    matching: nothing else changes.)"""
    qos = args[2] if len(args) > 2 else kwargs.get("qos_profile")
    if (
        isinstance(qos, QoSProfile)
        and qos.durability == DurabilityPolicy.VOLATILE
        and qos.reliability == ReliabilityPolicy.RELIABLE
        and qos.history == HistoryPolicy.KEEP_LAST
        and qos.depth < DEEP_WRITER
    ):
        qos = deep(qos, DEEP_WRITER)
        if len(args) > 2:
            args = (*args[:2], qos, *args[3:])
        else:
            kwargs = {**kwargs, "qos_profile": qos}
    return args, kwargs


def bus_node_class(cls: type, bus: InProcessBus) -> type:
    """A subclass of node class ``cls`` whose publishers and subscriptions join ``bus`` from
    its first one on (those made in ``__init__`` and later)."""

    class BusNode(cls):  # type: ignore[misc,valid-type]
        def create_publisher(self, *args, **kwargs):
            args, kwargs = _deep_volatile(args, kwargs)
            pub = super().create_publisher(*args, **kwargs)
            bus.add_publisher(pub)
            return pub

        def create_subscription(self, *args, **kwargs):
            sub = super().create_subscription(*args, **kwargs)
            bus.add_subscription(sub)
            return sub

        def destroy_subscription(self, subscription) -> bool:
            bus.remove_subscription(subscription)
            return super().destroy_subscription(subscription)

    BusNode.__name__ = BusNode.__qualname__ = cls.__name__
    BusNode.__module__ = cls.__module__
    return BusNode


class ContainerExecutor(LeanExecutor):
    """:class:`LeanExecutor` that also runs the bus's deliveries, waits on the container's DDS
    readers of bus topics only while a publisher outside is matched (and drops its own
    messages they take back), and has the nodes' services and QoS events in one wait every
    :data:`COLD_PERIOD_S` (``cold_period``)."""

    cold_period = COLD_PERIOD_S

    def __init__(self, *, context=None, stop: StopSignals | None = None, bus=None) -> None:
        super().__init__(context=context, stop=stop)
        self.bus: InProcessBus | None = bus
        if bus is not None:
            bus._wake = self._guard.trigger
            bus._owner = threading.get_ident()

    def _waited(self, sub) -> bool:
        return self.bus is None or self.bus.waited(sub)

    def _before_full_wait(self) -> None:
        bus = self.bus
        if bus is not None and bus.refresh_outside():
            self._entities = None  # an outside publisher came or went: rebuild the wait
            self._fresh_waited = bool(bus.fresh)  # this wait takes their events

    _fresh_waited = False

    def _take(self, sub):
        bus = self.bus
        if bus is not None and bus.is_local(sub):
            return bus.take(sub)
        return super()._take(sub)

    def _spin_once(self, timeout_sec: float | None) -> None:
        bus = self.bus
        if bus is not None and bus.fresh and self._fresh_waited:
            if self._tasks:  # the opened readers' events (as tasks) first, then their data
                self._run_tasks()
            bus.fresh.clear()
            self._fresh_waited = False
        if bus is not None and bus.pending:
            timeout_sec = 0.0  # deliveries waiting: look at DDS without blocking
        super()._spin_once(timeout_sec)
        if bus is not None and bus.pending:
            bus.drain(self._stopped, DRAIN_BUDGET_S)


# --------------------------------------------------------------------------- the process


def node_class(name: str) -> type:
    from wpg_ros.runtime.launch import NODES

    module, class_name, _argv = NODES[name]
    return getattr(importlib.import_module(module), class_name)


def build_node(name: str, cls: type, params: Mapping | None = None, **kwargs):
    """Node ``name`` of the suite (launch.NODES) as an instance of ``cls`` (its class, or a
    bus subclass of it) with ``params`` as parameter overrides."""
    overrides = [Parameter(k, value=v) for k, v in (params or {}).items()]
    kwargs.setdefault("enable_rosout", False)
    if name.startswith("pik_stage"):
        return cls(int(name[-1]), None, parameter_overrides=overrides, **kwargs)
    return cls(None, parameter_overrides=overrides, **kwargs)


#: the HAL last: its first /joint_states goes out when the pipeline already listens
def build_order(names: Sequence[str]) -> list[str]:
    return sorted(names, key=lambda n: n == "nao_hal")


def run_container(
    names: Sequence[str],
    params: Mapping[str, Mapping] | None = None,
    args: list[str] | None = None,
    bus: bool = True,
) -> int:
    """``rclpy.init``, build the nodes ``names``, spin them on one executor until Ctrl-C /
    SIGTERM / shutdown, then close and destroy each (as :func:`~.node_base.run_node` does for
    one node; a profile under ``$WPG_PROFILE_DIR`` is ``container.prof``). Returns the exit
    status (0, 2 on a refused parameter, 1 on any other exception)."""
    from rclpy.signals import SignalHandlerOptions

    from wpg_ros.runtime.node_base import PARAMETER_ERRORS, _profiler, report_crash

    rclpy.init(
        args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO
    )
    stop = StopSignals().install()
    nodes: list = []
    status = 0
    profile = _profiler()
    the_bus = InProcessBus() if bus else None
    executor = ContainerExecutor(stop=stop, bus=the_bus)
    try:
        for name in build_order(names):
            cls = node_class(name)
            if the_bus is not None:
                cls = bus_node_class(cls, the_bus)
            nodes.append(build_node(name, cls, (params or {}).get(name)))
        stop.arm()
        gc.freeze()
        for node in nodes:
            executor.add_node(node)
        if profile is not None:
            profile.enable()
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except PARAMETER_ERRORS as exc:
        print(f"parameter refused: {exc}", file=sys.stderr)
        status = 2
    except Exception as exc:
        report_crash(nodes, exc)
        status = 1
    finally:
        stop.arm()
        if profile is not None:
            profile.disable()
            profile.dump_stats(Path(os.environ["WPG_PROFILE_DIR"]) / "container.prof")
        for node in nodes:
            close = getattr(node, "close", None)
            if callable(close):
                try:
                    close()
                except Exception as exc:
                    print(f"{node.get_name()}: {type(exc).__name__}: {exc}", file=sys.stderr)
                    status = 1
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=0)
        rclpy.try_shutdown()
        stop.uninstall()
    return status


def main(args: list[str] | None = None) -> int:
    from rclpy.utilities import remove_ros_args

    from wpg_ros.runtime.launch import NODES

    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="python -m wpg_ros.runtime.container")
    parser.add_argument("--nodes", nargs="+", choices=list(NODES), default=list(NODES))
    parser.add_argument(
        "--params-json", default="{}", help='per-node overrides: {"node": {"param": value}}'
    )
    parser.add_argument(
        "--no-bus", action="store_true", help="hand messages over through DDS, not the bus"
    )
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    return run_container(opts.nodes, json.loads(opts.params_json), argv, bus=not opts.no_bus)


if __name__ == "__main__":
    raise SystemExit(main())
