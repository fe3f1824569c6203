"""``wpg generate``: one-line refusal of bad tables before any file; complete, readable outputs."""

import json
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from wpg_ros.cli.main import main as wpg
from wpg_testing import SUMMARY_KEYS


def _table(tmp_path: Path, steps: str) -> Path:
    f = tmp_path / "steps.yaml"
    f.write_text(f"landmark: [1.0, 1.0, 0.5]\nsteps:\n{steps}")
    return f


@pytest.mark.parametrize(
    "steps, words",
    [
        ("  - [0.0, 0.1125, 0]\n  - [.nan, -0.1125, 0]\n", "sx = nan"),
        ("  - [0.0, 0.1125, 0]\n  - [0.40, -0.1125, 0]\n", "reach"),
        ("  - [0.0, 0.1125, 0]\n  - [0.05, 0.05, 0]\n", "step 2"),
    ],
)
def test_bad_table_refused_in_one_line_before_any_file(tmp_path, capsys, steps, words):
    out = tmp_path / "out"
    status = wpg(["generate", "--footsteps", str(_table(tmp_path, steps)), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert err.startswith("wpg: error:") and "\n" not in err and words in err, err
    assert not out.exists() or not any(out.iterdir())


def test_short_walk_writes_mcap_summary_and_plots(tmp_path, capsys):
    steps = "  - [0.0, 0.1125, 0]\n  - [0.05, -0.1125, 0]\n  - [0.05, 0.1125, 0]\n"
    out = tmp_path / "run"
    assert wpg(["generate", "--footsteps", str(_table(tmp_path, steps)), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["joint_limit_violations"] == 0
    assert {p.name for p in (out / "plots").iterdir()} >= {
        "x.png",
        "y.png",
        "top.png",
        "strip.png",
        "zmp_error.png",
    }
    with AnyReader([out / "run.mcap"]) as bag:  # the independent reader
        topics = {c.topic for c in bag.connections}
        n = sum(1 for c, _, _ in bag.messages() if c.topic == "/joint_commands")
    assert {
        "/joint_commands",
        "/wpg/zmp/reference",
        "/wpg/zmp/preview",
        "/wpg/zmp/real",
        "/wpg/com/reference",
        "/wpg/com/corrected",
        "/wpg/base_pose",
        "/wpg/footsteps",
        "/landmark",
    } <= topics
    assert n == summary["samples"]
