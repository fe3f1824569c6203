"""Closed loop in the node suite (issue 13 item 3): ``wpg demo --closed-loop`` puts the
stabilizer node between pik_stage2 (its feed-forward on /wpg/joint_commands/feedforward) and
nao_hal, on the MuJoCo backend's sensors.

- the kinematic backend has no sensors: ``--closed-loop`` with it is a one-line error;
- the stabilizer off (``enabled: false``), single process: /joint_commands is the recorded
  feed-forward bit for bit, and that is ``wpg generate``'s walk (the ``offline`` fixture);
- on: the short walk in MuJoCo, lock-step, corrected every tick, ends on its plan, never a
  command outside the position or velocity limits.
"""

import subprocess

import numpy as np
import yaml

from wpg_testing import ROOT
from wpg_testing.suite import BAGS, assert_commands_safe, bag_inputs, commands_from_plan_start

FF = "/wpg/joint_commands/feedforward"


def _joint_topics(path):
    """{topic: {sample: 22 angles}} of /joint_commands and the feed-forward."""
    from wpg_msgs_py.convert import joint_positions, time_to_ns
    from wpg_ros.recording.mcap_io import read_messages

    out = {"/joint_commands": {}, FF: {}}
    for topic, _, msg in read_messages(path, list(out)):
        out[topic][round(time_to_ns(msg.header.stamp) / 1e7)] = joint_positions(msg)
    return out


def _answered(cmd: dict, ff: dict) -> bool:
    """Every feed-forward sample got its command (the last one or two may still have been on
    their way when the recorder stopped), and no other command was sent."""
    later = [k for k in ff if k not in cmd]
    return set(cmd) <= set(ff) and len(later) <= 2 and min(later, default=max(ff)) >= max(cmd)


def _run(out, **kwargs):
    from wpg_ros.cli.demo import start_posture
    from wpg_ros.runtime.launch import run_suite

    footsteps, _, landmark = bag_inputs(BAGS / "footsteps_short.mcap")
    hal = {"backend": "mujoco", "initial_posture": start_posture()}
    return run_suite(
        out,
        footsteps=footsteps,
        landmark=landmark,
        quiet=True,
        closed_loop=True,
        hal_params=hal,
        **kwargs,
    )


def test_closed_loop_needs_a_backend_with_sensors(tmp_path):
    proc = subprocess.run(
        [str(ROOT / ".venv/bin/wpg"), "demo", "--closed-loop", "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "--backend mujoco" in lines[0], proc.stderr
    assert not (tmp_path / "x").exists()


def test_stabilizer_off_is_the_feed_forward_single_process(tmp_path, offline):
    from wpg_core.paths import PARAMS_DIR

    raw = yaml.safe_load((PARAMS_DIR / "stabilizer.yaml").read_text())
    params = tmp_path / "off.yaml"
    params.write_text(yaml.safe_dump({**raw, "enabled": False}))
    _run(tmp_path, stabilizer_params=params, single_process=True)
    rec = _joint_topics(tmp_path / "run.mcap")
    cmd, ff = rec["/joint_commands"], rec[FF]
    assert len(cmd) > 300 and _answered(cmd, ff)
    for k in cmd:
        assert np.array_equal(cmd[k], ff[k]), k  # bit for bit
    online = commands_from_plan_start(tmp_path / "run.mcap")
    err = np.abs(online - offline.final.q[:, 7:]).max()
    assert err < 1e-6, f"max |closed loop, off - wpg generate| = {err:.3g} rad"


def test_closed_loop_walk_in_mujoco_ends_on_its_plan(tmp_path, nao):
    from wpg_ros.recording.run_reader import read_run

    summary = _run(tmp_path)
    assert summary["fell"] is False
    run = read_run(tmp_path / "run.mcap")
    rec = _joint_topics(tmp_path / "run.mcap")
    cmd, ff = rec["/joint_commands"], rec[FF]
    assert _answered(cmd, ff)
    correction = max(np.abs(cmd[k] - ff[k]).max() for k in cmd)
    assert 1e-4 < correction < 0.3, correction  # it corrected, by ankle-sized angles
    assert_commands_safe(cmd, nao)
    for topic in ("/wpg/stabilizer/zmp_command", "/wpg/stabilizer/dcm", "/wpg/zmp/measured"):
        assert len(run.topic(topic)) > 300, topic
    # lock-step: every command from the readings of its own tick (none taken from the tick before)
    from wpg_ros.recording.mcap_io import read_messages

    values = {}
    for _, _, msg in read_messages(tmp_path / "run.mcap", ["/diagnostics"]):
        for st in msg.status:
            if st.name == "stabilizer":
                values.update({kv.key: kv.value for kv in st.values})
    assert values["late_reading_ticks"] == "0" and values["fallback_ticks"] == "0", values
    planned, measured = run.topic("/wpg/base_pose"), run.topic("/wpg/base_pose/measured")
    k = max(planned)
    assert np.linalg.norm(measured[k][:2] - planned[k][:2]) < 0.03
