"""wpg_ros.runtime.executor.LeanExecutor: rclpy semantics for one thread (order, timers, guard
conditions, services and futures, async callbacks, shutdown), on a real DDS graph."""

import threading
import time

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import Int32

from wpg_msgs_py.qos import PIPELINE
from wpg_ros.runtime.env import ros_environment
from wpg_ros.runtime.executor import LeanExecutor


@pytest.fixture
def ctx():
    with ros_environment(force=True):
        context = Context()
        rclpy.init(context=context)
        try:
            yield context
        finally:
            rclpy.try_shutdown(context=context)


def _spin_until(ex, predicate, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        ex.spin_once(timeout_sec=0.05)


def test_messages_arrive_once_and_in_order_between_two_nodes(ctx):
    ex = LeanExecutor(context=ctx)
    a = rclpy.create_node("lean_a", context=ctx)
    b = rclpy.create_node("lean_b", context=ctx)
    got, with_info = [], []
    b.create_subscription(Int32, "/lean/n", lambda m: got.append(m.data), PIPELINE)
    b.create_subscription(
        Int32,
        "/lean/n",
        lambda m, info: with_info.append((m.data, info["source_timestamp"])),
        PIPELINE,
    )
    pub = a.create_publisher(Int32, "/lean/n", PIPELINE)
    ex.add_node(a)
    ex.add_node(b)
    _spin_until(ex, lambda: pub.get_subscription_count() == 2)
    sent = list(range(200))
    for i in sent:
        pub.publish(Int32(data=i))
        if i % 5 == 0:
            ex.spin_once(timeout_sec=0.0)
    _spin_until(ex, lambda: len(got) == len(sent) and len(with_info) == len(sent))
    assert got == sent  # reliable, depth 10: none lost, in order
    assert [d for d, _ in with_info] == sent
    assert all(t > 0 for _, t in with_info)  # MessageInfo reaches two-argument callbacks
    for _ in range(5):
        ex.spin_once(timeout_sec=0.01)
    assert len(got) == len(sent)  # and nothing twice


def test_timer_guard_condition_and_async_callback(ctx):
    ex = LeanExecutor(context=ctx)
    node = rclpy.create_node("lean_timer", context=ctx)
    ex.add_node(node)
    ticks, woken, awaited = [], [], []
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    gc = node.create_guard_condition(lambda: woken.append(threading.get_ident()))

    async def coroutine_callback():
        awaited.append(True)

    async_timer = node.create_timer(0.02, coroutine_callback)
    threading.Timer(0.05, gc.trigger).start()  # another thread wakes the executor
    _spin_until(ex, lambda: len(ticks) >= 10 and woken and awaited)
    node.destroy_timer(async_timer)
    ex.spin_once(timeout_sec=0.0)  # runs the last coroutine still pending
    assert woken == [threading.get_ident()]  # the callback ran in the spinning thread
    # a 10 ms timer is called once per period (a late call may be followed closely by the next
    # on schedule, so count calls against elapsed periods rather than look at gaps)
    assert len(ticks) - 1 <= (ticks[-1] - ticks[0]) / 0.01 + 1


def test_service_call_resolves_its_future(ctx):
    ex = LeanExecutor(context=ctx)
    server = rclpy.create_node(
        "lean_server",
        context=ctx,
        parameter_overrides=[rclpy.parameter.Parameter("gain", value=2.5)],
        automatically_declare_parameters_from_overrides=True,
    )
    client_node = rclpy.create_node("lean_client", context=ctx)
    ex.add_node(server)
    ex.add_node(client_node)
    client = client_node.create_client(GetParameters, "/lean_server/get_parameters")
    _spin_until(ex, client.service_is_ready)
    future = client.call_async(GetParameters.Request(names=["gain"]))
    ex.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done()
    assert future.result().values[0].double_value == 2.5


def test_shutdown_ends_spin(ctx):
    ex = LeanExecutor(context=ctx)
    node = rclpy.create_node("lean_spin", context=ctx)
    ex.add_node(node)
    done = threading.Event()

    def run():
        try:
            ex.spin()
        except ExternalShutdownException:  # what rclpy's executors raise too
            pass
        done.set()

    threading.Thread(target=run, daemon=True).start()
    time.sleep(0.2)
    assert not done.is_set()  # spin blocks while nothing happens
    rclpy.shutdown(context=ctx)
    assert done.wait(5.0), "spin() did not return on shutdown"


def test_pipeline_qos_gives_a_late_reader_the_samples_sent_before_it_matched(ctx):
    # discovery is pairwise: on a loaded machine a pipeline reader can match after the first
    # samples went out; PIPELINE (transient-local, keep-last 1000) must still deliver them
    ex = LeanExecutor(context=ctx)
    a = rclpy.create_node("late_writer", context=ctx)
    pub = a.create_publisher(Int32, "/lean/late", PIPELINE)
    for i in range(50):
        pub.publish(Int32(data=i))
    b = rclpy.create_node("late_reader", context=ctx)
    got = []
    b.create_subscription(Int32, "/lean/late", lambda m: got.append(m.data), PIPELINE)
    ex.add_node(a)
    ex.add_node(b)
    _spin_until(ex, lambda: len(got) == 50)
    assert got == list(range(50))
