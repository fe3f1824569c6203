"""``wpg demo``: the node suite as separate processes, one walk, run.mcap + summary.json.

The command: it checks the input (finite goal and landmark, a goal the planner can walk to, the
obstacle file, the backend) before starting anything, then runs the walk with the launcher
(:func:`wpg_ros.runtime.launch.run_suite`: start the processes, send the goal, wait until the
robot stands still, record, stop every process) and prints the summary
(:func:`wpg_ros.recording.summary.demo_text`).

``--planner FILE`` (e.g. ``params/planner_fast.yaml``): the planner file's pace (its ``pace``:
t_ss, t_ds, z_c, swing height) for every node, written to ``OUT/pattern.yaml`` (params/pattern.yaml
with those keys) and given to each node as ``pattern_params``, and its ``cmd_vel`` step limits to
footstep_planner.

``--closed-loop`` (default ``--open-loop``): the stabilizer node corrects pik_stage2's
feed-forward from the robot's sensors (``--stabilizer FILE``, default params/stabilizer.yaml);
it needs a backend with sensors (``--backend mujoco`` or ``lola``).

SIGINT (Ctrl-C) and SIGTERM stop it in any phase (:class:`wpg_ros.runtime.launch.LauncherSignals`):
the recorder is stopped first and finishes run.mcap (a ``run.mcap.tmp`` left by a recorder that
could not is recovered), every process is stopped, and the command prints ``wpg demo: stopped
by SIGTERM during <phase>`` and exits 130 (SIGINT) or 143 (SIGTERM), without a traceback.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np


def _finite3(values, what: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape != (3,):
        raise ValueError(f"{what} must be three numbers, got {np.ravel(v).tolist()}")
    for i, x in enumerate(v.tolist()):
        if not math.isfinite(x):
            raise ValueError(f"{what} {v.tolist()}: value {i + 1} is {x}, not a finite number")
    return v


def check_inputs(goal, landmark, obstacles=None, warnings=None, pattern=None, limits=None):
    """Refuse bad input before any process starts (ValueError / FootstepError, one line);
    ``goal=None``: a velocity walk (nothing to plan here); ``landmark=None``: the pattern
    parameters' (``params/pattern.yaml`` ``landmark``). Returns (goal, landmark) as arrays.

    The landmark and the plan are checked as ``wpg generate`` checks them
    (:func:`wpg_ros.cli.generate.check_landmark_along`, ``check_walk_limits``): a landmark too
    close to the head's path or too far below or above it from some stance (of the plan to
    ``goal``; the initial stance for a velocity walk) is refused, one behind the robot is
    walked with the head at the nearest direction it can face (``warnings``, a list, gets the
    warning; the head_tracker node also WARNs on /diagnostics); more steps or a longer walk
    than ``params/pattern.yaml`` ``limits`` allow are refused. ``pattern`` / ``limits``: the
    pattern parameters and planner step limits of the run (default: params/)."""
    from wpg_core.config import load_pattern_params
    from wpg_core.footsteps import FootstepPlan, initial_stance
    from wpg_core.model import NaoModel
    from wpg_core.planner import obstacles_from_dict, plan_to_goal
    from wpg_core.zmp_reference import build_timeline
    from wpg_ros.cli.generate import GenerateError, check_landmark_along, check_walk_limits

    pattern = pattern if pattern is not None else load_pattern_params(None)
    nao = NaoModel()
    landmark = _finite3(pattern.landmark if landmark is None else landmark, "--landmark")
    plan = FootstepPlan(initial=initial_stance(), steps=[])
    if goal is not None:
        goal = _finite3(goal, "--goal")
        obs = obstacles_from_dict({"obstacles": obstacles}) if obstacles else ()
        plan = plan_to_goal(initial_stance(), goal, pattern, nao, limits, obstacles=obs)
        if not plan.steps:
            raise ValueError(f"--goal {goal.tolist()} is where the robot already stands")
    try:
        if plan.steps:
            timeline = build_timeline(plan, pattern.timing, pattern.sample_time)
            check_walk_limits(len(plan.steps), timeline.duration, pattern, "--goal")
        warning = check_landmark_along(landmark, plan, pattern, nao)
    except GenerateError as exc:
        raise ValueError(str(exc)) from None
    if warning is not None and warnings is not None:
        warnings.append(warning)
    return goal, landmark


def _node_limits():
    """The footstep_planner node's step limits (params/nodes.yaml)."""
    from wpg_core.paths import PARAMS_DIR
    from wpg_core.planner import PlannerLimits
    from wpg_ros.runtime.parameters import load_params_section

    return PlannerLimits.from_dict(
        load_params_section(PARAMS_DIR / "nodes.yaml", "footstep_planner")
    )


def _cmd_vel_clipped(cmd_vel, pattern, limits) -> str | None:
    """What the footstep_planner node clips of the twist (:func:`wpg_core.velocity.clip_report`)
    at the run's pace and step limits, or None."""
    from wpg_core.velocity import Twist, clip_report

    timing = pattern.timing
    return clip_report(Twist(*map(float, cmd_vel)), limits, timing.t_ss + timing.t_ds)


def load_pace(path):
    """(pattern parameters, step limits) of ``wpg demo --planner FILE``: params/pattern.yaml with
    the file's ``pace``, and its ``cmd_vel`` limits (or the node's); CliError in one line."""
    from wpg_core.config import ParamsError, load_pattern_params
    from wpg_core.footsteps import OVERRIDE_KEYS
    from wpg_core.planner.config import load_planner_config
    from wpg_ros.cli.errors import CliError

    pattern = load_pattern_params(None)
    if path is None:
        return pattern, _node_limits()
    try:
        cfg = load_planner_config(path)
        overrides = {OVERRIDE_KEYS[k]: v for k, v in cfg.pace.overrides().items()}
        limits = cfg.cmd_vel_limits() if cfg.cmd_vel is not None else _node_limits()
        return pattern.replace(**overrides), limits
    except (ParamsError, OSError, ValueError) as exc:
        raise CliError(f"--planner {path}: {exc}") from None


def _pace_params(out: Path, pattern, limits) -> dict[str, dict]:
    """Write OUT/pattern.yaml (the run's pattern parameters) and the ``-p`` overrides that make
    every node use it, and footstep_planner the step limits."""
    import dataclasses

    import yaml

    from wpg_core.paths import PARAMS_DIR
    from wpg_ros.runtime.launch import NODES
    from wpg_ros.runtime.parameters import load_params_section

    out.mkdir(parents=True, exist_ok=True)
    path = out / "pattern.yaml"
    text = yaml.safe_dump(dataclasses.asdict(pattern), sort_keys=False)
    path.write_text(
        "# wpg demo --planner: params/pattern.yaml with the planner file's pace\n" + text
    )
    params: dict[str, dict] = {}
    for name in NODES:
        try:
            section = load_params_section(PARAMS_DIR / "nodes.yaml", name)
        except KeyError:
            continue
        if "pattern_params" in section:
            params[name] = {"pattern_params": str(path.resolve())}
    params.setdefault("footstep_planner", {}).update(dataclasses.asdict(limits))
    return params


def _check_cmd_vel_time(seconds: float, pattern) -> None:
    """CliError if a velocity walk of ``seconds`` would be longer than params/pattern.yaml
    ``limits.max_duration``."""
    from wpg_ros.cli.errors import CliError

    limit = pattern.limits.max_duration
    if seconds > limit:
        raise CliError(
            f"--cmd-vel-time {seconds:g}: longer than the limit of {limit:g} s "
            f"(params/pattern.yaml limits.max_duration)"
        )


def start_posture(pattern=None) -> list[float]:
    """The 22 joint angles of the still stance the PIK nodes start from (pik_solver), so that the
    robot (nao_hal's backend) starts there rather than at the zero posture."""
    from wpg_core.config import load_pattern_params
    from wpg_core.ik import PrioritizedIK
    from wpg_core.model import NaoModel
    from wpg_core.pattern import standing_configuration

    pattern = pattern if pattern is not None else load_pattern_params(None)
    nao = NaoModel()
    q0 = standing_configuration(nao, PrioritizedIK(nao, pattern.ik), pattern)
    return [float(v) for v in q0[7:]]


def _cmd_demo(args) -> int:
    from wpg_ros.runtime.launch import Interrupted, LauncherSignals

    out = Path(args.out)
    signals = LauncherSignals("checking the input")
    with signals:  # kept until the end: a second signal cannot cut the report short
        try:
            return _run_demo(args, signals)
        except Interrupted as stop:
            bag = out / "run.mcap"
            kept = ""
            if bag.is_file() and stop.phase != "checking the input":  # (not a previous run's)
                from wpg_ros.recording.mcap_io import check_file

                check = check_file(bag)
                kept = (
                    f"; kept {bag} ({check.message_count} messages)"
                    if check.ok
                    else f"; {bag} is damaged: {'; '.join(check.problems)}"
                )
            print(f"wpg demo: {stop}{kept}", file=sys.stderr, flush=True)
            return stop.exit_status


def _run_demo(args, signals) -> int:
    from wpg_core.footsteps import FootstepError
    from wpg_ros.cli.errors import CliError
    from wpg_ros.recording.summary import demo_text
    from wpg_ros.runtime.launch import DemoError, run_suite

    if args.backend == "mujoco":
        from wpg_ros.hal.backends import BACKENDS, BackendError

        try:
            BACKENDS["mujoco"]()
        except BackendError:
            raise CliError("--backend mujoco: the mujoco backend is not available") from None
    stabilizer_params = _check_loop(args)
    pattern, limits = load_pace(getattr(args, "planner", None))
    obstacles = None
    if args.obstacles:
        from wpg_core.config import ParamsError, read_yaml
        from wpg_core.planner import PlannerError, obstacles_from_dict

        try:
            raw = read_yaml(args.obstacles)
            obstacles_from_dict(raw, args.obstacles)  # the one-line error before anything starts
        except (ParamsError, PlannerError) as exc:
            raise CliError(str(exc)) from None
        obstacles = raw["obstacles"]
    cmd_vel = None
    warnings: list[str] = []
    if args.cmd_vel is not None:
        try:
            cmd_vel = _finite3(args.cmd_vel, "--cmd-vel")
        except ValueError as exc:
            raise CliError(str(exc)) from None
        if not (math.isfinite(args.cmd_vel_time) and args.cmd_vel_time > 0):
            raise CliError(f"--cmd-vel-time {args.cmd_vel_time}: must be > 0 s")
        clipped = _cmd_vel_clipped(cmd_vel, pattern, limits)
        if clipped:
            print(f"wpg demo: warning: --cmd-vel {cmd_vel.tolist()}: {clipped}", file=sys.stderr)
        _check_cmd_vel_time(args.cmd_vel_time, pattern)
    try:
        goal, landmark = check_inputs(
            None if cmd_vel is not None else args.goal,
            args.landmark,
            obstacles=obstacles,
            warnings=warnings,
            pattern=pattern,
            limits=limits,
        )
    except (ValueError, FootstepError) as exc:
        raise CliError(str(exc)) from None
    for warning in warnings:
        print(f"wpg demo: warning: {warning}", file=sys.stderr, flush=True)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {out}: exists and is not a directory")
    node_params = _pace_params(out, pattern, limits) if getattr(args, "planner", None) else None
    try:
        summary = run_suite(
            out,
            goal=goal,
            landmark=landmark,
            obstacles=obstacles,
            cmd_vel=cmd_vel,
            cmd_vel_time=args.cmd_vel_time,
            realtime=args.realtime or args.backend == "lola",  # LoLA's clock is the wall clock
            timeout=args.timeout,
            plots=True,
            hal_params={
                "backend": args.backend,
                "initial_posture": start_posture(pattern),
                **({"lola_socket": args.lola_socket} if args.backend == "lola" else {}),
            },
            signals=signals,
            foxglove_port=args.foxglove_port if args.foxglove else None,
            single_process=args.single_process,
            closed_loop=args.closed_loop,
            stabilizer_params=stabilizer_params,
            node_params=node_params,
            pattern_params=out / "pattern.yaml" if node_params else None,
        )
    except DemoError as exc:
        print(f"wpg demo: error: {exc}", file=sys.stderr)
        return 1
    signals.phase = "printing the summary"
    print(demo_text(summary, out))
    if args.video:
        signals.phase = "video"
        _write_video(out)
    return 0


def _check_loop(args):
    """The stabilizer YAML of a closed-loop run (checked now, one line), or None."""
    from wpg_ros.cli.errors import CliError

    if not args.closed_loop:
        if args.stabilizer:
            raise CliError("--stabilizer: only with --closed-loop")
        return None
    if args.backend == "kinematic":
        raise CliError(
            "--closed-loop: the kinematic backend has no sensors; use --backend mujoco or lola"
        )
    from wpg_core.stabilizer import StabilizerParamsError, load_stabilizer_params

    try:
        load_stabilizer_params(args.stabilizer)
    except StabilizerParamsError as exc:
        raise CliError(f"--stabilizer: {exc}") from None
    return str(Path(args.stabilizer).resolve()) if args.stabilizer else None


def _write_video(out: Path) -> None:
    """OUT/walk.mp4 of the recorded walk (OUT/run.mcap), as ``wpg generate --video``."""
    from wpg_ros.recording.progress import ProgressBar
    from wpg_ros.recording.run_reader import read_run
    from wpg_ros.recording.video import run_view, write_walk_video

    view = run_view(read_run(out / "run.mcap"), title=f"wpg demo ({out.name})")
    used = write_walk_video(view, out / "walk.mp4", progress=ProgressBar())
    print(f"  wrote {out}/walk.mp4 ({used})")


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="run the ROS 2 node suite on one walk (separate processes)")
    p.add_argument(
        "--goal",
        nargs=3,
        type=float,
        default=(0.5, 0.2, 0.5),
        metavar=("X", "Y", "THETA"),
        help="goal of the mid-stance frame (m, m, rad)",
    )
    p.add_argument(
        "--landmark",
        nargs=3,
        type=float,
        default=None,
        metavar=("X", "Y", "Z"),
        help="world point the head looks at (default: params/pattern.yaml landmark)",
    )
    p.add_argument(
        "--obstacles",
        default=None,
        help="obstacle file (the `wpg plan` format), sent on /wpg/obstacles",
    )
    p.add_argument(
        "--cmd-vel",
        nargs=3,
        type=float,
        default=None,
        metavar=("VX", "VY", "WZ"),
        help="walk at this velocity (m/s, m/s, rad/s) on /cmd_vel instead of a goal",
    )
    p.add_argument(
        "--cmd-vel-time",
        type=float,
        default=5.0,
        help="s of velocity walking before the zero twist that stops it",
    )
    p.add_argument("--backend", choices=("kinematic", "mujoco", "lola"), default="kinematic")
    loop = p.add_mutually_exclusive_group()
    loop.add_argument(
        "--closed-loop",
        dest="closed_loop",
        action="store_true",
        help="the stabilizer node corrects the feed-forward from the FSRs, IMU and joints "
        "(needs --backend mujoco or lola)",
    )
    loop.add_argument(
        "--open-loop",
        dest="closed_loop",
        action="store_false",
        help="the feed-forward pattern as it is (the default)",
    )
    p.add_argument(
        "--stabilizer",
        default=None,
        metavar="FILE",
        help="--closed-loop: stabilizer parameters YAML (default params/stabilizer.yaml)",
    )
    p.add_argument(
        "--lola-socket",
        default="/tmp/robocup",
        metavar="PATH",
        help="--backend lola: LoLA's unix socket (a NAO V6, or wpg lola-sim)",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="real time (nao_hal's wall-clock timer) instead of lock-step sim time",
    )
    p.add_argument(
        "--single-process",
        action="store_true",
        help="every node in one process on one executor, with in-process hand-off "
        "(wpg_ros.runtime.container; ~1/3 of the CPU); default: each node its own process",
    )
    p.add_argument(
        "--planner",
        default=None,
        metavar="FILE",
        help="a planner YAML whose pace and /cmd_vel limits the suite walks at "
        "(e.g. params/planner_fast.yaml: 20 cm/s); written to OUT/pattern.yaml",
    )
    p.add_argument("--timeout", type=float, default=600.0, help="give up after this many s")
    p.add_argument("--out", default="demo_out", help="output directory (default demo_out)")
    p.add_argument(
        "--video",
        action="store_true",
        help="after the run, write OUT/walk.mp4 from OUT/run.mcap (as wpg generate --video)",
    )
    p.add_argument(
        "--foxglove",
        action="store_true",
        help="live view: also start foxglove_bridge, a Foxglove WebSocket server with the robot, "
        "its TF, markers and plots (open ws://127.0.0.1:PORT in the Foxglove app with "
        "docs/foxglove/wpg_layout.json)",
    )
    p.add_argument(
        "--foxglove-port",
        type=int,
        default=8765,
        metavar="N",
        help="--foxglove: the server's port (default 8765)",
    )
    p.set_defaults(func=_cmd_demo)
