"""Timing of the preview controller: gains (DARE + preview gains) and a batch run on an
800-sample reference. Figures only (median of many runs); no pass/fail.

    .venv/bin/python bench/preview.py
"""

from __future__ import annotations

import platform
import statistics
import sys
import time

import numpy as np
import scipy

from wpg_core.preview import PreviewController, preview_batch, preview_gains


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    T, z_c, g, n_l, K = 0.01, 0.27, 9.81, 160, 800
    gains = preview_gains(T, z_c, g, 1.0, 0.0, 1e-6, n_l)
    t = np.arange(K) * T
    # a footstep-like reference: 5 cm forward and 10 cm across every 0.7 s
    ref = np.column_stack(
        [0.05 * np.floor(t / 0.7), 0.05 + 0.05 * np.sign(np.sin(np.pi * t / 0.7))]
    )
    x0 = np.zeros((3, 2))
    x0[0] = ref[0]
    t_gains = median_time(lambda: preview_gains(T, z_c, g, 1.0, 0.0, 1e-6, n_l), 50)
    t_batch = median_time(lambda: preview_batch(gains, ref, x0), 200)
    padded = np.vstack([ref, np.repeat(ref[-1:], n_l, axis=0)])
    ctrl = PreviewController(gains, x0)
    t_step = median_time(lambda: ctrl.step(padded[: n_l + 1]), 2000)
    print(
        f"python {platform.python_version()}  numpy {np.__version__}  scipy {scipy.__version__}"
        f"  ({platform.machine()}, {sys.platform})"
    )
    print(f"preview_gains (T = {T} s, N_L = {n_l}):        {t_gains * 1e3:8.3f} ms")
    print(f"preview_batch ({K} samples, x and y):         {t_batch * 1e3:8.3f} ms")
    print(f"PreviewController.step (one sample, x and y): {t_step * 1e6:8.1f} us")


if __name__ == "__main__":
    main()
