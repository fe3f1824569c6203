"""Stress probe of stops: ``wpg demo`` stopped at random times, and the recorder flooded and
stopped at random times; prints the counts that must be zero.

    .venv/bin/python bench/stress.py            # ~2-3 min on 2 cores
    .venv/bin/python bench/stress.py --n 20 --floods 100 --seed 7

Demos: ``--n`` runs of ``wpg demo --backend kinematic``, each stopped by SIGINT, SIGTERM or
SIGKILL of the launcher (in turn) at a random time in its run (start-up to plots). For each:
the bag (run.mcap must read completely with mcap and rosbags, statistics == stored; after
SIGKILL a ``run.mcap.tmp`` is recovered with ``wpg bag recover`` and counted), processes left
2 s after the launcher ended, tracebacks (launcher output and node logs), hangs (launcher not
ended 60 s after the signal), exit statuses (130 / 143 / 0 if the walk ended first).
Recorder floods: ``--floods`` recorder processes under a flood of /wpg/zmp/reference and
/joint_states, each stopped (SIGINT to its group, as ProcessGroup.stop) 0-300 ms after start.

``CASES`` below is the table of runs; add rows (e.g. bad inputs: extra ``argv``, the expected
exit status and message) and they are run and counted like the random stops.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))  # wpg_testing (as bench/ros.py)

from wpg_testing.procs import (  # noqa: E402
    alive,
    descendants,
    recording,
    start_recorders,
    stop_at_random,
)

WPG = str(ROOT / ".venv/bin/wpg")
FLOOD_SCRIPT = ROOT / "test/suite/test_recording_integrity.py"  # its ``flood`` mode
FLOOD_TOPICS = ("/wpg/zmp/reference", "/joint_states")


@dataclass
class Case:
    """One ``wpg demo`` run: extra ``argv``; ``stop``: the signal sent to the launcher (None:
    let it end); ``at``: seconds after start (None: random in ``--window``); ``expect``: the
    exit statuses that are right; ``message``: text the output must hold."""

    name: str
    argv: list[str] = field(default_factory=list)
    stop: int | None = None
    at: float | None = None
    expect: tuple[int, ...] = (0,)
    message: str = ""


#: The table of runs. ``random_stops`` appends the random ones; bad inputs go here, e.g.
#: Case("goal NaN", ["--goal", "nan", "0", "0"], expect=(2,), message="not a finite number").
CASES: list[Case] = []


def random_stops(n: int, rng: random.Random, window: tuple[float, float]) -> list[Case]:
    kinds = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
    out = []
    for i in range(n):
        sig = kinds[i % 3]
        expect = {signal.SIGINT: (130, 0), signal.SIGTERM: (143, 0), signal.SIGKILL: (-9,)}[sig]
        out.append(
            Case(f"{sig.name} #{i // 3 + 1}", stop=sig, at=rng.uniform(*window), expect=expect)
        )
    return out


# --------------------------------------------------------------------------- helpers


def check_bag(path: Path) -> str:
    """'' if ``path`` is a sound recording, else what is wrong."""
    try:
        from wpg_ros.recording.mcap_io import check_file
    except ImportError:
        check_file = None
    problems: list[str] = []
    n_mcap = None
    if check_file is not None:
        c = check_file(path)
        problems += c.problems
        n_mcap = c.message_count
    else:  # an older wpg: statistics vs what the index reaches
        from mcap.reader import make_reader

        try:
            with open(path, "rb") as f:
                r = make_reader(f)
                s = r.get_summary()
                n_mcap = sum(1 for _ in r.iter_messages(log_time_order=False))
                if s is None or s.statistics is None or s.statistics.message_count != n_mcap:
                    problems.append(f"statistics != {n_mcap} stored")
        except Exception as exc:
            problems.append(f"mcap: {type(exc).__name__}: {exc}")
    try:
        from rosbags.highlevel import AnyReader

        with AnyReader([path]) as reader:
            n = sum(1 for _ in reader.messages())
        if n_mcap is not None and n != n_mcap:
            problems.append(f"rosbags reads {n}, mcap {n_mcap}")
        if n == 0:
            problems.append("no message")
    except Exception as exc:
        problems.append(f"rosbags: {type(exc).__name__}: {exc}")
    return "; ".join(problems)


# --------------------------------------------------------------------------- demos


def run_case(case: Case, out: Path, counts: dict, verbose: bool) -> None:
    proc = subprocess.Popen(
        [WPG, "demo", "--backend", "kinematic", "--out", str(out), *case.argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    pids: set[int] = set()
    t0 = time.monotonic()
    sent = False
    while proc.poll() is None:
        pids |= descendants(proc.pid)
        if case.stop is not None and not sent and time.monotonic() - t0 >= (case.at or 0.0):
            os.kill(proc.pid, case.stop)
            sent = True
            t_sig = time.monotonic()
        if sent and time.monotonic() - t_sig > 60:
            counts["hangs"] += 1
            proc.kill()
            break
        if not sent and time.monotonic() - t0 > 400:
            counts["hangs"] += 1
            proc.kill()
            break
        time.sleep(0.05)
    code = proc.wait()
    reader.join(timeout=5)
    t_end = time.monotonic()
    while [p for p in pids if alive(p)] and time.monotonic() - t_end < 2.0:
        time.sleep(0.05)
    left = [p for p in pids if alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    text = "".join(lines)
    logs = "".join(p.read_text(errors="replace") for p in (out / "logs").glob("*.log"))
    note = []
    if left:
        counts["leftover processes"] += len(left)
        note.append(f"{len(left)} left")
    if "Traceback" in text or "Traceback" in logs:
        counts["tracebacks"] += 1
        note.append("traceback" + (" (node log)" if "Traceback" not in text else ""))
    if code not in case.expect:
        counts["wrong exit status"] += 1
        note.append(f"exit {code}")
    if case.message and case.message not in text:
        counts["wrong message"] += 1
        note.append("message?")
    if case.stop in (signal.SIGINT, signal.SIGTERM) and code != 0:
        if f"stopped by {signal.Signals(case.stop).name} during" not in text:
            counts["wrong message"] += 1
            note.append("no 'stopped by'")
    bag, tmp = out / "run.mcap", out / "run.mcap.tmp"
    if tmp.exists() and not bag.exists():
        done = subprocess.run(
            [WPG, "bag", "recover", str(tmp), str(bag)], capture_output=True, text=True
        )
        counts["recovered (.tmp)"] += 1
        note.append("recovered: " + done.stdout.strip()[:60])
    if bag.exists():
        problem = check_bag(bag)
        if problem:
            counts["damaged bags"] += 1
            note.append(f"DAMAGED: {problem}")
        else:
            counts["bags ok"] += 1
    elif (out / "logs" / "wpg_recorder.log").exists():
        counts["no bag (recorder had started)"] += 1
        note.append("no bag")
    else:
        counts["no bag (stopped before the recorder)"] += 1
    phase = next(
        (ln.split(" during ")[1].split(";")[0].strip() for ln in lines if "stopped by" in ln), ""
    )
    if verbose:
        at = f"{case.at:.1f}s" if case.at is not None else "-"
        print(
            f"  {case.name:14s} at {at:>6s}: exit {code:4d} {phase:22s} {', '.join(note)}",
            flush=True,
        )


# --------------------------------------------------------------------------- recorder floods


def run_floods(n: int, rng: random.Random, tmp: Path, counts: dict, parallel: int = 4) -> None:
    from wpg_ros.runtime.env import ros_environment
    from wpg_ros.runtime.processes import ProcessGroup

    with ros_environment(force=True) as env, ProcessGroup(env) as procs:
        fl = procs.start("flood", [sys.executable, str(FLOOD_SCRIPT), "flood", "3600"])
        while "flooding" not in fl.output_tail():
            procs.check()
            time.sleep(0.05)
        done = 0
        while done < n:
            ids = range(done, done + min(parallel, n - done))
            outs = {f"wpg_recorder_{i}": tmp / f"flood_{i}.mcap" for i in ids}
            batch = start_recorders(procs, outs, FLOOD_TOPICS)
            deadline = time.monotonic() + 30
            while not recording(batch):
                if time.monotonic() > deadline or not all(p.alive() for p, _ in batch):
                    break
                time.sleep(0.01)
            codes = stop_at_random(batch, rng, 0.3)
            for p, out in batch:
                procs.processes.remove(p)
                counts["flood stops"] += 1
                if codes[p.name] != 0:
                    counts["flood: recorder exit != 0"] += 1
                if not out.exists():
                    counts["flood: no file"] += 1
                    continue
                problem = check_bag(out) if out.stat().st_size else "empty"
                if problem and "no message" not in problem:
                    counts["flood: damaged files"] += 1
                    print(f"  flood {out.name}: DAMAGED: {problem}", flush=True)
                out.unlink()
                Path(f"{out}.tmp").unlink(missing_ok=True)
            done += len(batch)


# --------------------------------------------------------------------------- bad inputs


def bad_input_table(tmp: Path) -> list[tuple[str, list[str], str]]:
    """(name, ``wpg`` argv, text the one-line error must hold): every bad input of the issue."""
    binary = tmp / "binary.yaml"
    binary.write_bytes(bytes(range(256)) * 4)
    broken = tmp / "broken.yaml"
    broken.write_text("t_ss: [1, 2\n")
    unknown = tmp / "unknown.yaml"
    unknown.write_text("bogus: 1\n")
    many = tmp / "many.yaml"
    many.write_text(
        "steps:\n"
        + "".join(f"  - [0.01, {0.1 if i % 2 == 0 else -0.1}, 0]\n" for i in range(10_000))
    )
    out = str(tmp / "bad_out")
    gen = ["generate", "--scenario", "forward", "--out", out]
    return [
        ("binary footstep file", ["generate", "--footsteps", str(binary), "--out", out], "UTF-8"),
        ("bad YAML --params", [*gen, "--params", str(broken)], "not valid YAML"),
        ("unknown key --params", [*gen, "--params", str(unknown)], "unknown key"),
        (
            "binary --params (plan)",
            [
                "plan",
                "--goal",
                "1",
                "0",
                "0",
                "--params",
                str(binary),
                "--out",
                str(tmp / "p.yaml"),
            ],
            "UTF-8",
        ),
        (
            "binary --obstacles",
            [
                "plan",
                "--goal",
                "1",
                "0",
                "0",
                "--obstacles",
                str(binary),
                "--out",
                str(tmp / "p.yaml"),
            ],
            "UTF-8",
        ),
        ("landmark at the head", [*gen, "--landmark", "-0.0372", "0.0492", "0.4713"], "head"),
        ("landmark at z = -5", [*gen, "--landmark", "1", "0", "-5"], "below"),
        ("10,000 steps", ["generate", "--footsteps", str(many), "--out", out], "limit"),
        ("NaN goal (demo)", ["demo", "--goal", "nan", "0", "0", "--out", out], "nan"),
        ("NaN landmark (demo)", ["demo", "--landmark", "1", "nan", "0", "--out", out], "nan"),
    ]


def run_bad_inputs(tmp: Path, counts: dict) -> None:
    print("bad inputs (each: one line 'wpg: error: ...', status 2, no output, < 60 s):")
    for name, argv, needle in bad_input_table(tmp):
        t0 = time.monotonic()
        try:
            done = subprocess.run([WPG, *argv], capture_output=True, text=True, timeout=60)
        except subprocess.TimeoutExpired:
            counts["bad input: hangs"] += 1
            print(f"  {name:26s} HANG (> 60 s)")
            continue
        err = [line for line in done.stderr.splitlines() if line.startswith("wpg: error: ")]
        verdict = "ok"
        if "Traceback" in done.stderr:
            counts["bad input: tracebacks"] += 1
            verdict = "TRACEBACK"
        elif done.returncode != 2 or len(err) != 1 or needle.lower() not in err[0].lower():
            counts["bad input: not a one-line error"] += 1
            verdict = f"status {done.returncode}: {done.stderr.strip()[:80]!r}"
        if (tmp / "bad_out").exists():
            counts["bad input: partial output"] += 1
            verdict += " + OUTPUT LEFT"
        dt = time.monotonic() - t0
        print(f"  {name:26s} {dt:5.1f} s  {verdict:4s}  {err[0][12:90] if err else ''}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=6, help="random demo stops (default 6)")
    ap.add_argument("--floods", type=int, default=40, help="recorder flood stops (default 40)")
    ap.add_argument(
        "--window",
        type=float,
        nargs=2,
        default=(1.0, 32.0),
        help="stop times, s after the start of wpg demo (default 1 32)",
    )
    ap.add_argument("--seed", type=int, default=20111)
    ap.add_argument("--out", default="/tmp/wpg_stress")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    tmp = Path(args.out)
    tmp.mkdir(parents=True, exist_ok=True)
    counts: dict[str, int] = {
        k: 0
        for k in (
            "damaged bags",
            "leftover processes",
            "tracebacks",
            "hangs",
            "wrong exit status",
            "wrong message",
            "flood: damaged files",
            "flood: recorder exit != 0",
            "bad input: tracebacks",
            "bad input: hangs",
            "bad input: not a one-line error",
            "bad input: partial output",
        )
    }
    for k in (
        "bags ok",
        "recovered (.tmp)",
        "flood stops",
        "flood: no file",
        "no bag (recorder had started)",
        "no bag (stopped before the recorder)",
    ):
        counts[k] = 0
    run_bad_inputs(tmp, counts)
    cases = CASES + random_stops(args.n, rng, tuple(args.window))
    t0 = time.monotonic()
    print(f"{len(cases)} demo runs:", flush=True)
    for i, case in enumerate(cases):
        run_case(case, tmp / f"demo_{i}", counts, verbose=True)
    t_demo = time.monotonic() - t0
    print(f"{args.floods} recorder flood stops ...", flush=True)
    run_floods(args.floods, rng, tmp, counts)
    print(
        f"\n{len(cases)} demos in {t_demo:.0f} s, {args.floods} flood stops in "
        f"{time.monotonic() - t0 - t_demo:.0f} s"
    )
    for k, v in counts.items():
        print(f"  {k:40s} {v}")
    bad = sum(counts[k] for k in list(counts)[:12])
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
