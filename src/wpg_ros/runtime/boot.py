"""Start-up before a process has its own signal handling: a stop exits at once, quietly.

``python -m wpg_ros.runtime.boot MODULE ARGS...`` runs ``MODULE`` as ``__main__`` (as
``python -m MODULE ARGS...``) with SIGINT and SIGTERM exiting quietly (status 128 + signal)
while it imports and builds its node; :func:`wpg_ros.runtime.node_base.run_node` then installs
the node's own handlers (a stop sets a flag, the recorder finishes its file). Without it a stop
in the first seconds of a demo (pinocchio, rclpy importing) left a ``KeyboardInterrupt``
traceback in the node's log.
"""

from __future__ import annotations

import contextlib
import runpy
import signal
import sys
from collections.abc import Iterator

STOPS = (signal.SIGINT, signal.SIGTERM)


def _exit(signum: int, _frame) -> None:
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def quiet_signals() -> Iterator[None]:
    """SIGINT/SIGTERM raise SystemExit(128 + signal) inside the block (no traceback), then
    the handlers before it come back."""
    before = {s: signal.signal(s, _exit) for s in STOPS}
    try:
        yield
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit("usage: python -m wpg_ros.runtime.boot MODULE [ARGS...]")
    module = sys.argv.pop(1)
    for s in STOPS:  # until run_node installs the node's own handlers
        signal.signal(s, _exit)
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
