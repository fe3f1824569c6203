"""Every bad input to ``wpg`` is one line ``wpg: error: ...``, exit status 2, no output written,
no traceback, in bounded time (each command under a 60 s timeout; they take ~1 s)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

#: these tests start processes (nodes, wpg): the multi-process part of the suite
pytestmark = pytest.mark.suite

BINARY = bytes([0xB7, 0x00, 0xFF, 0xFE, 0x80]) * 60


def wpg(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "97"))
    return subprocess.run(
        [sys.executable, "-m", "wpg_ros.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def assert_one_line_error(run: subprocess.CompletedProcess, *needles: str) -> str:
    err = [line for line in run.stderr.splitlines() if line.strip()]
    errors = [line for line in err if line.startswith("wpg: error: ")]
    assert run.returncode == 2, (run.returncode, run.stderr)
    assert len(errors) == 1, run.stderr
    assert "Traceback" not in run.stderr and "np.float64" not in run.stderr, run.stderr
    for needle in needles:
        assert needle in errors[0], errors[0]
    return errors[0]


@pytest.fixture
def files(tmp_path) -> dict[str, Path]:
    out = {}
    for name, content in {
        "binary.yaml": BINARY,
        "syntax.yaml": b"foo: [\n",
        "list.yaml": b"- 1\n- 2\n",
        "unknown.yaml": b"bogus: 1\n",
    }.items():
        out[name] = tmp_path / name
        out[name].write_bytes(content)
    return out


@pytest.mark.parametrize("command", ["generate", "simulate"])
@pytest.mark.parametrize("bad", ["binary.yaml", "syntax.yaml", "list.yaml", "unknown.yaml"])
def test_bad_params_file(tmp_path, files, command, bad):
    out = tmp_path / "out"
    run = wpg(command, "--scenario", "forward", "--params", str(files[bad]), "--out", str(out))
    assert_one_line_error(run, f"{files[bad]}: ")
    assert not out.exists()


@pytest.mark.parametrize("bad", ["binary.yaml", "syntax.yaml", "list.yaml"])
def test_bad_footstep_file(tmp_path, files, bad):
    out = tmp_path / "out"
    run = wpg("generate", "--footsteps", str(files[bad]), "--out", str(out))
    assert_one_line_error(run, f"{files[bad]}: ")
    assert not out.exists()


@pytest.mark.parametrize("flag", ["--params", "--planner", "--obstacles"])
@pytest.mark.parametrize("bad", ["binary.yaml", "syntax.yaml", "list.yaml"])
def test_plan_bad_files(tmp_path, files, flag, bad):
    out = tmp_path / "plan.yaml"
    run = wpg("plan", "--goal", "1", "0", "0", flag, str(files[bad]), "--out", str(out))
    assert_one_line_error(run, f"{files[bad]}: ")
    assert not out.exists()


@pytest.mark.parametrize("bad", ["binary.yaml", "syntax.yaml", "list.yaml", "unknown.yaml"])
def test_demo_bad_planner_file(tmp_path, files, bad):
    out = tmp_path / "out"
    run = wpg("demo", "--planner", str(files[bad]), "--out", str(out))
    assert_one_line_error(run, "--planner", f"{files[bad]}")
    assert not out.exists()


def test_simulate_bad_physics_file(tmp_path, files):
    out = tmp_path / "out"
    run = wpg(
        "simulate",
        "--scenario",
        "forward",
        "--physics",
        str(files["binary.yaml"]),
        "--out",
        str(out),
    )
    assert_one_line_error(run, f"{files['binary.yaml']}: ", "UTF-8")
    assert not out.exists()


@pytest.mark.parametrize(
    "landmark, needle",
    [
        (("-0.0372", "0.0492", "0.4713"), "from the head's path"),  # at the head
        (("0", "0", "-5"), "below the head's horizon"),
        (("1", "0", "5"), "above the head's horizon"),
        (("nan", "0", "0"), "[nan, 0.0, 0.0]"),
    ],
)
def test_generate_refuses_a_landmark_the_head_cannot_aim_at(tmp_path, landmark, needle):
    out = tmp_path / "out"
    # refused before any sample is computed (no progress line), within the timeout: no hang
    run = wpg(
        "generate", "--scenario", "forward", "--landmark", *landmark, "--out", str(out), timeout=20
    )
    assert_one_line_error(run, needle)
    assert "stage 1:" not in run.stderr
    assert not out.exists()


def _steps(n: int) -> list[list[float]]:
    return [[0.05, 0.1 if i % 2 == 0 else -0.1, 0.0] for i in range(n)]


@pytest.mark.parametrize(
    "table, needle",
    [
        ({"steps": _steps(10000)}, "10000 steps, more than the limit of 2500"),
        ({"t_ss": 10.0, "steps": _steps(300)}, "longer than the limit of 2000 s"),
    ],
)
def test_generate_refuses_a_walk_beyond_the_limits(tmp_path, table, needle):
    path = tmp_path / "steps.yaml"
    path.write_text(yaml.safe_dump(table), encoding="utf-8")
    out = tmp_path / "out"
    run = wpg("generate", "--footsteps", str(path), "--out", str(out), timeout=20)
    assert_one_line_error(run, needle)
    assert "stage 1:" not in run.stderr  # refused before any sample is computed
    assert not out.exists()


def test_generate_walks_a_landmark_behind_with_one_warning(tmp_path):
    import json

    out = tmp_path / "out"
    run = wpg(
        "generate", "--scenario", "forward", "--landmark", "-1", "0", "0.5", "--out", str(out)
    )
    assert run.returncode == 0, run.stderr
    warnings = [line for line in run.stderr.splitlines() if "warning: " in line]
    assert len(warnings) == 1 and "yaw range" in warnings[0], run.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert "yaw range" in summary["gaze_warning"]


@pytest.mark.parametrize(
    "args, needle",
    [
        (("--landmark", "-0.0372", "0.0492", "0.4713"), "from the head's path"),
        (("--landmark", "0", "0", "-5"), "below the head's horizon"),
        (("--goal", "nan", "0", "0"), "value 1 is nan"),
        (("--cmd-vel", "0.05", "0", "0", "--cmd-vel-time", "99999"), "limit of 2000 s"),
    ],
)
def test_demo_refuses_before_starting_anything(tmp_path, args, needle):
    out = tmp_path / "out"
    run = wpg("demo", *args, "--out", str(out), timeout=30)
    assert_one_line_error(run, needle)
    assert "started" not in run.stderr and not out.exists()


def test_demo_warns_of_a_clipped_twist(tmp_path):
    out = tmp_path / "out"
    run = wpg("demo", "--cmd-vel", "10", "0", "0", "--cmd-vel-time", "99999", "--out", str(out))
    assert_one_line_error(run, "limit of 2000 s")
    warnings = [line for line in run.stderr.splitlines() if "warning: " in line]
    assert len(warnings) == 1 and "vx 10 -> 0.07143 m/s" in warnings[0], run.stderr


def test_demo_bad_obstacle_file(tmp_path, files):
    out = tmp_path / "out"
    run = wpg("demo", "--obstacles", str(files["binary.yaml"]), "--out", str(out))
    assert_one_line_error(run, f"{files['binary.yaml']}: ")
    assert not out.exists()
