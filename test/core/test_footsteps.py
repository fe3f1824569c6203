"""Footstep tables -> absolute footsteps (Fig. 4.1), and the refusal of plans NAO cannot walk."""

import math

import numpy as np
import pytest
import yaml

from wpg_core.config import PatternParams
from wpg_core.footsteps import (
    SCENARIOS,
    Footstep,
    FootstepError,
    FootstepPlan,
    FootstepTable,
    apply_overrides,
    leg_reach,
    load_footstep_table,
    plan_from_table,
    scenario_path,
    table_from_dict,
    validate_plan,
)

Z_C = 0.27


def _plan(name):
    return plan_from_table(load_footstep_table(scenario_path(name)))


def _table(rows, **extra):
    return table_from_dict({"steps": [list(r) for r in rows], **extra}, "test")


def _pose(f):
    return (f.side, f.x, f.y, f.theta)


def _refuse(rows, nao, match):
    with pytest.raises(FootstepError, match=match) as info:
        validate_plan(plan_from_table(_table(rows)), nao, Z_C)
    assert "\n" not in str(info.value)
    return str(info.value)


FORWARD = [[0.0, 0.1125, 0]] + [[0.05, -0.1125 if n % 2 == 0 else 0.1125, 0] for n in range(2, 11)]


def test_table_file_reads_degrees_as_radians():
    table = load_footstep_table(scenario_path("curve"))
    assert table.steps.shape == (12, 3)
    assert table.steps[0, 2] == pytest.approx(math.pi / 12)  # 15 deg
    assert table.steps[5, 2] == pytest.approx(-math.pi / 12)  # -15 deg
    np.testing.assert_allclose(table.landmark, [1.0, 1.0, 0.5])
    assert table.overrides == {}


def test_forward_by_hand():
    plan = _plan("forward")
    assert [f.side for f in plan.steps] == ["left", "right"] * 5
    # step n lands at x = 0.05 (n - 1); left at y = 0.1125, right at y = 0
    assert _pose(plan.steps[0]) == pytest.approx(("left", 0.0, 0.1125, 0.0))
    assert _pose(plan.steps[1]) == pytest.approx(("right", 0.05, 0.0, 0.0))
    assert _pose(plan.steps[2]) == pytest.approx(("left", 0.10, 0.1125, 0.0))
    assert _pose(plan.steps[9]) == pytest.approx(("right", 0.45, 0.0, 0.0))
    assert plan.initial["right"].position == pytest.approx([0.0, 0.0])
    assert plan.initial["left"].position == pytest.approx([0.0, 0.1])


def test_backward_by_hand():
    plan = _plan("backward")
    assert _pose(plan.steps[2]) == pytest.approx(("left", -0.10, 0.1125, 0.0))
    assert _pose(plan.steps[9]) == pytest.approx(("right", -0.45, 0.0, 0.0))


def test_curve_composes_yaw():
    plan = _plan("curve")
    # step 1 in the right sole frame (identity): (0.05, 0.1125), 15 deg
    assert _pose(plan.steps[0]) == pytest.approx(("left", 0.05, 0.1125, math.radians(15)))
    # step 2 = step 1 + R(15 deg) (0.05, -0.1125), heading 25 deg:
    # cos 15 = 0.9659258, sin 15 = 0.2588190
    # dx = 0.05 * 0.9659258 + 0.1125 * 0.2588190 = 0.0774134
    # dy = 0.05 * 0.2588190 - 0.1125 * 0.9659258 = -0.0957257
    assert _pose(plan.steps[1]) == pytest.approx(
        ("right", 0.1274134, 0.0167743, math.radians(25)), abs=1e-6
    )
    # headings: 15, 25, 40, 50, 50, 35, 25, 10, 0, 0, 0, 0 deg
    assert [math.degrees(f.theta) for f in plan.steps] == pytest.approx(
        [15, 25, 40, 50, 50, 35, 25, 10, 0, 0, 0, 0]
    )


def test_turn_by_hand():
    plan = _plan("turn")
    assert _pose(plan.steps[0]) == pytest.approx(("left", 0.0, 0.1125, math.radians(10)))
    # (0, 0.1125) + R(10 deg)(0, -0.1125) = (0.1125 sin 10, 0.1125 (1 - cos 10))
    assert _pose(plan.steps[1]) == pytest.approx(
        ("right", 0.0195353, 0.0017091, math.radians(20)), abs=1e-6
    )
    assert math.degrees(plan.steps[-1].theta) == pytest.approx(100.0)


def test_right_foot_first_when_sy_negative():
    plan = plan_from_table(_table([[0.0, -0.1125, 0], [0.05, 0.1125, 0]]))
    assert [f.side for f in plan.steps] == ["right", "left"]
    # step 1 is in the frame of the left sole (0, 0.1)
    assert plan.steps[0].position == pytest.approx([0.0, -0.0125])
    assert plan.steps[1].position == pytest.approx([0.05, 0.1])


@pytest.mark.parametrize("name", SCENARIOS)
def test_seed_tables_pass(name, nao):
    validate_plan(_plan(name), nao, Z_C)


def test_se3_and_position():
    f = Footstep("left", 0.1, 0.2, math.pi / 2)
    m = f.se3()
    np.testing.assert_allclose(m.translation, [0.1, 0.2, 0.0])
    np.testing.assert_allclose(m.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(f.position, [0.1, 0.2])


def test_leg_reach_by_hand(nao):
    # hips z_c - 0.085 above the floor, ankles 0.04511 above it, leg 0.1 + 0.10274
    h = 0.27 - 0.085 - 0.04511
    assert leg_reach(nao, 0.27) == pytest.approx(math.sqrt(0.20274**2 - h**2))
    assert leg_reach(nao, 0.27) == pytest.approx(0.14675, abs=1e-5)
    with pytest.raises(FootstepError, match="com_height"):
        leg_reach(nao, 0.40)  # hips higher than the straight legs reach


def test_nan_refused(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "steps:\n  - [0.0, 0.1125, 0]\n  - [0.05, -0.1125, 0]\n"
        "  - [0.05, 0.1125, 0]\n  - [.nan, -0.1125, 0]\n"
    )
    assert math.isnan(yaml.safe_load(path.read_text())["steps"][3][0])
    with pytest.raises(FootstepError, match=r"step 4: sx = nan is not a finite number") as info:
        load_footstep_table(path)
    assert "\n" not in str(info.value)


def test_non_number_and_unknown_key_refused():
    with pytest.raises(FootstepError, match=r"step 1: sy = 'a' is not a number"):
        _table([[0.0, "a", 0]])
    with pytest.raises(FootstepError, match=r"unknown key\(s\) \['t_sss'\]"):
        _table([[0.0, 0.1125, 0]], t_sss=0.5)
    with pytest.raises(FootstepError, match="step 1: sy = 0"):
        plan_from_table(_table([[0.0, 0.0, 0]]))


def test_overrides_map_to_params():
    table = _table([[0.0, 0.1125, 0]], t_ss=0.5, z_c=0.26)
    assert table.overrides == {"timing.t_ss": 0.5, "com_height": 0.26}
    params = apply_overrides(PatternParams(), table)
    assert params.timing.t_ss == 0.5 and params.com_height == 0.26
    with pytest.raises(FootstepError, match="t_ds = -0.1"):
        _table([[0.0, 0.1125, 0]], t_ds=-0.1)


def test_long_step_refused(nao):
    rows = [list(r) for r in FORWARD]
    rows[2][0] = 0.3  # 0.3 m forward on step 3
    msg = _refuse(rows, nao, r"step 3: 0\.300 m from the support foot")
    assert "exceeds the leg reach 0.293 m" in msg


def test_crossing_refused(nao):
    rows = [list(r) for r in FORWARD]
    rows[1][1] = +0.1125  # right foot placed left of the left foot
    _refuse(rows, nao, r"step 2: the right foot would cross the left foot")


def test_overlap_refused(nao):
    rows = [list(r) for r in FORWARD]
    rows[1][1] = -0.05  # feet 5 cm apart: soles 7.76 cm wide inside
    _refuse(rows, nao, r"step 2: the right foot would overlap the left foot")


def test_turn_too_large_refused(nao):
    _refuse([[0.0, 0.1125, 45]], nao, r"step 1: the feet would be turned 45\.0 deg apart")
    validate_plan(plan_from_table(_table([[0.0, 0.1125, 45]])), nao, Z_C, max_turn=math.pi / 3)


def test_wrong_alternation_refused(nao):
    # in a table the sides alternate by construction: two sy > 0 put the right foot on the left
    _refuse([[0.0, 0.1125, 0], [0.05, 0.1125, 0]], nao, "step 2: the right foot would cross")
    # in a plan given directly, the same foot twice
    plan = _plan("forward")
    bad = FootstepPlan(
        initial=plan.initial, steps=[plan.steps[0], Footstep("left", 0.05, 0.1125, 0.0)]
    )
    with pytest.raises(FootstepError, match="step 2: the left foot moves twice in a row"):
        validate_plan(bad, nao, Z_C)


def test_nan_in_plan_refused(nao):
    plan = _plan("forward")
    plan.steps[4] = Footstep("left", float("nan"), 0.1125, 0.0)
    with pytest.raises(FootstepError, match="step 5: x = nan is not a finite number"):
        validate_plan(plan, nao, Z_C)


def test_scenario_path():
    assert scenario_path("forward").name == "forward.yaml"
    with pytest.raises(FootstepError, match="sideways"):
        scenario_path("sideways")


def test_table_dataclass_is_frozen():
    t = FootstepTable(steps=np.zeros((1, 3)), landmark=None, overrides={}, source="x")
    with pytest.raises(AttributeError):
        t.source = "y"
