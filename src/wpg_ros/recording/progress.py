"""A terminal progress bar for long offline jobs (no dependency; quiet when not a TTY)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """``bar(label, done, total)`` redraws one line on a TTY, or logs every 25 % otherwise;
    ``done`` is clamped to [0, ``total``]: it never shows more than 100 %."""

    def __init__(self, stream=None, width: int = 32):
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._label = None
        self._t0 = time.perf_counter()
        self._last_quarter = -1

    def __call__(self, label: str, done: int, total: int) -> None:
        if label != self._label:
            if self._label is not None and self.tty:
                self.stream.write("\n")
            self._label, self._t0, self._last_quarter = label, time.perf_counter(), -1
        done = max(0, min(int(done), int(total))) if total > 0 else done
        frac = min(max(done / total, 0.0), 1.0) if total > 0 else 1.0
        elapsed = time.perf_counter() - self._t0
        if self.tty:
            filled = int(round(frac * self.width))
            bar = "#" * filled + "-" * (self.width - filled)
            self.stream.write(
                f"\r{label:>8} [{bar}] {100 * frac:5.1f}% {done}/{total} {elapsed:5.1f}s"
            )
            if done >= total:
                self.stream.write("\n")
                self._label = None
        else:
            quarter = int(frac * 4)
            if quarter > self._last_quarter:
                self._last_quarter = quarter
                self.stream.write(f"{label}: {100 * frac:.0f}% ({done}/{total}, {elapsed:.1f}s)\n")
        self.stream.flush()
