"""footstep_planner node in-process (fake ticks): /cmd_vel velocity walking, /wpg/obstacles.

Ticks are /joint_states stamps published by the test; the planner sees the stage-1 frontier
tick + N_L + 1 as in the suite. Footstep geometry is checked by hand against the twist.
"""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from wpg_msgs_py.convert import (
    joint_state,
    obstacle_markers,
    pose_stamped_from_xytheta,
    soles_from_pose_array,
    twist_msg,
)
from wpg_msgs_py.topics import CMD_VEL, FOOTSTEPS, GOAL_POSE, JOINT_STATES, OBSTACLES
from wpg_testing.inprocess import graph, start_planner_pipeline


def _tick_to(g, planner, k_end, k_start=None):
    k = (planner.tick or 0) + 1 if k_start is None else k_start
    while k <= k_end:
        g.publish(JOINT_STATES, joint_state(np.zeros(22), k * 0.01))
        g.spin_until(lambda: planner.tick == k, f"tick {k}")
        k += 1


def test_cmd_vel_walks_replans_every_step_and_stops_side_by_side():
    with graph() as g:
        planner = g.add("footstep_planner")
        plans = g.listen(FOOTSTEPS)
        start_planner_pipeline(g)
        d = 0.04  # m per step
        g.publish(CMD_VEL, twist_msg(vx=d / planner.step_period))
        g.spin_until(lambda: plans, "a velocity plan")
        first = soles_from_pose_array(plans[0])
        # rows: 2 stance soles, then cmd_vel_steps steps of 4 cm, then the closing step
        steps = first[2:]
        assert len(steps) == planner.cmd_vel_steps + 1
        assert np.allclose(np.diff(np.r_[first[:2, 0].max(), steps[:-1, 0]]), d)
        # walking on: one replan per step, the walked prefix kept, same start stamp
        start = plans[0].header.stamp
        _tick_to(g, planner, planner.state.start + 300)
        assert len(plans) >= 3
        for m in plans[1:]:
            assert m.header.stamp == start
            rows = soles_from_pose_array(m)
            n_common = min(len(rows), len(first)) - 2  # all but the old closing step
            assert np.allclose(rows[:n_common], first[:n_common], atol=1e-12)
            first = rows
        # a new twist while walking waits for the next boundary, then the steps follow it
        n_before = len(plans)
        g.publish(CMD_VEL, twist_msg(vx=0.5 * d / planner.step_period))
        g.spin_for(0.2)
        assert len(plans) == n_before  # no replan per twist message
        _tick_to(g, planner, planner.tick + 75)  # > one step period: a boundary
        assert len(plans) > n_before
        rows = soles_from_pose_array(plans[-1])
        dx = np.diff(rows[2:-1, 0])
        assert np.isclose(dx[-1], 0.5 * d)  # the newest twist's 2 cm steps
        # stop: the last plan ends with both feet side by side (0.1 m apart, parallel)
        n_before = len(plans)
        g.publish(CMD_VEL, twist_msg())
        g.spin_until(lambda: len(plans) > n_before, "the stop plan")
        rows = soles_from_pose_array(plans[-1])
        a, b = rows[-2], rows[-1]
        assert abs(a[2] - b[2]) < 1e-9
        assert math.hypot(a[0] - b[0], a[1] - b[1]) == pytest.approx(0.1, abs=1e-6)
        assert abs(a[0] - b[0]) < 1e-6  # no stagger (they face +x)
        end = planner.state.end
        _tick_to(g, planner, end + 5)
        assert planner.twist is None
        cut = planner.state.prepare(planner.frontier + 1)  # the walk is over: standing
        assert cut.boundary is None and cut.kept == []


def test_bad_twist_is_refused_and_nothing_is_planned():
    with graph() as g:
        g.add("footstep_planner")
        plans = g.listen(FOOTSTEPS)
        start_planner_pipeline(g)
        g.publish(CMD_VEL, twist_msg(vx=float("inf")))
        g.spin_until(lambda: g.status("footstep_planner", DiagnosticStatus.ERROR), "an ERROR")
        msg = g.status("footstep_planner", DiagnosticStatus.ERROR)[-1].message
        assert "/cmd_vel refused" in msg and "inf" in msg and "\n" not in msg
        bad = twist_msg(vx=0.1)
        bad.linear.z = 0.2
        g.publish(CMD_VEL, bad)
        g.spin_until(
            lambda: any(
                "linear.z" in s.message
                for s in g.status("footstep_planner", DiagnosticStatus.ERROR)
            ),
            "an ERROR about linear.z",
        )
        g.spin_for(0.2)
        assert plans == []


def test_obstacles_topic_reroutes_the_goal_and_refuses_a_goal_inside_one():
    with graph() as g:
        planner = g.add("footstep_planner")
        plans = g.listen(FOOTSTEPS)
        start_planner_pipeline(g)
        disc = {"circle": {"center": [0.3, 0.05], "radius": 0.08}}
        g.publish(OBSTACLES, obstacle_markers([disc]))
        g.spin_until(lambda: len(planner.obstacles) == 1, "the obstacle")
        g.publish(GOAL_POSE, pose_stamped_from_xytheta(0.6, 0.05, 0.0))
        g.spin_until(lambda: plans, "a plan around the disc", timeout=60)
        rows = soles_from_pose_array(plans[-1])
        clearance = np.hypot(rows[:, 0] - 0.3, rows[:, 1] - 0.05) - 0.08
        assert clearance.min() > 0.0  # sole origins outside the disc
        assert np.allclose(rows[-2:, :2].mean(axis=0), [0.6, 0.05], atol=1e-6)
        # a goal inside the obstacle: one-line ERROR, no new plan
        n = len(plans)
        g.publish(GOAL_POSE, pose_stamped_from_xytheta(0.3, 0.05, 0.0))
        g.spin_until(
            lambda: any(
                "refused" in s.message for s in g.status("footstep_planner", DiagnosticStatus.ERROR)
            ),
            "an ERROR",
            timeout=60,
        )
        msg = g.status("footstep_planner", DiagnosticStatus.ERROR)[-1].message
        assert "\n" not in msg and "0.3" in msg
        assert len(plans) == n


def test_planner_state_cut_goes_stale_once_its_boundary_passes():
    """prepare() cuts at the first footstep boundary >= frontier + margin (+ lead); the cut
    stays valid until the frontier passes that boundary, then a later cut keeps more steps."""
    from wpg_core.config import load_pattern_params
    from wpg_core.footsteps import Footstep
    from wpg_core.model import NaoModel
    from wpg_core.planner import PlannerLimits
    from wpg_core.replanning import PlannerState

    pattern = load_pattern_params(None)
    state = PlannerState(pattern, NaoModel(), PlannerLimits(), margin=20)
    steps = [
        Footstep("left" if i % 2 == 0 else "right", 0.05 * (i + 1), 0.1 if i % 2 == 0 else 0.0, 0.0)
        for i in range(6)
    ]
    idle = state.prepare(frontier=100)
    assert idle.boundary is None and idle.start == 120 and idle.kept == []
    plan, start = state.commit(idle, steps)
    assert start == 120 and len(plan.steps) == 6
    cut = state.prepare(frontier=100, lead=40)
    b1 = state.boundary_of_step(1)
    assert cut.boundary == b1 and len(cut.kept) == 1  # step 1's boundary is far enough
    assert cut.first == "right" and cut.stance["left"] == steps[0]
    assert state.still_valid(cut, b1 - 20)  # frontier + margin == boundary
    assert not state.still_valid(cut, b1 - 19)  # the search came too late for it
    later = state.prepare(frontier=b1 - 19)
    assert later.boundary == state.boundary_of_step(2) and len(later.kept) == 2
    state.commit(later, [])  # a new plan: older cuts are stale
    assert not state.still_valid(later, b1 - 19)


def test_a_slow_goal_search_that_misses_its_boundary_is_planned_again_later(monkeypatch):
    """A goal mid-walk whose search outlasts its boundary: WARN, searched again from a later
    boundary, and the plan published keeps the steps walked meanwhile."""
    import threading

    import wpg_ros.nodes.footstep_planner as planner_mod  # the name the node calls

    real = planner_mod.plan_to_goal
    calls = []
    release = threading.Event()

    def slow(*args, **kwargs):
        calls.append(len(calls))
        if len(calls) == 2:  # the mid-walk goal's first search: held back
            release.wait(20.0)
        return real(*args, **kwargs)

    monkeypatch.setattr(planner_mod, "plan_to_goal", slow)
    with graph() as g:
        planner = g.add("footstep_planner", planning_lead_samples=0)
        plans = g.listen(FOOTSTEPS)
        start_planner_pipeline(g)
        g.publish(GOAL_POSE, pose_stamped_from_xytheta(0.6, 0.05, 0.0))
        g.spin_until(lambda: plans, "the first plan", timeout=60)
        start = planner.state.start
        _tick_to(g, planner, start + 100)
        g.publish(GOAL_POSE, pose_stamped_from_xytheta(0.6, 0.25, 0.0))
        g.spin_until(lambda: len(calls) >= 2, "the slow search")
        # ticks go on while it searches: 150 samples, past its boundary (<= T_ss + T_ds +
        # margin = 90 samples ahead), then the search ends
        _tick_to(g, planner, planner.tick + 150)
        release.set()
        g.spin_until(lambda: len(plans) >= 2, "the replan", timeout=60)
        warn = g.status("footstep_planner", DiagnosticStatus.WARN)
        assert any("missed its footstep boundary" in s.message for s in warn)
        assert len(calls) >= 3  # searched again
        first, final = (soles_from_pose_array(m) for m in (plans[0], plans[-1]))
        assert plans[-1].header.stamp == plans[0].header.stamp
        kept = 0
        while kept < min(len(first), len(final)) and np.allclose(first[kept], final[kept]):
            kept += 1
        assert kept >= 3  # the stance and >= 1 walked step
        assert np.allclose(final[-2:, :2].mean(axis=0), [0.6, 0.25], atol=1e-6)


def test_a_clipped_twist_is_a_warning_naming_what_was_clipped():
    with graph() as g:
        planner = g.add("footstep_planner")
        start_planner_pipeline(g)
        g.publish(CMD_VEL, twist_msg(vx=10.0))
        g.spin_until(
            lambda: any(
                "clipped" in s.message for s in g.status("footstep_planner", DiagnosticStatus.WARN)
            ),
            "a WARN about the clipped twist",
        )
        [warn] = [
            s for s in g.status("footstep_planner", DiagnosticStatus.WARN) if "clipped" in s.message
        ][:1]
        # 5 cm per 0.7 s step at most: vx 10 m/s becomes 0.05 / 0.7 = 0.0714 m/s
        limit = planner.limits.max_forward / planner.step_period
        assert f"{limit:.4g}" in warn.message and "vx 10" in warn.message
