"""Nodes of the suite built in the test process (one LeanExecutor, one probe node), on an
isolated DDS domain: the in-process node tests (test/ros/test_nodes_faults.py,
test/ros/test_footstep_planner_node.py)."""

from __future__ import annotations

import contextlib
import time

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from wpg_msgs_py.convert import joint_state
from wpg_msgs_py.topics import DIAGNOSTICS, JOINT_COMMANDS, JOINT_STATES
from wpg_ros.runtime.env import ros_environment
from wpg_ros.runtime.executor import LeanExecutor
from wpg_ros.runtime.launch import NODES


def node_factory(name: str, params_file=None, **kwargs):
    """A callable building node ``name`` of the suite (wpg_ros.runtime.launch.NODES) in this
    process; ``params_file``: its parameter file (default: the node's own)."""
    import importlib

    module, class_name, _argv = NODES[name]
    cls = getattr(importlib.import_module(module), class_name)
    if name.startswith("pik_stage"):
        return lambda: cls(int(name[-1]), params_file, **kwargs)
    return lambda: cls(params_file, **kwargs)


class Graph:
    """Nodes of the suite in this process, plus a probe to publish and listen."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.executor = LeanExecutor(context=ctx)  # the nodes' own executor
        self.nodes = []
        self.probe = rclpy.create_node("fault_probe", context=ctx, start_parameter_services=False)
        self.executor.add_node(self.probe)
        self.pubs, self.got = {}, {}

    def add(self, name, **params):
        node = node_factory(
            name,
            context=self.ctx,
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
        )()
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def listen(self, topic):
        box = self.got.setdefault(topic.name, [])
        self.probe.create_subscription(topic.type, topic.name, box.append, topic.qos)
        return box

    def publish(self, topic, msg):
        if topic.name not in self.pubs:
            self.pubs[topic.name] = self.probe.create_publisher(topic.type, topic.name, topic.qos)
            self.spin_until(
                lambda: self.pubs[topic.name].get_subscription_count() > 0,
                f"a subscriber on {topic.name}",
            )
        self.pubs[topic.name].publish(msg)

    def spin_until(self, cond, what, timeout=20.0):
        end = time.monotonic() + timeout
        while not cond():
            assert time.monotonic() < end, f"timed out waiting for {what}"
            self.executor.spin_once(timeout_sec=0.02)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def status(self, node_name, level):
        return [
            s
            for d in self.got.get(DIAGNOSTICS.name, [])
            for s in d.status
            if s.name.lstrip("/") == node_name and s.level == level
        ]


@contextlib.contextmanager
def graph():
    with ros_environment(force=True) as env:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
        g = Graph(ctx)
        g.listen(DIAGNOSTICS)
        try:
            yield g
        finally:
            for n in [*g.nodes, g.probe]:
                g.executor.remove_node(n)
                n.destroy_node()
            ctx.try_shutdown()


def start_planner_pipeline(g):
    """Make the planner believe the pipeline runs: one joint command and a tick."""
    planner = g.nodes[0]
    g.publish(JOINT_COMMANDS, joint_state(np.zeros(22), 0.0))
    g.spin_until(lambda: planner.running, "the planner to see a command")
    g.publish(JOINT_STATES, joint_state(np.zeros(22), 0.5))
    g.spin_until(lambda: planner.frontier is not None, "the planner's frontier")
