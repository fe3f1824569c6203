"""Footstep planner (wpg_core.planner) and ``wpg plan``: feasibility, obstacles, step counts."""

import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from wpg_core.footsteps import initial_stance, load_footstep_table, plan_from_table, validate_plan
from wpg_core.planner import (
    PlannerError,
    PlannerLimits,
    circle,
    load_planner_config,
    plan_to_goal,
    polygon,
)

# -- independent geometry (no code shared with the planner) ------------------------------------


def _seg_point(p, a, b):
    p, a, b = map(np.asarray, (p, a, b))
    ab = b - a
    t = 0.0 if not ab.any() else min(1.0, max(0.0, float((p - a) @ ab / (ab @ ab))))
    return float(np.linalg.norm(p - (a + t * ab)))


def _segments_cross(a, b, c, d):
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    return (orient(a, b, c) * orient(a, b, d) < 0) and (orient(c, d, a) * orient(c, d, b) < 0)


def _inside(p, poly):
    """p inside the convex polygon (either orientation)."""
    s = [
        np.sign(
            (poly[(i + 1) % len(poly)][0] - poly[i][0]) * (p[1] - poly[i][1])
            - (poly[(i + 1) % len(poly)][1] - poly[i][1]) * (p[0] - poly[i][0])
        )
        for i in range(len(poly))
    ]
    return all(v >= 0 for v in s) or all(v <= 0 for v in s)


def _edges(poly):
    return (
        [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]
        if len(poly) > 2
        else [(poly[0], poly[-1])]
    )


def _dist(shape, obs):
    """Distance between a polygon/segment ``shape`` (list of points) and an obstacle dict."""
    if obs["kind"] == "circle":
        c, r = obs["c"], obs["r"]
        if len(shape) > 2 and _inside(c, shape):
            return -r
        return min(_seg_point(c, a, b) for a, b in _edges(shape)) - r
    poly = obs["v"]
    if any(_inside(p, poly) for p in shape) or (
        len(shape) > 2 and any(_inside(q, shape) for q in poly)
    ):
        return 0.0
    best = math.inf
    for a, b in _edges(shape):
        for c, d in _edges(poly):
            if _segments_cross(a, b, c, d):
                return 0.0
            best = min(
                best,
                _seg_point(a, c, d),
                _seg_point(b, c, d),
                _seg_point(c, a, b),
                _seg_point(d, a, b),
            )
    return best


def _check_clear(plan, nao, obstacles, margin):
    """Every landing sole ≥ margin and every swing sweep ≥ half width + margin from obstacles."""
    half = 0.5 * (nao.sole.inner + nao.sole.outer)
    feet = dict(plan.initial)
    for n, foot in enumerate(plan.steps, start=1):
        old = feet[foot.side]
        corners = nao.sole.corners(foot.side)
        centre = corners.mean(axis=0)
        sole = list(foot.to_world(corners))
        sweep = [old.to_world(centre), foot.to_world(centre)]
        for k, o in enumerate(obstacles, start=1):
            assert _dist(sole, o) >= margin - 1e-9, f"step {n}: sole within margin of {k}"
            assert _dist(sweep, o) >= half + margin - 1e-9, f"step {n}: sweep hits {k}"
        feet[foot.side] = foot


def _obs_dict(o):
    if o.kind == "circle":
        return {"kind": "circle", "c": o.vertices[0], "r": o.radius}
    return {"kind": "polygon", "v": list(o.vertices)}


# -- tests -------------------------------------------------------------------------------------


@pytest.mark.parametrize("goal", [(1.0, 0.05, 0.0), (2.0, 0.05, 0.0), (1.2, 1.25, math.pi / 4)])
def test_open_floor_step_count_near_lower_bound(goal, params, nao, cfg):
    plan = plan_to_goal(initial_stance(), goal, params, nao)
    validate_plan(plan, nao, params.com_height)
    bound = math.hypot(goal[0], goal[1] - 0.05) / cfg.step_x.max
    assert len(plan.steps) <= 1.2 * bound, (len(plan.steps), bound)
    # ends side by side at the goal
    left, right = (
        [f for f in plan.steps if f.side == "left"][-1],
        [f for f in plan.steps if f.side == "right"][-1],
    )
    mid = 0.5 * (left.position + right.position)
    assert np.allclose(mid, goal[:2], atol=1e-9) and abs(left.theta - goal[2]) < 1e-9
    assert np.isclose(np.linalg.norm(left.position - right.position), cfg.separation)


def test_turn_in_place_when_only_theta_changes(params, nao):
    plan = plan_to_goal(initial_stance(), (0.0, 0.05, 1.2), params, nao)
    validate_plan(plan, nao, params.com_height)
    # either foot may lead (a toe-in step of the right foot first costs less than a longer
    # left-first sequence); the yaw only grows towards the goal's
    yaws = [f.theta for f in plan.steps]
    assert all(0.0 <= y <= 1.2 + 1e-9 for y in yaws) and yaws[-1] == pytest.approx(1.2)
    for f in plan.steps:
        assert np.hypot(f.x, f.y - 0.05) < 0.12
    assert len(plan.steps) <= 8


def test_goal_at_the_stance_gives_no_steps(params, nao):
    assert plan_to_goal(initial_stance(), (0.0, 0.05, 0.0), params, nao).steps == []


def test_goal_inside_obstacle_one_line_error(params, nao):
    obs = [circle((2.0, 2.0), 0.1), circle((1.0, 0.0), 0.3)]
    with pytest.raises(PlannerError, match=r"^goal \(1\.000, 0\.050\) is inside obstacle 2$"):
        plan_to_goal(initial_stance(), (1.0, 0.05, 0.0), params, nao, obstacles=obs)


def test_unreachable_goal_one_line_error(params, nao, cfg):
    ring = [
        polygon(
            [
                (0.6 * math.cos(a), 0.05 + 0.6 * math.sin(a)),
                (0.6 * math.cos(b), 0.05 + 0.6 * math.sin(b)),
                (0.8 * math.cos(b), 0.05 + 0.8 * math.sin(b)),
                (0.8 * math.cos(a), 0.05 + 0.8 * math.sin(a)),
            ]
        )
        for a, b in zip(
            np.linspace(0, 2 * math.pi, 13)[:-1], np.linspace(0, 2 * math.pi, 13)[1:] + 0.01
        )
    ]
    import dataclasses

    small = dataclasses.replace(cfg, max_expansions=3000)
    with pytest.raises(PlannerError) as exc:
        plan_to_goal(initial_stance(), (1.5, 0.05, 0.0), params, nao, obstacles=ring, config=small)
    msg = str(exc.value)
    assert "\n" not in msg and "unreachable" in msg


def test_plan_avoids_obstacles(params, nao, cfg):
    obs = [
        circle((0.6, 0.4), 0.15),
        polygon([(1.0, -0.4), (1.2, -0.4), (1.2, -0.18), (1.0, -0.18)]),
    ]
    plan = plan_to_goal(initial_stance(), (1.5, 0.05, 0.0), params, nao, obstacles=obs)
    assert len(plan.steps) < 40
    validate_plan(plan, nao, params.com_height)
    _check_clear(plan, nao, [_obs_dict(o) for o in obs], cfg.margin)


@settings(
    max_examples=30, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    gx=st.floats(-0.4, 1.2),
    gy=st.floats(-0.6, 0.6),
    gt=st.floats(-1.5, 1.5),
    ox=st.floats(0.1, 1.0),
    oy=st.floats(-0.5, 0.5),
    r=st.floats(0.03, 0.15),
    poly=st.booleans(),
)
def test_random_goals_feasible_or_one_line_error(gx, gy, gt, ox, oy, r, poly, params, nao, cfg):
    import dataclasses

    small = dataclasses.replace(cfg, max_expansions=300)
    obs = [
        polygon([(ox - r, oy - r), (ox + r, oy - r), (ox, oy + r)]) if poly else circle((ox, oy), r)
    ]
    try:
        plan = plan_to_goal(
            initial_stance(), (gx, gy, gt), params, nao, obstacles=obs, config=small
        )
    except PlannerError as exc:
        assert "\n" not in str(exc)
        # an exhausted search proves nothing: discarded, not counted as a pass
        assume("expansions" not in str(exc))
        assert (
            "inside obstacle" in str(exc) or "unreachable" in str(exc) or "closer than" in str(exc)
        ), str(exc)
        return
    if plan.steps:
        validate_plan(plan, nao, params.com_height)
        _check_clear(plan, nao, [_obs_dict(o) for o in obs], cfg.margin)


@settings(
    max_examples=25, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    goal=st.tuples(st.floats(-1.0, 2.0), st.floats(-1.0, 1.0), st.floats(-math.pi, math.pi)),
    obs=st.lists(
        st.tuples(
            st.floats(-1.0, 2.0),
            st.floats(-1.0, 1.0),
            st.floats(0.05, 0.2),
            st.floats(0.0, 2.0 * math.pi),
            st.booleans(),
        ),
        min_size=5,
        max_size=5,
    ),
)
def test_random_goals_among_five_obstacles(goal, obs, params, nao, cfg):
    """The bench's random sets (bench/planner.py --random): a plan passes validate_plan and keeps
    every sole and swing sweep clear (independent geometry above), or the error is one line and
    names the goal or the obstacle."""
    import dataclasses

    small = dataclasses.replace(cfg, max_expansions=2000)
    shapes = [
        circle((x, y), r)
        if round_
        else polygon(
            [(x + r * math.cos(a + k * 2.1), y + r * math.sin(a + k * 2.1)) for k in range(3)]
        )
        for x, y, r, a, round_ in obs
    ]
    try:
        plan = plan_to_goal(initial_stance(), goal, params, nao, obstacles=shapes, config=small)
    except PlannerError as exc:
        msg = str(exc)
        assert "\n" not in msg
        assume("expansions" not in msg)  # an exhausted search proves nothing: discarded
        assert "inside obstacle" in msg or "unreachable" in msg or "closer than" in msg, msg
        assert f"({goal[0]:.3f}, {goal[1]:.3f})" in msg or "obstacle" in msg, msg
        return
    if plan.steps:
        validate_plan(plan, nao, params.com_height)
        _check_clear(plan, nao, [_obs_dict(o) for o in shapes], cfg.margin)
        last = {f.side: f for f in plan.steps}
        mid = 0.5 * (
            last.get("left", plan.initial["left"]).position
            + last.get("right", plan.initial["right"]).position
        )
        assert np.allclose(mid, goal[:2], atol=1e-9)


def test_node_call_signature(params, nao):
    """The ROS node calls plan_to_goal(stance, goal, pattern, nao, limits, first=...)."""
    lim = PlannerLimits.from_dict(
        {
            "max_forward": 0.05,
            "max_backward": 0.03,
            "max_lateral": 0.02,
            "max_turn": 0.15,
            "separation": 0.1,
        }
    )
    steps = plan_to_goal(initial_stance(), (0.4, 0.1, 0.3), params, nao, lim, first="right").steps
    assert steps[0].side == "right"
    prev = initial_stance()["left"]
    for f in steps:
        sx, _ = prev.to_local(f.position)
        assert sx <= 0.05 + 1e-9 and abs(f.theta - prev.theta) <= 0.3 + 1e-9
        prev = f


def test_wpg_plan_file_round_trip(tmp_path, params, nao):
    from wpg_ros.cli.main import main

    obs = tmp_path / "obs.yaml"
    obs.write_text(
        yaml.safe_dump({"obstacles": [{"circle": {"center": [0.5, 0.3], "radius": 0.1}}]})
    )
    out = tmp_path / "plan.yaml"
    assert (
        main(
            [
                "plan",
                "--goal",
                "0.8",
                "0.3",
                "0.5",
                "--landmark",
                "1",
                "1",
                "0.5",
                "--obstacles",
                str(obs),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert out.with_suffix(".png").stat().st_size > 0
    table = load_footstep_table(out)
    assert np.allclose(table.landmark, [1, 1, 0.5])
    again = plan_from_table(table)
    direct = plan_to_goal(
        initial_stance(),
        (0.8, 0.3, 0.5),
        params,
        nao,
        obstacles=[circle((0.5, 0.3), 0.1)],
        landmark=(1, 1, 0.5),
    )
    assert [f.side for f in again.steps] == [f.side for f in direct.steps]
    for a, b in zip(again.steps, direct.steps):
        assert np.allclose([a.x, a.y, a.theta], [b.x, b.y, b.theta], atol=1e-7)
    validate_plan(again, nao, params.com_height)


def test_wpg_plan_refuses_goal_in_obstacle(tmp_path, capsys):
    from wpg_ros.cli.main import main

    obs = tmp_path / "obs.yaml"
    obs.write_text(yaml.safe_dump({"obstacles": [{"polygon": [[0.4, 0], [0.6, 0], [0.5, 0.3]]}]}))
    out = tmp_path / "plan.yaml"
    assert (
        main(["plan", "--goal", "0.5", "0.1", "0", "--obstacles", str(obs), "--out", str(out)]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert err == "wpg: error: goal (0.500, 0.100) is inside obstacle 1", err
    assert not out.exists()


def test_point_distance_to_obstacles_by_hand_and_as_a_degenerate_segment():
    """The floor grid's point path of distance_to_obstacle: hand-worked values, and the same as
    the segment path on a zero-length segment."""
    from wpg_core.planner.distance import distance_to_obstacle

    square = polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    disc = circle([0.0, 0.0], 0.5)
    pts = np.array([[2.0, 0.5], [2.0, 2.0], [0.5, 0.5], [-0.3, 0.5], [0.0, -2.0]])
    np.testing.assert_allclose(
        distance_to_obstacle(pts[:, None, :], square),
        [1.0, math.sqrt(2.0), 0.0, 0.3, 2.0],
        atol=1e-12,
    )
    np.testing.assert_allclose(
        distance_to_obstacle(pts[:, None, :], disc),
        np.hypot(pts[:, 0], pts[:, 1]) - 0.5,
        atol=1e-12,
    )
    rng = np.random.default_rng(3)
    p = rng.uniform(-2, 3, size=(200, 2))
    for obs in (square, disc, polygon([[0.2, 0.1], [0.9, 0.4], [0.1, 0.8]])):
        seg = np.repeat(p[:, None, :], 2, axis=1)
        np.testing.assert_allclose(
            distance_to_obstacle(p[:, None, :], obs), distance_to_obstacle(seg, obs), atol=1e-12
        )


def _random_obstacles(rng, n=4):
    out = []
    for _ in range(n):
        c = rng.uniform([0.0, -0.5], [1.0, 0.5])
        r = rng.uniform(0.05, 0.15)
        if rng.random() < 0.5:
            out.append(circle(c, r))
        else:
            a = rng.uniform(0, 2 * math.pi) + np.array([0.0, 2.1, 4.2])
            out.append(polygon(c + r * np.column_stack([np.cos(a), np.sin(a)])))
    return out


def test_floor_grid_clearance_brackets_the_exact_distance_and_open_floor_distance_is_a_bound():
    """The grid's clearance bounds (nearest cell ∓ half a cell diagonal) hold the exact distance
    from a point to the nearest obstacle (independent geometry above); on open floor its path
    distance is at most the straight line (the shortest way there)."""
    from wpg_core.planner.floor_grid import ARRIVAL_DISTANCE, FloorGrid

    rng = np.random.default_rng(11)
    obs = _random_obstacles(rng)
    goals = [np.array([1.5, 0.1]), np.array([1.5, 0.0])]
    grid = FloorGrid([np.zeros(2)] + goals, obs, 0.06, goals, 0.04, 0.8, ARRIVAL_DISTANCE)
    pts = rng.uniform([-1.2, -1.5], [2.6, 1.5], size=(400, 2))  # some off the grid
    look = grid.lookup(pts)
    for p, row in zip(pts, look):
        exact = min(_dist([p, p], _obs_dict(o)) for o in obs)
        assert row[2] - 1e-12 <= max(exact, 0.0) <= row[5] + 1e-12, (p, row[2], exact, row[5])
    # open floor: one small obstacle far behind the robot
    far = [circle((-0.6, 0.0), 0.05)]
    grid = FloorGrid([np.zeros(2)] + goals, far, 0.06, goals, 0.04, 0.8, ARRIVAL_DISTANCE)
    pts = rng.uniform([0.0, -0.6], [2.3, 0.6], size=(300, 2))
    look = grid.lookup(pts)
    for k, g in enumerate(goals):
        assert np.all(look[:, k] <= np.hypot(*(pts - g).T) + 1e-12)


def test_grid_shortcuts_of_the_obstacle_test_agree_with_exact_geometry(params, nao, cfg):
    """Every successor the search keeps or drops (grid clearance shortcuts, exact test for the
    rest) is kept exactly when its landing sole is ≥ margin and its swing sweep ≥ half the sole
    width + margin from every obstacle (independent geometry above)."""
    from wpg_core.footsteps import Footstep, other
    from wpg_core.planner.lattice import step_lattice
    from wpg_core.planner.search import FootstepSearch

    rng = np.random.default_rng(5)
    half = 0.5 * (nao.sole.inner + nao.sole.outer)
    lat = step_lattice(cfg, nao, params.com_height)
    checked = kept = 0
    for _ in range(12):
        obs = _random_obstacles(rng, 5)
        search = FootstepSearch(
            initial_stance(), np.array([1.5, 0.05]), 0.0, params, nao, cfg, obs, None
        )
        od = [_obs_dict(o) for o in obs]
        for _ in range(6):
            side_f = "left" if rng.random() < 0.5 else "right"
            f = np.r_[rng.uniform([0.0, -0.5], [1.0, 0.5]), rng.uniform(-math.pi, math.pi)]
            # the swing foot's previous pose: a lattice step behind the support foot
            act = lat.side_actions[other(side_f)][rng.integers(len(lat.actions))]
            c, s = math.cos(f[2]), math.sin(f[2])
            o = np.array(
                [f[0] + c * -act[0] - s * act[1], f[1] + s * -act[0] + c * act[1], f[2] - act[2]]
            )
            poses, _, _, _, ok = search.expand(side_f, f, o, 0.0)
            mover = other(side_f)
            corners = nao.sole.corners(mover)
            centre = corners.mean(axis=0)
            old = Footstep(mover, *o)
            for pose, k in zip(poses, ok):
                foot = Footstep(mover, *pose)
                sole = list(foot.to_world(corners))
                sweep = [old.to_world(centre), foot.to_world(centre)]
                gaps = [
                    min(_dist(sole, d) for d in od) - cfg.margin,
                    min(_dist(sweep, d) for d in od) - half - cfg.margin,
                ]
                if min(abs(g) for g in gaps) < 1e-7:
                    continue  # on the boundary: rounding decides
                # kept -> clear by the old centre-segment rule too (the swept-sole bound,
                # test_swept_clearance.py, contains it; it may refuse what that rule passed)
                if k:
                    assert min(gaps) > 0.0, (pose, gaps, k)
                checked += 1
                kept += bool(k)
    assert 0 < kept < checked  # both outcomes were exercised


def test_abs_wrap_is_the_distance_to_the_nearest_full_turn():
    from wpg_core.planner.heuristic import abs_wrap

    x = np.random.default_rng(2).uniform(-20.0, 20.0, size=(3, 50))
    want = np.array([[abs(math.remainder(v, 2.0 * math.pi)) for v in row] for row in x])
    np.testing.assert_allclose(abs_wrap(x.copy()), want, atol=1e-12)


def test_polygon_clearance_test_agrees_with_exact_distance():
    """The search's exact test against a polygon (separating axis + vertex-edge distances) says
    'clear' exactly when the independent distance above is at least the required gap, for
    soles (rectangles) and swing segments, zero-length ones included."""
    from wpg_core.planner.distance import clear_of_polygon, polygon_axes

    rng = np.random.default_rng(8)
    box = np.array([[-0.05, -0.04], [0.11, -0.04], [0.11, 0.05], [-0.05, 0.05]])
    outcomes = set()
    for _ in range(40):
        a = np.sort(rng.uniform(0, 2 * math.pi, rng.integers(3, 7)))
        if np.min(np.diff(np.r_[a, a[0] + 2 * math.pi])) < 0.3:
            continue
        obs = polygon(
            rng.uniform(-0.2, 0.2, 2)
            + rng.uniform(0.05, 0.3) * np.column_stack([np.cos(a), np.sin(a)])
        )
        od = _obs_dict(obs)
        p0 = rng.uniform(-0.6, 0.6, (30, 2))
        th = rng.uniform(-math.pi, math.pi, 30)
        soles = np.array(
            [
                box @ np.array([[math.cos(t), math.sin(t)], [-math.sin(t), math.cos(t)]]) + p
                for t, p in zip(th, p0)
            ]
        )
        segs = np.stack([p0, p0 + rng.uniform(-0.15, 0.15, (30, 2))], axis=1)
        segs[:3, 1] = segs[:3, 0]
        for shapes, need in ((soles, 0.02), (segs, 0.064)):
            got = clear_of_polygon(shapes, polygon_axes(obs), need)
            for shape, g in zip(shapes, got):
                d = _dist(list(shape), od)
                if abs(d - need) > 1e-9:
                    assert bool(g) == (d >= need), (shape, d, need)
                    outcomes.add(bool(g))
    assert outcomes == {True, False}


def test_planner_config_defaults_are_the_parameter_file():
    from wpg_core.planner import PlannerConfig

    assert PlannerConfig() == load_planner_config()
