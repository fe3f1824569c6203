"""Benchmarks of the ROS 2 node suite (every node its own process, as ``wpg demo`` runs it).

    .venv/bin/python bench/ros.py [--duration 60] [--lockstep-samples 400] [--single-process]

1. lock-step: throughput (ticks/s of simulated time), CPU ms per tick per process;
2. real time (nao_hal's 100 Hz wall timer) for ``--duration`` s of walking, with the overrides
   ``wpg demo --realtime`` gives (params/nodes.yaml ``wpg_demo.realtime``: SCHED_FIFO
   priorities, a start delay for stage 1's pre-roll, the command of tick k + 1 made at tick k;
   ``--normal-scheduler``: without the priorities): goal -> first /joint_commands and goal ->
   /wpg/footsteps latency, missed deadlines (at the probe: a command for tick k seen after
   nao_hal's state of tick k + 1; and as nao_hal counts them: a tick without its command),
   latency from the state a command is made on to the command, p50/p99 of each node's work per
   sample (the nodes' own TickTimer, from /diagnostics), CPU per tick, and the CPU time the
   hypervisor took from this VM (steal) meanwhile.

``--modes processes foxglove``: also with ``foxglove_bridge`` (``wpg demo --foxglove``) and a
WebSocket client subscribed to every channel it advertises (wpg_testing.foxglove), the rate the
client gets per channel (target: >= 30 Hz without slowing the 100 Hz chain).

``--modes processes closed``: also the closed loop (``wpg demo --backend mujoco --closed-loop``:
the stabilizer node between pik_stage2 and nao_hal; nao_hal's CPU then includes MuJoCo's).

``--single-process`` (= ``--modes processes bus dds``): the same runs with every node in one
process too (wpg_ros.runtime.container, with its in-process bus and with DDS between its
nodes), all in one run, and a table of the modes side by side with each single-process mode's
CPU per tick as a ratio of the separate processes'. CPU per tick is summed over the suite's
processes (the probe of this process not counted), and split by thread (``main``: Python's, the
nodes' work; ``dds.*``: Fast DDS's). ``--repeat N``: every mode N times, interleaved (the
machine is shared: the table gives the median and the min of the repeats, the most missed
deadlines of any).

Targets (issue 4): zero missed deadlines at 100 Hz, p99 < 5 ms per node, first command < 100 ms
after the goal, on a 2-core machine. The machine is shared: the load average is printed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# the one path line: wpg_testing.ros (ros_graph, Probe) lives in the test tree, not the package
sys.path.insert(0, str(ROOT / "test"))


def _cpu(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _thread_cpu(pid: int) -> dict[str, float]:
    """CPU time (s) of each thread of ``pid`` by thread name (/proc/PID/task/*: comm), threads
    of the same name summed (Fast DDS's receive threads, rclpy's, Python's)."""
    out: dict[str, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return out
    for tid in tids:
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                head, rest = f.read().rsplit(")", 1)
        except OSError:  # the thread ended meanwhile
            continue
        name = head.split("(", 1)[1]
        name = "main" if tid == str(pid) else name
        fields = rest.split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
    return out


def _steal_s() -> float:
    """CPU time the hypervisor took from this VM's CPUs (all CPUs, /proc/stat), in s."""
    with open("/proc/stat") as f:
        fields = f.readline().split()
    return int(fields[8]) / os.sysconf("SC_CLK_TCK") if len(fields) > 8 else 0.0


def run(
    realtime: bool,
    goal,
    duration: float,
    samples: int,
    normal_scheduler: bool = False,
    single_process: bool = False,
    bus: bool = True,
    foxglove: bool = False,
    closed_loop: bool = False,
) -> dict:
    from wpg_msgs_py.convert import point_stamped, pose_stamped_from_xytheta
    from wpg_msgs_py.pipeline import sample_index
    from wpg_msgs_py.topics import (
        DIAGNOSTICS,
        FOOTSTEPS,
        GOAL_POSE,
        JOINT_COMMANDS,
        JOINT_STATES,
        LANDMARK,
    )
    from wpg_ros.runtime.launch import SUITE, realtime_overrides, start_suite
    from wpg_testing.ros import ros_graph

    T_NS = 10_000_000
    out: dict = {}
    with ros_graph() as (env, procs, probe):
        # the probe takes ~6 messages per tick: rclpy's executor would delay its own stamps
        from wpg_ros.runtime.executor import LeanExecutor

        probe.executor.remove_node(probe.node)
        probe.executor = LeanExecutor(context=probe.context)
        probe.executor.add_node(probe.node)
        # real time: the overrides of params/nodes.yaml wpg_demo.realtime, as wpg demo gives them
        # (--normal-scheduler: without their SCHED_FIFO priorities)
        plain = {n: {"sched_priority": 0} for n in SUITE} if normal_scheduler else {}
        hal_params = {
            "mode": "realtime" if realtime else "lockstep",
            "watchdog_periods": 3 if realtime else 100,
        }
        if closed_loop:  # the stabilizer between pik_stage2 and nao_hal, on MuJoCo's sensors
            from wpg_ros.cli.demo import start_posture
            from wpg_ros.runtime.launch import closed_loop_params

            extra = closed_loop_params()
            plain = {n: {**plain.get(n, {}), **extra.get(n, {})} for n in {*plain, *extra}}
            hal_params.update(
                backend="mujoco", commander="stabilizer", initial_posture=start_posture()
            )
        start_suite(
            procs,
            hal_params=hal_params,
            realtime=realtime,
            node_params=plain or None,
            single_process=single_process,
            bus=bus,
            closed_loop=closed_loop,
        )
        viewer = None
        if foxglove:  # the live view and a client on every channel (wpg demo --foxglove)
            import asyncio
            import threading

            from wpg_testing.foxglove import foxglove_client, free_port

            port = free_port()
            procs.start_node(
                "wpg_ros.nodes.foxglove_bridge", name="foxglove_bridge", params={"port": port}
            )
            stop, seen = threading.Event(), {}
            viewer = threading.Thread(
                target=lambda: seen.update(
                    got=asyncio.run(foxglove_client(port, None, 1e9, stop))[2]
                ),
                daemon=True,
            )
            viewer.start()
        lead = (
            int(realtime_overrides().get("preview_controller", {}).get("command_lead", 0))
            if realtime
            else 0
        )  # command k is made on the state of tick k - lead
        cmd_t: dict[int, float] = {}
        state_t: dict[int, float] = {}
        plan_t: list[float] = []
        diags: dict[str, dict] = {}
        node = probe.node
        node.create_subscription(
            JOINT_COMMANDS.type,
            JOINT_COMMANDS.name,
            lambda m: cmd_t.setdefault(sample_index(m.header.stamp, T_NS), time.perf_counter()),
            1000,
        )
        node.create_subscription(
            JOINT_STATES.type,
            JOINT_STATES.name,
            lambda m: state_t.setdefault(sample_index(m.header.stamp, T_NS), time.perf_counter()),
            1000,
        )
        node.create_subscription(
            FOOTSTEPS.type,
            FOOTSTEPS.name,
            lambda m: plan_t.append(time.perf_counter()),
            FOOTSTEPS.qos,
        )

        hal: dict = {}

        def on_diag(m):
            for st in m.status:
                vals = {kv.key: kv.value for kv in st.values}
                if "tick_ms_p99" in vals:
                    diags[st.name.lstrip("/")] = vals
                if st.name.lstrip("/") == "nao_hal" and "missed_deadlines" in vals:
                    if hal and vals["missed_deadlines"] != hal["missed_deadlines"]:
                        print(
                            f"  [nao_hal missed tick {vals['last_missed_tick']}: {st.message}]",
                            flush=True,
                        )
                    hal.update(vals)

        node.create_subscription(DIAGNOSTICS.type, DIAGNOSTICS.name, on_diag, 100)
        t_start = time.monotonic()
        procs.wait_for_nodes(list(SUITE), timeout=60, node=node)
        probe.wait_for_subscribers(LANDMARK)
        probe.publish(LANDMARK, point_stamped([1.0, 1.0, 0.5], 0.0))
        probe.spin_until(lambda: len(cmd_t) > 20, timeout=60, what="the pipeline to run")
        out["startup_s"] = time.monotonic() - t_start
        probe.wait_for_subscribers(GOAL_POSE)
        time.sleep(0.2)
        probe.executor.spin_once(timeout_sec=0.01)
        t_goal = time.perf_counter()
        probe.publish(GOAL_POSE, pose_stamped_from_xytheta(*goal, stamp=0.0))
        probe.spin_until(lambda: any(t > t_goal for t in cmd_t.values()), what="a command")
        out["goal_to_first_command_ms"] = 1e3 * (
            min(t for t in cmd_t.values() if t > t_goal) - t_goal
        )
        probe.spin_until(lambda: bool(plan_t), what="/wpg/footsteps")
        out["goal_to_plan_ms"] = 1e3 * (plan_t[0] - t_goal)
        c0 = {p.name: _cpu(p.pid) for p in procs.processes}
        th0 = {p.name: _thread_cpu(p.pid) for p in procs.processes}
        k0, w0 = max(cmd_t), time.monotonic()
        hal0 = dict(hal)
        steal0 = _steal_s()
        if realtime:
            probe.spin_until(
                lambda: time.monotonic() - w0 > duration,
                timeout=duration + 30,
                what=f"{duration} s of walking",
            )
        else:
            probe.spin_until(
                lambda: max(cmd_t) - k0 >= samples, timeout=600, what=f"{samples} samples"
            )
        wall = time.monotonic() - w0
        w1 = time.monotonic()
        hal1 = dict(hal)  # the HAL's counters at the end of the window
        if viewer is not None:
            stop.set()
            viewer.join(timeout=10)
            out["foxglove_hz"] = {
                t: sum(1 for m in ms if w0 <= m[0] <= w1) / wall
                for t, ms in seen.get("got", {}).items()
            }
        out["steal_ms_per_s"] = 1e3 * (_steal_s() - steal0) / wall
        ticks = max(cmd_t) - k0
        out["ticks"] = ticks
        out["ticks_per_s"] = ticks / wall
        out["cpu_ms_per_tick"] = {
            p.name: 1e3 * (_cpu(p.pid) - c0[p.name]) / max(ticks, 1) for p in procs.processes
        }
        out["cpu_ms_per_tick_total"] = sum(out["cpu_ms_per_tick"].values())
        out["thread_cpu_ms_per_tick"] = {}
        for p in procs.processes:
            th1 = _thread_cpu(p.pid)
            out["thread_cpu_ms_per_tick"][p.name] = {
                n: 1e3 * (v - th0[p.name].get(n, 0.0)) / max(ticks, 1) for n, v in th1.items()
            }
        ks = [k for k in range(k0, max(cmd_t)) if k in cmd_t]
        missed = sum(1 for k in ks if k + 1 in state_t and cmd_t[k] > state_t[k + 1])
        absent = sum(1 for k in range(k0, max(cmd_t)) if k not in cmd_t)
        out["missed_deadlines"] = missed + absent
        lat = np.array([1e3 * (cmd_t[k] - state_t[k - lead]) for k in ks if k - lead in state_t])
        out["command_lead"] = lead
        out["tick_latency_ms"] = (
            {"p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99))}
            if lat.size
            else {}
        )
        try:
            probe.spin_until(lambda: len(diags) >= 5, timeout=5, what="node timings")
        except AssertionError:
            pass  # a node in fault or WARN reports no timings
        out["node_tick_ms"] = {
            n: {k: float(v[k]) for k in ("tick_ms_p50", "tick_ms_p99")}
            for n, v in sorted(diags.items())
        }
        if realtime and hal1 and hal0:  # nao_hal's own count (1 Hz status: window +- 1 s)
            out["hal_missed_deadlines"] = int(hal1["missed_deadlines"]) - int(
                hal0["missed_deadlines"]
            )
            out["hal_ticks"] = int(hal1["tick"]) - int(hal0["tick"])
    return out


def report(label: str, r: dict) -> None:
    print(f"== {label}")
    print(
        f"  start-up {r['startup_s']:.1f} s; goal -> first /joint_commands "
        f"{r['goal_to_first_command_ms']:.1f} ms; goal -> /wpg/footsteps "
        f"{r['goal_to_plan_ms']:.1f} ms"
    )
    print(
        f"  {r['ticks']} ticks, {r['ticks_per_s']:.1f} ticks/s; missed deadlines "
        f"{r['missed_deadlines']}; latency state k -> command k + {r['command_lead']} "
        + ", ".join(f"{k} {v:.1f} ms" for k, v in r["tick_latency_ms"].items())
    )
    if "foxglove_hz" in r:
        rates = r["foxglove_hz"]
        print(
            f"  Foxglove client on {len(rates)} channels: "
            + ", ".join(
                f"{t} {rates[t]:.0f} Hz"
                for t in ("/tf", "/wpg/markers", "/joint_commands")
                if t in rates
            )
        )
    if "hal_missed_deadlines" in r:
        print(
            f"  nao_hal: {r['hal_missed_deadlines']} of {r['hal_ticks']} ticks without the "
            "command of the previous state (missed deadlines counted at the HAL)"
        )
    print(
        "  node work per sample: "
        + "; ".join(
            f"{n} p50 {v['tick_ms_p50']:.2f} / p99 {v['tick_ms_p99']:.2f} ms"
            for n, v in r["node_tick_ms"].items()
        )
    )
    print(
        f"  CPU per tick {r['cpu_ms_per_tick_total']:.2f} ms over {len(r['cpu_ms_per_tick'])} "
        "processes: "
        + ", ".join(f"{n} {v:.2f} ms" for n, v in r["cpu_ms_per_tick"].items())
        + f"; CPU stolen by the hypervisor {r['steal_ms_per_s']:.0f} ms/s"
    )
    threads: dict[str, float] = {}
    for per in r.get("thread_cpu_ms_per_tick", {}).values():
        for n, v in per.items():
            threads[n] = threads.get(n, 0.0) + v
    top = sorted(threads.items(), key=lambda kv: -kv[1])
    print(
        "  by thread (summed over the processes): "
        + ", ".join(f"{n} {v:.2f} ms" for n, v in top if v >= 0.005)
    )


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else float("nan")


def side_by_side(results: dict[str, dict[str, list[dict]]]) -> None:
    """One line per mode and run: CPU per tick summed over the processes (median and min of
    the repeats), missed deadlines (the most of any repeat; real time only: in lock-step a
    command cannot be late), ticks/s, the largest node p99; then each single-process mode's
    CPU as a ratio of the separate processes' in the same run."""
    print("== side by side (CPU ms per 10 ms tick, summed over the processes)")
    print(
        f"  {'mode':32s} {'run':10s} {'procs':>5s} {'CPU/tick med':>12s} {'min':>7s} "
        f"{'n':>2s} {'missed':>7s} {'ticks/s':>8s} {'node p99 max':>13s}"
    )
    cpu: dict[tuple[str, str], float] = {}
    for mode, runs in results.items():
        for what, rs in runs.items():
            totals = [r["cpu_ms_per_tick_total"] for r in rs]
            cpu[mode, what] = _median(totals)
            p99 = max(
                (v["tick_ms_p99"] for r in rs for v in r["node_tick_ms"].values()),
                default=float("nan"),
            )
            missed = f"{max(r['missed_deadlines'] for r in rs):d}" if what == "real time" else "-"
            print(
                f"  {mode:32s} {what:10s} {len(rs[0]['cpu_ms_per_tick']):5d} "
                f"{cpu[mode, what]:9.2f} ms {min(totals):4.2f} ms {len(rs):2d} {missed:>7s} "
                f"{_median([r['ticks_per_s'] for r in rs]):8.1f} {p99:10.2f} ms"
            )
    base = next(iter(results))
    for mode, runs in list(results.items())[1:]:
        print(
            f"  {mode} / {base}: "
            + ", ".join(
                f"{what} {cpu[mode, what] / cpu[base, what]:.2f}x"
                for what in runs
                if (base, what) in cpu
            )
        )


#: the modes bench/ros.py can run (--modes), with their keyword arguments of :func:`run`
MODES = {
    "processes": ("separate processes", {}),
    "bus": ("single process, in-process bus", {"single_process": True}),
    "dds": ("single process, DDS hand-off", {"single_process": True, "bus": False}),
    "foxglove": ("separate processes + Foxglove bridge", {"foxglove": True}),
    "closed": ("separate processes, closed loop (MuJoCo)", {"closed_loop": True}),
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="real-time walk (s)")
    parser.add_argument("--lockstep-samples", type=int, default=400)
    parser.add_argument("--skip-realtime", action="store_true")
    parser.add_argument("--skip-lockstep", action="store_true")
    parser.add_argument(
        "--normal-scheduler",
        action="store_true",
        help="real time without the SCHED_FIFO priorities of params/nodes.yaml",
    )
    parser.add_argument(
        "--single-process",
        action="store_true",
        help="also every node in one process (wpg_ros.runtime.container): with its in-process "
        "bus, and with DDS between its nodes (--no-bus); all modes side by side (= --modes "
        "processes bus dds)",
    )
    parser.add_argument(
        "--modes", nargs="+", choices=list(MODES), help="which suites to run (default: processes)"
    )
    parser.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="run each mode N times, interleaved (a shared machine: the median and min are shown)",
    )
    opts = parser.parse_args()
    keys = opts.modes or (list(MODES) if opts.single_process else ["processes"])
    modes = {MODES[k][0]: MODES[k][1] for k in keys}
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    results: dict[str, dict[str, list[dict]]] = {m: {} for m in modes}
    # ~60 s of walking: 0.05 m per step
    goal = (0.05 * opts.duration / 0.7, 0.05, 0.0)
    sched = "normal scheduler" if opts.normal_scheduler else "SCHED_FIFO"
    for rep in range(opts.repeat):
        tag = f" (repeat {rep + 1} of {opts.repeat})" if opts.repeat > 1 else ""
        if not opts.skip_lockstep:
            for mode, kw in modes.items():
                r = run(False, (1.0, 0.05, 0.0), 0.0, opts.lockstep_samples, **kw)
                results[mode].setdefault("lock-step", []).append(r)
                report(f"lock-step, {mode}{tag}", r)
        if not opts.skip_realtime:
            for mode, kw in modes.items():
                r = run(True, goal, opts.duration, 0, opts.normal_scheduler, **kw)
                results[mode].setdefault("real time", []).append(r)
                report(f"real time, {opts.duration:.0f} s, {sched}, {mode}{tag}", r)
    side_by_side(results)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    print("targets: 0 missed deadlines at 100 Hz, p99 < 5 ms per node, first command < 100 ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
