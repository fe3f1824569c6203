"""The footstep planner's swing-sweep clearance against an independent swept-sole distance.

The swing foot moves from its previous landing pose to its new one with x, y and yaw on one
blend (``wpg_core.swing.feet_trajectories``: p0 + (p1 − p0)·b(u), the yaw by the shortest
angle), so in the horizontal plane the sole frame at s ∈ [0, 1] is
o(s) = (1 − s)·o0 + s·o1, θ(s) = θ0 + s·wrap(θ1 − θ0). Here the sole rectangle is placed at
N + 1 evenly spaced s and its exact distance to each obstacle computed with the small geometry
below (point–segment, segment crossings, point in convex polygon; no code of the planner).

Sampling error: a sole point q moves at |do/ds + θ'(s)·R'q| ≤ |o1 − o0| + |φ|·ρ (ρ = the
largest |q|, the farthest corner from the sole origin) per unit s, and every s is within
1/(2N) of a sample, so the swept sole is within tol = (|o1 − o0| + |φ|ρ)/(2N) (Hausdorff) of
the sampled soles: sampled − tol ≤ true ≤ sampled (the samples are part of the sweep).
"""

import math

import numpy as np
import pytest

from wpg_core.footsteps import initial_stance, other
from wpg_core.planner import circle, plan_to_goal, polygon

N_SAMPLES = 200


# -- independent geometry --------------------------------------------------------------------


def _wrap(a):
    return (np.asarray(a, float) + math.pi) % (2.0 * math.pi) - math.pi


def _point_segment(px, py, ax, ay, bx, by):
    """Distance from points (px, py) to segments a-b, all broadcast."""
    ex, ey = bx - ax, by - ay
    L2 = ex * ex + ey * ey
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / np.where(L2 > 0.0, L2, 1.0), 0.0, 1.0)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


def _left_of(ax, ay, bx, by, px, py):
    """z of (b − a) × (p − a): > 0 when p is left of a → b."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


def _rect_distance(rects, obs):
    """Exact distance (S,) from convex CCW quadrilaterals ``rects`` (S, 4, 2) to an obstacle
    (``("circle", centre, r)`` or ``("polygon", (n, 2) CCW)``); ≤ 0 when they overlap."""
    ax, ay = rects[..., 0], rects[..., 1]
    bx, by = np.roll(ax, -1, axis=1), np.roll(ay, -1, axis=1)
    if obs[0] == "circle":
        (cx, cy), r = obs[1], obs[2]
        d = _point_segment(cx, cy, ax, ay, bx, by).min(axis=1)
        inside = np.all(_left_of(ax, ay, bx, by, cx, cy) >= 0.0, axis=1)
        return np.where(inside, 0.0, d) - r
    w = np.asarray(obs[1], float)
    wx, wy = w[:, 0], w[:, 1]
    vx, vy = np.roll(wx, -1), np.roll(wy, -1)
    # rect corners (S, 4, 1) to obstacle edges (n,); obstacle vertices (S, 1, n) to rect edges
    A = (ax[..., None], ay[..., None])
    B = (bx[..., None], by[..., None])
    d = np.minimum(
        _point_segment(*A, wx, wy, vx, vy).min(axis=(1, 2)),
        _point_segment(wx, wy, *A, *B).min(axis=(1, 2)),
    )
    corner_in = np.all(_left_of(wx, wy, vx, vy, *A) >= 0.0, axis=2).any(axis=1)
    vertex_in = np.all(_left_of(*A, *B, wx, wy) >= 0.0, axis=1).any(axis=1)
    o1 = _left_of(*A, *B, wx, wy)
    o2 = _left_of(*A, *B, vx, vy)
    o3 = _left_of(wx, wy, vx, vy, *A)
    o4 = _left_of(wx, wy, vx, vy, *B)
    crossing = ((o1 * o2 < 0.0) & (o3 * o4 < 0.0)).any(axis=(1, 2))
    return np.where(corner_in | vertex_in | crossing, 0.0, d)


def _soles(corners, poses):
    """The sole rectangles (S, 4, 2) at poses (S, 3)."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    return np.stack(
        [
            poses[:, :1] + c * corners[:, 0] - s * corners[:, 1],
            poses[:, 1:2] + s * corners[:, 0] + c * corners[:, 1],
        ],
        axis=-1,
    )


def _sweep_poses(old, new, n=N_SAMPLES):
    """(n + 1, 3) poses of the swing from ``old`` to ``new`` (the module docstring)."""
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    d = np.array([new[0] - old[0], new[1] - old[1], _wrap(new[2] - old[2])])
    return np.asarray(old, float) + s * d


def _sweep_tolerance(corners, old, new, n=N_SAMPLES):
    rho = float(np.max(np.hypot(corners[:, 0], corners[:, 1])))
    return (
        math.hypot(new[0] - old[0], new[1] - old[1]) + abs(float(_wrap(new[2] - old[2]))) * rho
    ) / (2.0 * n)


def _sweeps_distance(corners, old, news, obstacles, n=N_SAMPLES):
    """Sampled swept distance (K,) from ``old`` (3,) to each of ``news`` (K, 3) to the nearest
    obstacle, and each sweep's sampling tolerance (K,)."""
    poses = np.concatenate([_sweep_poses(old, p, n) for p in news])
    rects = _soles(corners, poses)
    d = np.min([_rect_distance(rects, o) for o in obstacles], axis=0)
    tol = np.array([_sweep_tolerance(corners, old, p, n) for p in news])
    return d.reshape(len(news), n + 1).min(axis=1), tol


def _as_tuple(o):
    if o.kind == "circle":
        return ("circle", tuple(o.vertices[0]), o.radius)
    return ("polygon", o.vertices)


def test_independent_geometry_by_hand():
    """The rectangle distance on hand-worked cases (the yardstick of the tests below)."""
    sq = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]])
    assert _rect_distance(sq, ("circle", (2.0, 0.5), 0.5))[0] == pytest.approx(0.5)
    assert _rect_distance(sq, ("circle", (2.0, 2.0), 0.1))[0] == pytest.approx(math.sqrt(2) - 0.1)
    assert _rect_distance(sq, ("circle", (0.5, 0.5), 0.1))[0] == pytest.approx(-0.1)
    tri = np.array([[1.5, 0.2], [3.0, 0.2], [1.5, 0.9]])
    assert _rect_distance(sq, ("polygon", tri))[0] == pytest.approx(0.5)
    assert _rect_distance(sq, ("polygon", tri - [1.0, 0.0]))[0] == 0.0  # corner inside
    small = np.array([[0.4, 0.4], [0.6, 0.4], [0.5, 0.6]])
    assert _rect_distance(sq, ("polygon", small))[0] == 0.0  # held inside
    cross = np.array([[-0.5, 0.4], [1.5, 0.4], [1.5, 0.6], [-0.5, 0.6]])
    assert _rect_distance(sq, ("polygon", cross))[0] == 0.0  # edges cross only
    diamond = np.array([[2.5, 0.5], [3.0, 0.0], [3.5, 0.5], [3.0, 1.0]])
    assert _rect_distance(sq, ("polygon", diamond))[0] == pytest.approx(1.5)
    # a pure turn of a 2 x 0.2 bar about its end by 90°: the sweep reaches (1.4, 1.4)
    bar = np.array([[0.0, -0.1], [2.0, -0.1], [2.0, 0.1], [0.0, 0.1]])
    d, tol = _sweeps_distance(
        bar, (0, 0, 0), np.array([[0.0, 0.0, math.pi / 2]]), [("circle", (1.6, 1.6), 0.05)], n=400
    )
    true = math.hypot(1.6, 1.6) - math.hypot(2.0, 0.1) - 0.05
    assert true <= d[0] <= true + tol[0] + 1e-12


# -- random cases ----------------------------------------------------------------------------


def _random_obstacles(rng, n):
    obs = []
    for _ in range(n):
        c = rng.uniform([0.1, -0.6], [1.4, 0.6])
        r = rng.uniform(0.04, 0.2)
        if rng.random() < 0.5:
            obs.append(circle(c, r))
        else:
            k = int(rng.integers(3, 6))
            a = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
            if np.max(np.diff(np.r_[a, a[0] + 2.0 * math.pi])) > math.pi - 0.1:
                a = rng.uniform(0.0, 2.0 * math.pi) + np.arange(k) * 2.0 * math.pi / k
            obs.append(polygon(c + r * np.column_stack([np.cos(a), np.sin(a)])))
    return obs


def _random_sweeps(params, nao, cfg, seed, n_sets, n_expansions):
    """Successors of random expansions among random obstacles: (side, old pose, poses (K, 3),
    the search's verdict (K,), the exact bound's verdict (K,), sampled distance (K,), tol (K,))."""
    from wpg_core.planner.lattice import step_lattice
    from wpg_core.planner.search import FootstepSearch

    rng = np.random.default_rng(seed)
    lat = step_lattice(cfg, nao, params.com_height)
    out = []
    for _ in range(n_sets):
        obs = _random_obstacles(rng, 5)
        search = FootstepSearch(
            initial_stance(), np.array([1.5, 0.05]), 0.0, params, nao, cfg, obs, None
        )
        shapes = [_as_tuple(o) for o in obs]
        for _ in range(n_expansions):
            side_f = "left" if rng.random() < 0.5 else "right"
            # the support foot 0–25 cm beyond an obstacle's bounding circle: sweeps near it
            o = obs[rng.integers(len(obs))]
            a = rng.uniform(-math.pi, math.pi)
            xy = o.center + (o.bound + rng.uniform(0.0, 0.25)) * np.array(
                [math.cos(a), math.sin(a)]
            )
            f = np.r_[xy, rng.uniform(-math.pi, math.pi)]
            # the swing foot's previous pose: a lattice step behind the support foot
            act = lat.side_actions[other(side_f)][rng.integers(len(lat.actions))]
            c, s = math.cos(f[2]), math.sin(f[2])
            o = np.array(
                [f[0] + c * -act[0] - s * act[1], f[1] + s * -act[0] + c * act[1], f[2] - act[2]]
            )
            poses, _, _, _, ok = search.expand(side_f, f, o, 0.0)
            mover = other(side_f)
            exact = search.field.exact_clear(mover, poses, list(range(len(obs))), o)
            d, tol = _sweeps_distance(nao.sole.corners(mover), o, poses, shapes)
            out.append((mover, o, poses, ok, exact, d, tol))
    return out


@pytest.fixture(scope="module")
def sweeps(params, nao, cfg):
    return _random_sweeps(params, nao, cfg, seed=11, n_sets=10, n_expansions=8)


def test_clear_sweeps_keep_the_margin(sweeps, cfg):
    """(a) Whatever the planner's sweep test passes (the search's grid shortcuts and its exact
    bound alike) keeps its sampled swept sole ≥ margin from every obstacle — sampled ≥ true, so
    this holds exactly if the bound is sound (a breach deeper than 2·tol cannot hide between
    samples; tol ≤ 0.8 mm here) — and the grid shortcuts never pass a sweep the bound refuses."""
    m = cfg.margin
    n_ok = n_exact = 0
    worst = math.inf
    for _, _, _, ok, exact, d, tol in sweeps:
        assert np.all(tol < 1e-3)
        assert np.all(d[ok] >= m - 1e-9), (d[ok].min(), m)
        assert np.all(d[exact] >= m - 1e-9), (d[exact].min(), m)
        assert not np.any(ok & ~exact)
        n_ok += int(ok.sum())
        n_exact += int(exact.sum())
        if exact.any():
            worst = min(worst, float(d[exact].min()))
    # both verdicts exercised, and clear sweeps come close to the margin (a real test)
    total = sum(len(s[3]) for s in sweeps)
    assert 0 < n_ok < total and n_ok == n_exact
    assert worst < m + 0.005, worst


def test_the_bound_is_not_absurdly_conservative(sweeps, cfg):
    """(c) Of the sweeps whose true clearance is surely ≥ margin + 1 cm (sampled − tol), the
    planner refuses at most 2 % (measured, seed 11: 24 of 1 560, 1.5 %); of those between
    margin + 1 cm and + 3 cm, the ones the bound's slack matters for, at most 15 % (24 of 197,
    12 %; 7 of 202 when side steps opened the feet to 0.14 m: the narrower lattice's feet turn
    closer together); of those ≥ margin + 3 cm, none (0 of 1 363). The refused ones turn by
    0.6–0.9 rad: the hull of the end soles fills the concave side of a turning sweep, and ρφ²/8
    adds 5–12 mm."""
    m = cfg.margin
    sure1 = refused1 = band = refused_band = sure3 = refused3 = 0
    for _, _, _, ok, _, d, tol in sweeps:
        low = d - tol
        sure1 += int(np.count_nonzero(low >= m + 0.01))
        refused1 += int(np.count_nonzero((low >= m + 0.01) & ~ok))
        in_band = (low >= m + 0.01) & (low < m + 0.03)
        band += int(np.count_nonzero(in_band))
        refused_band += int(np.count_nonzero(in_band & ~ok))
        sure3 += int(np.count_nonzero(low >= m + 0.03))
        refused3 += int(np.count_nonzero((low >= m + 0.03) & ~ok))
    counts = (refused1, sure1, refused_band, band, refused3, sure3)
    assert sure1 > 1000 and band > 100 and sure3 > 1000, counts
    assert refused1 <= 0.02 * sure1, counts
    assert refused_band <= 0.15 * band, counts
    assert refused3 == 0, counts


# -- the reproduction of issue "honest obstacle clearance" ------------------------------------

COURSE = [
    circle((0.7, 0.02), 0.15),
    circle((1.3, 0.3), 0.12),
    polygon([(1.0, -0.6), (1.2, -0.6), (1.2, -0.2), (1.0, -0.2)]),
]

# the sweeps of the plan to (2, 0, 0) before the fix (the sole-centre segment inflated by half
# the sole width) that breach the margin: step, the swing foot, its old and new pose, the true
# clearance (m; ±0.1 mm, sampled 1000 times)
OLD_SWEEPS = [
    (12, "right", (0.624716, 0.241817, 0.0), (0.729098, 0.273973, -0.6), 0.01983),
    (19, "left", (1.066616, 0.190205, -0.15), (1.16223, 0.125097, -0.15), 0.00939),
]


def _plan_sweeps(plan):
    feet = {s: plan.initial[s] for s in plan.initial}
    for n, foot in enumerate(plan.steps, start=1):
        old = feet[foot.side]
        yield n, foot.side, (old.x, old.y, old.theta), (foot.x, foot.y, foot.theta)
        feet[foot.side] = foot


def test_reproduction_every_sweep_and_sole_keeps_the_margin(params, nao, cfg):
    """(b) The plan to (2, 0, 0) among the issue's obstacles: every swing sweep (sampled) and
    every landing sole (exact) ≥ 20 mm from every obstacle."""
    plan = plan_to_goal(initial_stance(), (2.0, 0.0, 0.0), params, nao, obstacles=COURSE)
    shapes = [_as_tuple(o) for o in COURSE]
    assert plan.steps
    least = math.inf
    for n, side, old, new in _plan_sweeps(plan):
        corners = nao.sole.corners(side)
        d, tol = _sweeps_distance(corners, old, np.array([new]), shapes)
        assert d[0] >= cfg.margin - 1e-9, f"step {n}: sweep {1e3 * d[0]:.2f} mm (tol {tol[0]})"
        sole = _soles(corners, np.array([new]))
        landing = min(float(_rect_distance(sole, o)[0]) for o in shapes)
        assert landing >= cfg.margin - 1e-9, f"step {n}: sole {1e3 * landing:.2f} mm"
        least = min(least, float(d[0] - tol[0]))
    assert least >= cfg.margin - 1e-3


def test_reproduction_the_old_plans_sweeps_are_refused(params, nao, cfg):
    """The old plan's sweeps that came within 19.8 and 9.4 mm (steps 12 and 19) are refused by
    the planner's sweep test now."""
    from wpg_core.planner.search import FootstepSearch

    search = FootstepSearch(
        initial_stance(), np.array([2.0, 0.0]), 0.0, params, nao, cfg, COURSE, None
    )
    shapes = [_as_tuple(o) for o in COURSE]
    for n, side, old, new, clearance in OLD_SWEEPS:
        old_p, new_p = np.array(old), np.array([new])
        d, tol = _sweeps_distance(nao.sole.corners(side), old_p, new_p, shapes, n=1000)
        assert abs(d[0] - clearance) < 1e-4, (n, d[0])
        assert d[0] < cfg.margin
        assert not search.field.exact_clear(side, new_p, [0, 1, 2], old_p)[0], n
