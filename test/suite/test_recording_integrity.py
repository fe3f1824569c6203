"""A recording is never damaged by a stop: the recorder, flooded with /wpg/zmp/reference and
/joint_states by a publisher process, is stopped with SIGINT or SIGTERM at a random time
0-300 ms after it started, 200+ times, and every file must read completely with ``mcap``
(through its index and record by record) and with ``rosbags``, hold exactly what the recorder
counted, with statistics equal to the stored messages (wpg_ros.recording.mcap_io.check_file).

To stay well under a minute on 2 cores, most stops run the recorder in this process, through
the very path of a recorder process (``run_node``: its signal handlers, the executor's wake-up,
``close()``), the signal sent to this process by a timer thread; a few batches of real recorder
processes, several at once, are stopped as ``ProcessGroup.stop`` does (SIGINT to the group).

Also: ``wpg bag recover`` of a killed recorder's ``.tmp`` (every whole message, a valid file).

``python test/ros/test_recording_integrity.py flood`` is the flood publisher (also used by
bench/stress.py).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve()
FLOOD_TOPICS = ("/wpg/zmp/reference", "/joint_states")
IN_PROCESS_STOPS, IN_PROCESS_WORKERS = 180, 4
PROCESS_BATCHES, PROCESSES_PER_BATCH = 6, 4


def flood(seconds: float = 120.0) -> int:
    """Publish /wpg/zmp/reference and /joint_states as fast as possible (raw CDR)."""
    import rclpy

    from wpg_core.joints import JOINT_NAMES
    from wpg_msgs_py.convert import joint_state, point_stamped
    from wpg_msgs_py.topics import JOINT_STATES, ZMP_REFERENCE
    from wpg_ros.recording.mcap_io import serialize

    rclpy.init()
    node = rclpy.create_node("wpg_flood", start_parameter_services=False)
    pubs = [node.create_publisher(t.type, t.name, t.qos) for t in (ZMP_REFERENCE, JOINT_STATES)]
    zmp = serialize(point_stamped([0.01, 0.02, 0.0], 0.5))
    js = serialize(joint_state([0.1] * len(JOINT_NAMES), 0.5))
    print("flooding", flush=True)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end and rclpy.ok():
            for _ in range(50):
                pubs[0].publish(zmp)
                pubs[1].publish(js)
            time.sleep(0.001)  # a flood, but the recorders still get a share of 2 cores
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def check_recording(path: Path, written: dict[str, int] | None = None) -> list[str]:
    """What is wrong with the recording at ``path`` ([] = nothing): mcap (index, records,
    statistics), rosbags (every message read, a sample deserialized), and the recorder's own
    counts ``written`` if given."""
    from rosbags.highlevel import AnyReader

    from wpg_ros.recording.mcap_io import check_file

    if not path.is_file():
        return [
            f"{path.name}: not written" + (" (a .tmp left)" if Path(f"{path}.tmp").exists() else "")
        ]
    check = check_file(path)
    problems = list(check.problems)
    if written is not None:
        for topic in set(written) | set(check.stored):
            if written.get(topic, 0) != check.stored.get(topic, 0):
                problems.append(
                    f"{topic}: recorder wrote {written.get(topic, 0)}, "
                    f"file holds {check.stored.get(topic, 0)}"
                )
    try:
        n = 0
        with AnyReader([path]) as reader:
            for i, (conn, _, raw) in enumerate(reader.messages()):
                if i % 97 == 0:
                    reader.deserialize(raw, conn.msgtype)
                n += 1
        if n != check.message_count:
            problems.append(f"rosbags reads {n} messages, mcap {check.message_count}")
    except Exception as exc:
        problems.append(f"rosbags: {type(exc).__name__}: {exc}")
    return problems


def stop_loop(out_dir: Path, n: int, seed: int) -> dict:
    """``n`` recorders in this process (``run_node``, as a recorder process runs), each
    signalled (SIGINT / SIGTERM in turn) by a timer thread 0-300 ms after it was built; every
    file checked (:func:`check_recording` against the recorder's own counts)."""
    from wpg_ros.nodes.recorder import Recorder
    from wpg_ros.runtime.node_base import run_node

    rng = random.Random(seed)
    bad: list[str] = []
    messages = 0
    for i in range(n):
        out = out_dir / f"inproc_{seed}_{i}.mcap"
        sig = signal.SIGINT if i % 2 else signal.SIGTERM
        delay = rng.uniform(0.0, 0.3)
        holder = []

        def factory(out=out, sig=sig, delay=delay, holder=holder):
            node = Recorder(str(out), FLOOD_TOPICS, node_name=f"wpg_recorder_inproc_{seed}")
            holder.append(node)
            threading.Timer(delay, os.kill, (os.getpid(), sig)).start()
            return node

        status = run_node(factory, ["recorder"])
        written = holder[0].writer.channel_counts() if holder else None
        if status != 0:
            bad.append(f"{out.name}: run_node returned {status}")
        problems = check_recording(out, written)
        if problems:
            bad.append(
                f"{out.name} ({signal.Signals(sig).name} after {1e3 * delay:.0f} ms): {problems}"
            )
        messages += sum((written or {}).values())
        out.unlink(missing_ok=True)
    return {"stops": n, "messages": messages, "bad": bad}


@pytest.fixture
def flood_graph(tmp_path):
    from wpg_ros.runtime.env import ros_environment
    from wpg_ros.runtime.processes import ProcessGroup

    with (
        ros_environment(force=True) as env,
        ProcessGroup(env, sigint_timeout=5.0, sigterm_timeout=3.0) as procs,
    ):
        fl = procs.start("flood", [sys.executable, str(HERE), "flood"])
        deadline = time.monotonic() + 30
        while "flooding" not in fl.output_tail():
            procs.check()
            assert time.monotonic() < deadline, "the flood publisher did not start"
            time.sleep(0.05)
        yield env, procs


def test_random_stops_under_a_flood_never_damage_the_file(flood_graph, tmp_path):
    import json

    from wpg_ros.recording.mcap_io import check_file
    from wpg_testing.procs import (  # (this file also runs as a script)
        recording,
        start_recorders,
        stop_at_random,
    )

    env, procs = flood_graph
    rng = random.Random(20111)
    t0 = time.monotonic()
    bad: list[str] = []
    total_messages = 0
    # -- IN_PROCESS_WORKERS processes, each stopping its own in-process recorder again and again
    workers = [
        procs.start(
            f"stops_{w}",
            [
                sys.executable,
                str(HERE),
                "stops",
                str(tmp_path),
                str(IN_PROCESS_STOPS // IN_PROCESS_WORKERS),
                str(w),
            ],
        )
        for w in range(IN_PROCESS_WORKERS)
    ]

    # -- meanwhile real recorder processes, PROCESSES_PER_BATCH at once, stopped at random
    #    times as ProcessGroup does (SIGINT to the group, SIGTERM after 5 s, SIGKILL)
    n_proc = 0
    for b in range(PROCESS_BATCHES):
        outs = {
            f"wpg_recorder_{b}_{i}": tmp_path / f"proc_{b}_{i}.mcap"
            for i in range(PROCESSES_PER_BATCH)
        }
        batch = start_recorders(procs, outs, FLOOD_TOPICS)
        deadline = time.monotonic() + 30
        while not recording(batch):
            for p, _ in batch:
                assert p.alive(), p.describe_exit()
            assert time.monotonic() < deadline, "a recorder did not start"
            time.sleep(0.01)
        codes = stop_at_random(batch, rng, 0.3)
        for p, out in batch:
            procs.processes.remove(p)
            n_proc += 1
            if codes[p.name] != 0:
                bad.append(f"{p.name}: exit status {codes[p.name]}: {p.output_tail(5)}")
            problems = check_recording(out)
            if problems:
                bad.append(f"{out.name}: {problems}")
            else:
                total_messages += check_file(out).message_count
            out.unlink(missing_ok=True)
    t_proc = time.monotonic() - t0

    n_inproc = 0
    for w in workers:
        w.popen.wait(timeout=120)
        assert w.returncode == 0, w.output_tail()
        result = json.loads(w.output_tail().splitlines()[-1])
        n_inproc += result["stops"]
        total_messages += result["messages"]
        bad += result["bad"]
    t_all = time.monotonic() - t0
    print(
        f"\n{n_proc} recorder processes stopped in {t_proc:.1f} s; {n_inproc} in-process "
        f"stops in {IN_PROCESS_WORKERS} workers; {t_all:.1f} s in all; {total_messages} "
        f"messages recorded; {len(bad)} damaged"
    )
    assert n_proc + n_inproc >= 200
    assert total_messages > 10_000  # the flood reached the recorders
    assert not bad, "\n".join(bad[:10])


def test_killed_recorder_tmp_is_recovered(flood_graph, tmp_path):
    """SIGKILL leaves run.mcap.tmp; ``wpg bag recover`` keeps every whole message of it."""
    env, procs = flood_graph
    out = tmp_path / "run.mcap"
    # a small chunk size is not available from the command line: flood long enough for the
    # writer to have flushed whole chunks (1 MiB each) before the kill
    p = procs.start_node(
        "wpg_ros.nodes.recorder",
        name="wpg_recorder_killed",
        args=["--out", str(out), "--topics", *FLOOD_TOPICS],
    )
    tmp = Path(f"{out}.tmp")
    deadline = time.monotonic() + 30
    while not (tmp.exists() and tmp.stat().st_size > 2_500_000):
        procs.check()
        assert time.monotonic() < deadline, "the recorder did not write 2.5 MB"
        time.sleep(0.02)
    os.kill(p.pid, signal.SIGKILL)
    p.popen.wait(timeout=10)
    procs.processes.remove(p)
    assert tmp.exists() and not out.exists()
    done = subprocess.run(
        [sys.executable, "-m", "wpg_ros.cli.main", "bag", "recover", str(tmp), str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert "kept" in done.stdout and "messages" in done.stdout, done.stdout
    kept = int(done.stdout.split("kept ")[1].split()[0])
    assert kept > 1000
    assert check_recording(out) == []
    from wpg_ros.recording.mcap_io import check_file

    assert check_file(out).message_count == kept


if __name__ == "__main__":
    if sys.argv[1:2] == ["flood"]:
        raise SystemExit(flood(float(sys.argv[2]) if len(sys.argv) > 2 else 120.0))
    if sys.argv[1:2] == ["stops"]:
        import json

        print(json.dumps(stop_loop(Path(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))))
        raise SystemExit(0)
    raise SystemExit(f"usage: {sys.argv[0]} flood [SECONDS] | stops OUT_DIR N SEED")
