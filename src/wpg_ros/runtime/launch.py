"""The launcher: start the node suite, every node as its own process (:func:`start_suite`), and
run one walk with it (:func:`run_suite`, what ``wpg demo`` does). ``NODES`` names each node's
module and class (``wpg node NAME``; tests build them in one process).

Node graph (topics in docs/interfaces.md)::

    /goal_pose, /wpg/footstep_goals ─► footstep_planner ─► /wpg/footsteps ─┐
    /joint_states (tick) ─────────────────────────────────────────────────► preview_controller
        ─► /wpg/stage1/tasks ─► head_tracker ─► /wpg/gaze/target ─┐  (/landmark ─► head_tracker)
        ─► /wpg/stage1/tasks ─► pik_stage1 ◄──────────────────────┘
               ─► /wpg/stage1/{joint_positions,base_pose} ─► zmp_estimator ─► /wpg/zmp/real_stage1
                                                                 ─► preview_controller (stage 2)
        ─► /wpg/stage2/tasks ─► pik_stage2 ─► /joint_commands, /wpg/base_pose ─► nao_hal
                                                        └─► zmp_estimator ─► /wpg/zmp/real
    nao_hal ─► /joint_states, /clock (lock-step: tick k+1 after the command of tick k)

Closed loop (``closed_loop=True``, ``wpg demo --closed-loop``; a backend with sensors)::

    pik_stage2 ─► /wpg/joint_commands/feedforward, /wpg/base_pose ─► stabilizer ─► /joint_commands
    nao_hal ─► /joint_states, /wpg/fsr, /imu ─► stabilizer ◄─ /wpg/zmp/preview, /wpg/footsteps
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from wpg_ros.runtime.parameters import NODES_PARAMS, load_params_section

#: node name -> (module, node class, extra argv of ``python -m module``)
NODES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "nao_hal": ("wpg_ros.hal.nao_hal", "NaoHal", ()),
    "footstep_planner": ("wpg_ros.nodes.footstep_planner", "FootstepPlannerNode", ()),
    "head_tracker": ("wpg_ros.nodes.head_tracker", "HeadTrackerNode", ()),
    "zmp_estimator": ("wpg_ros.nodes.zmp_estimator", "ZmpEstimatorNode", ()),
    "pik_stage1": ("wpg_ros.nodes.pik_solver", "PikSolverNode", ("--stage", "1")),
    "pik_stage2": ("wpg_ros.nodes.pik_solver", "PikSolverNode", ("--stage", "2")),
    "preview_controller": ("wpg_ros.nodes.preview_controller", "PreviewControllerNode", ()),
    "stabilizer": ("wpg_ros.nodes.stabilizer", "StabilizerNode", ()),
}
#: started only in closed loop
CLOSED_LOOP_NODES = ("stabilizer",)
#: the open-loop suite (what start_suite starts by default)
SUITE = tuple(n for n in NODES if n not in CLOSED_LOOP_NODES)

SETTLE_SAMPLES = 30  # after the plan's end: the CoM must be still for this many samples
#: s (wall) a real-time run goes on after the walk before the recorder stops: it lags behind
#: the 100 Hz streams on a loaded machine (closed loop, load 6-8 on 2 cores: up to 1.6 s)
RECORDER_CATCH_UP = 3.0
STILL_SPEED = 1e-4  # m/s
RECORD_EXTRA = ("/wpg/zmp/real_stage1", "/wpg/zmp/measured", "/wpg/obstacles")


def closed_loop_topics() -> list[str]:
    """What a closed-loop run also records: the feed-forward, the stabilizer's topics, the
    sensors (imported here: the launcher starts before any message module is loaded)."""
    from wpg_msgs_py.topics import FSR, IMU, JOINT_COMMANDS_FEEDFORWARD, STABILIZER_TOPICS

    return [t.name for t in (JOINT_COMMANDS_FEEDFORWARD, *STABILIZER_TOPICS, FSR, IMU)]


def closed_loop_params(stabilizer_params=None) -> dict[str, dict]:
    """The ``-p`` overrides that put the stabilizer in the loop: pik_stage2's commands become
    its feed-forward input (and the stage-2 motion zmp_estimator's /wpg/zmp/real is of);
    ``stabilizer_params``: its YAML (None: params/stabilizer.yaml)."""
    from wpg_msgs_py.topics import JOINT_COMMANDS_FEEDFORWARD

    stab = {"stabilizer_params": str(stabilizer_params)} if stabilizer_params else {}
    return {
        "pik_stage2": {"output_topic": JOINT_COMMANDS_FEEDFORWARD.name},
        "zmp_estimator": {"joints_topic": JOINT_COMMANDS_FEEDFORWARD.name},
        "stabilizer": stab,
    }


class DemoError(RuntimeError):
    """A failed run (one line first)."""


class Interrupted(KeyboardInterrupt):
    """The launcher was stopped by a signal: ``signum``, ``phase`` (what it was doing)."""

    def __init__(self, signum: int, phase: str):
        super().__init__(f"stopped by {signal.Signals(signum).name} during {phase}")
        self.signum, self.phase = int(signum), phase

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        return 128 + self.signum  # 130 for SIGINT, 143 for SIGTERM


class LauncherSignals:
    """SIGINT and SIGTERM of the launcher process (a context manager, main thread only).

    The first signal raises :class:`Interrupted` (where the launcher is, as Ctrl-C's
    ``KeyboardInterrupt`` would) naming the signal and :attr:`phase`; the cleanup that follows
    (stopping the recorder first, so that run.mcap is finished, then every other process) cannot
    be cut short: later signals are only counted. ``phase`` is set by :func:`run_suite`
    ("start-up", "walking", "stopping", "summary"; "plots" while the figures are drawn).
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, phase: str = "start-up"):
        self.phase = phase
        self.signum: int | None = None
        self.repeated = 0
        self._old: dict[int, object] = {}

    def __enter__(self) -> LauncherSignals:
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                self._old[s] = signal.signal(s, self._on_signal)
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)  # type: ignore[arg-type]
        self._old.clear()

    def _phase_of(self, frame) -> str:
        if self.phase == "summary":
            while frame is not None:  # the figures are drawn inside the summary step
                if frame.f_code.co_filename.endswith("recording/plots.py"):
                    return "plots"
                frame = frame.f_back
        return self.phase

    def _on_signal(self, signum, frame) -> None:
        if self.signum is not None:
            self.repeated += 1  # already stopping: let the cleanup finish
            return
        self.signum = signum
        raise Interrupted(signum, self._phase_of(frame))


def _finish_bag(mcap_path: Path, say) -> str:
    """After a failed or interrupted recorder stop: a ``run.mcap.tmp`` left behind becomes
    ``run.mcap`` of its whole messages (:func:`wpg_ros.recording.mcap_io.recover`). Returns a
    one-line note ('' when nothing was to do)."""
    from wpg_ros.recording.mcap_io import recover

    tmp = mcap_path.with_name(mcap_path.name + ".tmp")
    if not tmp.is_file():
        return ""
    try:
        rec = recover(tmp, mcap_path)
    except Exception as exc:
        return f"{tmp} could not be recovered ({type(exc).__name__}: {exc}); it is kept"
    tmp.unlink()
    note = f"recovered {rec.message_count} whole messages from {tmp.name} into {mcap_path.name}" + (
        f" (stopped at: {rec.stopped})" if rec.stopped else ""
    )
    say(f"wpg demo: {note}")
    return note


def realtime_overrides(params_file=None) -> dict[str, dict]:
    """The ``-p`` overrides of each node in real time (``wpg_demo.realtime`` of the nodes
    YAML: SCHED_FIFO priorities, the preview controller's start delay)."""
    out: dict[str, dict] = {}
    for key, value in load_params_section(params_file or NODES_PARAMS, "wpg_demo").items():
        head, _, rest = key.partition(".")
        if head == "realtime" and "." in rest:
            node, _, param = rest.partition(".")
            out.setdefault(node, {})[param] = value
    return out


def start_suite(
    procs,
    *,
    params_file=None,
    hal_params: Mapping | None = None,
    node_params: Mapping[str, Mapping] | None = None,
    skip=(),
    realtime: bool = False,
    single_process: bool = False,
    bus: bool = True,
    closed_loop: bool = False,
) -> list[str]:
    """Start every node of the suite in ``procs`` (a ProcessGroup), each its own process;
    ``params_file``: a nodes YAML passed as ``--params-file`` (overrides params/nodes.yaml);
    ``hal_params``/``node_params``: ``-p`` overrides; ``realtime``: each node also gets
    :func:`realtime_overrides` (under those). ``single_process``: every node in one process
    ``wpg_suite`` instead (wpg_ros.runtime.container; ``bus``: its in-process hand-off).
    ``closed_loop``: the stabilizer node too (give pik_stage2 :func:`closed_loop_params`).
    Returns the node names."""
    names = []
    extra = realtime_overrides(params_file) if realtime else {}
    if not closed_loop:
        skip = (*skip, *CLOSED_LOOP_NODES)
    if single_process:  # python -m wpg_ros.runtime.container (its per-node -p as JSON)
        every = {
            n: {**extra.get(n, {}), **(node_params or {}).get(n, {})}
            for n in NODES
            if n not in skip
        }
        if "nao_hal" in every:
            every["nao_hal"] = {**(hal_params or {}), **every["nao_hal"]}
        argv = [sys.executable, "-m", "wpg_ros.runtime.boot", "wpg_ros.runtime.container"]
        argv += ["--nodes", *every, "--params-json", json.dumps(every)]
        argv += [*(() if bus else ("--no-bus",)), "--ros-args"]
        procs.start(
            "wpg_suite", argv + (["--params-file", str(params_file)] if params_file else [])
        )
        return list(every)
    for name, (module, _cls, argv) in NODES.items():
        if name in skip:
            continue
        params = dict(extra.get(name, {}))
        params.update((node_params or {}).get(name, {}))
        if name == "nao_hal":
            params = {**(hal_params or {}), **params}
        pf = params_file if name != "nao_hal" else None
        procs.start_node(module, name=name, params=params, params_file=pf, args=list(argv))
        names.append(name)
    return names


# --------------------------------------------------------------------------- one walk


#: nao_hal's message for a command it clamped into the joint limits (hal/nao_hal.py)
CLAMPED = "command clamped to joint limits"


class Monitor:
    """The launcher's own node: publishes the inputs, follows the walk, collects errors."""

    def __init__(self, context, t_ns: int, pattern):
        import rclpy

        from wpg_msgs_py.topics import COM_CORRECTED, DIAGNOSTICS, FOOTSTEPS, JOINT_COMMANDS

        self.node = rclpy.create_node("wpg_demo", context=context, start_parameter_services=False)
        from wpg_ros.runtime.executor import LeanExecutor

        self.executor = LeanExecutor(context=context)
        self.executor.add_node(self.node)
        self.t_ns, self.pattern = t_ns, pattern
        self.signals: LauncherSignals | None = None  # the launcher's, if it has them
        self.errors: list[str] = []
        self.warnings: list[str] = []
        self.planner_status = ""
        self.plan_msg = None
        self.last_command = None
        self.commands = 0
        self.com: list[tuple[int, np.ndarray]] = []
        self._pubs = {}
        n = self.node
        n.create_subscription(DIAGNOSTICS.type, DIAGNOSTICS.name, self._on_diag, DIAGNOSTICS.qos)
        n.create_subscription(FOOTSTEPS.type, FOOTSTEPS.name, self._on_plan, FOOTSTEPS.qos)
        n.create_subscription(
            JOINT_COMMANDS.type, JOINT_COMMANDS.name, self._on_cmd, JOINT_COMMANDS.qos
        )
        n.create_subscription(
            COM_CORRECTED.type, COM_CORRECTED.name, self._on_com, COM_CORRECTED.qos
        )

    def publish(self, topic, msg) -> None:
        pub = self._pubs.get(topic.name)
        if pub is None:
            pub = self._pubs[topic.name] = self.node.create_publisher(
                topic.type, topic.name, topic.qos
            )
        pub.publish(msg)

    def wait_subscribers(self, topic, n: int, procs, timeout: float) -> None:
        if topic.name not in self._pubs:
            self._pubs[topic.name] = self.node.create_publisher(topic.type, topic.name, topic.qos)
        pub = self._pubs[topic.name]
        procs.wait_for(
            lambda: pub.get_subscription_count() >= n,
            timeout,
            f"{n} subscriber(s) on {topic.name}",
            spin=self.spin,
        )

    def spin(self, t: float = 0.02) -> None:
        try:
            self.executor.spin_once(timeout_sec=t)
        except RuntimeError:
            # a signal's Interrupted raised while pybind11 converts a message comes out as its
            # "Unable to convert call argument" RuntimeError: it is the stop, not a fault
            s = self.signals
            if s is not None and s.signum is not None:
                raise Interrupted(s.signum, s.phase) from None
            raise

    def _on_diag(self, msg) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus

        for st in msg.status:
            if st.name.lstrip("/") == "footstep_planner":
                self.planner_status = st.message
            text = f"{st.name.lstrip('/')}: {st.message}"
            # the suite's PIK never commands outside the limits: a clamped command is foreign
            # or broken, and a walk made of it is not the plan
            clamped = st.message.startswith(CLAMPED) and st.name.lstrip("/") == "nao_hal"
            if (st.level == DiagnosticStatus.ERROR or clamped) and text not in self.errors:
                self.errors.append(text)
            elif st.level == DiagnosticStatus.WARN and text not in self.warnings:
                self.warnings.append(text)

    def _on_plan(self, msg) -> None:
        self.plan_msg = msg

    def _on_cmd(self, msg) -> None:
        from wpg_msgs_py.pipeline import sample_index

        self.last_command = sample_index(msg.header.stamp, self.t_ns)
        self.commands += 1

    def _on_com(self, msg) -> None:
        from wpg_msgs_py.pipeline import sample_index

        self.com.append(
            (sample_index(msg.header.stamp, self.t_ns), np.array([msg.point.x, msg.point.y]))
        )
        del self.com[: -SETTLE_SAMPLES - 1]

    def plan_window(self):
        """(start, end) samples of the plan being executed, or None."""
        if self.plan_msg is None:
            return None
        from wpg_core.zmp_reference import build_timeline
        from wpg_msgs_py.pipeline import plan_from_footsteps, sample_index

        plan = plan_from_footsteps(self.plan_msg)
        start = sample_index(self.plan_msg.header.stamp, self.t_ns)
        n = build_timeline(plan, self.pattern.timing, self.pattern.sample_time).n_samples
        return start, start + n

    def still(self) -> bool:
        if len(self.com) <= SETTLE_SAMPLES:
            return False
        c = np.array([p for _, p in self.com])
        speed = np.linalg.norm(np.diff(c, axis=0), axis=1).max() / self.pattern.sample_time
        return speed < STILL_SPEED

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


def run_suite(
    out: str | Path,
    *,
    goal=None,
    footsteps=None,
    landmark=None,
    obstacles=None,
    cmd_vel=None,
    cmd_vel_time: float = 5.0,
    plots: bool = False,
    realtime: bool = False,
    timeout: float = 300.0,
    quiet: bool = False,
    node_params=None,
    hal_params=None,
    fail_on_error: bool = True,
    expect_walk: bool = True,
    on_walking=None,
    on_walking_sample: int = 50,
    signals: LauncherSignals | None = None,
    single_process: bool = False,
    foxglove_port: int | None = None,
    closed_loop: bool = False,
    stabilizer_params=None,
    pattern_params=None,
) -> dict:
    """Run the suite once; returns the summary dict (also written to ``out/summary.json``).

    ``pattern_params``: a pattern YAML the nodes were given (``node_params``' ``pattern_params``,
    ``wpg demo --planner``), for the summary; default params/pattern.yaml.

    1. starts nao_hal (lock-step simulated time, or ``realtime``), the six pipeline nodes and
       the recorder, each as its own process (a ProcessGroup in a DDS domain of its own:
       wpg_ros.runtime.env), and waits until they are on the graph;
    2. publishes ``/landmark`` (default: ``params/pattern.yaml`` ``landmark``) and the goal
       (``/goal_pose``, ``/wpg/footstep_goals`` or ``/cmd_vel``), prints the progress while the
       robot walks, and waits until the plan has ended and the CoM is still;
    3. stops the recorder (run.mcap is complete only then), then every other process: on
       success, on failure (an ERROR on /diagnostics, a dead node, a timeout) and on Ctrl-C;
    4. computes summary.json from the recorded topics
       (:func:`wpg_ros.recording.summary.summary_from_mcap`; ``plots``: also plots/).

    ``footsteps``: absolute sole poses (x, y, θ) to walk via /wpg/footstep_goals instead of a
    goal. ``obstacles``: the contract's obstacle list (``[{circle: ...}, {polygon: ...}]``),
    sent on /wpg/obstacles before the goal. ``cmd_vel``: (v_x, v_y, ω) instead of a goal, sent
    on /cmd_vel; ``cmd_vel_time`` s into the walk an all-zero twist stops it.
    ``on_walking(procs, sample)``: called once ``on_walking_sample`` samples into the walk
    (fault and replanning tests). ``signals``: a :class:`LauncherSignals` whose ``phase`` this
    run keeps up to date (``wpg demo``: SIGINT/SIGTERM raise :class:`Interrupted`).
    ``single_process``: the seven nodes in one process (wpg_ros.runtime.container), not seven.
    ``foxglove_port``: also start ``foxglove_bridge`` (the live view for the Foxglove app,
    ``ws://127.0.0.1:PORT``) as a process of its own. ``closed_loop``: the stabilizer node
    corrects pik_stage2's feed-forward from the sensors (a backend with sensors: mujoco, lola),
    with ``stabilizer_params`` (a YAML; None: params/stabilizer.yaml); it is nao_hal's
    commander, and run.mcap also holds the feed-forward and the stabilizer's topics.
    Raises DemoError on a fault (after stopping every process; no summary written). Stopped by
    a signal (:class:`Interrupted`), it stops the recorder first and keeps run.mcap.
    """
    import rclpy
    from rclpy.context import Context

    from wpg_core.config import load_pattern_params
    from wpg_msgs_py.convert import (
        obstacle_markers,
        point_stamped,
        pose_array_from_soles,
        pose_stamped_from_xytheta,
        twist_msg,
    )
    from wpg_msgs_py.pipeline import period_ns
    from wpg_msgs_py.topics import (
        CLOCK_TOPIC,
        CMD_VEL,
        FOOTSTEP_GOALS,
        GOAL_POSE,
        LANDMARK,
        OBSTACLES,
        TOPICS,
    )
    from wpg_ros.recording.run_reader import RecordingError
    from wpg_ros.recording.summary import summary_from_mcap
    from wpg_ros.runtime.env import ros_environment
    from wpg_ros.runtime.processes import ProcessError, ProcessGroup

    def phase(name: str) -> None:
        if signals is not None:
            signals.phase = name

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    pattern = load_pattern_params(pattern_params)
    if landmark is None:
        landmark = pattern.landmark
    t_ns = period_ns(pattern)
    mcap_path = out / "run.mcap"
    for stale in (mcap_path, mcap_path.with_name(mcap_path.name + ".tmp")):
        stale.unlink(missing_ok=True)  # a previous run's: never summarised as this one's
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    topics = [t.name for t in TOPICS if t is not CLOCK_TOPIC] + list(RECORD_EXTRA)
    if closed_loop:
        topics += closed_loop_topics()
        loop = closed_loop_params(stabilizer_params)
        node_params = {n: {**loop.get(n, {}), **(node_params or {}).get(n, {})} for n in NODES}
    hal = {
        "mode": "realtime" if realtime else "lockstep",
        # lock-step: the pipeline's start-up burst (N_L + 2 samples) must not trip the watchdog
        "watchdog_periods": 3 if realtime else 100,
        # one commander: any other publisher is a fault
        "commander": "stabilizer" if closed_loop else "pik_stage2",
        **(hal_params or {}),
    }
    t_wall = time.monotonic()
    phase("start-up")
    recorder_note = ""
    try:
        with (
            ros_environment() as env,
            ProcessGroup(env, log_dir=out / "logs", sigint_timeout=5.0) as procs,
        ):
            names = start_suite(
                procs,
                hal_params=hal,
                node_params=node_params,
                realtime=realtime,
                single_process=single_process,
                closed_loop=closed_loop,
            )
            recorder = procs.start_node(
                "wpg_ros.nodes.recorder",
                name="wpg_recorder",
                args=["--out", str(mcap_path), "--visual", "--topics", *topics],
                params={"use_sim_time": True},
            )
            if foxglove_port is not None:  # the live view (wpg demo --foxglove)
                procs.start_node(
                    "wpg_ros.nodes.foxglove_bridge",
                    name="foxglove_bridge",
                    params={"port": int(foxglove_port)},
                )
                say(f"Foxglove: open a connection to ws://127.0.0.1:{foxglove_port}")
            ctx = Context()
            rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
            mon = Monitor(ctx, t_ns, pattern)
            mon.signals = signals
            try:
                say(
                    f"wpg demo: started {len(procs.processes)} processes (ROS_DOMAIN_ID="
                    f"{env['ROS_DOMAIN_ID']}), waiting for the graph ..."
                )
                procs.wait_for_nodes([*names, "wpg_recorder"], timeout=60.0, node=mon.node)
                mon.wait_subscribers(LANDMARK, 2, procs, 30.0)  # head_tracker + recorder
                mon.publish(LANDMARK, point_stamped(landmark, 0.0))
                if obstacles:
                    mon.wait_subscribers(OBSTACLES, 2, procs, 30.0)  # planner + recorder
                    mon.publish(OBSTACLES, obstacle_markers(obstacles, 0.0))
                    procs.wait_for(
                        lambda: f"{len(obstacles)} obstacles" in mon.planner_status,
                        30.0,
                        "footstep_planner to take the obstacles",
                        spin=mon.spin,
                    )
                stop_at = None
                if footsteps is not None:
                    topic, msg = FOOTSTEP_GOALS, pose_array_from_soles(footsteps, 0.0)
                elif cmd_vel is not None:
                    topic, msg = CMD_VEL, twist_msg(*cmd_vel)
                    stop_at = int(round(cmd_vel_time / pattern.sample_time))
                else:
                    topic, msg = GOAL_POSE, pose_stamped_from_xytheta(*goal, stamp=0.0)
                mon.wait_subscribers(topic, 2, procs, 30.0)  # planner + recorder
                mon.publish(topic, msg)
                say(f"wpg demo: sent {topic.name}; walking ...")
                phase("walking")
                deadline = time.monotonic() + timeout
                last_print = 0.0
                window = None
                while True:
                    procs.check()
                    mon.spin(0.02)
                    if fail_on_error and mon.errors:
                        raise DemoError(mon.errors[0])
                    window = mon.plan_window() or window
                    if (
                        stop_at is not None
                        and window is not None
                        and mon.last_command is not None
                        and mon.last_command >= window[0] + stop_at
                    ):
                        mon.publish(CMD_VEL, twist_msg())  # all zeros: stop in a still stance
                        say("wpg demo: sent a zero /cmd_vel; stopping ...")
                        stop_at = None
                    if (
                        on_walking is not None
                        and window is not None
                        and mon.last_command is not None
                        and mon.last_command >= window[0] + on_walking_sample
                    ):
                        on_walking(procs, mon.last_command - window[0])
                        on_walking = None
                    if window is not None and mon.last_command is not None:
                        done = (
                            mon.last_command >= window[1] + SETTLE_SAMPLES
                            and mon.still()
                            and stop_at is None
                        )
                        if time.monotonic() - last_print > 2.0:
                            last_print = time.monotonic()
                            n = window[1] - window[0]  # (the settling after it: 100 %)
                            k = min(max(mon.last_command - window[0], 0), n)
                            say(f"  sample {k}/{n} of the walk ({100.0 * k / max(n, 1):.0f}%)")
                        if done:
                            break
                    if not expect_walk and mon.errors:
                        break
                    if time.monotonic() > deadline:
                        what = "the plan" if window is None else "the end of the walk"
                        raise DemoError(
                            f"timed out after {timeout:.0f} s waiting for {what}"
                            + (f" ({mon.errors[0]})" if mon.errors else "")
                        )
                compute = time.monotonic() - t_wall
                phase("stopping")
                if realtime:  # the recorder may lag on a loaded machine: let it catch up
                    end = time.monotonic() + RECORDER_CATCH_UP
                    while time.monotonic() < end:
                        procs.check()
                        mon.spin(0.02)
                code = recorder.stop()
                if code != 0:  # its file failed the check, or it could not finish it
                    tail = recorder.output_tail(5)
                    recorder_note = _finish_bag(mcap_path, say)
                    if not mcap_path.is_file():
                        raise DemoError(f"the recorder exited with status {code}: {tail}")
                    recorder_note = f"recorder: exited with status {code}; {recorder_note}"
            except ProcessError as exc:
                raise DemoError(str(exc).splitlines()[0] + "\n" + str(exc)) from None
            finally:
                mon.close()
                ctx.try_shutdown()
    except Interrupted:
        _finish_bag(mcap_path, say)  # every process is stopped: a .tmp left is final
        raise
    phase("summary")
    if not mcap_path.is_file():
        raise DemoError(f"{mcap_path} was not written")
    try:
        summary = summary_from_mcap(mcap_path, out / "plots" if plots else None, pattern)
    except RecordingError as exc:
        raise DemoError(str(exc)) from None
    summary["compute_time_s"] = compute
    summary["warnings"] = mon.warnings + ([recorder_note] if recorder_note else [])
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(out / "summary.json")
    return summary
