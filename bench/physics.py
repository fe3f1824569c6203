"""Speed of the MuJoCo NAO: realtime factor of NaoSim.step (10 x 1 ms per 10 ms sample).

    .venv/bin/python bench/physics.py [--seconds 5]

Prints the raw mj_step rate, NaoSim.step with the FSR/contact readout of every 1 ms step,
and replay() of a standing posture (step + measured ZMP + support polygon per sample).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from wpg_core.footsteps import initial_stance
from wpg_core.ik import initial_configuration
from wpg_core.model import NaoModel
from wpg_core.physics.sim import NaoSim, replay_joints


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per case")
    args = ap.parse_args()
    nao = NaoModel()
    feet = {s: f.se3() for s, f in initial_stance().items()}
    q0 = initial_configuration(nao, 0.27, feet)
    sim = NaoSim(nao)
    n = int(round(args.seconds / 0.01))

    sim.reset(q0)
    t = time.perf_counter()
    mujoco.mj_step(sim.model, sim.data, nstep=10 * n)
    raw = time.perf_counter() - t

    sim.reset(q0)
    t = time.perf_counter()
    for _ in range(n):
        sim.step(q0[7:], 0.01)
    stepped = time.perf_counter() - t

    t = time.perf_counter()
    replay_joints(q0, np.tile(q0[7:], (n, 1)), 0.01, sim=sim, hold=0.0)
    replayed = time.perf_counter() - t

    print(
        f"{args.seconds:.1f} s simulated (timestep {sim.model.opt.timestep * 1e3:.1f} ms, "
        f"{sim.physics.integrator})"
    )
    for label, wall in (
        ("raw mj_step", raw),
        ("NaoSim.step (+ FSR readout)", stepped),
        ("replay (+ ZMP, support polygon)", replayed),
    ):
        print(f"  {label:34s} {wall:7.3f} s wall   realtime x{args.seconds / wall:7.1f}")


if __name__ == "__main__":
    main()
