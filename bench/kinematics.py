"""Per-call cost of the kinematics the IK runs every sample, and of the multibody ZMP check.

    .venv/bin/python bench/kinematics.py [--calls 2000]

Prints figures only (median over random configurations); no assertions on time.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from wpg_core import kinematics as kin
from wpg_core.model import NaoModel
from wpg_core.zmp_estimation import multibody_zmp_trajectory


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def median_us(fn, args_list) -> float:
    times = []
    for args in args_list:
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--samples", type=int, default=800)
    args = parser.parse_args()

    nao = NaoModel()
    model, data = nao.model, nao.data
    rng = np.random.default_rng(0)

    def random_q():
        quat = rng.normal(size=4)
        return np.concatenate(
            [rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(nao.lower, nao.upper)]
        )

    qs = [random_q() for _ in range(args.calls)]
    vs = [rng.normal(size=model.nv) for _ in range(args.calls)]
    frames = ("r_sole", "l_sole", "head")

    def all_of_it(q, v):
        kin.forward_kinematics(model, data, q)
        for f in frames:
            kin.geometric_jacobian(model, data, q, f)
        kin.com_jacobian(model, data, q)
        kin.momentum(model, data, q, v)

    cases = [
        ("forward_kinematics", lambda q, v: kin.forward_kinematics(model, data, q)),
        (
            "geometric_jacobian (1 frame)",
            lambda q, v: kin.geometric_jacobian(model, data, q, "r_sole"),
        ),
        (
            "analytical_jacobian (1 frame)",
            lambda q, v: kin.analytical_jacobian(model, data, q, "r_sole"),
        ),
        (
            "mobile_base_geometric_jacobian",
            lambda q, v: kin.mobile_base_geometric_jacobian(model, data, q, "r_sole"),
        ),
        (
            "mobile_base_analytical_jacobian",
            lambda q, v: kin.mobile_base_analytical_jacobian(model, data, q, "r_sole"),
        ),
        ("com_jacobian", lambda q, v: kin.com_jacobian(model, data, q)),
        ("momentum", lambda q, v: kin.momentum(model, data, q, v)),
        ("FK + 3 frame Jacobians + CoM Jacobian + momentum", all_of_it),
    ]

    print(
        f"Python {platform.python_version()}, numpy {np.__version__}, pinocchio {pin.__version__}"
    )
    print(f"CPU: {cpu_name()}")
    print(
        f"model: nq {model.nq}, nv {model.nv}, {model.njoints - 1} joints; "
        f"median of {args.calls} random configurations"
    )
    arg_list = list(zip(qs, vs))
    for fn_name, fn in cases:
        fn(*arg_list[0])  # warm-up
        print(f"  {fn_name:<50} {median_us(fn, arg_list):8.1f} us")

    # multibody ZMP of a smooth K-sample walk-like joint trajectory
    K, T = args.samples, 0.01
    t = np.arange(K) * T
    q0 = pin.neutral(model)
    q0[2] = 0.31
    traj = np.tile(q0, (K, 1))
    traj[:, 0] = 0.05 * t
    traj[:, 1] = 0.03 * np.sin(np.pi * t)
    traj[:, 7:] = 0.5 * (nao.lower + nao.upper) + 0.1 * np.sin(
        2 * t[:, None] + rng.uniform(0, 6, 22)
    )
    multibody_zmp_trajectory(model, data, traj, T)  # warm-up
    runs = []
    for _ in range(20):
        t0 = time.perf_counter()
        multibody_zmp_trajectory(model, data, traj, T)
        runs.append(time.perf_counter() - t0)
    print(
        f"  {'multibody_zmp_trajectory (' + str(K) + ' samples)':<50} "
        f"{statistics.median(runs) * 1e3:8.2f} ms (median of 20)"
    )


if __name__ == "__main__":
    main()
