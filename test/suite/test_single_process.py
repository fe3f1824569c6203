"""Issue 15 item 5: the single-process suite (every node in one process on one executor, with
the in-process bus: wpg_ros.runtime.container) gives the same joint commands as the suite of
separate processes, lock-step, on the same inputs (bags/footsteps_short.mcap)."""

import numpy as np

from wpg_testing.suite import BAGS, bag_inputs, commands_from_plan_start


def _commands_after_plan_start(path):
    """(plan start sample, /joint_commands (K, 22) from it to the last recorded one)."""
    from wpg_ros.recording.run_reader import read_run

    run = read_run(path)
    cmd = run.series["/joint_commands"]
    ks = range(run.plan_start, max(cmd) + 1)
    return run.plan_start, np.array([cmd[k] for k in ks if k in cmd]), all(k in cmd for k in ks)


def test_single_process_suite_gives_the_joint_commands_of_the_process_suite(
    footsteps_run, tmp_path
):
    from wpg_ros.runtime.launch import run_suite

    footsteps, _, landmark = bag_inputs(BAGS / "footsteps_short.mcap")
    summary = run_suite(
        tmp_path, footsteps=footsteps, landmark=landmark, quiet=True, single_process=True
    )
    multi_out, multi_summary = footsteps_run
    _, single, whole_single = _commands_after_plan_start(tmp_path / "run.mcap")
    _, multi, whole_multi = _commands_after_plan_start(multi_out / "run.mcap")
    assert whole_single and whole_multi  # a command for every tick from the plan's start on
    n = min(len(single), len(multi))  # (both settle; the run stops at its own moment)
    assert n >= len(commands_from_plan_start(tmp_path / "run.mcap"))  # the whole plan, at least
    err = np.abs(single[:n] - multi[:n]).max()
    assert err <= 1e-12, f"max |single-process - separate processes| = {err:.3g} rad"
    assert summary.get("fell") == multi_summary.get("fell")
    logs = sorted(p.name for p in (tmp_path / "logs").iterdir())
    assert logs == ["wpg_recorder.log", "wpg_suite.log"]  # two processes: the suite, the recorder
