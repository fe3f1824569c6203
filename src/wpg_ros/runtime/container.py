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
``depth`` messages for a local subscription made later, as DDS would.

On a topic that a node of the container publishes, its nodes' subscriptions take their messages
only from the bus: their DDS readers stay (on the graph) but are neither waited on nor their
QoS events (so nao_hal's ``matched`` callback, its one-commander check, does not run), so a
message from outside on such a topic is not taken. Topics that no container node publishes (the
inputs: /goal_pose, /landmark, /cmd_vel, ...) come over DDS as usual.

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
import traceback
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription

from wpg_ros.runtime.executor import LeanExecutor, StopSignals

_MESSAGE_ONLY = Subscription.CallbackType.MessageOnly
#: a transient-local publisher this shallow is a state topic: always published on DDS too
LATCHED_DEPTH = 10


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
        self.delivered = 0
        self.dds_published = 0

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
        latched = self._latched.get(topic)
        if latched and sub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            self._queue.extend((sub, data) for data in latched)

    def remove_subscription(self, sub) -> None:
        for subs in self.subscriptions.values():
            if sub in subs:
                subs.remove(sub)

    def is_local(self, sub) -> bool:
        """True if ``sub`` takes its messages from the bus (a container node publishes its
        topic), not from DDS."""
        return bool(self.publishers.get(sub.topic_name))

    # -- publishing -------------------------------------------------------------------------------
    def publish(self, pub, topic: str, dds_publish, msg, latched: bool, always: bool) -> None:
        subs = self.subscriptions.get(topic)
        if subs or latched:
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            if latched:
                self._latched[topic].append(data)
            if subs:
                self._queue.extend((sub, data) for sub in subs)
                if self._wake is not None and threading.get_ident() != self._owner:
                    self._wake()
        # on DDS when someone outside the container listens (the container's own readers of the
        # topic are matched too)
        if always or pub.get_subscription_count() > len(subs or ()):
            dds_publish(msg)
            self.dds_published += 1

    @property
    def pending(self) -> bool:
        return bool(self._queue)

    def drain(self, stopped: Callable[[], bool]) -> None:
        """Run the deliveries queued so far (FIFO); those they queue wait for the next round,
        after a look at DDS and the timers (lock-step, the tick's chain never ends on the bus
        alone: a drain to empty would never take a /goal_pose)."""
        queue = self._queue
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


def bus_node_class(cls: type, bus: InProcessBus) -> type:
    """A subclass of node class ``cls`` whose publishers and subscriptions join ``bus`` from
    its first one on (those made in ``__init__`` and later)."""

    class BusNode(cls):  # type: ignore[misc,valid-type]
        def create_publisher(self, *args, **kwargs):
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
    """:class:`LeanExecutor` that also runs the bus's deliveries and does not wait on the
    container's DDS readers of bus topics."""

    def __init__(self, *, context=None, stop: StopSignals | None = None, bus=None) -> None:
        super().__init__(context=context, stop=stop)
        self.bus: InProcessBus | None = bus
        if bus is not None:
            bus._wake = self._guard.trigger
            bus._owner = threading.get_ident()

    def _waited(self, sub) -> bool:
        return self.bus is None or not self.bus.is_local(sub)

    def _spin_once(self, timeout_sec: float | None) -> None:
        bus = self.bus
        if bus is not None and bus.pending:
            timeout_sec = 0.0  # deliveries waiting: look at DDS without blocking
        super()._spin_once(timeout_sec)
        if bus is not None and bus.pending:
            bus.drain(self._stopped)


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

    from wpg_ros.runtime.node_base import PARAMETER_ERRORS, _profiler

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
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        for node in nodes:
            try:
                node.diagnostics.update("ERROR", f"{type(exc).__name__}: {exc}")
            except Exception:
                pass
        traceback.print_exc()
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
