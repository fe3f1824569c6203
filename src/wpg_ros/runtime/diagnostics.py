"""A node's status on ``/diagnostics`` and the timing of its work per sample."""

from __future__ import annotations

import collections
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from wpg_msgs_py.topics import DIAGNOSTICS

LEVELS = {
    "OK": DiagnosticStatus.OK,
    "WARN": DiagnosticStatus.WARN,
    "ERROR": DiagnosticStatus.ERROR,
    "STALE": DiagnosticStatus.STALE,
}
LEVEL_NAMES = {v: k for k, v in LEVELS.items()}


class Diagnostics:
    """One DiagnosticStatus of a node on ``/diagnostics``.

    Published at 1 Hz (steady clock), like diagnostic_updater. A new level is published and
    logged at once; a new message at the same level too (an ERROR always), unless the last one
    went out less than ``min_interval`` s ago (a status that changes every tick, e.g. nao_hal's
    list of rate-limited joints, would otherwise publish and log 100 times a second from a
    real-time process); the periodic publish then carries the latest message.
    """

    def __init__(
        self,
        node: Node,
        name: str | None = None,
        hardware_id: str = "",
        period: float = 1.0,
        min_interval: float = 0.5,
        clock=time.monotonic,
    ):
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
        self._timer = node.create_timer(
            period, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    def update(self, level: str | bytes, message: str, **values: Any) -> None:
        """Set the status; publish now if the level or the message changed (see the class)."""
        lvl = LEVELS[level] if isinstance(level, str) else level
        now = self._clock()
        changed = lvl != self.level or (
            message != self.message
            and (lvl == DiagnosticStatus.ERROR or now - self._last_change >= self.min_interval)
        )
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
        msg.status = [
            DiagnosticStatus(
                level=self.level,
                name=self.name,
                message=self.message,
                hardware_id=self.hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in self.values.items()],
            )
        ]
        self._pub.publish(msg)


class TickTimer:
    """Wall time of a node's work per sample: p50/p99 (ms) over the last ``window`` samples,
    reported in the node's /diagnostics values (``tick_ms_p50``, ``tick_ms_p99``, bench/ros.py)."""

    def __init__(self, window: int = 500):
        self._clock = time.perf_counter
        self.samples: collections.deque[float] = collections.deque(maxlen=window)
        self._t0 = 0.0

    def __enter__(self):
        self._t0 = self._clock()
        return self

    def __exit__(self, *exc):
        self.samples.append(1e3 * (self._clock() - self._t0))
        return False

    def values(self) -> dict[str, str]:
        if not self.samples:
            return {}
        a = np.asarray(self.samples)
        return {
            "tick_ms_p50": f"{np.percentile(a, 50):.3f}",
            "tick_ms_p99": f"{np.percentile(a, 99):.3f}",
            "tick_ms_max": f"{a.max():.3f}",
        }
