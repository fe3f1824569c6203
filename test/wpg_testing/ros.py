"""Shared ROS test helpers (the multi-process ROS tests of test/ros/, and bench/ros.py).

* :func:`ros_graph` -- an isolated DDS graph for one test: ``ros_environment(force=True)`` (own
  ``ROS_DOMAIN_ID``, localhost-only Fast DDS profile), a :class:`ProcessGroup` for the child
  processes, and a :class:`Probe` node of the test process in its own rclpy context;
  everything is stopped on exit.
* :class:`Probe` -- publishes/subscribes contract topics and spins until a condition holds.
* ``python test/wpg_testing/ros.py publish_commands ...`` -- a child process that publishes
  ``/joint_commands`` (for the two-process tests).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from wpg_core.joints import JOINT_NAMES
from wpg_msgs_py.convert import joint_positions, joint_state
from wpg_msgs_py.topics import DIAGNOSTICS, JOINT_COMMANDS, JOINT_STATES, Topic
from wpg_ros.runtime.env import ros_environment
from wpg_ros.runtime.processes import ProcessGroup

HELPER_SCRIPT = Path(__file__).resolve()
#: Generous: a loaded 2-core CI machine starting pinocchio + rclpy processes.
TIMEOUT = 20.0


class Probe:
    """A node of the test process: record topics, publish, spin until something holds."""

    def __init__(
        self, context: Context, procs: ProcessGroup | None = None, name: str = "wpg_test_probe"
    ):
        self.context = context
        self.procs = procs
        self.node = rclpy.create_node(name, context=context, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received: dict[str, list] = {}
        self._pubs: dict[str, object] = {}

    def subscribe(self, topic: Topic, qos=None) -> list:
        box = self.received.setdefault(topic.name, [])
        self.node.create_subscription(
            topic.type, topic.name, box.append, topic.qos if qos is None else qos
        )
        return box

    def publish(self, topic: Topic, msg) -> None:
        pub = self._pubs.get(topic.name)
        if pub is None:
            pub = self._pubs[topic.name] = self.node.create_publisher(
                topic.type, topic.name, topic.qos
            )
        pub.publish(msg)

    def spin_until(
        self, predicate: Callable[[], bool], timeout: float = TIMEOUT, what: str = "condition"
    ) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if self.procs is not None:
                self.procs.check()
            if time.monotonic() > deadline:
                tails = ""
                if self.procs is not None:
                    tails = "\n".join(
                        f"--- {p.name}:\n{p.output_tail(15)}" for p in self.procs.processes
                    )
                raise AssertionError(f"timed out waiting for {what}\n{tails}")
            self.executor.spin_once(timeout_sec=0.02)

    def wait_for_subscribers(self, topic: Topic, n: int = 1) -> None:
        if topic.name not in self._pubs:
            self._pubs[topic.name] = self.node.create_publisher(topic.type, topic.name, topic.qos)
        pub = self._pubs[topic.name]
        self.spin_until(
            lambda: pub.get_subscription_count() >= n, what=f"{n} subscriber(s) on {topic.name}"
        )

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


@contextlib.contextmanager
def ros_graph(
    log_dir=None, sigint_timeout: float = 3.0
) -> Iterator[tuple[dict, ProcessGroup, Probe]]:
    """An isolated graph: (env, process group, probe); all torn down on exit."""
    with (
        ros_environment(force=True, log_dir=log_dir) as env,
        ProcessGroup(env, sigint_timeout=sigint_timeout, sigterm_timeout=2.0) as procs,
    ):
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
        probe = Probe(ctx, procs)
        try:
            yield env, procs, probe
        finally:
            probe.close()
            ctx.try_shutdown()


class HalDriver:
    """Drive a lock-step nao_hal from the probe: one command, then the state of that tick."""

    def __init__(self, probe: Probe):
        self.probe = probe
        self.states = probe.subscribe(JOINT_STATES)
        self.diags = probe.subscribe(DIAGNOSTICS)

    def wait_ready(self) -> None:
        self.probe.wait_for_subscribers(JOINT_COMMANDS)
        self.probe.spin_until(lambda: bool(self.states), what="a first /joint_states")

    @property
    def q(self) -> np.ndarray:
        return joint_positions(self.states[-1])

    def send(self, msg_or_q, ticks: int = 1) -> np.ndarray:
        """Publish a command ``ticks`` times, each after the previous tick's state."""
        msg = msg_or_q if not isinstance(msg_or_q, np.ndarray) else joint_state(msg_or_q, 0.0)
        for _ in range(ticks):
            n = len(self.states)
            self.probe.publish(JOINT_COMMANDS, msg)
            self.probe.spin_until(
                lambda: len(self.states) > n, what="/joint_states after a command"
            )
        return self.q

    def statuses(self):
        return [
            d.status[0] for d in self.diags if d.status and d.status[0].name.endswith("nao_hal")
        ]

    def wait_status(self, level: bytes, text: str):
        def found():
            return any(s.level == level and text in s.message for s in self.statuses())

        self.probe.spin_until(found, what=f"/diagnostics level {level!r} with {text!r}")
        return next(s for s in self.statuses() if s.level == level and text in s.message)


def start_hal(procs: ProcessGroup, probe: Probe, **params) -> HalDriver:
    procs.start_node("wpg_ros.hal.nao_hal", params=params)
    driver = HalDriver(probe)
    driver.wait_ready()
    return driver


# --------------------------------------------------------------------------- child process


def _publish_commands(argv: list[str]) -> int:
    """Child: publish /joint_commands (target posture) at ``--rate`` Hz for ``--duration`` s."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--joint", default="HeadYaw")
    parser.add_argument("--value", type=float, default=0.5)
    parser.add_argument("--rate", type=float, default=100.0)
    parser.add_argument("--duration", type=float, default=30.0)
    opts = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node("command_publisher")
    pub = node.create_publisher(JOINT_COMMANDS.type, JOINT_COMMANDS.name, JOINT_COMMANDS.qos)
    q = np.zeros(len(JOINT_NAMES))
    q[JOINT_NAMES.index(opts.joint)] = opts.value
    end = time.monotonic() + opts.duration
    try:
        while time.monotonic() < end and rclpy.ok():
            pub.publish(joint_state(q, node.get_clock().now()))
            rclpy.spin_once(node, timeout_sec=1.0 / opts.rate)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "publish_commands":
        sys.exit(_publish_commands(sys.argv[2:]))
    sys.exit(f"usage: {sys.argv[0]} publish_commands [--joint J --value V --rate HZ --duration S]")
