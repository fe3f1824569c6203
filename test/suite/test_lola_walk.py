"""The real-robot path end to end: ``wpg lola-sim`` (the MuJoCo NAO behind LoLA's socket, 12 ms
cycle, real time) and the whole suite with nao_hal on ``backend:=lola`` walk a goal; the
simulator's ground truth says where the robot stands at the end."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pytest

from wpg_testing import ROOT

pytest.importorskip("mujoco")

GOAL = (0.3, 0.1, 0.2)  # m, m, rad: a short walk (~8 s)
SPEED = 0.5
TOLERANCE = (0.03, math.radians(3.0))


def hal_diagnostics(mcap) -> dict:
    """The values of nao_hal's last /diagnostics status in a recorded run."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    last: dict = {}
    with open(mcap, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=["/diagnostics"]):
            for st in msg.status:
                if st.name.lstrip("/") == "nao_hal" and len(st.values) > 20:
                    last = {kv.key: kv.value for kv in st.values}
    return last


def test_goal_walk_through_lola_sim(tmp_path):
    from wpg_core.config import load_pattern_params
    from wpg_core.ik import PrioritizedIK
    from wpg_core.model import NaoModel
    from wpg_core.pattern import standing_configuration
    from wpg_ros.runtime.launch import run_suite

    sock = tmp_path / "robocup"
    truth = tmp_path / "truth.json"
    sim = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "wpg_ros.cli.lola_sim",
            "--socket",
            str(sock),
            "--truth",
            str(truth),
            # at half speed: its Python physics (~5 ms of a 12 ms cycle) misses replies on a
            # loaded 2-core CI machine, and a missed reply is a held set-point for the robot
            "--speed",
            str(SPEED),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        pattern, nao = load_pattern_params(None), NaoModel()
        posture = standing_configuration(nao, PrioritizedIK(nao, pattern.ik), pattern)[7:]
        deadline = time.monotonic() + 60
        while not sock.exists():
            assert sim.poll() is None, sim.stdout.read()
            assert time.monotonic() < deadline, "lola-sim did not come up"
            time.sleep(0.1)
        summary = run_suite(
            tmp_path / "run",
            goal=GOAL,
            realtime=True,
            quiet=True,
            timeout=240,
            hal_params={
                "backend": "lola",
                "lola_socket": str(sock),
                "initial_posture": [float(v) for v in posture],
            },
        )
    finally:
        sim.terminate()
        out, _ = sim.communicate(timeout=20)
    print(out)
    t = json.loads(truth.read_text())
    print(json.dumps(t, indent=1))
    print(summary.get("warnings"))
    diag = hal_diagnostics(tmp_path / "run" / "run.mcap")
    print({k: v for k, v in diag.items() if not k.startswith("temperature.")})
    assert not t["fell"]
    x, y, yaw = t["mid_stance"]
    err = math.hypot(x - GOAL[0], y - GOAL[1])
    dyaw = abs(math.remainder(yaw - GOAL[2], math.tau))
    print(f"final mid-stance error {100 * err:.1f} cm, {math.degrees(dyaw):.1f} deg")
    assert err < TOLERANCE[0] and dyaw < TOLERANCE[1]
    assert summary["warnings"] is not None
