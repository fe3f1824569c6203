"""Velocity walking (wpg_core.velocity): twist -> footsteps within the step limits.

The mid-stance frame is recomputed here from the soles (mean position, mean yaw) and the
expected motion is the twist integrated by hand over the step period; feasibility is the
pattern generator's own validate_plan plus a separate sole-distance check.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wpg_core.footsteps import Footstep, FootstepError, FootstepPlan, initial_stance, validate_plan
from wpg_core.model import NaoModel
from wpg_core.planner import PlannerLimits
from wpg_core.velocity import Twist, step_motion, twist_steps

LIM = PlannerLimits()
T_STEP = 0.7


@pytest.fixture(scope="module")
def nao():
    return NaoModel()


def _mid(a: Footstep, b: Footstep):
    """Mid-stance frame of two soles (docs/interfaces.md), by hand."""
    yaw = b.theta + 0.5 * math.remainder(a.theta - b.theta, 2 * math.pi)
    return np.array([(a.x + b.x) / 2, (a.y + b.y) / 2]), yaw


def _walk(steps, stance=None):
    """Stances after each step."""
    feet = dict(stance or initial_stance())
    out = []
    for f in steps:
        feet[f.side] = f
        out.append(dict(feet))
    return out


def test_forward_twist_lands_dx_ahead_and_ends_side_by_side(nao, params):
    v = 0.04 / T_STEP  # 4 cm per step
    steps = twist_steps(initial_stance(), Twist(vx=v), T_STEP, LIM, n_steps=4)
    assert [s.side for s in steps] == ["left", "right", "left", "right", "left"]
    # each swing sole lands 4 cm ahead of the support sole, 0.1 m to its side, parallel
    feet = dict(initial_stance())
    for f in steps[:4]:
        sup = feet["right" if f.side == "left" else "left"]
        assert f.x - sup.x == pytest.approx(0.04, abs=1e-12)
        assert abs(f.y - sup.y) == pytest.approx(0.1, abs=1e-12)
        assert f.theta == pytest.approx(0.0, abs=1e-12)
        feet[f.side] = f
    # the closing step puts the left foot beside the right one: mid-stance at 4 × 4 cm
    end = _walk(steps)[-1]
    mid, yaw = _mid(end["left"], end["right"])
    assert end["left"].x == pytest.approx(end["right"].x, abs=1e-12)
    np.testing.assert_allclose(mid, [0.16, 0.05], atol=1e-12)
    validate_plan(FootstepPlan(initial_stance(), steps), nao, params.com_height)


@pytest.mark.parametrize(
    "vy, first", [(LIM.max_lateral / T_STEP, "left"), (-LIM.max_lateral / T_STEP, "right")]
)
def test_side_twist_opens_then_closes_and_moves_the_mid_frame_dy_per_step(vy, first):
    steps = twist_steps(initial_stance(), Twist(vy=vy), T_STEP, LIM, n_steps=4)
    assert steps[0].side == first
    stances = _walk(steps[:4])
    for i, st_ in enumerate(stances, start=1):
        mid, yaw = _mid(st_["left"], st_["right"])
        # hand integration: M_i = M_0 + i · (0, vy T)
        np.testing.assert_allclose(mid, [0.0, 0.05 + i * vy * T_STEP], atol=1e-12)
        gap = st_["left"].y - st_["right"].y
        # the feet open by 2 dy on the odd steps (the leading foot), close on the even ones
        assert gap == pytest.approx(0.1 if i % 2 == 0 else 0.1 + 2 * LIM.max_lateral, abs=1e-12)


def test_turn_twist_splays_then_closes_and_turns_the_mid_frame(nao, params):
    w = 0.1 / T_STEP
    steps = twist_steps(initial_stance(), Twist(wz=w), T_STEP, LIM, n_steps=6)
    assert steps[0].side == "left"
    for i, st_ in enumerate(_walk(steps[:6]), start=1):
        _, yaw = _mid(st_["left"], st_["right"])
        assert yaw == pytest.approx(0.1 * i, abs=1e-12)
        rel = st_["left"].theta - st_["right"].theta
        assert rel == pytest.approx(0.2 if i % 2 else 0.0, abs=1e-12)
    validate_plan(FootstepPlan(initial_stance(), steps), nao, params.com_height)


def test_twist_is_clipped_to_the_step_limits():
    d = step_motion(Twist(vx=10.0, vy=-10.0, wz=10.0), T_STEP, LIM)
    np.testing.assert_allclose(d, [LIM.max_forward, -LIM.max_lateral, LIM.max_turn])
    d = step_motion(Twist(vx=-10.0), T_STEP, LIM)
    assert d[0] == -LIM.max_backward


def test_zero_twist_stands_still_or_closes_the_stance():
    assert twist_steps(initial_stance(), Twist(), T_STEP, LIM, n_steps=4) == []
    # staggered stance (left 3 cm ahead): one step of the right foot beside the left one
    stance = initial_stance()
    stance["left"] = Footstep("left", 0.03, 0.1, 0.0)
    steps = twist_steps(stance, Twist(), T_STEP, LIM, n_steps=4, first="right")
    assert len(steps) == 1 and steps[0].side == "right"
    assert (steps[0].x, steps[0].y, steps[0].theta) == pytest.approx((0.03, 0.0, 0.0))


def test_bad_twist_is_refused():
    with pytest.raises(FootstepError, match="vx = nan"):
        Twist(vx=float("nan"))
    with pytest.raises(FootstepError, match="step period"):
        twist_steps(initial_stance(), Twist(vx=0.1), 0.0, LIM, n_steps=2)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    vx=st.floats(-0.2, 0.2), vy=st.floats(-0.1, 0.1), wz=st.floats(-0.5, 0.5), n=st.integers(1, 6)
)
def test_every_twist_gives_walkable_steps_that_end_side_by_side(nao, params, vx, vy, wz, n):
    steps = twist_steps(initial_stance(), Twist(vx, vy, wz), T_STEP, LIM, n_steps=n)
    if not steps:
        return
    validate_plan(FootstepPlan(initial_stance(), steps), nao, params.com_height)
    end = _walk(steps)[-1]
    # side by side (to the 0.1 mm closing tolerance): parallel, 0.1 m apart, no stagger
    r, l = end["right"], end["left"]
    assert math.remainder(l.theta - r.theta, 2 * math.pi) == pytest.approx(0.0, abs=1e-4)
    local = np.array(
        [[math.cos(r.theta), math.sin(r.theta)], [-math.sin(r.theta), math.cos(r.theta)]]
    ) @ (l.position - r.position)
    np.testing.assert_allclose(local, [0.0, 0.1], atol=1e-4)
    # no sole overlap, checked conservatively: every corner of the landing sole lies beyond
    # the support sole's inner edge (B-Human sole dimensions, params/nao.yaml)
    sole = nao.params.sole
    feet = dict(initial_stance())
    for f in steps:
        sup = feet["right" if f.side == "left" else "left"]
        sigma = 1.0 if f.side == "left" else -1.0
        corners = np.array(
            [
                [x, y]
                for x in (sole.front, -sole.back)
                for y in (sigma * sole.outer, -sigma * sole.inner)
            ]
        )
        world = (
            corners
            @ np.array(
                [[math.cos(f.theta), math.sin(f.theta)], [-math.sin(f.theta), math.cos(f.theta)]]
            )
            + f.position
        )
        c, s = math.cos(sup.theta), math.sin(sup.theta)
        y_local = -s * (world[:, 0] - sup.x) + c * (world[:, 1] - sup.y)
        assert np.all(sigma * y_local > sole.inner)
        feet[f.side] = f


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    vx=st.floats(-0.2, 0.2), vy=st.floats(-0.1, 0.1), wz=st.floats(-0.5, 0.5), k=st.integers(1, 4)
)
def test_a_replan_at_a_boundary_continues_the_same_steps(vx, vy, wz, k):
    """Replanning from the stance after k steps (the node does it every step) with the same
    twist gives the steps the first plan would have walked next."""
    tw = Twist(vx, vy, wz)
    chain = twist_steps(initial_stance(), tw, T_STEP, LIM, n_steps=k + 3)
    if len(chain) < k + 3:
        return  # a zero twist: nothing to continue
    stance = _walk(chain[:k])[-1]
    again = twist_steps(stance, tw, T_STEP, LIM, n_steps=3, first=chain[k].side)
    for a, b in zip(again[:3], chain[k : k + 3]):
        assert a.side == b.side
        np.testing.assert_allclose([a.x, a.y, a.theta], [b.x, b.y, b.theta], atol=1e-12)
