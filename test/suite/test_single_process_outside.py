"""The single-process suite (wpg_ros.runtime.container) and the processes around it:

* one commander: a second publisher of /joint_commands in another process is refused by the
  container's nao_hal (ERROR, hold), as in the process suite, and its commands are taken (and
  refused): nao_hal's ``matched`` check and the outside messages on a topic the container
  publishes itself (pik_stage2's /joint_commands);
* a /goal_pose published by a separate process is planned by the container's footstep planner.
"""

from __future__ import annotations

import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus

from wpg_msgs_py.convert import (
    joint_state,
    point_stamped,
    soles_from_pose_array,
)
from wpg_msgs_py.topics import DIAGNOSTICS, FOOTSTEPS, JOINT_COMMANDS, JOINT_STATES, LANDMARK
from wpg_ros.runtime.launch import NODES, start_suite
from wpg_testing.ros import ros_graph

GOAL = (0.3, 0.1, 0.0)

#: a separate process publishing one /goal_pose (x y theta from argv) once it is matched
GOAL_SENDER = """
import sys, time
import rclpy
from wpg_msgs_py.convert import pose_stamped_from_xytheta
from wpg_msgs_py.topics import GOAL_POSE
rclpy.init()
node = rclpy.create_node("goal_sender")
pub = node.create_publisher(GOAL_POSE.type, GOAL_POSE.name, GOAL_POSE.qos)
end = time.monotonic() + 30
while pub.get_subscription_count() < 1 and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
pub.publish(pose_stamped_from_xytheta(*map(float, sys.argv[1:4]), stamp=0.0))
time.sleep(3.0)
node.destroy_node()
rclpy.try_shutdown()
"""


def _hal_values(diags) -> list[tuple[int, str, dict]]:
    return [
        (st.level, st.message, {kv.key: kv.value for kv in st.values})
        for d in diags
        for st in d.status
        if st.name.lstrip("/") == "nao_hal"
    ]


def test_a_second_commander_in_another_process_is_refused_by_the_containers_hal():
    with ros_graph() as (_env, procs, probe):
        diags = probe.subscribe(DIAGNOSTICS)
        states = probe.subscribe(JOINT_STATES)
        start_suite(
            procs,
            hal_params={"mode": "lockstep", "commander": "pik_stage2"},
            skip=[n for n in NODES if n not in ("nao_hal", "pik_stage2")],
            single_process=True,
        )
        procs.wait_for_nodes(["nao_hal", "pik_stage2"], timeout=60, node=probe.node)
        probe.spin_until(lambda: bool(states), timeout=60, what="nao_hal's first state")
        probe.wait_for_subscribers(JOINT_COMMANDS)
        q = np.zeros(22)
        q[0] = 0.5  # HeadYaw: a command nao_hal must not execute

        def refused() -> bool:
            probe.publish(JOINT_COMMANDS, joint_state(q, 0.01))
            return any(
                level == DiagnosticStatus.ERROR
                and "publishers on /joint_commands" in msg
                and int(vals.get("rejected_commands", 0)) > 0
                for level, msg, vals in _hal_values(diags)
            )

        probe.spin_until(refused, timeout=30, what="nao_hal to refuse the second commander")
        level, msg, _ = next(v for v in _hal_values(diags) if v[0] == DiagnosticStatus.ERROR)
        assert "wpg_test_probe" in msg and "pik_stage2" in msg  # both publishers named
        assert "holding the last safe posture" in msg
        head = [s.position[0] for s in states]
        assert np.allclose(head, head[0], atol=1e-9), head  # HeadYaw never moved


def test_a_goal_from_a_separate_process_is_planned_by_the_single_process_suite():
    with ros_graph() as (_env, procs, probe):
        plans = probe.subscribe(FOOTSTEPS)
        commands = probe.subscribe(JOINT_COMMANDS)
        names = start_suite(procs, hal_params={"mode": "lockstep"}, single_process=True)
        procs.wait_for_nodes(names, timeout=60, node=probe.node)
        probe.wait_for_subscribers(LANDMARK)
        probe.publish(LANDMARK, point_stamped([1.0, 1.0, 0.5], 0.0))
        probe.spin_until(lambda: len(commands) > 20, timeout=60, what="the pipeline to run")
        procs.start("goal_sender", [sys.executable, "-c", GOAL_SENDER, *map(str, GOAL)])
        probe.spin_until(lambda: bool(plans), timeout=60, what="a plan of the goal")
        soles = soles_from_pose_array(plans[-1])
        # the last two soles stand side by side around the goal (mid-stance frame)
        mid = soles[-2:, :2].mean(axis=0)
        assert np.allclose(mid, GOAL[:2], atol=1e-6), mid
