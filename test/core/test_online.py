"""wpg_core.online: the sliced ZMP window against the per-sample targets it stands for."""

import numpy as np

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import FootstepTable, initial_stance, plan_from_table
from wpg_core.online import WalkSchedule

STEPS = np.array([[0.0, 0.1125, 0.0], [0.05, -0.1125, 0.1], [0.05, 0.1125, 0.1]])


def _window_by_samples(schedule, k, n):
    return np.array([schedule.sample(j).zmp_ref for j in range(k, k + n)])


def test_zmp_window_equals_the_samples_across_idle_walk_and_end():
    params = load_pattern_params()
    schedule = WalkSchedule(params, initial_stance())
    n = params.preview.horizon + 1
    assert np.array_equal(schedule.zmp_window(0, n), _window_by_samples(schedule, 0, n))
    plan = plan_from_table(
        FootstepTable(steps=STEPS, landmark=np.zeros(3), overrides={}, source="test")
    )
    start = 50
    schedule.set_plan(plan, start, 0)
    end = schedule.walk.end
    # windows before the start, straddling it, inside, straddling the end, after the end
    for k in (0, start - n, start - 3, start, start + 7, end - n + 1, end - 5, end, end + 9):
        k = max(k, 0)
        got = schedule.zmp_window(k, n)
        assert got.shape == (n, 2)
        assert np.array_equal(got, _window_by_samples(schedule, k, n)), k
    # the walk moved the ZMP: after the end it rests between the final soles, not the first
    last = schedule.zmp_window(end + 1, 1)[0]
    soles = plan.soles()
    assert np.allclose(last, 0.5 * (soles[-1].position + soles[-2].position), atol=1e-12)
    assert np.linalg.norm(last - schedule.zmp_window(0, 1)[0]) > 0.05


def test_a_second_walk_starts_from_where_the_first_one_ended():
    """After a walk has ended (frontier past its end), a new plan must start from that walk's
    last two soles, not from the stance before it (the preview controller refused a second goal
    after a finished walk)."""
    import pytest

    from wpg_core.footsteps import FootstepPlan
    from wpg_core.online import ScheduleError

    params = load_pattern_params()
    schedule = WalkSchedule(params, initial_stance())
    first = plan_from_table(
        FootstepTable(steps=STEPS, landmark=np.zeros(3), overrides={}, source="test")
    )
    schedule.set_plan(first, 10, 0)
    end = schedule.walk.end
    soles = first.soles()
    ended = {soles[-1].side: soles[-1], soles[-2].side: soles[-2]}
    again = plan_from_table(
        FootstepTable(steps=STEPS[1:], landmark=np.zeros(3), overrides={}, source="test"),
        initial=ended,
    )
    with pytest.raises(ScheduleError, match="robot stands at"):  # from the old stance: refused
        schedule.set_plan(FootstepPlan(initial_stance(), again.steps), end + 5, end + 5)
    schedule.set_plan(again, end + 5, end + 5)
    assert schedule.walk.start == end + 5
    for side in ("left", "right"):  # standing before it on the first walk's final soles
        np.testing.assert_array_equal(schedule.sample(end + 2).feet[side][:2], ended[side].position)
