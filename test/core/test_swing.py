"""Floating-foot trajectories (sec. 3.4.1): boundary conditions of the cubic and the corrected
linear profiles, and the feet of a whole walk."""

import math

import numpy as np
import pytest

from wpg_core.config import TimingParams
from wpg_core.footsteps import (
    Footstep,
    FootstepPlan,
    load_footstep_table,
    plan_from_table,
    scenario_path,
)
from wpg_core.swing import cubic_height, cubic_swing, feet_trajectories, linear_height, linear_swing
from wpg_core.zmp_reference import build_timeline

TI, TSS, ZE = 0.4, 0.6, 0.0405  # t_i, T_ss, z_elev = 0.15 z_c
TM, TF = TI + TSS / 2, TI + TSS
H = 1e-6


def _d(f, t):
    """Central finite difference."""
    return (f(t + H) - f(t - H)) / (2 * H)


def test_cubic_boundary_conditions():
    s = lambda t: cubic_swing(0.05, 0.15, t, TI, TSS)
    assert s(TI) == pytest.approx(0.05, abs=1e-15)
    assert s(TF) == pytest.approx(0.15, abs=1e-15)
    assert s(TM) == pytest.approx(0.10)  # symmetric cubic: midpoint at t_m
    # zero velocity at lift-off and touch-down (one-sided differences, O(h) accurate)
    assert abs((s(TI + H) - s(TI)) / H) < 1e-4
    assert abs((s(TF) - s(TF - H)) / H) < 1e-4
    # the largest speed, 1.5 Δ / T_ss, at t_m
    assert _d(s, TM) == pytest.approx(1.5 * 0.1 / TSS, rel=1e-6)


def test_cubic_height_boundary_conditions():
    z = lambda t: cubic_height(t, TI, TSS, ZE)
    assert z(TI) == 0.0 and z(TF) == pytest.approx(0.0, abs=1e-18)
    assert z(TM) == pytest.approx(ZE)  # apex z_elev at t_m
    assert abs(_d(z, TM)) < 1e-6  # ... with zero vertical velocity
    assert abs((z(TI + H) - z(TI)) / H) < 1e-4
    assert abs((z(TF) - z(TF - H)) / H) < 1e-4
    t = np.linspace(TI, TF, 601)
    assert np.all(z(t) <= ZE + 1e-15) and np.all(z(t) >= 0.0)
    # eq. 3.18 as printed, first branch, at a quarter: 3 z (τ/h)² - 2 z (τ/h)³, τ/h = 1/2
    assert z(TI + TSS / 4) == pytest.approx(ZE * (3 / 4 - 2 / 8))


def test_linear_corrected():
    s = lambda t: linear_swing(0.05, 0.15, t, TI, TSS)
    assert s(TI) == pytest.approx(0.05) and s(TF) == pytest.approx(0.15)
    # through the midpoint of the swing at t_m; the seed's eq. 3.15 ("+ p_n^ref") would put the
    # floating foot on the support foot p_n there
    assert s(TM) == pytest.approx(0.10)
    assert _d(s, TM) == pytest.approx(0.1 / TSS)
    z = lambda t: linear_height(t, TI, TSS, ZE)
    assert z(TI) == 0.0 and z(TF) == pytest.approx(0.0, abs=1e-17)
    assert z(TM) == pytest.approx(ZE)
    # continuous at t_m (the seed's z_elev / T_ss slope jumps from z_elev/2 to z_elev there)
    assert z(TM - 1e-9) == pytest.approx(ZE, rel=1e-6)
    assert z(TM + 1e-9) == pytest.approx(ZE, rel=1e-6)
    seed_first_branch_at_tm = ZE / TSS * (TM - TI)
    assert seed_first_branch_at_tm == pytest.approx(ZE / 2)  # the typo, for the record
    assert _d(z, TI + 0.1) == pytest.approx(ZE / (TSS / 2))


def test_clipped_outside_single_support():
    assert cubic_swing(1.0, 2.0, TI - 0.1, TI, TSS) == 1.0
    assert cubic_swing(1.0, 2.0, TF + 0.1, TI, TSS) == 2.0
    assert cubic_height(TF + 0.1, TI, TSS, ZE) == 0.0
    assert linear_height(TI - 0.1, TI, TSS, ZE) == 0.0


@pytest.mark.parametrize("profile", ["cubic", "linear"])
@pytest.mark.parametrize("name", ["forward", "curve", "turn"])
def test_walk_feet(name, profile):
    plan = plan_from_table(load_footstep_table(scenario_path(name)))
    tl = build_timeline(plan, TimingParams(), 0.01)
    feet = feet_trajectories(tl, ZE, profile)
    t = tl.times()
    assert feet["left"].shape == feet["right"].shape == (tl.n_samples, 4)
    # start in the initial stance, end on the last footsteps
    np.testing.assert_allclose(feet["right"][0], [0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(feet["left"][0], [0, 0.1, 0, 0], atol=1e-15)
    for side in ("left", "right"):
        last = [f for f in plan.steps if f.side == side][-1]
        np.testing.assert_allclose(feet[side][-1], [last.x, last.y, 0.0, last.theta], atol=1e-12)
    for seg in tl.segments:
        inside = (t >= seg.t0 - 1e-9) & (t < seg.t1 - 1e-9)
        if seg.kind == "double":
            for side in ("left", "right"):
                assert np.all(feet[side][inside, 2] == 0.0)
            continue
        sup = feet[seg.support][inside]
        # the support foot is still, flat, on its footstep
        assert np.all(sup == sup[0])
        foot = seg.stance[0]
        np.testing.assert_allclose(sup[0], [foot.x, foot.y, 0.0, foot.theta], atol=1e-15)
        sw = feet[seg.swing_side]
        k0 = int(np.argmax(inside))
        k1 = k0 + int(np.count_nonzero(inside))  # first sample after: landed
        a, b = seg.swing_from, seg.swing_to
        np.testing.assert_allclose(sw[k0], [a.x, a.y, 0.0, a.theta], atol=1e-15)
        np.testing.assert_allclose(sw[k1], [b.x, b.y, 0.0, b.theta], atol=1e-12)
        km = k0 + (k1 - k0) // 2  # t_m falls on a sample (0.6 s / 2)
        assert sw[km, 2] == pytest.approx(ZE)
        assert sw[inside, 2].max() == pytest.approx(ZE)
        if profile == "cubic":
            # zero velocity at lift-off and touch-down: the first/last sample steps are O(T²)
            step0 = np.abs(sw[k0 + 1, :2] - sw[k0, :2]).max()
            step1 = np.abs(sw[k1, :2] - sw[k1 - 1, :2]).max()
            span = np.abs(np.array([b.x - a.x, b.y - a.y])).max()
            assert step0 <= 3 * span * (0.01 / 0.6) ** 2 + 1e-15
            assert step1 <= 3 * span * (0.01 / 0.6) ** 2 + 1e-15


def test_yaw_shortest_angle():
    start = Footstep("left", 0.0, 0.1, math.radians(170))
    plan = FootstepPlan(
        initial={"right": Footstep("right", 0.0, 0.0, 0.0), "left": start},
        steps=[Footstep("left", 0.0, 0.1, math.radians(-170))],
    )
    tl = build_timeline(plan, TimingParams(), 0.01)
    feet = feet_trajectories(tl, ZE)
    seg = next(s for s in tl.segments if s.kind == "single")
    km = int(round((seg.t0 + seg.t1) / 2 / 0.01))
    # halfway from 170 deg to -170 deg the short way: 180 deg (not 0)
    assert math.cos(feet["left"][km, 3]) == pytest.approx(-1.0)
    yaw = feet["left"][:, 3]
    assert np.abs(np.diff(yaw)).max() < math.radians(2)  # no 340 deg sweep, no 2π jump
    assert math.cos(yaw[-1] - math.radians(-170)) == pytest.approx(1.0)


def test_bad_profile():
    plan = plan_from_table(load_footstep_table(scenario_path("forward")))
    tl = build_timeline(plan, TimingParams(), 0.01)
    with pytest.raises(ValueError, match="quintic"):
        feet_trajectories(tl, ZE, "quintic")
