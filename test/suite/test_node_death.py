"""Item 6: a node that dies mid-walk (the suite as processes): the launcher reports it, naming
the node and the signal, and writes no summary (the in-process fault tests are
test/ros/test_nodes_faults.py)."""

import os
import signal

import pytest


def test_node_dying_mid_walk_is_reported_and_hal_holds(tmp_path):
    from wpg_ros.runtime.launch import DemoError, run_suite

    killed = {}

    def kill(procs, sample):
        p = next(p for p in procs.processes if p.name == "pik_stage2")
        killed["pid"] = p.pid
        os.kill(p.pid, signal.SIGKILL)

    with pytest.raises(DemoError, match=r"pik_stage2 \(pid \d+\) exited with signal 9"):
        run_suite(
            tmp_path,
            footsteps=[(0.0, 0.1125, 0.0), (0.05, 0.0, 0.0)],
            landmark=(1.0, 1.0, 0.5),
            quiet=True,
            on_walking=kill,
            timeout=120,
        )
    assert killed
    assert not (tmp_path / "summary.json").exists()
