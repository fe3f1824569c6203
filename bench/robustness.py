"""Robustness of the MuJoCo walk, open loop beside closed loop (wpg_core.stabilizer).

    .venv/bin/python bench/robustness.py [--jobs N] [--quick]

Prints, for the forward walk: the largest mid-walk push survived for each of +x, −x, +y, −y
(N·s, bisection to 0.1 between 0 and 6; "survived": not fallen by physics.yaml's rule), the
slope range walked (uphill/downhill along x, 1° steps to ±10°), the largest command latency
(ticks of 10 ms, to 10) and the softest kp scale still reaching the goal (within 3 cm and 3°,
not fallen); and the measured (FSR) ZMP − ZMP_ref rms / max on the four walks and on
params/walks/fast_forward.yaml (20 cm/s).

Fastest stable walks (issue #13 item 7): at the pace of params/planner_fast.yaml (its ``pace``:
t_ss + t_ds = 0.4 s, z_c, swing height), a /cmd_vel walk (wpg_core.velocity.twist_table, 10 steps
of the twist, then the closing step) forward, sideways (+y) and turning (+yaw), its step motion
raised in fixed increments until it fails; the speed printed is the largest step motion / 0.4 s
that passed. "Stable": the plan generates (validate_plan, the PIK) with its feet on their targets
(foot placement <= 1 mm), every PIK sample converged, every joint below 99 % of its velocity
limit (at 100 % the PIK's velocity bound, ``ik.velocity_dt``, has cut the motion: the plan no
longer follows its own CoM and feet) and its stage-2 multibody ZMP within 10 mm of ZMP_pc; and
the simulated walk does not fall and ends within 3 cm and 3° of the plan's goal. ``--speeds``
runs this section alone (~3 min on 2 cores).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import (
    SCENARIOS,
    FootstepError,
    apply_overrides,
    initial_stance,
    load_footstep_table,
    scenario_path,
    table_from_dict,
)
from wpg_core.ik import IKError
from wpg_core.metrics import summarize
from wpg_core.model import NaoModel
from wpg_core.paths import PARAMS_DIR
from wpg_core.pattern import PatternGenerator
from wpg_core.physics.disturbance import disturbance_from_dict
from wpg_core.physics.metrics import sim_summary
from wpg_core.physics.sim import NaoSim, replay
from wpg_core.planner import PlannerLimits, load_planner_config
from wpg_core.stabilizer import Stabilizer, load_stabilizer_params
from wpg_core.velocity import Twist, twist_table

GOAL_M, GOAL_DEG = 0.03, 3.0
FAST_WALKS = ("fast_forward",)  # params/walks/*.yaml beside the seed's four in the ZMP rows
FAST_PLANNER = PARAMS_DIR / "planner_fast.yaml"
#: the speed search: twist component, step motions tried (ascending; m or rad per step), unit
SPEEDS = {
    "forward": ("vx", [0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14], "cm/s"),
    "sideways": ("vy", [0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05, 0.06], "cm/s"),
    "turning": ("wz", [0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5], "deg/s"),
}
SPEED_STEPS = 10  # twist steps of one speed trial (then the closing step)
PLAN_FOOT_M = 1e-3  # a plan whose feet miss their targets by more is not stable,
PLAN_RATE_SHARE = 0.99  # ... nor one with a joint at this share of its velocity limit,
PLAN_ZMP_M = 0.01  # ... nor one whose stage-2 multibody ZMP is further from ZMP_pc


@functools.cache
def _nao() -> NaoModel:
    return NaoModel()


@functools.cache
def _plan(name: str):
    path = scenario_path(name) if name in SCENARIOS else PARAMS_DIR / "walks" / f"{name}.yaml"
    table = load_footstep_table(path)
    params = apply_overrides(load_pattern_params(None), table)
    return PatternGenerator(_nao(), params).generate(table)


def run_case(name: str, disturbance: dict, closed: bool, hold: float = 1.0) -> dict:
    nao, result = _nao(), _plan(name)
    stab = Stabilizer(load_stabilizer_params(), nao) if closed else None
    sim = NaoSim(nao, disturbance=disturbance_from_dict(disturbance))
    run = replay(result, sim, hold=hold, stabilizer=stab)
    s = sim_summary(result, run, nao)
    s["reached"] = (
        not s["fell"] and s["final_error_m"] <= GOAL_M and s["final_error_deg"] <= GOAL_DEG
    )
    return s


def _mid(name: str) -> float:
    return float(_plan(name).times[-1]) / 2.0


def _push_survived(args) -> bool:
    impulse, direction, closed = args
    d = {"pushes": [{"impulse": impulse, "direction_deg": direction, "at": _mid("forward")}]}
    return not run_case("forward", d, closed, hold=0.5)["fell"]


def push_limit(direction: float, closed: bool, hi: float = 6.0, tol: float = 0.1) -> float:
    lo = 0.0
    if _push_survived((hi, direction, closed)):
        return hi
    while hi - lo > tol + 1e-9:
        mid = round((lo + hi) / 2.0, 3)
        if _push_survived((mid, direction, closed)):
            lo = mid
        else:
            hi = mid
    return lo


def _task(task):
    kind, closed = task[0], task[1]
    if kind == "push":
        return task, push_limit(task[2], closed)
    if kind == "slope":
        walked = []
        for sign in (1, -1):
            last = 0
            for deg in range(1, 11):
                if run_case("forward", {"slope_deg": sign * deg}, closed)["reached"]:
                    last = sign * deg
                else:
                    break
            walked.append(last)
        return task, (walked[1], walked[0])
    if kind == "latency":
        last = 0
        for n in range(1, 11):
            if run_case("forward", {"latency_ticks": n}, closed)["reached"]:
                last = n
            else:
                break
        return task, last
    if kind == "kp":
        softest = 1.0
        for s in (0.7, 0.5, 0.4, 0.33, 0.25, 0.2, 0.15, 0.1):
            if run_case("forward", {"kp_scale": s}, closed)["reached"]:
                softest = s
            else:
                break
        return task, softest
    if kind == "zmp":
        s = run_case(task[2], {}, closed)
        e = s["zmp_error_vs_reference"] or {"rms": float("nan"), "max": float("nan")}
        return task, (e["rms"] * 1e3, e["max"] * 1e3, s["fell"], s["final_error_m"] * 100)
    if kind == "speed":
        return task, speed_limits(task[2])
    raise ValueError(kind)


def _speed_plan(direction: str, step: float):
    """The /cmd_vel walk of ``step`` m (rad) per step ``direction`` at planner_fast.yaml's pace
    -> (WalkResult, None), or (None, why it is not stable)."""
    cfg = load_planner_config(FAST_PLANNER)
    base = load_pattern_params(None)
    period = cfg.pace.step_period(base.timing)
    component = SPEEDS[direction][0]
    twist = Twist(**{component: step / period})
    # limits at the step itself: the search, not the file's cmd_vel limits, sets the step
    limits = PlannerLimits(
        max_forward=max(step, 0.01),
        max_backward=0.01,
        max_lateral=max(step, 0.01),
        max_turn=max(step, 0.01),
        separation=cfg.cmd_vel_limits().separation,
    )
    raw = twist_table(
        initial_stance(), twist, period, limits, SPEED_STEPS, cfg.pace.overrides(), base.landmark
    )
    table = table_from_dict(raw, f"{direction} {step:g}/step")
    try:
        result = PatternGenerator(_nao(), apply_overrides(base, table)).generate(table)
    except (FootstepError, IKError) as exc:
        return None, f"plan refused: {exc}"
    s = summarize(result, _nao())
    if s["foot_placement_error_max"] > PLAN_FOOT_M or s["ik_converged_fraction"] < 1.0:
        return None, (
            f"plan: feet {s['foot_placement_error_max'] * 1e3:.1f} mm off, "
            f"{100 * s['ik_converged_fraction']:.0f} % converged"
        )
    rate = np.abs(np.diff(result.final.q[:, 7:], axis=0)) / base.sample_time
    share = float((rate / _nao().velocity_limit).max())
    zmp = s["zmp_error_stage2"]["max"]
    what = f"joint rate max {100 * share:.0f} % of its limit, stage-2 ZMP error {zmp * 1e3:.1f} mm"
    print(f"  speed {direction} {step:g}/step plan: {what}", file=sys.stderr, flush=True)
    if share > PLAN_RATE_SHARE or zmp > PLAN_ZMP_M:
        return None, f"plan: {what}"
    return result, None


def speed_limits(direction: str) -> dict:
    """The largest step of ``direction`` (SPEEDS) walked, open and closed loop: step motions
    tried in ascending order until both loops have failed once. {closed: (step or 0, why the
    next one failed)}."""
    nao = _nao()
    best: dict[bool, float] = {False: 0.0, True: 0.0}
    why: dict[bool, str] = {False: "", True: ""}
    alive = {False: True, True: True}
    for step in SPEEDS[direction][1]:
        result, refused = _speed_plan(direction, step)
        for closed in (False, True):
            if not alive[closed]:
                continue
            if result is None:
                ok, reason = False, refused
            else:
                stab = Stabilizer(load_stabilizer_params(), nao) if closed else None
                run = replay(result, NaoSim(nao), hold=1.0, stabilizer=stab)
                s = sim_summary(result, run, nao)
                ok = not s["fell"] and s["final_error_m"] <= GOAL_M
                ok = ok and s["final_error_deg"] <= GOAL_DEG
                reason = (
                    "fell"
                    if s["fell"]
                    else (
                        f"ended {s['final_error_m'] * 100:.1f} cm, {s['final_error_deg']:.1f}° off"
                    )
                )
            loop = "closed" if closed else "open"
            print(
                f"  speed {direction} {step:g}/step {loop}: {'ok' if ok else reason}",
                file=sys.stderr,
                flush=True,
            )
            if ok:
                best[closed] = step
            else:
                alive[closed], why[closed] = False, str(reason)
        if not any(alive.values()):
            break
    return {c: (best[c], why[c]) for c in (False, True)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="pushes and ZMP errors only")
    ap.add_argument("--speeds", action="store_true", help="the fastest stable walks only")
    args = ap.parse_args(argv)
    t0 = time.time()
    tasks = []
    if not args.speeds:
        for closed in (False, True):
            tasks += [("push", closed, d) for d in (0.0, 180.0, 90.0, 270.0)]
            tasks += [("zmp", closed, w) for w in SCENARIOS + FAST_WALKS]
            if not args.quick:
                tasks += [("slope", closed), ("latency", closed), ("kp", closed)]
    if not args.quick:  # one task per direction: open and closed loop share its plans
        tasks = [("speed", None, d) for d in SPEEDS] + tasks
    with ProcessPoolExecutor(args.jobs) as ex:
        results = dict(ex.map(_task, tasks))
    rows = []
    if not args.quick:
        period = load_planner_config(FAST_PLANNER).pace.step_period(load_pattern_params().timing)
        for d, (_, _, unit) in SPEEDS.items():
            cells = []
            for c in (False, True):
                step, why = results[("speed", None, d)][c]
                v = step / period * (100.0 if unit == "cm/s" else 57.29577951308232)
                cells.append(
                    f"{v:.1f} ({step:g} per {period:g} s step)" + (f"; next: {why}" if why else "")
                )
            rows.append((f"fastest stable {d} walk ({unit})", *cells))
    if args.speeds:
        _print(rows, t0)
        return 0
    label = {0.0: "+x", 180.0: "-x", 90.0: "+y", 270.0: "-y"}
    for d in (0.0, 180.0, 90.0, 270.0):
        rows.append(
            (
                f"largest mid-walk push {label[d]} (N·s)",
                *(f"{results[('push', c, d)]:.1f}" for c in (False, True)),
            )
        )
    if not args.quick:
        for kind, what, fmt in (
            ("slope", "slope range walked along x (deg)", lambda v: f"{v[0]:+d} .. {v[1]:+d}"),
            (
                "latency",
                "largest latency reaching the goal (ticks)",
                lambda v: f"{v} ({10 * v} ms)",
            ),
            ("kp", "softest kp scale reaching the goal", lambda v: f"{v:.2f}"),
        ):
            rows.append((what, *(fmt(results[(kind, c)]) for c in (False, True))))
    for w in SCENARIOS + FAST_WALKS:
        cells = []
        for c in (False, True):
            rms, mx, fell, fe = results[("zmp", c, w)]
            cells.append(f"{rms:.1f} / {mx:.1f}" + (" (fell)" if fell else f", end {fe:.1f} cm"))
        rows.append((f"{w}: FSR ZMP − ZMP_ref rms / max (mm)", *cells))
    _print(rows, t0)
    return 0


def _print(rows, t0: float) -> None:
    print("| figure | open loop | closed loop |")
    print("|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} |")
    print(f"\n({time.time() - t0:.0f} s; goal = within {GOAL_M * 100:.0f} cm and {GOAL_DEG:.0f}°)")


if __name__ == "__main__":
    sys.exit(main())
