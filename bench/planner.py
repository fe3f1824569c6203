"""Footstep planner bench (issue 6 targets): a 3 m goal among 5 obstacles (time, step count vs
the lower bound distance / longest step), open-floor step counts, goals behind / beside the robot,
obstacles squarely in the way, and N random goal/obstacle sets (infeasible steps must be 0;
unreachable ones reported with their one-line error; time p50 / p95 / max).

    .venv/bin/python bench/planner.py [--random N] [--random-expansions M]
"""

import argparse
import dataclasses
import math
import time

import numpy as np

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import FootstepError, initial_stance, validate_plan
from wpg_core.model import NaoModel
from wpg_core.planner import PlannerError, circle, load_planner_config, plan_to_goal, polygon
from wpg_core.planner.distance import distance_to_obstacle

OBSTACLES = [
    circle((0.8, 0.45), 0.15),
    circle((1.6, -0.35), 0.2),
    polygon([(1.3, 0.35), (1.6, 0.35), (1.6, 0.6), (1.3, 0.6)]),
    circle((2.2, 0.45), 0.15),
    polygon([(2.5, -0.4), (2.7, -0.2), (2.5, -0.15)]),
]


def clearance_violations(plan, nao, obstacles, margin):
    half = 0.5 * (nao.sole.inner + nao.sole.outer)
    feet, bad = dict(plan.initial), 0
    for foot in plan.steps:
        old = feet[foot.side]
        corners = nao.sole.corners(foot.side)
        c = corners.mean(axis=0)
        sole = foot.to_world(corners)[None]
        seg = np.array([[old.to_world(c), foot.to_world(c)]])
        for o in obstacles:
            if (
                distance_to_obstacle(sole, o)[0] < margin - 1e-9
                or distance_to_obstacle(seg, o)[0] < half + margin - 1e-9
            ):
                bad += 1
        feet[foot.side] = foot
    return bad


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--random", type=int, default=200)
    ap.add_argument(
        "--random-expansions",
        type=int,
        default=5000,
        help="max_expansions for the random sets (bounds a walled-in goal's search)",
    )
    args = ap.parse_args()
    nao, params, cfg = NaoModel(), load_pattern_params(None), load_planner_config()
    longest = cfg.step_x.max

    goal = (3.0, 0.05, 0.0)
    times, setup, search, plan = [], [], [], None
    for _ in range(20):
        t = time.perf_counter()
        plan = plan_to_goal(
            initial_stance(), goal, params, nao, obstacles=OBSTACLES, landmark=(1.0, 1.0, 0.5)
        )
        times.append(time.perf_counter() - t)
        setup.append(plan.seconds["setup"])
        search.append(plan.seconds["search"])
    bound = 3.0 / longest
    print(
        f"3 m among 5 obstacles: median {1e3 * np.median(times):.0f} ms (target < 100; "
        f"setup with the floor grid {1e3 * np.median(setup):.0f} ms, search "
        f"{1e3 * np.median(search):.0f} ms), {len(plan.steps)} steps, lower bound "
        f"{bound:.1f} ({len(plan.steps) / bound - 1:+.0%}), {plan.expansions} expansions, "
        f"landmark in view: {plan.landmark_visible}"
    )

    for g in [
        (1.0, 0.05, 0.0),
        (3.0, 0.05, 0.0),
        (2.0, 1.05, math.atan2(1, 2)),
        (1.2, 1.25, math.pi / 4),
    ]:
        t = time.perf_counter()
        p = plan_to_goal(initial_stance(), g, params, nao)
        dt = time.perf_counter() - t
        b = math.hypot(g[0], g[1] - 0.05) / longest
        print(
            f"open floor goal {np.round(g, 3).tolist()}: {len(p.steps)} steps, bound {b:.1f} "
            f"({len(p.steps) / b - 1:+.0%}, target <= +20%), {1e3 * dt:.0f} ms"
        )

    hard = {
        "behind, turn around (-1, 0.05, pi)": ((-1.0, 0.05, math.pi), []),
        "behind, same yaw (-1, 0.05, 0)": ((-1.0, 0.05, 0.0), []),
        "beside (0, 1.05, pi/2)": ((0.0, 1.05, math.pi / 2), []),
        "beside (0, -0.95, 0)": ((0.0, -0.95, 0.0), []),
        "behind-diagonal (-1, -1, -2)": ((-1.0, -1.0, -2.0), []),
        "circle r 0.3 in the way (2, 0.05, 0)": ((2.0, 0.05, 0.0), [circle((1.0, 0.05), 0.3)]),
        "wall 1.1 m in the way (2, 0.05, 0)": (
            (2.0, 0.05, 0.0),
            [polygon([(0.8, -0.5), (1.0, -0.5), (1.0, 0.6), (0.8, 0.6)])],
        ),
        "circle in the way behind (-1.5, 0.05, pi)": (
            (-1.5, 0.05, math.pi),
            [circle((-0.7, 0.05), 0.25)],
        ),
    }
    for name, (g, obs) in hard.items():
        t = time.perf_counter()
        p = plan_to_goal(initial_stance(), g, params, nao, obstacles=obs)
        dt = time.perf_counter() - t
        print(
            f"{name}: {len(p.steps)} steps, cost {p.cost:.1f}, {p.expansions} expansions, "
            f"{1e3 * dt:.0f} ms"
        )

    rcfg = dataclasses.replace(cfg, max_expansions=args.random_expansions)
    rng = np.random.default_rng(6)
    dts = []
    infeasible = ok = 0
    kinds = {}
    t0 = time.perf_counter()
    messages = {}
    for _ in range(args.random):
        g = (rng.uniform(-1, 2), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi))
        obs = []
        for _ in range(5):
            c = rng.uniform([-1, -1], [2, 1])
            if rng.random() < 0.5:
                obs.append(circle(c, rng.uniform(0.05, 0.2)))
            else:
                r = rng.uniform(0.05, 0.2)
                a = rng.uniform(0, 2 * math.pi) + np.array([0, 2.1, 4.2])
                obs.append(polygon(c + r * np.column_stack([np.cos(a), np.sin(a)])))
        t = time.perf_counter()
        try:
            p = plan_to_goal(initial_stance(), g, params, nao, obstacles=obs, config=rcfg)
        except PlannerError as exc:
            dts.append(time.perf_counter() - t)
            msg = str(exc)
            assert "\n" not in msg
            kind = (
                "inside"
                if "inside" in msg
                else "walled in"
                if "close every way" in msg
                else "search exhausted"
                if "expansions" in msg
                else "near obstacle"
                if "closer than" in msg
                else "other"
            )
            kinds[kind] = kinds.get(kind, 0) + 1
            messages.setdefault(kind, msg)
            continue
        dts.append(time.perf_counter() - t)
        ok += 1
        try:
            if p.steps:
                validate_plan(p, nao, params.com_height)
        except FootstepError:
            infeasible += 1
        infeasible += clearance_violations(p, nao, obs, cfg.margin)
    if not dts:
        return
    dts = 1e3 * np.array(dts)
    print(
        f"{args.random} random goal/obstacle sets in {time.perf_counter() - t0:.1f} s "
        f"(max_expansions {args.random_expansions}): {ok} planned, {infeasible} infeasible "
        f"steps (target 0); refused with a one-line error: {kinds}; time per goal p50 "
        f"{np.percentile(dts, 50):.0f} ms, p95 {np.percentile(dts, 95):.0f} ms, "
        f"max {dts.max():.0f} ms"
    )
    for kind, msg in messages.items():
        print(f"  e.g. ({kind}): {msg}")


if __name__ == "__main__":
    main()
