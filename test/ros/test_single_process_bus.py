"""The single-process container's bus and executor (wpg_ros.runtime.container) in this process:
the container is one rclpy context (one DDS participant), "outside" is a second one.

* a message of a container node reaches a container subscriber once, over the bus, while it
  also goes on DDS to an outside subscriber (and comes back to the container's own reader: an
  echo, dropped);
* a publisher outside the container on the same topic is taken too, each message once, and the
  subscription's ``matched`` callback runs (nao_hal's one-commander check rests on it);
* the nodes' services, in the container's cold wait, still answer.
"""

from __future__ import annotations

import time

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters
from rclpy.context import Context
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32

from wpg_ros.runtime.container import COLD_PERIOD_S, ContainerExecutor, InProcessBus, bus_node_class
from wpg_ros.runtime.env import ros_environment
from wpg_ros.runtime.executor import LeanExecutor

TOPIC = "/sp_bus/x"
QOS = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)  # volatile: no history


@pytest.fixture
def two_contexts():
    with ros_environment(force=True) as env:
        contexts = []
        for _ in range(2):
            ctx = Context()
            rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
            contexts.append(ctx)
        try:
            yield contexts
        finally:
            for ctx in contexts:
                ctx.try_shutdown()


def _spin_until(executors, cond, what, timeout=15.0):
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        for ex in executors:
            ex.spin_once(timeout_sec=0.005)


def test_local_and_outside_messages_each_arrive_once_and_the_matched_callback_runs(
    two_contexts,
):
    inside, outside = two_contexts
    bus = InProcessBus()
    container = ContainerExecutor(context=inside, bus=bus)
    bus_node = bus_node_class(Node, bus)
    a = bus_node("sp_a", context=inside)
    b = bus_node("sp_b", context=inside)
    got: list[int] = []
    matched: list[int] = []
    b.create_subscription(
        Int32,
        TOPIC,
        lambda m: got.append(m.data),
        QOS,
        event_callbacks=SubscriptionEventCallbacks(
            matched=lambda info: matched.append(info.current_count)
        ),
    )
    pub_a = a.create_publisher(Int32, TOPIC, QOS)
    for n in (a, b):
        container.add_node(n)

    other = LeanExecutor(context=outside)
    c = Node("sp_c", context=outside)
    d = Node("sp_d", context=outside)
    seen_outside: list[int] = []
    d.create_subscription(Int32, TOPIC, lambda m: seen_outside.append(m.data), QOS)
    pub_c = c.create_publisher(Int32, TOPIC, QOS)
    for n in (c, d):
        other.add_node(n)
    both = (container, other)
    try:
        # A is matched with B's reader and D; C with B's reader and D
        _spin_until(both, lambda: pub_a.get_subscription_count() == 2, "A's subscribers")
        _spin_until(both, lambda: pub_c.get_subscription_count() == 2, "C's subscribers")
        _spin_until(both, lambda: bus.open, "B's reader opened for the outside publisher")
        _spin_until(both, lambda: matched, "B's matched callback")
        assert matched[-1] == 2  # A and C, as in separate processes

        ours, theirs = list(range(100)), list(range(1000, 1100))
        for i, j in zip(ours, theirs):
            pub_a.publish(Int32(data=i))
            pub_c.publish(Int32(data=j))
            if i % 10 == 0:
                container.spin_once(timeout_sec=0.0)
        _spin_until(both, lambda: len(got) >= 200 and len(seen_outside) >= 200, "deliveries")
        end = time.monotonic() + 0.5  # time for a duplicate to show up
        while time.monotonic() < end:
            for ex in both:
                ex.spin_once(timeout_sec=0.01)
        assert [x for x in got if x < 1000] == ours  # the bus: once, in order
        assert [x for x in got if x >= 1000] == theirs  # from outside: once, in order
        assert sorted(seen_outside) == sorted(ours + theirs)  # A's went on DDS too
        assert bus.outside_taken == len(theirs)  # A's echoes on B's reader were dropped

        # the outside publisher leaves: B's reader is not waited on any more
        other.remove_node(c)
        c.destroy_node()
        _spin_until(
            both, lambda: not bus.open, "B's reader closed", timeout=10 * COLD_PERIOD_S + 10
        )
        pub_a.publish(Int32(data=100))
        _spin_until(both, lambda: got[-1] == 100, "a bus delivery after it closed")
    finally:
        for ex, nodes in ((container, (a, b)), (other, (d,))):
            for n in nodes:
                ex.remove_node(n)
                n.destroy_node()


def test_a_parameter_service_of_a_container_node_answers(two_contexts):
    inside, outside = two_contexts
    bus = InProcessBus()
    container = ContainerExecutor(context=inside, bus=bus)
    node = bus_node_class(Node, bus)("sp_params", context=inside)
    node.declare_parameter("answer", 42)
    container.add_node(node)
    asker = Node("sp_asker", context=outside)
    other = LeanExecutor(context=outside)
    other.add_node(asker)
    client = asker.create_client(GetParameters, "/sp_params/get_parameters")
    both = (container, other)
    try:
        _spin_until(both, client.service_is_ready, "the parameter service")
        future = client.call_async(GetParameters.Request(names=["answer"]))
        _spin_until(both, future.done, "the reply")
        assert future.result().values[0].integer_value == 42
    finally:
        container.remove_node(node)
        node.destroy_node()
        other.remove_node(asker)
        asker.destroy_node()
