"""Small helpers shared by the wpg rclpy nodes (ros2/examples style).

* :func:`load_params_section` / :meth:`WpgNode.declare_from_yaml` -- parameters declared from a
  ``params/*.yaml`` section in ROS 2 parameter-file form (``node: {ros__parameters: {...}}``);
  the YAML value is the default and its type the parameter's type, so ``--ros-args -p k:=v`` and
  ``--params-file`` still override them.
* :class:`Diagnostics` -- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) with OK/WARN/ERROR
  and key-values: published at once when the level or message changes (a message at most every
  0.5 s), and at 1 Hz (steady clock) otherwise, like diagnostic_updater.
* ``use_sim_time``: rclpy declares it on every node; pass ``-p use_sim_time:=true`` and the
  node clock follows ``/clock`` (stamps from :meth:`WpgNode.now_msg`).
* :func:`run_node` -- init, spin, clean shutdown on Ctrl-C / SIGTERM.
* ``sched_priority`` (every node, default 0): > 0 runs the node's process under SCHED_FIFO at
  that priority (:func:`set_realtime_priority`); ``wpg demo --realtime`` sets it from
  ``params/nodes.yaml`` ``wpg_demo.realtime``.
"""

from __future__ import annotations

import gc
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from wpg_core.paths import PARAMS_DIR
from wpg_msgs_py.topics import DIAGNOSTICS, Topic

from wpg_ros.runtime.executor import spin


LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
          "ERROR": DiagnosticStatus.ERROR, "STALE": DiagnosticStatus.STALE}
LEVEL_NAMES = {v: k for k, v in LEVELS.items()}


def load_params_section(path: str | Path, section: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``section`` in a ROS 2 parameter file, flattened with dots.

    ``section`` may also be ``/**`` (wildcard) or a plain mapping without ``ros__parameters``.
    """
    path = Path(path)
    with open(path, encoding="utf-8") as f:
        raw = yaml.safe_load(f) or {}
    if section not in raw:
        raise KeyError(f"{path}: no section {section!r} (sections: {', '.join(map(str, raw))})")
    body = raw[section] or {}
    if isinstance(body, Mapping) and "ros__parameters" in body:
        body = body["ros__parameters"] or {}
    out: dict[str, Any] = {}

    def flatten(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                flatten(f"{prefix}{k}.", v)
        else:
            out[prefix[:-1]] = value

    flatten("", body)
    return out


class Diagnostics:
    """One DiagnosticStatus of a node on ``/diagnostics``.

    A new level is published and logged at once; a new message at the same level too (an ERROR
    always), unless the last one went out less than ``min_interval`` s ago (a status that changes every tick,
    e.g. nao_hal's list of rate-limited joints, would otherwise publish and log 100 times a
    second from a real-time process); the periodic publish then carries the latest message.
    """

    def __init__(self, node: Node, name: str | None = None, hardware_id: str = "",
                 period: float = 1.0, min_interval: float = 0.5, clock=time.monotonic):
        self.node = node
        self.min_interval = min_interval
        self._clock = clock
        self._last_change = -float("inf")
        self.name = name or node.get_fully_qualified_name().lstrip("/")
        self.hardware_id = hardware_id
        self.level = DiagnosticStatus.OK
        self.message = "starting"
        self.values: dict[str, str] = {}
        self._pub = node.create_publisher(DIAGNOSTICS.type, DIAGNOSTICS.name, DIAGNOSTICS.qos)
        self._timer = node.create_timer(period, self.publish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def update(self, level: str | bytes, message: str, **values: Any) -> None:
        """Set the status; publish now if the level or the message changed (see the class)."""
        lvl = LEVELS[level] if isinstance(level, str) else level
        now = self._clock()
        changed = lvl != self.level or (message != self.message and (
            lvl == DiagnosticStatus.ERROR or now - self._last_change >= self.min_interval))
        self.level, self.message = lvl, message
        self.values.update({k: str(v) for k, v in values.items()})
        if changed:
            self._last_change = now
            # (rclpy forbids one call site logging at different severities)
            text = f"[{LEVEL_NAMES.get(lvl, lvl)}] {message}"
            if lvl == DiagnosticStatus.OK:
                self.node.get_logger().info(text)
            elif lvl == DiagnosticStatus.WARN:
                self.node.get_logger().warning(text)
            else:
                self.node.get_logger().error(text)
            self.publish()

    def publish(self) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [DiagnosticStatus(
            level=self.level, name=self.name, message=self.message,
            hardware_id=self.hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in self.values.items()])]
        self._pub.publish(msg)


#: every wpg node's scheduling parameter: 0 = the normal scheduler, N > 0 = SCHED_FIFO at N
SCHED_PARAM = "sched_priority"


def set_realtime_priority(priority: int) -> str:
    """Run every thread of this process (rclpy's, Fast DDS's) under SCHED_FIFO at ``priority``
    (1–99; 0: leave the normal scheduler). A 100 Hz controller on a loaded machine needs it:
    under the normal scheduler a tick's chain of nodes waits behind whatever else runs
    (bench/ros.py). Returns '' or, when the system refuses (no CAP_SYS_NICE / rtprio limit),
    a one-line note; the node then runs with normal scheduling."""
    if priority <= 0:
        return ""
    if not hasattr(os, "sched_setscheduler") or priority > 99:
        return f"{SCHED_PARAM} {priority}: SCHED_FIFO 1-99 only on Linux; normal scheduling"
    try:
        for tid in os.listdir("/proc/self/task"):
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as exc:
        return (f"{SCHED_PARAM} {priority}: SCHED_FIFO refused ({exc.strerror or exc}; needs "
                "CAP_SYS_NICE or an rtprio limit); normal scheduling")
    return ""


class WpgNode(Node):
    """rclpy Node with YAML-declared parameters, contract-topic helpers and diagnostics."""

    def __init__(self, node_name: str, *, params_file: str | Path | None = None,
                 section: str | None = None, hardware_id: str = "", **kwargs):
        super().__init__(node_name, **kwargs)
        self.params: dict[str, Any] = {}
        if params_file is not None:
            self.params = self.declare_from_yaml(params_file, section or node_name)
        self.diagnostics = Diagnostics(self, hardware_id=hardware_id)
        if SCHED_PARAM not in self.params:
            self.params[SCHED_PARAM] = self.declare_parameter(SCHED_PARAM, 0).value
        self.sched_note = set_realtime_priority(int(self.params[SCHED_PARAM]))
        if self.sched_note:
            self.diagnostics.update("WARN", self.sched_note)

    def declare_from_yaml(self, path: str | Path, section: str) -> dict[str, Any]:
        """Declare every parameter of ``section`` (YAML value = default); return the values.

        ``use_sim_time`` (already declared by rclpy) is set instead of declared, unless it was
        overridden on the command line.
        """
        values = {}
        for name, default in load_params_section(path, section).items():
            if name == "use_sim_time":
                if name not in self._parameter_overrides:
                    self.set_parameters([Parameter(name, value=bool(default))])
                values[name] = self.get_parameter(name).value
                continue
            if isinstance(default, list) and not default:
                raise ValueError(f"{path}: parameter {section}.{name} is an empty list; "
                                 "give at least one element so its type is known")
            values[name] = self.declare_parameter(name, default).value
        return values

    def now_msg(self):
        """builtin_interfaces/Time of the node clock (simulated if use_sim_time)."""
        return self.get_clock().now().to_msg()

    def publisher(self, topic: Topic):
        return self.create_publisher(topic.type, topic.name, topic.qos)

    def subscription(self, topic: Topic, callback: Callable, *, raw: bool = False, qos=None):
        return self.create_subscription(topic.type, topic.name, callback,
                                        topic.qos if qos is None else qos, raw=raw)


#: Set to a directory to profile each node's spin with cProfile (``<dir>/<node>.prof``).
PROFILE_ENV = "WPG_PROFILE_DIR"


def _profiler():
    if not os.environ.get(PROFILE_ENV):
        return None
    import cProfile

    Path(os.environ[PROFILE_ENV]).mkdir(parents=True, exist_ok=True)
    return cProfile.Profile(time.process_time)  # CPU time: the suite shares 2 cores


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """``rclpy.init``, build the node, spin until Ctrl-C / SIGTERM / shutdown, clean up.

    Returns the process exit status (0 on a requested stop, 1 on an exception).
    """
    rclpy.init(args=sys.argv if args is None else args)
    # SIGTERM (from wpg_ros.runtime.processes) stops as cleanly as Ctrl-C.
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = None
    status = 0
    profile = _profiler()
    try:
        node = factory()
        # everything built so far (models, modules, solvers) lives as long as the process: out
        # of the cyclic GC's reach, a full collection takes ~0 ms instead of 13-23 ms (pik node)
        gc.freeze()
        if profile is not None:
            profile.enable()
        spin(node)  # wpg_ros.runtime.executor.LeanExecutor: rclpy's executor costs ~1 ms per message
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # report on stderr (captured by processes.py), then exit 1
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        if node is not None:
            try:
                node.diagnostics.update("ERROR", f"{type(exc).__name__}: {exc}")
            except Exception:
                pass
        traceback.print_exc()
        status = 1
    finally:
        if profile is not None and node is not None:
            profile.disable()
            profile.dump_stats(Path(os.environ[PROFILE_ENV]) / f"{node.get_name()}.prof")
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return status
