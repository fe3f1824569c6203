"""Processes seen from /proc: a process tree and whether a pid still runs (the stop tests,
bench/stress.py)."""

from __future__ import annotations

import os
from pathlib import Path


def descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parent_of = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            parent_of[int(entry)] = int(stat.rsplit(")", 1)[1].split()[1])
    found: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {c for c, p in parent_of.items() if p in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    """Running (a zombie waiting for its reaper counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def start_recorders(procs, outs: dict[str, Path], topics) -> list[tuple]:
    """Start a recorder node per ``name -> output path`` in ``procs`` (a ProcessGroup), each
    recording ``topics``: [(process, path)]."""
    return [
        (
            procs.start_node(
                "wpg_ros.nodes.recorder", name=name, args=["--out", str(out), "--topics", *topics]
            ),
            out,
        )
        for name, out in outs.items()
    ]


def recording(batch) -> bool:
    """Every recorder of ``batch`` ([(process, path)]) has said it is recording."""
    return all("recording" in p.output_tail() for p, _ in batch)


def stop_at_random(batch, rng, max_delay: float) -> dict[str, int]:
    """Stop every process of ``batch`` ([(process, path)]) at once, each after a random delay
    in [0, ``max_delay``] s, as ProcessGroup does (SIGINT, SIGTERM after 5 s, then SIGKILL):
    name -> exit status."""
    import threading
    import time

    codes: dict[str, int] = {}

    def stop(p, delay):
        time.sleep(delay)
        codes[p.name] = p.stop(sigint_timeout=5.0, sigterm_timeout=3.0)

    threads = [
        threading.Thread(target=stop, args=(p, rng.uniform(0.0, max_delay))) for p, _ in batch
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return codes
