"""A new goal and a new landmark during a walk: replanned from the next footstep boundary after
the stage-1 frontier, the walked steps kept, CoM continuous, the walk ends still with the
mid-stance frame at the new goal; the gaze turns to the new landmark smoothly (issue 4, item 2).

The new goal lies ahead of the walking robot: a goal behind or beside it takes the A* planner
seconds (its heuristic ignores heading, see README), during which the first walk may end."""

import sys
import textwrap

import numpy as np

from wpg_core.model import NaoModel
from wpg_testing.suite import assert_commands_safe

FIRST_GOAL = (0.60, 0.0, 0.0)
NEW_GOAL = (0.80, 0.20, 0.3)
NEW_LANDMARK = (1.5, -0.5, 0.5)

# A child process publishes the new goal on /goal_pose (the launcher's env: same DDS domain),
# started when the walk starts; it sends the goal and the landmark CHANGE_AFTER seconds of
# simulated time into the plan (stamps of /joint_states against the plan's start stamp), so the
# change lands at the same point of the walk however fast the suite or the child start up.
CHANGE_AFTER = 3.0
PUBLISH_GOAL = textwrap.dedent(f"""
    import time, rclpy
    from wpg_msgs_py.convert import point_stamped, pose_stamped_from_xytheta, time_to_ns
    from wpg_msgs_py.topics import FOOTSTEPS, GOAL_POSE, JOINT_STATES, LANDMARK
    rclpy.init()
    node = rclpy.create_node("replan_goal")
    pub = node.create_publisher(GOAL_POSE.type, GOAL_POSE.name, GOAL_POSE.qos)
    lm = node.create_publisher(LANDMARK.type, LANDMARK.name, LANDMARK.qos)  # latched
    seen = {{}}
    node.create_subscription(FOOTSTEPS.type, FOOTSTEPS.name,
                             lambda m: seen.setdefault("start", time_to_ns(m.header.stamp)),
                             FOOTSTEPS.qos)
    node.create_subscription(JOINT_STATES.type, JOINT_STATES.name,
                             lambda m: seen.__setitem__("now", time_to_ns(m.header.stamp)),
                             JOINT_STATES.qos)
    deadline = time.monotonic() + 20.0
    # the planner and the recorder (reliable, volatile: a message before matching is lost)
    while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    while not ("start" in seen and seen.get("now", 0) >= seen["start"] + {CHANGE_AFTER!r} * 1e9):
        rclpy.spin_once(node, timeout_sec=0.05)
    pub.publish(pose_stamped_from_xytheta(*{NEW_GOAL!r}))
    lm.publish(point_stamped({NEW_LANDMARK!r}))
    while True:            # stay alive: the launcher treats an exited child as a fault
        time.sleep(0.2)
""")


def test_new_goal_mid_walk_replans_continuously(tmp_path):
    from wpg_ros.recording.run_reader import read_run
    from wpg_ros.runtime.launch import run_suite

    def send_new_goal(procs, sample):
        procs.start("replan_goal", [sys.executable, "-c", PUBLISH_GOAL])

    run_suite(tmp_path, goal=FIRST_GOAL, quiet=True, on_walking=send_new_goal, on_walking_sample=0)
    run = read_run(tmp_path / "run.mcap")
    data, plan, landmark = run.series, run.plan, run.landmark

    # two plans with the same start: the replan kept the walked prefix and changed the rest
    from wpg_msgs_py.pipeline import plan_from_footsteps
    from wpg_ros.recording.mcap_io import read_messages

    msgs = [m for _, _, m in read_messages(tmp_path / "run.mcap", topics=["/wpg/footsteps"])]
    assert len(msgs) >= 2
    first, final = plan_from_footsteps(msgs[0]), plan_from_footsteps(msgs[-1])
    assert msgs[0].header.stamp == msgs[-1].header.stamp
    assert first.initial == final.initial
    kept = 0
    for a, b in zip(first.steps, final.steps):
        if a != b:
            break
        kept += 1
    assert 1 <= kept < len(first.steps), kept  # some steps walked, then a new path

    # the executed plan ends side by side at the new goal (mid-stance frame)
    last = plan.soles()[-2:]
    mid = 0.5 * (last[0].position + last[1].position)
    yaw = np.arctan2(
        np.sin(last[0].theta) + np.sin(last[1].theta), np.cos(last[0].theta) + np.cos(last[1].theta)
    )
    np.testing.assert_allclose(mid, NEW_GOAL[:2], atol=0.01)
    assert abs(yaw - NEW_GOAL[2]) < np.deg2rad(3.0)

    # continuous CoM: no sample-to-sample jump beyond what 0.5 m/s allows
    com = data["/wpg/com/corrected"]
    ks = sorted(com)
    c = np.array([com[k][:2] for k in ks])
    assert np.all(np.diff(ks) == 1)
    assert np.linalg.norm(np.diff(c, axis=0), axis=1).max() < 0.005

    # every joint command inside its limits and below its velocity limit
    nao = NaoModel()
    cmd = data["/joint_commands"]
    assert_commands_safe(cmd, nao)

    # the gaze: on the first landmark before the change, then it turns to the new one at
    # most angular_speed (head_tracker) plus the walk's own head motion, and ends on it
    import pinocchio as pin

    from wpg_ros.runtime.parameters import NODES_PARAMS, load_params_section

    np.testing.assert_allclose(landmark, NEW_LANDMARK)
    speed = load_params_section(NODES_PARAMS, "head_tracker")["angular_speed"]
    base = data["/wpg/base_pose"]
    ks = sorted(set(cmd) & set(base))
    data_fk = nao.model.createData()
    fid = nao.model.getFrameId("head")
    axes, heads = [], []
    for k in ks:
        pin.framesForwardKinematics(nao.model, data_fk, np.concatenate([base[k], cmd[k]]))
        M = data_fk.oMf[fid]
        axes.append(M.rotation[:, 0].copy())  # (a view into data_fk otherwise)
        heads.append(M.translation.copy())
    axes, heads = np.array(axes), np.array(heads)

    def error_to(p):
        d = np.asarray(p) - heads
        cos = np.einsum("ij,ij->i", axes, d) / np.linalg.norm(d, axis=1)
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    old, new = error_to((1.0, 1.0, 0.5)), error_to(NEW_LANDMARK)
    turn = np.flatnonzero(old > 1.0)[0]  # the first sample off the old landmark
    assert turn > 100  # looked at the old one until the change
    assert old[:turn].max() <= 1.0
    assert new[-50:].max() < 1.0  # and ends on the new one
    step = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", axes[1:], axes[:-1]), -1, 1)))
    # aim turn (angular_speed T) + the walk's own head rotation (< 0.5 deg per sample: 0.44
    # before the change in this walk); a jump to the new landmark would be ~80 deg
    assert step[turn - 1 :].max() <= np.degrees(speed * 0.01) + 0.5, step.max()
