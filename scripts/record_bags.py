#!/usr/bin/env python
"""Regenerate the reference bags in bags/ by running the node suite (launch.run_suite).

    .venv/bin/python scripts/record_bags.py [--only footsteps_short|goal_short]

Each bag is the recorder's run.mcap of one lock-step run, rewritten with zstd chunks (same
channels, schemas, QoS metadata and messages) to stay small. test/suite/test_bags.py replays
the inputs of each bag (/wpg/footstep_goals or /goal_pose, /landmark) through the nodes and compares
the /joint_commands with the recorded ones.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
#: absolute sole poses (x, y, theta): the first three steps of the seed's forward table
FOOTSTEPS_SHORT = [(0.0, 0.1125, 0.0), (0.05, 0.0, 0.0), (0.1, 0.1125, 0.0)]
GOAL_SHORT = (0.05, 0.0, 0.1)
RUNS = {"footsteps_short": {"footsteps": FOOTSTEPS_SHORT}, "goal_short": {"goal": GOAL_SHORT}}


def compress(src: Path, dst: Path) -> None:
    from mcap.reader import make_reader

    from wpg_ros.recording.mcap_io import McapRosWriter

    with open(src, "rb") as f, McapRosWriter(dst, compression="zstd") as out:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out.copy_message(schema, channel, message)


def record(name: str) -> Path:
    from wpg_ros.runtime.launch import run_suite

    with tempfile.TemporaryDirectory(prefix="wpg-bag-") as tmp:
        run_suite(tmp, quiet=True, **RUNS[name])  # landmark: params/pattern.yaml's
        BAGS.mkdir(exist_ok=True)
        out = BAGS / f"{name}.mcap"
        compress(Path(tmp) / "run.mcap", out)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(RUNS))
    opts = parser.parse_args()
    for name in [opts.only] if opts.only else RUNS:
        path = record(name)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
