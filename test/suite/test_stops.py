"""Stops behave: ``wpg demo`` stopped by SIGINT / SIGTERM in a phase says so, keeps a complete
bag and exits 130 / 143 without a traceback; killed outright (SIGKILL), it leaves no process
behind (PR_SET_PDEATHSIG + the nodes' prompt SIGTERM) and a readable bag; every node, idle,
stops within 1 s of SIGINT or SIGTERM."""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

from wpg_testing import ROOT
from wpg_testing.procs import alive, descendants

WPG = str(ROOT / ".venv/bin/wpg")


class Demo:
    """``wpg demo`` as a process of its own session, its output collected line by line."""

    def __init__(self, out: Path):
        self.out = out
        self.proc = subprocess.Popen(
            [WPG, "demo", "--backend", "kinematic", "--out", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        self.lines: list[str] = []
        self.pids: set[int] = set()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    @property
    def text(self) -> str:
        return "\n".join(self.lines)

    def wait_for(self, predicate, timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            self.pids |= descendants(self.proc.pid)
            assert self.proc.poll() is None, f"wpg demo ended before {what}:\n{self.text}"
            assert time.monotonic() < deadline, f"timed out waiting for {what}:\n{self.text}"
            time.sleep(0.05)
        self.pids |= descendants(self.proc.pid)

    def walking(self, samples: int = 100) -> bool:
        for line in self.lines:
            if line.strip().startswith("sample ") and int(line.split()[1].split("/")[0]) >= samples:
                return True
        return False

    def finish(self, timeout: float = 60.0) -> int:
        code = self.proc.wait(timeout=timeout)
        self._reader.join(timeout=5)
        return code


def _assert_bag_complete(out: Path) -> int:
    from wpg_ros.recording.mcap_io import check_file

    bag = out / "run.mcap"
    assert bag.is_file() and not (out / "run.mcap.tmp").exists()
    check = check_file(bag)
    assert check.ok, check.problems
    assert check.message_count > 1000
    return check.message_count


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_demo_stopped_mid_walk(tmp_path, sig):
    demo = Demo(tmp_path / "d")
    demo.wait_for(demo.walking, 180, "the walk")
    os.kill(demo.proc.pid, sig)
    code = demo.finish()
    name = signal.Signals(sig).name
    assert code == 128 + sig, demo.text
    assert f"wpg demo: stopped by {name} during walking" in demo.text, demo.text
    assert "Traceback" not in demo.text, demo.text
    n = _assert_bag_complete(tmp_path / "d")
    assert f"kept {tmp_path / 'd' / 'run.mcap'} ({n} messages)" in demo.text
    for log in (tmp_path / "d" / "logs").glob("*.log"):
        assert "Traceback" not in log.read_text(), log
    assert not [p for p in demo.pids if alive(p)]


def test_demo_interrupted_in_the_summary(tmp_path):
    demo = Demo(tmp_path / "d")
    # the summary starts once the recorder has finished run.mcap and every node has stopped
    demo.wait_for(lambda: (tmp_path / "d" / "run.mcap").is_file(), 240, "run.mcap")
    demo.wait_for(
        lambda: not any(alive(p) for p in descendants(demo.proc.pid)), 30, "the nodes to stop"
    )
    os.kill(demo.proc.pid, signal.SIGINT)
    code = demo.finish()
    if code == 0:
        pytest.skip("the summary was done before the signal (a fast machine)")
    assert code == 130, demo.text
    assert "Traceback" not in demo.text and "Error" not in demo.text, demo.text
    assert any(
        f"wpg demo: stopped by SIGINT during {phase}" in demo.text
        for phase in ("stopping", "summary", "plots")
    ), demo.text
    _assert_bag_complete(tmp_path / "d")


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[-120:]
    except OSError:
        return "?"


def test_killed_launcher_leaves_no_process(tmp_path):
    """SIGKILL of ``wpg demo`` mid-walk: every process it started is gone within 2 s (each
    child gets SIGTERM from PR_SET_PDEATHSIG and stops at once), and the recorder has
    finished run.mcap itself (no ``wpg bag recover`` needed)."""
    demo = Demo(tmp_path / "d")
    demo.wait_for(demo.walking, 180, "the walk")
    pids = demo.pids | descendants(demo.proc.pid)
    assert len(pids) >= 8  # 7 nodes and the recorder
    os.kill(demo.proc.pid, signal.SIGKILL)
    t0 = time.monotonic()
    demo.finish()
    while [p for p in pids if alive(p)] and time.monotonic() - t0 < 2.0:
        time.sleep(0.02)
    left = [p for p in pids if alive(p)]
    gone_after = time.monotonic() - t0
    names = {p: _cmdline(p) for p in left}
    for p in left:  # do not leave them to other tests
        os.kill(p, signal.SIGKILL)
    assert not left, f"still running {gone_after:.1f} s after the launcher's SIGKILL: {names}"
    _assert_bag_complete(tmp_path / "d")
    # (its last log line is lost with the launcher that read its output; the complete
    # run.mcap and no run.mcap.tmp show that it finished the file itself)


def test_idle_nodes_stop_within_a_second(tmp_path):
    """Every node of the suite and the recorder, started and left idle (no goal: no tick
    flows), ends within 1 s of SIGTERM (half of them) or SIGINT, with status 0."""
    from wpg_ros.runtime.env import ros_environment
    from wpg_ros.runtime.launch import start_suite
    from wpg_ros.runtime.processes import ProcessGroup

    with ros_environment(force=True) as env, ProcessGroup(env) as procs:
        names = start_suite(procs, hal_params={"mode": "lockstep"})
        procs.start_node(
            "wpg_ros.nodes.recorder",
            name="wpg_recorder",
            args=["--out", str(tmp_path / "idle.mcap"), "--topics", "/diagnostics"],
        )
        procs.wait_for_nodes([*names, "wpg_recorder"], timeout=60)
        time.sleep(1.0)  # settled: every node waits in rcl_wait
        took = {}
        for i, p in enumerate(procs.processes):
            sig = signal.SIGTERM if i % 2 == 0 else signal.SIGINT
            t0 = time.monotonic()
            os.kill(p.pid, sig)
            try:
                code = p.popen.wait(timeout=5)
            except subprocess.TimeoutExpired:
                code = None
            took[p.name] = (signal.Signals(sig).name, time.monotonic() - t0, code)
            if code != 0:
                took[p.name] += (p.output_tail(8),)
    print(took)
    slow = {n: t for n, t in took.items() if t[1] >= 1.0 or t[2] != 0}
    assert not slow, took
