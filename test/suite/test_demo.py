"""Item 4: ``wpg demo`` (contract): input checks, the walk, run.mcap and summary.json; ``wpg node``
(the ``--backend mujoco`` check, in-process: test/ros/test_demo_backend.py)."""

import json
import subprocess

import numpy as np

from wpg_msgs_py.topics import CLOCK_TOPIC, TOPICS
from wpg_testing import ROOT, SUMMARY_KEYS

WPG = str(ROOT / ".venv/bin/wpg")


def _wpg(*args, timeout=60):
    return subprocess.run([WPG, *args], capture_output=True, text=True, timeout=timeout)


def test_demo_refuses_bad_input_before_starting(tmp_path):
    out = tmp_path / "x"
    disc = tmp_path / "disc.yaml"
    disc.write_text("obstacles:\n  - circle: {center: [0.3, 0.05], radius: 0.1}\n")
    bad = tmp_path / "bad.yaml"
    bad.write_text("obstacles:\n  - circle: {center: [0.3, 0.05], radius: -1}\n")
    for args, needle in (
        (["--goal", "nan", "0", "0"], "--goal"),
        (["--landmark", "1", "inf", "0"], "--landmark"),
        (["--goal", "0", "0.05", "0"], "already stands"),
        (["--goal", "0.3", "0.05", "0", "--obstacles", str(disc)], "inside obstacle 1"),
        (["--obstacles", str(bad)], "obstacle 1"),
        (["--cmd-vel", "0.05", "nan", "0"], "--cmd-vel"),
        (["--cmd-vel", "0.05", "0", "0", "--cmd-vel-time", "0"], "--cmd-vel-time"),
    ):
        proc = _wpg("demo", *args, "--out", str(out))
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], proc.stderr
        assert not out.exists()


def test_wpg_node_unknown_name():
    proc = _wpg("node", "not_a_node")
    assert proc.returncode == 2 and "choose one of" in proc.stderr


def test_demo_walks_to_the_goal_and_writes_outputs(goal_run):
    from wpg_ros.recording.mcap_io import channel_info, read_messages

    out, proc = goal_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "wrote" in proc.stdout and "walking" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["joint_limit_violations"] == 0
    assert summary["samples"] > 300 and summary["foot_placement_error_max"] < 1e-3
    info = channel_info(out / "run.mcap")
    for t in TOPICS:
        if t is not CLOCK_TOPIC:
            assert t.name in info, t.name
            assert "offered_qos_profiles" in info[t.name]["metadata"]
    assert "transient_local" in info["/wpg/footsteps"]["metadata"]["offered_qos_profiles"]
    for name in (
        "/joint_commands",
        "/wpg/base_pose",
        "/wpg/zmp/real",
        "/wpg/zmp/preview",
        "/wpg/com/corrected",
        "/joint_states",
    ):
        assert info[name]["count"] > 300, name
    # the robot ends standing still at the goal: the last two soles side by side around it
    plan = [m for _, _, m in read_messages(out / "run.mcap", topics=["/wpg/footsteps"])][-1]
    last = np.array([[p.position.x, p.position.y] for p in plan.poses[-2:]])
    goal = [float(v) for v in proc.args[proc.args.index("--goal") + 1 :][:3]]
    np.testing.assert_allclose(last.mean(axis=0), goal[:2], atol=1e-9)
    assert not list(out.glob("*.tmp"))
