"""``wpg demo``: the node suite as separate processes, one walk, run.mcap + summary.json.

1. checks the input (finite goal and landmark, a goal the planner can walk to) before starting
   anything;
2. starts nao_hal (lock-step simulated time by default), the six pipeline nodes and the recorder,
   each as its own process (wpg_ros.runtime.processes.ProcessGroup, own DDS domain: wpg_ros.runtime.env), and
   waits until they are on the graph;
3. publishes ``/landmark`` and the goal (``/goal_pose``, or ``/wpg/footstep_goals``), prints the
   progress while the robot walks, and waits until the plan has ended and the CoM is still;
4. stops the recorder (run.mcap is complete only then), then every other process: on success, on
   failure (an ERROR on /diagnostics, a dead node, a timeout) and on Ctrl-C;
5. writes summary.json (the contract's keys) computed from the recorded topics.

``wpg node NAME`` starts one node alone with its parameters (params/nodes.yaml, or --params).
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import yaml

SETTLE_SAMPLES = 30          # after the plan's end: the CoM must be still for this many samples
STILL_SPEED = 1e-4           # m/s
RECORD_EXTRA = ("/wpg/zmp/real_stage1", "/wpg/zmp/measured", "/wpg/obstacles")


class DemoError(RuntimeError):
    """A failed run (one line first)."""


def _finite3(values, what: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape != (3,):
        raise ValueError(f"{what} must be three numbers, got {list(np.ravel(v))}")
    for i, x in enumerate(v):
        if not math.isfinite(x):
            raise ValueError(f"{what} {list(v)}: value {i + 1} is {x}, not a finite number")
    return v


def check_inputs(goal, landmark, footsteps=None, obstacles=None):
    """Refuse bad input before any process starts (ValueError / FootstepError, one line);
    ``goal=None`` with ``footsteps=None``: a velocity walk (nothing to plan here)."""
    from wpg_core.footsteps import initial_stance
    from wpg_core.model import NaoModel
    from wpg_core.planner import plan_to_goal

    from wpg_msgs_py.pipeline import load_pattern

    landmark = _finite3(landmark, "--landmark")
    if footsteps is None and goal is not None:
        from wpg_core.planner import obstacles_from_dict

        goal = _finite3(goal, "--goal")
        obs = obstacles_from_dict({"obstacles": obstacles}) if obstacles else ()
        plan = plan_to_goal(initial_stance(), goal, load_pattern(None), NaoModel(),
                            obstacles=obs)
        if not plan.steps:
            raise ValueError(f"--goal {goal.tolist()} is where the robot already stands")
    return goal, landmark


class Monitor:
    """The launcher's own node: publishes the inputs, follows the walk, collects errors."""

    def __init__(self, context, t_ns: int, pattern):
        import rclpy

        from wpg_msgs_py.topics import COM_CORRECTED, DIAGNOSTICS, FOOTSTEPS, JOINT_COMMANDS

        self.node = rclpy.create_node("wpg_demo", context=context,
                                      start_parameter_services=False)
        from wpg_ros.runtime.executor import LeanExecutor

        self.executor = LeanExecutor(context=context)
        self.executor.add_node(self.node)
        self.t_ns, self.pattern = t_ns, pattern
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
        n.create_subscription(JOINT_COMMANDS.type, JOINT_COMMANDS.name, self._on_cmd,
                              JOINT_COMMANDS.qos)
        n.create_subscription(COM_CORRECTED.type, COM_CORRECTED.name, self._on_com,
                              COM_CORRECTED.qos)

    def publish(self, topic, msg) -> None:
        pub = self._pubs.get(topic.name)
        if pub is None:
            pub = self._pubs[topic.name] = self.node.create_publisher(topic.type, topic.name,
                                                                     topic.qos)
        pub.publish(msg)

    def wait_subscribers(self, topic, n: int, procs, timeout: float) -> None:
        if topic.name not in self._pubs:
            self._pubs[topic.name] = self.node.create_publisher(topic.type, topic.name,
                                                               topic.qos)
        pub = self._pubs[topic.name]
        procs.wait_for(lambda: pub.get_subscription_count() >= n, timeout,
                       f"{n} subscriber(s) on {topic.name}", spin=self.spin)

    def spin(self, t: float = 0.02) -> None:
        self.executor.spin_once(timeout_sec=t)

    def _on_diag(self, msg) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus

        for st in msg.status:
            if st.name.lstrip("/") == "footstep_planner":
                self.planner_status = st.message
            text = f"{st.name.lstrip('/')}: {st.message}"
            if st.level == DiagnosticStatus.ERROR and text not in self.errors:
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

        self.com.append((sample_index(msg.header.stamp, self.t_ns),
                         np.array([msg.point.x, msg.point.y])))
        del self.com[:-SETTLE_SAMPLES - 1]

    def plan_window(self):
        """(start, end) samples of the plan being executed, or None."""
        if self.plan_msg is None:
            return None
        from wpg_core.zmp_reference import build_timeline

        from wpg_msgs_py.pipeline import sample_index
        from wpg_ros.nodes.preview_controller import plan_from_footsteps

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


def run_suite(out: str | Path, *, goal=None, footsteps=None, landmark=(1.0, 1.0, 0.5),
              obstacles=None, cmd_vel=None, cmd_vel_time: float = 5.0, plots: bool = False,
              realtime: bool = False, timeout: float = 300.0, quiet: bool = False,
              node_params=None, hal_params=None, fail_on_error: bool = True,
              expect_walk: bool = True, on_walking=None, on_walking_sample: int = 50) -> dict:
    """Run the suite once (see the module docstring); returns the summary dict.

    ``footsteps``: absolute sole poses (x, y, θ) to walk via /wpg/footstep_goals instead of a
    goal. ``obstacles``: the contract's obstacle list (``[{circle: ...}, {polygon: ...}]``),
    sent on /wpg/obstacles before the goal. ``cmd_vel``: (v_x, v_y, ω) instead of a goal, sent
    on /cmd_vel; ``cmd_vel_time`` s into the walk an all-zero twist stops it.
    ``on_walking(procs, sample)``: called once ``on_walking_sample`` samples into the walk
    (fault and replanning tests).
    Raises DemoError on a fault (after stopping every process; no summary written).
    """
    import rclpy
    from rclpy.context import Context

    from wpg_msgs_py.convert import (obstacle_markers, point_stamped, pose_array_from_soles,
                                     pose_stamped_from_xytheta, twist_msg)
    from wpg_msgs_py.topics import (CMD_VEL, FOOTSTEP_GOALS, GOAL_POSE, LANDMARK, OBSTACLES,
                                    TOPICS, CLOCK_TOPIC)

    from wpg_ros.runtime.env import ros_environment
    from wpg_msgs_py.pipeline import load_pattern, period_ns
    from wpg_ros.runtime.launch import start_suite
    from wpg_ros.runtime.processes import ProcessError, ProcessGroup

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    pattern = load_pattern(None)
    t_ns = period_ns(pattern)
    mcap_path = out / "run.mcap"
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    topics = [t.name for t in TOPICS if t is not CLOCK_TOPIC] + list(RECORD_EXTRA)
    hal = {"mode": "realtime" if realtime else "lockstep",
           # lock-step: the pipeline's start-up burst (N_L + 2 samples) must not trip the watchdog
           "watchdog_periods": 3 if realtime else 100, **(hal_params or {})}
    t_wall = time.monotonic()
    with ros_environment() as env, ProcessGroup(env, log_dir=out / "logs",
                                                sigint_timeout=5.0) as procs:
        names = start_suite(procs, hal_params=hal, node_params=node_params, realtime=realtime)
        recorder = procs.start_node("wpg_ros.nodes.recorder", name="wpg_recorder",
                                    args=["--out", str(mcap_path), "--topics", *topics],
                                    params={"use_sim_time": True})
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
        mon = Monitor(ctx, t_ns, pattern)
        try:
            say(f"wpg demo: started {len(names) + 1} processes (ROS_DOMAIN_ID="
                f"{env['ROS_DOMAIN_ID']}), waiting for the graph ...")
            procs.wait_for_nodes([*names, "wpg_recorder"], timeout=60.0, node=mon.node)
            mon.wait_subscribers(LANDMARK, 2, procs, 30.0)       # head_tracker + recorder
            mon.publish(LANDMARK, point_stamped(landmark, 0.0))
            if obstacles:
                mon.wait_subscribers(OBSTACLES, 2, procs, 30.0)  # planner + recorder
                mon.publish(OBSTACLES, obstacle_markers(obstacles, 0.0))
                procs.wait_for(lambda: f"{len(obstacles)} obstacles" in mon.planner_status,
                               30.0, "footstep_planner to take the obstacles", spin=mon.spin)
            stop_at = None
            if footsteps is not None:
                topic, msg = FOOTSTEP_GOALS, pose_array_from_soles(footsteps, 0.0)
            elif cmd_vel is not None:
                topic, msg = CMD_VEL, twist_msg(*cmd_vel)
                stop_at = int(round(cmd_vel_time / pattern.sample_time))
            else:
                topic, msg = GOAL_POSE, pose_stamped_from_xytheta(*goal, stamp=0.0)
            mon.wait_subscribers(topic, 2, procs, 30.0)          # planner + recorder
            mon.publish(topic, msg)
            say(f"wpg demo: sent {topic.name}; walking ...")
            deadline = time.monotonic() + timeout
            last_print = 0.0
            window = None
            while True:
                procs.check()
                mon.spin(0.02)
                if fail_on_error and mon.errors:
                    raise DemoError(mon.errors[0])
                window = mon.plan_window() or window
                if (stop_at is not None and window is not None and mon.last_command
                        is not None and mon.last_command >= window[0] + stop_at):
                    mon.publish(CMD_VEL, twist_msg())      # all zeros: stop in a still stance
                    say("wpg demo: sent a zero /cmd_vel; stopping ...")
                    stop_at = None
                if (on_walking is not None and window is not None and mon.last_command
                        is not None and mon.last_command >= window[0] + on_walking_sample):
                    on_walking(procs, mon.last_command - window[0])
                    on_walking = None
                if window is not None and mon.last_command is not None:
                    done = (mon.last_command >= window[1] + SETTLE_SAMPLES and mon.still()
                            and stop_at is None)
                    if time.monotonic() - last_print > 2.0:
                        last_print = time.monotonic()
                        k = mon.last_command - window[0]
                        say(f"  sample {k}/{window[1] - window[0]} of the walk "
                            f"({max(0.0, 100.0 * k / (window[1] - window[0])):.0f}%)")
                    if done:
                        break
                if not expect_walk and mon.errors:
                    break
                if time.monotonic() > deadline:
                    what = "the plan" if window is None else "the end of the walk"
                    raise DemoError(f"timed out after {timeout:.0f} s waiting for {what}"
                                    + (f" ({mon.errors[0]})" if mon.errors else ""))
            compute = time.monotonic() - t_wall
            code = recorder.stop()
            if code != 0:
                raise DemoError(f"the recorder exited with status {code}: "
                                f"{recorder.output_tail(5)}")
        except ProcessError as exc:
            raise DemoError(str(exc).splitlines()[0] + "\n" + str(exc)) from None
        finally:
            mon.close()
            ctx.try_shutdown()
    if not mcap_path.is_file():
        raise DemoError(f"{mcap_path} was not written")
    summary = summary_from_mcap(mcap_path, out / "plots" if plots else None)
    summary["compute_time_s"] = compute
    summary["warnings"] = mon.warnings
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(out / "summary.json")
    return summary


def recorded_walk(path):
    """Per-sample arrays of a recorded suite run: {topic: {sample: value}}, the last plan and
    its start sample, the last landmark."""
    from wpg_msgs_py.convert import joint_positions, point_from_msg

    from wpg_ros.recording.mcap_io import read_messages
    from wpg_msgs_py.pipeline import base_from_msg, load_pattern, period_ns, sample_index
    from wpg_ros.nodes.preview_controller import plan_from_footsteps

    t_ns = period_ns(load_pattern(None))
    data: dict[str, dict[int, np.ndarray]] = {}
    plan = start = landmark = None
    for topic, _, msg in read_messages(path):
        if topic == "/wpg/footsteps":
            plan, start = plan_from_footsteps(msg), sample_index(msg.header.stamp, t_ns)
            continue
        if topic == "/landmark":
            landmark = point_from_msg(msg)
            continue
        if not hasattr(msg, "header"):
            continue
        j = sample_index(msg.header.stamp, t_ns)
        if topic == "/joint_commands":
            value = joint_positions(msg)
        elif topic in ("/wpg/base_pose", "/wpg/base_pose/measured"):
            value = base_from_msg(msg)
        elif hasattr(msg, "point"):
            value = point_from_msg(msg)
        else:
            continue
        data.setdefault(topic, {})[j] = value
    return data, plan, start, landmark


def _measured_figures(data, result, start: int) -> dict:
    """What the robot (or MuJoCo) measured: FSR ZMP vs ZMP_ref, and whether the base fell."""
    from wpg_core.metrics import error_stats

    out = {}
    n = len(result.times)
    measured = data.get("/wpg/zmp/measured", {})
    got = [k for k in range(start, start + n) if k in measured]
    if got:
        err = np.array([measured[k][:2] for k in got]) - result.zmp_ref[[k - start for k in got]]
        out["zmp_measured_error"] = error_stats(err)
        out["zmp_measured_samples"] = len(got)
    base = data.get("/wpg/base_pose/measured", {})
    if base:
        from wpg_core.physics.config import load_physics_params

        fall_height = load_physics_params().fall_base_height
        z = np.array([b[2] for b in base.values()])
        out["base_height_min_measured"] = float(z.min())
        out["fell"] = bool(z.min() < fall_height)
    return out


def summary_from_mcap(path, plots_dir: Path | None = None) -> dict:
    """The contract's summary.json of a recorded suite run (over the executed plan)."""
    from wpg_core.metrics import joint_limit_violations, summarize
    from wpg_core.model import NaoModel
    from wpg_core.pattern import StageResult, WalkResult
    from wpg_core.swing import feet_trajectories
    from wpg_core.zmp_reference import build_timeline, phase_kinds, support_sides, zmp_reference

    from wpg_msgs_py.pipeline import load_pattern

    p = load_pattern(None)
    nao = NaoModel()
    data, plan, start, landmark = recorded_walk(path)
    if plan is None:
        raise DemoError(f"{path}: no /wpg/footsteps recorded")
    tl = build_timeline(plan, p.timing, p.sample_time)
    n = tl.n_samples
    ks = range(start, start + n)

    def arr(topic, dim=None):
        d = data.get(topic, {})
        missing = [k for k in ks if k not in d]
        if missing:
            raise DemoError(f"{path}: {topic} misses {len(missing)} samples of the walk "
                            f"(first {missing[0]})")
        a = np.array([d[k] for k in ks])
        return a[:, :dim] if dim else a

    q = np.hstack([arr("/wpg/base_pose"), arr("/joint_commands")])
    ones = np.ones(n, dtype=bool)
    s1 = StageResult(com=arr("/wpg/com/reference"), q=q, zmp_real=arr("/wpg/zmp/real_stage1", 2),
                     iterations=np.zeros(n, int), converged=ones, compute_time=0.0)
    s2 = StageResult(com=arr("/wpg/com/corrected"), q=q, zmp_real=arr("/wpg/zmp/real", 2),
                     iterations=np.zeros(n, int), converged=ones, compute_time=0.0)
    feet = feet_trajectories(tl, p.swing.elevation_ratio * p.com_height, p.swing.profile)
    result = WalkResult(timeline=tl, landmark=landmark if landmark is not None else
                        np.asarray(p.landmark), times=tl.times(), zmp_ref=zmp_reference(tl),
                        zmp_pc=arr("/wpg/zmp/preview", 2), feet=feet,
                        support=support_sides(tl), phase=phase_kinds(tl), stages=[s1, s2])
    summary = summarize(result, nao)
    summary.update(_measured_figures(data, result, start))
    if plots_dir is not None:               # the offline figures, from what was recorded
        from wpg_msgs_py.convert import obstacles_from_markers

        from wpg_ros.recording.mcap_io import read_messages
        from wpg_ros.recording.plots import write_all

        obstacles = []
        for _, _, msg in read_messages(path, topics=["/wpg/obstacles"]):
            obstacles = obstacles_from_markers(msg)           # the last set sent
        write_all(result, nao, Path(plots_dir), "wpg demo", obstacles)
    for key in ("ik_converged_fraction", "ik_iterations_mean", "compute_time_per_sample_ms"):
        summary.pop(key, None)
    all_cmd = np.array(list(data.get("/joint_commands", {}).values()))
    summary["joint_limit_violations"] = int(joint_limit_violations(
        nao, np.hstack([np.zeros((len(all_cmd), 7)), all_cmd]))) if len(all_cmd) else 0
    summary["plan_start_sample"] = int(start)
    summary["joint_commands"] = len(all_cmd)
    return summary


# --------------------------------------------------------------------------- CLI

def format_summary(s: dict, out: Path) -> str:
    e1, e2 = s["zmp_error_stage1"], s["zmp_error_stage2"]
    return "\n".join([
        f"wpg demo: walked {s['samples']} samples at {s['sample_time']} s in "
        f"{s['compute_time_s']:.1f} s wall",
        f"  ZMP error stage 1: rms {1e3 * e1['rms']:.2f} mm, max {1e3 * e1['max']:.2f} mm; "
        f"stage 2: rms {1e3 * e2['rms']:.2f} mm, max {1e3 * e2['max']:.2f} mm",
        f"  support margin min {1e3 * s['support_margin_min']:.1f} mm, gaze error max "
        f"{s['gaze_error_max_deg']:.2f} deg, foot placement max "
        f"{1e3 * s['foot_placement_error_max']:.2f} mm, joint-limit violations "
        f"{s['joint_limit_violations']}",
        *([f"  measured (FSR) ZMP vs ZMP_ref: rms {1e3 * s['zmp_measured_error']['rms']:.1f} mm, "
           f"max {1e3 * s['zmp_measured_error']['max']:.1f} mm; fell: {s.get('fell')}"]
          if "zmp_measured_error" in s else []),
        f"  wrote {out}/run.mcap, {out}/summary.json, {out}/plots/"])


def start_posture() -> list[float]:
    """The 22 joint angles of the still stance the PIK nodes start from (pik_solver), so that the
    robot (nao_hal's backend) starts there rather than at the zero posture."""
    from wpg_core.footsteps import initial_stance
    from wpg_core.ik import PrioritizedIK
    from wpg_core.model import NaoModel
    from wpg_core.pattern import start_configuration

    from wpg_msgs_py.pipeline import load_pattern

    pattern, nao = load_pattern(None), NaoModel()
    st = initial_stance()
    feet = {s: np.array([st[s].x, st[s].y, 0.0, st[s].theta]) for s in st}
    q0 = start_configuration(nao, PrioritizedIK(nao, pattern.ik), pattern, feet,
                             np.asarray(pattern.landmark, dtype=float))
    return [float(v) for v in q0[7:]]


def _cmd_demo(args) -> int:
    from wpg_core.footsteps import FootstepError

    from wpg_ros.cli.errors import CliError

    if args.backend == "mujoco":
        from wpg_ros.hal.backends import BACKENDS, BackendError
        try:
            BACKENDS["mujoco"]()
        except BackendError:
            raise CliError("--backend mujoco: the mujoco backend is not available") from None
        except Exception:
            pass        # implemented (it needs arguments): nao_hal builds it
    obstacles = None
    if args.obstacles:
        from wpg_core.planner import PlannerError, load_obstacles
        try:
            load_obstacles(args.obstacles)          # the one-line error before anything starts
        except PlannerError as exc:
            raise CliError(str(exc)) from None
        with open(args.obstacles, encoding="utf-8") as f:
            obstacles = yaml.safe_load(f)["obstacles"]
    cmd_vel = None
    if args.cmd_vel is not None:
        try:
            cmd_vel = _finite3(args.cmd_vel, "--cmd-vel")
        except ValueError as exc:
            raise CliError(str(exc)) from None
        if not (math.isfinite(args.cmd_vel_time) and args.cmd_vel_time > 0):
            raise CliError(f"--cmd-vel-time {args.cmd_vel_time}: must be > 0 s")
    try:
        goal, landmark = check_inputs(None if cmd_vel is not None else args.goal,
                                      args.landmark, obstacles=obstacles)
    except (ValueError, FootstepError) as exc:
        raise CliError(str(exc)) from None
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {out}: exists and is not a directory")
    try:
        summary = run_suite(out, goal=goal, landmark=landmark, obstacles=obstacles,
                            cmd_vel=cmd_vel, cmd_vel_time=args.cmd_vel_time,
                            realtime=args.realtime,
                            timeout=args.timeout, plots=True,
                            hal_params={"backend": args.backend,
                                        "initial_posture": start_posture()})
    except DemoError as exc:
        print(f"wpg demo: error: {exc}", file=sys.stderr)
        return 1
    print(format_summary(summary, out))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="run the ROS 2 node suite on one walk (separate processes)")
    p.add_argument("--goal", nargs=3, type=float, default=(0.5, 0.2, 0.5),
                   metavar=("X", "Y", "THETA"), help="goal of the mid-stance frame (m, m, rad)")
    p.add_argument("--landmark", nargs=3, type=float, default=(1.0, 1.0, 0.5),
                   metavar=("X", "Y", "Z"), help="world point the head looks at")
    p.add_argument("--obstacles", default=None,
                   help="obstacle file (the `wpg plan` format), sent on /wpg/obstacles")
    p.add_argument("--cmd-vel", nargs=3, type=float, default=None, metavar=("VX", "VY", "WZ"),
                   help="walk at this velocity (m/s, m/s, rad/s) on /cmd_vel instead of a goal")
    p.add_argument("--cmd-vel-time", type=float, default=5.0,
                   help="s of velocity walking before the zero twist that stops it")
    p.add_argument("--backend", choices=("kinematic", "mujoco"), default="kinematic")
    p.add_argument("--realtime", action="store_true",
                   help="real time (nao_hal's wall-clock timer) instead of lock-step sim time")
    p.add_argument("--timeout", type=float, default=600.0, help="give up after this many s")
    p.add_argument("--out", default="demo_out", help="output directory (default demo_out)")
    p.set_defaults(func=_cmd_demo)
