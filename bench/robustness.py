"""Robustness of the MuJoCo walk, open loop beside closed loop (wpg_core.stabilizer).

    .venv/bin/python bench/robustness.py [--jobs N] [--quick]

Prints, for the forward walk: the largest mid-walk push survived for each of +x, −x, +y, −y
(N·s, bisection to 0.1 between 0 and 6; "survived": not fallen by physics.yaml's rule), the
slope range walked (uphill/downhill along x, 1° steps to ±10°), the largest command latency
(ticks of 10 ms, to 10) and the softest kp scale still reaching the goal (within 3 cm and 3°,
not fallen); and the measured (FSR) ZMP − ZMP_ref rms / max on the four walks.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import SCENARIOS, apply_overrides, load_footstep_table, scenario_path
from wpg_core.model import NaoModel
from wpg_core.pattern import PatternGenerator
from wpg_core.physics.disturbance import disturbance_from_dict
from wpg_core.physics.metrics import sim_summary
from wpg_core.physics.sim import NaoSim, replay
from wpg_core.stabilizer import Stabilizer, load_stabilizer_params

GOAL_M, GOAL_DEG = 0.03, 3.0


@functools.cache
def _nao() -> NaoModel:
    return NaoModel()


@functools.cache
def _plan(name: str):
    table = load_footstep_table(scenario_path(name))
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
    raise ValueError(kind)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="pushes and ZMP errors only")
    args = ap.parse_args(argv)
    t0 = time.time()
    tasks = []
    for closed in (False, True):
        tasks += [("push", closed, d) for d in (0.0, 180.0, 90.0, 270.0)]
        tasks += [("zmp", closed, w) for w in SCENARIOS]
        if not args.quick:
            tasks += [("slope", closed), ("latency", closed), ("kp", closed)]
    with ProcessPoolExecutor(args.jobs) as ex:
        results = dict(ex.map(_task, tasks))
    rows = []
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
    for w in SCENARIOS:
        cells = []
        for c in (False, True):
            rms, mx, fell, fe = results[("zmp", c, w)]
            cells.append(f"{rms:.1f} / {mx:.1f}" + (" (fell)" if fell else f", end {fe:.1f} cm"))
        rows.append((f"{w}: FSR ZMP − ZMP_ref rms / max (mm)", *cells))
    print("| figure | open loop | closed loop |")
    print("|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} |")
    print(f"\n({time.time() - t0:.0f} s; goal = within {GOAL_M * 100:.0f} cm and {GOAL_DEG:.0f}°)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
