"""Regenerate the README's results: the seed's four walks through ``wpg generate``.

    .venv/bin/python scripts/results.py        # or: make results

writes ``docs/results/<walk>/`` (summary.json, plots/) and ``docs/results.md`` (the table the
README shows). run.mcap files are not kept (they are large and regenerated in seconds).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from wpg_ros.cli.main import main as wpg

ROOT = Path(__file__).resolve().parents[1]

WALKS = ("forward", "backward", "curve", "turn")
DOCS = ROOT / "docs" / "results"


def row(name: str, s: dict) -> str:
    e1, e2 = s["zmp_error_stage1"], s["zmp_error_stage2"]
    per = s["compute_time_per_sample_ms"]
    return (
        f"| {name} | {s['samples']} | {1e3 * e1['rms']:.2f} / {1e3 * e1['max']:.2f} | "
        f"{1e3 * e2['rms']:.2f} / {1e3 * e2['max']:.2f} | {e1['max'] / e2['max']:.1f}x | "
        f"{1e3 * s['support_margin_min']:.1f} | {s['gaze_error_max_deg']:.2f} | "
        f"{1e3 * s['foot_placement_error_max']:.3f} | {s['joint_limit_violations']} | "
        f"{per['stage1']:.2f} / {per['stage2']:.2f} | {s['compute_time_s']:.2f} |"
    )


def main() -> int:
    lines = [
        "| walk | samples | ZMP error stage 1 rms / max (mm) | stage 2 rms / max (mm) | "
        "max cut | support margin min (mm) | gaze error max (°) | foot placement max (mm) "
        "| joint-limit violations | PIK ms/sample stage 1 / 2 | total s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in WALKS:
        out = DOCS / name
        with tempfile.TemporaryDirectory() as tmp:
            status = wpg(["generate", "--scenario", name, "--out", tmp])
            if status != 0:
                return status
            summary = json.loads((Path(tmp) / "summary.json").read_text())
            out.mkdir(parents=True, exist_ok=True)
            (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
            (out / "plots").mkdir(exist_ok=True)
            for png in (Path(tmp) / "plots").iterdir():
                png.replace(out / "plots" / png.name)
        lines.append(row(name, summary))
    table = "\n".join(lines) + "\n"
    (ROOT / "docs" / "results.md").write_text(
        "# Results of the seed's four walks (`make results`)\n\n" + table
    )
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
