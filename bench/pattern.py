"""The whole two-stage pattern generator on the seed's walks: time per sample, real-time factor.

    .venv/bin/python bench/pattern.py [forward backward curve turn] [--repeat N] [--no-pink]

For each walk and each PIK solver it runs ``PatternGenerator.generate`` (footsteps -> ZMP
reference -> preview -> PIK stage 1 -> multibody ZMP -> preview on the ZMP error -> PIK stage 2)
and prints the PIK time per sample per stage, the wall time of the whole walk and how much
faster than real time it is, and the targets of the pattern-generator issue (stage-2 cut of the
multibody-ZMP error, support margin, feet/CoM/gaze accuracy, joint-limit violations). The IK
step against pink (one weighted QP, daqp) on the same targets comes from bench/ik.py.
Speed targets of issue #3 (QP cascade, one core): PIK <= 0.5 ms per sample per stage, the
two-stage walk <= 0.75 s per 750 samples. With --repeat N: the best of N, and the median.
Figures only: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time

import numpy as np
import pinocchio as pin

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import load_footstep_table, scenario_path
from wpg_core.metrics import summarize
from wpg_core.model import NaoModel
from wpg_core.pattern import PatternGenerator

PIK_TARGET_MS = 0.5  # ms per sample per stage (issue #3)
WALK_TARGET_S = 0.75  # two-stage wall time per 750 samples (issue #3)
TARGET_SAMPLES = 750


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("walks", nargs="*", default=["forward", "backward", "curve", "turn"])
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs per walk and solver")
    ap.add_argument("--no-pink", action="store_true")
    args = ap.parse_args(argv)
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, pinocchio "
        f"{pin.__version__}, {platform.processor() or platform.machine()}"
    )
    nao = NaoModel()
    params = load_pattern_params()
    for name in args.walks:
        table = load_footstep_table(scenario_path(name))
        for solver in ("qp", "nullspace"):
            gen = PatternGenerator(nao, params, solver=solver)
            best = None
            walls = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                result = gen.generate(table, stages=2)
                wall = time.perf_counter() - t0
                walls.append(wall)
                if best is None or wall < best[0]:
                    best = (wall, result)
            wall, result = best
            s = summarize(result, nao)
            n = s["samples"]
            per = s["compute_time_per_sample_ms"]
            e1, e2 = s["zmp_error_stage1"], s["zmp_error_stage2"]
            duration = n * s["sample_time"]
            per750 = wall * TARGET_SAMPLES / n
            ok = per750 <= WALK_TARGET_S and max(per["stage1"], per["stage2"]) <= PIK_TARGET_MS
            median = f" (median {np.median(walls):.3f} s)" if len(walls) > 1 else ""
            print(
                f"== {name} [{solver}] {n} samples ({duration:.2f} s of walk): wall {wall:.3f} s"
                f"{median} = {duration / wall:.1f}x real time, {per750:.3f} s per "
                f"{TARGET_SAMPLES} samples; PIK {per['stage1']:.3f} / {per['stage2']:.3f} ms per"
                f" sample (stage 1 / 2); issue #3 (<= {WALK_TARGET_S} s, <= {PIK_TARGET_MS} ms)"
                f" {'OK' if ok else 'MISSED'}"
            )
            print(
                f"   ZMP error rms/max stage 1 {1e3 * e1['rms']:.2f}/{1e3 * e1['max']:.2f} mm, "
                f"stage 2 {1e3 * e2['rms']:.2f}/{1e3 * e2['max']:.2f} mm: cut x"
                f"{e1['rms'] / e2['rms']:.1f} rms, x{e1['max'] / e2['max']:.1f} max (target "
                f"x5 max); support margin min {1e3 * s['support_margin_min']:.1f} mm; gaze max "
                f"{s['gaze_error_max_deg']:.2f} deg; foot placement max "
                f"{1e3 * s['foot_placement_error_max']:.3f} mm; joint-limit violations "
                f"{s['joint_limit_violations']}, velocity {s['joint_velocity_violations']}"
            )
    if not args.no_pink:
        import ik as ik_bench

        print("== IK step vs pink (bench/ik.py, forward):")
        ik_bench.main(["forward"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
