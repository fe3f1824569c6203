"""ZMP reference timeline: durations by hand, continuity, the ZMP on the support sole and inside
the support polygon."""

import numpy as np
import pytest

from wpg_core.config import TimingParams
from wpg_core.footsteps import SCENARIOS, load_footstep_table, plan_from_table, scenario_path
from wpg_core.zmp_reference import (
    build_timeline,
    phase_kinds,
    support_polygon,
    support_sides,
    zmp_reference,
)

T = 0.01
# Fixed here (not the params/ defaults) so that the hand counts below stay true.
TIMING = TimingParams(
    t_ss=0.6, t_ds=0.1, start_hold=0.1, start_shift=0.3, end_shift=0.3, end_hold=0.6
)


def _timeline(name, timing=TIMING):
    return build_timeline(plan_from_table(load_footstep_table(scenario_path(name))), timing, T)


def _inside(point, polygon, tol=1e-12):
    """Point in a counter-clockwise convex polygon: left of (or on) every edge."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (point[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (point[0] - a[:, 0])
    return bool(np.all(cross >= -tol))


def test_forward_duration_by_hand():
    # start_hold 0.1 + start_shift 0.3 + 10 single supports of 0.6 + 9 double supports of 0.1
    # (none after the last step) + end_shift 0.3 + end_hold 0.6 = 8.2 s -> K = 820 + 1
    tl = _timeline("forward")
    assert tl.duration == pytest.approx(0.1 + 0.3 + 10 * 0.6 + 9 * 0.1 + 0.3 + 0.6)
    assert tl.duration == pytest.approx(8.2)
    assert tl.n_samples == 821
    assert tl.times()[-1] == pytest.approx(8.2)
    assert len(tl.segments) == 2 + 10 + 9 + 2
    kinds = phase_kinds(tl)
    assert np.count_nonzero(kinds == "single") == 10 * 60  # 60 samples in each [t0, t1)


def test_curve_duration_by_hand():
    # 12 steps: 0.4 + 12 * 0.6 + 11 * 0.1 + 0.9 = 9.6 s
    tl = _timeline("curve")
    assert tl.duration == pytest.approx(9.6)
    assert tl.n_samples == 961


def test_other_timing():
    timing = TimingParams(
        t_ss=0.5, t_ds=0.2, start_hold=0.0, start_shift=0.2, end_shift=0.2, end_hold=0.0
    )
    tl = _timeline("turn", timing)
    # start_hold and end_hold of zero length are left out
    assert len(tl.segments) == 1 + 10 + 9 + 1
    assert tl.duration == pytest.approx(0.2 + 10 * 0.5 + 9 * 0.2 + 0.2)


def test_start_and_end_forward():
    tl = _timeline("forward")
    zmp = zmp_reference(tl)
    # start: midway between the initial soles (0, 0) and (0, 0.1)
    np.testing.assert_allclose(zmp[:11], np.tile([0.0, 0.05], (11, 1)), atol=1e-15)
    # after start_shift (t = 0.4 s) on the right sole (the left foot moves first)
    np.testing.assert_allclose(zmp[40], [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(zmp[25], [0.0, 0.025], atol=1e-12)  # halfway through the shift
    # end: midway between the last two soles, left (0.40, 0.1125) and right (0.45, 0)
    np.testing.assert_allclose(zmp[-61:], np.tile([0.425, 0.05625], (61, 1)), atol=1e-12)


@pytest.mark.parametrize("name", SCENARIOS)
def test_zmp_continuous(name):
    tl = _timeline(name)
    for a, b in zip(tl.segments, tl.segments[1:]):
        assert a.t1 == pytest.approx(b.t0)
        np.testing.assert_allclose(a.zmp1, b.zmp0, atol=1e-15)
    zmp = zmp_reference(tl)
    # fastest ramp: a double support moving between feet at most 0.13 m apart in 0.1 s
    jumps = np.linalg.norm(np.diff(zmp, axis=0), axis=1)
    assert jumps.max() <= 0.13 / 0.1 * T + 1e-12


@pytest.mark.parametrize("name", SCENARIOS)
def test_zmp_on_support_sole_in_single_support(name):
    tl = _timeline(name)
    zmp = zmp_reference(tl)
    sides = support_sides(tl)
    t = tl.times()
    plan = tl.plan
    soles = [plan.initial[plan.first_support], *plan.steps]  # p_0 ... p_N
    singles = [s for s in tl.segments if s.kind == "single"]
    assert len(singles) == len(plan.steps)
    for n, seg in enumerate(singles):
        k = (t >= seg.t0 - 1e-9) & (t < seg.t1 - 1e-9)
        assert np.count_nonzero(k) == 60
        np.testing.assert_allclose(zmp[k], np.tile(soles[n].position, (60, 1)), atol=1e-15)
        assert set(sides[k]) == {soles[n].side}
        assert seg.swing_side != seg.support
        assert seg.swing_to == soles[n + 1]


@pytest.mark.parametrize("name", SCENARIOS)
def test_zmp_inside_support_polygon(name, nao):
    tl = _timeline(name)
    zmp = zmp_reference(tl)
    kinds = phase_kinds(tl)
    for k in range(tl.n_samples):
        poly = support_polygon(tl, k, nao)
        assert _inside(zmp[k], poly), (name, k)
        # single support: the sole rectangle, 0.16 m x 0.08880 m
        if kinds[k] == "single":
            x, y = poly[:, 0], poly[:, 1]
            area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
            assert len(poly) == 4
            assert area == pytest.approx((0.110 + 0.050) * (0.03878 + 0.05002))


def test_double_support_polygon_is_hull_of_both_feet(nao):
    tl = _timeline("forward")
    poly = support_polygon(tl, 0, nao)  # initial stance: right (0, 0), left (0, 0.1)
    # both soles aligned: the hull is the rectangle x in [-0.05, 0.11], y in [-0.05002, 0.15002]
    assert len(poly) == 4
    np.testing.assert_allclose(np.sort(poly[:, 0]), [-0.05, -0.05, 0.11, 0.11])
    np.testing.assert_allclose(np.sort(poly[:, 1]), [-0.05002, -0.05002, 0.15002, 0.15002])


def test_support_sides_forward():
    tl = _timeline("forward")
    sides = support_sides(tl)
    assert sides[0] == "right"  # start: the side that supports next
    assert sides[45] == "right"  # first single support (t = 0.45 s)
    assert sides[105] == "left"  # second single support (t = 1.05 s)
