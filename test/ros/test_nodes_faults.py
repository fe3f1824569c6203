"""Item 6: bad input and faults, node by node (all in one process, fast; the node that dies
mid-walk, the suite as processes, is test/suite/test_node_death.py).

Every fault gives an ERROR (or WARN) on /diagnostics naming the bad value; the walk refuses to
start (nothing planned) or holds a safe posture; no joint command outside the limits is
published.
"""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from wpg_msgs_py.convert import (
    joint_positions,
    point_stamped,
    pose_array_from_soles,
    pose_stamped_from_xytheta,
)
from wpg_msgs_py.pipeline import tasks_msg
from wpg_msgs_py.topics import (
    FOOTSTEP_GOALS,
    FOOTSTEPS,
    GAZE_TARGET,
    GOAL_POSE,
    JOINT_COMMANDS,
    LANDMARK,
    STAGE1_TASKS,
    STAGE2_TASKS,
)
from wpg_testing.inprocess import graph, start_planner_pipeline

T_NS = 10_000_000


def test_planner_refuses_nan_goal_and_unreachable_steps():
    with graph() as g:
        planner = g.add("footstep_planner")
        plans = g.listen(FOOTSTEPS)
        start_planner_pipeline(g)
        bad = pose_stamped_from_xytheta(0.3, 0.0, 0.0)
        bad.pose.position.x = float("nan")
        g.publish(GOAL_POSE, bad)
        g.spin_until(lambda: g.status("footstep_planner", DiagnosticStatus.ERROR), "an ERROR")
        msg = g.status("footstep_planner", DiagnosticStatus.ERROR)[-1].message
        assert "/goal_pose refused" in msg and "nan" in msg, msg
        # a 40 cm step: beyond the legs' reach
        g.publish(FOOTSTEP_GOALS, pose_array_from_soles([(0.4, 0.1, 0.0), (0.4, 0.0, 0.0)]))
        g.spin_until(
            lambda: any(
                "leg reach" in s.message
                for s in g.status("footstep_planner", DiagnosticStatus.ERROR)
            ),
            "an ERROR about the leg reach",
        )
        # crossing feet
        g.publish(FOOTSTEP_GOALS, pose_array_from_soles([(0.05, 0.1, 0.0), (0.05, 0.2, 0.0)]))
        g.spin_until(
            lambda: any(
                "cross" in s.message or "overlap" in s.message
                for s in g.status("footstep_planner", DiagnosticStatus.ERROR)
            ),
            "an ERROR about crossing feet",
        )
        g.spin_for(0.3)
        assert plans == [], "a refused goal must not be planned"
        assert planner.state.plan is None  # still standing
        # a good goal afterwards is planned
        g.publish(GOAL_POSE, pose_stamped_from_xytheta(0.1, 0.05, 0.0))
        g.spin_until(lambda: plans, "a plan")
        assert len(plans[-1].poses) >= 4


def test_head_tracker_unreachable_landmark_warns_and_aims_within_range():
    with graph() as g:
        tracker = g.add("head_tracker")
        aims = g.listen(GAZE_TARGET)
        feet = {"right": np.zeros(4), "left": np.array([0.0, 0.1, 0.0, 0.0])}
        g.publish(LANDMARK, point_stamped([-2.0, 0.05, 0.4], 0.0))  # behind the robot
        g.spin_until(lambda: np.allclose(tracker.gaze.landmark, [-2.0, 0.05, 0.4]), "landmark")
        for j in range(5):
            g.publish(STAGE1_TASKS, tasks_msg(j, T_NS, [0.0, 0.05, 0.27], "right", feet))
        g.spin_until(lambda: len(aims) >= 6, "6 aim points")
        warn = g.status("head_tracker", DiagnosticStatus.WARN)
        assert warn and "outside the head's range" in warn[-1].message
        # the aim moves smoothly (<= angular_speed * T per sample) and stays within the range
        head = np.array([0.0, 0.05, tracker.gaze.h])
        dirs = [np.array([a.point.x, a.point.y, a.point.z]) - head for a in aims]
        for u, v in zip(dirs, dirs[1:]):
            ang = np.arccos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1, 1))
            assert ang <= tracker.gaze.step + 1e-9
        # NaN landmark: ERROR, ignored
        g.publish(
            LANDMARK,
            point_stamped([0.0, 0.0, 0.0], 0.0).__class__(
                header=point_stamped([0, 0, 0]).header,
                point=type(point_stamped([0, 0, 0]).point)(x=float("nan"), y=0.0, z=0.0),
            ),
        )
        g.spin_until(lambda: g.status("head_tracker", DiagnosticStatus.ERROR), "an ERROR")
        assert np.allclose(tracker.gaze.landmark, [-2.0, 0.05, 0.4])


@pytest.mark.parametrize("fault", ["no_convergence", "nan_target"])
def test_pik_fault_holds_last_safe_posture(fault, nao):
    with graph() as g:
        pik = g.add("pik_stage2", ik_try_max=0 if fault == "no_convergence" else -1)
        cmds = g.listen(JOINT_COMMANDS)
        q0 = pik.safe_q.copy()
        feet = {"right": np.zeros(4), "left": np.array([0.0, 0.1, 0.0, 0.0])}
        zc = pik.pattern.com_height
        com = [0.0, 0.05, zc]
        for j in range(3):  # standing: fine
            g.publish(GAZE_TARGET, point_stamped([1.0, 1.0, 0.5], j * 0.01))
            g.publish(STAGE2_TASKS, tasks_msg(j, T_NS, com, "right", feet))
        g.spin_until(lambda: len(cmds) >= 3, "3 commands")
        bad = [0.05, 0.05, zc] if fault == "no_convergence" else [float("nan"), 0.05, zc]
        for j in range(3, 6):
            g.publish(GAZE_TARGET, point_stamped([1.0, 1.0, 0.5], j * 0.01))
            g.publish(STAGE2_TASKS, tasks_msg(j, T_NS, bad if j == 3 else com, "right", feet))
        g.spin_until(lambda: len(cmds) >= 6, "6 commands")
        err = g.status("pik_stage2", DiagnosticStatus.ERROR)
        assert err, "no ERROR on /diagnostics"
        text = err[-1].message
        assert (
            ("did not converge" in text) if fault == "no_convergence" else ("non-finite" in text)
        ), text
        assert "holding the last safe posture" in text
        held = [joint_positions(c) for c in cmds[3:]]
        last_good = joint_positions(cmds[2])
        np.testing.assert_allclose(last_good, q0[7:], atol=1e-9)  # standing: (nearly) still
        for q in held:  # the last safe posture, held
            np.testing.assert_array_equal(q, last_good)
        for c in cmds:
            q = joint_positions(c)
            assert np.all((q >= nao.lower) & (q <= nao.upper))
