"""``wpg simulate``: play a walk in MuJoCo physics -> sim.json, plots/ and pictures of the walk.

    wpg simulate (--scenario NAME | --footsteps FILE | --run DIR) [--stages 1|2]
                 [--closed-loop | --open-loop] [--disturbance FILE] [--stabilizer FILE] --out DIR

The walk comes from the offline pattern generator (``--scenario`` / ``--footsteps``, as
``wpg generate``) or from a previous run's ``DIR/run.mcap`` (its ``/joint_commands``,
``/wpg/base_pose`` and ZMP topics). The robot starts at the walk's first configuration, its
servos get every joint sample as a 10 ms target (``wpg_core.physics.sim.replay``), and after
the walk it holds the last posture for ``--hold`` s. ``--closed-loop``: the balance stabilizer
(``wpg_core.stabilizer``, ``params/stabilizer.yaml``) corrects every command from the measured
FSRs, IMU and joints; ``--open-loop`` (the default until the closed loop holds the targets):
the feed-forward replay. ``--disturbance FILE``: pushes, latency, soft servos, a slope, sensor
noise, friction (``wpg_core.physics.disturbance``, examples in ``params/disturbances/``).

Outputs (written into a temporary directory beside ``--out`` and moved into place when
complete): ``sim.json`` (``fell``, ``final_error_m``, ``final_error_deg`` at the top, then the
figures of ``wpg_core.physics.metrics`` and the sampled series), ``sim.mcap``
(``wpg_ros.recording.sim_recording``),
``plots/zmp_x.png``, ``plots/zmp_y.png`` (measured vs planned ZMP) and ``plots/walk.png``,
pictures of the walk like the seed's Fig. 4.4: rendered offscreen by MuJoCo when an OpenGL
context is available (``MUJOCO_GL=egl``, the default here, or ``osmesa``), else matplotlib
stick figures.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is first imported

#: what ``--run`` reads of run.mcap
RUN_TOPICS = (
    "/joint_commands",
    "/wpg/base_pose",
    "/wpg/zmp/reference",
    "/wpg/zmp/preview",
    "/wpg/zmp/real",
    "/landmark",
)


class SimulateError(ValueError):
    """Bad input to ``wpg simulate`` (one line)."""


# -- the walk to play -------------------------------------------------------------------------
def walk_from_run(run_dir: Path, nao):
    """A WalkResult-like view of ``run_dir/run.mcap`` (what replay and the metrics read)."""
    import pinocchio as pin

    from wpg_core.config import load_pattern_params
    from wpg_ros.recording.mcap_io import McapError
    from wpg_ros.recording.run_reader import RecordingError, read_run

    path = run_dir / "run.mcap"
    if not path.is_file():
        raise SimulateError(f"--run {run_dir}: no run.mcap in it")
    try:
        run = read_run(path, RUN_TOPICS)
    except RecordingError as exc:
        raise SimulateError(f"--run {run_dir}: {exc}") from None
    except (McapError, OSError, ValueError) as exc:
        raise SimulateError(f"--run {run_dir}: cannot read run.mcap: {exc}") from None
    for needed in ("/joint_commands", "/wpg/base_pose"):
        if not run.topic(needed):
            raise SimulateError(f"--run {run_dir}: run.mcap has no {needed}")
    joints, base = run.topic("/joint_commands"), run.topic("/wpg/base_pose")
    samples = sorted(set(joints) & set(base))
    if len(samples) < 3:
        raise SimulateError(
            f"--run {run_dir}: fewer than 3 samples with joint commands and base poses"
        )
    times = np.array(samples) * run.sample_ns * 1e-9
    T = float(np.median(np.diff(times)))
    q = np.array([np.concatenate([base[k], joints[k]]) for k in samples])

    def zmp(topic):
        got = run.topic(topic)
        return np.array([got[k][:2] if k in got else (np.nan, np.nan) for k in samples])

    # Phases from the plan itself: a sole more than 1 mm above the floor is swinging.
    data = nao.model.createData()
    phase, support = [], []
    for qk in q:
        pin.framesForwardKinematics(nao.model, data, qk)
        up = [data.oMf[nao.frame_id[f]].translation[2] > 1e-3 for f in ("r_sole", "l_sole")]
        phase.append("single" if any(up) else "double")
        # the support foot: the one on the floor; in double support the last one that was
        support.append("left" if up[0] else "right" if up[1] or not support else support[-1])
    from wpg_core.pattern import walk_zmp

    zmp_real = zmp("/wpg/zmp/real")
    if not np.isfinite(zmp_real).all():
        zmp_real = walk_zmp(nao, q, T, 0.0)
    return SimpleNamespace(
        times=times,
        zmp_ref=zmp("/wpg/zmp/reference"),
        zmp_pc=zmp("/wpg/zmp/preview"),
        final=SimpleNamespace(q=q, zmp_real=zmp_real),
        phase=np.array(phase),
        support=np.array(support),
        landmark=np.asarray(
            run.landmark if run.landmark is not None else load_pattern_params(None).landmark, float
        ),
        timeline=SimpleNamespace(sample_time=T),
    )


def planned_walk(args):
    """Run the offline generator (``wpg generate``'s checks and defaults)."""
    import sys

    from wpg_ros.cli.generate import GenerateError, gaze_warning, prepare, walk
    from wpg_ros.recording.progress import ProgressBar

    try:
        generator, table, landmark, title = prepare(
            args.scenario, args.footsteps, args.params, args.landmark, args.solver
        )
        result = walk(generator, table, landmark, args.stages, ProgressBar())
    except GenerateError as exc:
        raise SimulateError(str(exc)) from None
    warning = gaze_warning(generator, result)
    if warning:
        print(f"wpg: warning: {warning}", file=sys.stderr, flush=True)
    return result, generator.nao, title


# -- pictures ---------------------------------------------------------------------------------
def plot_zmp(result, run, axis: int, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = run.n_plan
    t = result.times
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, result.zmp_ref[:, axis], color="0.2", lw=1.2, label="ZMP_ref")
    ax.plot(t, result.zmp_pc[:, axis], color="tab:blue", lw=1, ls="--", label="ZMP_pc")
    ax.plot(
        t, result.final.zmp_real[:, axis], color="tab:green", lw=1, label="planned multibody ZMP"
    )
    ax.plot(
        run.times[:n],
        run.zmp_measured[:n, axis],
        color="tab:red",
        lw=1.2,
        label="measured ZMP (FSR, physics)",
    )
    ax.plot(
        run.times[:n],
        run.zmp_contact[:n, axis],
        color="tab:orange",
        lw=0.7,
        alpha=0.7,
        label="true centre of pressure (physics)",
    )
    if run.fell:
        ax.axvline(run.fell_time, color="k", ls=":", label="fell")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{'xy'[axis]} (m)")
    ax.set_title(f"{title}: measured vs planned ZMP, {'xy'[axis]} direction")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def frame_samples(result, run, frames: int) -> np.ndarray:
    """Samples to picture: evenly over the simulated walk."""
    return np.linspace(0, len(run.times) - 1, frames).astype(int)


def render_frames(run, ks, landmark, width=480, height=400):
    """MuJoCo offscreen pictures (list of HxWx3 uint8) or raise if there is no GL context."""
    import mujoco

    from wpg_core.physics.sim import NaoSim

    sim = NaoSim(landmark=landmark)
    renderer = mujoco.Renderer(sim.model, height, width)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation, cam.distance = -125.0, -12.0, 1.1
    images = []
    try:
        for k in ks:
            sim.data.qpos[:] = run.qpos[k]
            mujoco.mj_forward(sim.model, sim.data)
            base = run.qpos[k][:3]
            cam.lookat[:] = [base[0], base[1], 0.22]
            renderer.update_scene(sim.data, camera=cam)
            images.append(renderer.render().copy())
    finally:
        renderer.close()
    return images


def write_walk_pictures(result, run, nao, path: Path, title: str, frames: int = 6) -> str:
    """``path``: the walk strip; returns 'mujoco' or 'matplotlib' (the fallback used)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ks = frame_samples(result, run, frames)
    try:
        images = render_frames(run, ks, result.landmark)
    except Exception:  # no OpenGL context (EGL/OSMesa missing): stick figures instead
        from wpg_ros.recording.plots import plot_stick_strip

        view = SimpleNamespace(
            times=run.times, final=SimpleNamespace(q=run.q), landmark=result.landmark
        )
        plot_stick_strip(
            SimpleNamespace(
                times=view.times[ks], final=SimpleNamespace(q=run.q[ks]), landmark=view.landmark
            ),
            nao,
            path,
            f"{title} (physics)",
            frames=len(ks),
        )
        return "matplotlib"
    fig, axes = plt.subplots(1, len(images), figsize=(2.6 * len(images), 2.5))
    for ax, img, k in zip(np.atleast_1d(axes), images, ks):
        ax.imshow(img)
        ax.set_title(f"t = {run.times[k]:.2f} s", fontsize=9)
        ax.axis("off")
    fig.suptitle(f"{title} in MuJoCo physics" + (" (fell)" if run.fell else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return "mujoco"


# -- outputs ----------------------------------------------------------------------------------
def _series(run) -> dict:
    def arr(a, nd=5):
        a = np.round(np.asarray(a, dtype=float), nd)
        return np.where(np.isfinite(a), a, None).tolist()

    return {
        "times": arr(run.times, 4),
        "zmp_measured": arr(run.zmp_measured),
        "zmp_contact": arr(run.zmp_contact),
        "fsr": arr(run.fsr, 3),
        "contacts_right_left": run.contacts.astype(int).tolist(),
        "base_pose": arr(run.q[:, :7]),
        "base_height": arr(run.base_height),
        "tilt": arr(run.tilt),
    }


def write_outputs(
    result, run, nao, out: Path, title: str, source: str, extra: dict | None = None
) -> dict:
    from wpg_core.physics.metrics import sim_document, sim_summary, stabilizer_summary
    from wpg_ros.recording.sim_recording import write_sim_mcap

    out.mkdir(parents=True, exist_ok=True)
    summary = sim_summary(result, run, nao)
    summary["source"] = source
    summary.update(extra or {})
    summary["stabilizer"] = stabilizer_summary(run)
    with tempfile.TemporaryDirectory(dir=out, prefix=".partial-") as tmp:
        tmp = Path(tmp)
        (tmp / "plots").mkdir()
        plot_zmp(result, run, 0, tmp / "plots" / "zmp_x.png", title)
        plot_zmp(result, run, 1, tmp / "plots" / "zmp_y.png", title)
        summary["pictures"] = write_walk_pictures(
            result, run, nao, tmp / "plots" / "walk.png", title
        )
        doc = sim_document(summary, _series(run))
        (tmp / "sim.json").write_text(json.dumps(doc, indent=1) + "\n")
        write_sim_mcap(result, run, tmp / "sim.mcap", nao=nao)
        (out / "plots").mkdir(exist_ok=True)
        for png in (tmp / "plots").iterdir():
            png.replace(out / "plots" / png.name)
        (tmp / "sim.mcap").replace(out / "sim.mcap")
        (tmp / "sim.json").replace(out / "sim.json")
    return summary


def load_loop_options(args):
    """(disturbance, stabilizer params or None for open loop) of the command line."""
    from wpg_core.physics.disturbance import DisturbanceError, load_disturbance
    from wpg_core.stabilizer import StabilizerParamsError, load_stabilizer_params
    from wpg_ros.cli.errors import CliError

    try:
        disturbance = load_disturbance(getattr(args, "disturbance", None))
    except DisturbanceError as exc:
        raise CliError(f"--disturbance: {exc}") from None
    if not getattr(args, "closed_loop", False):
        return disturbance, None
    try:
        return disturbance, load_stabilizer_params(getattr(args, "stabilizer", None))
    except StabilizerParamsError as exc:
        raise CliError(f"--stabilizer: {exc}") from None


def simulate_walk(result, nao, physics, disturbance, stabilizer_params, hold, progress=None):
    """The walk in MuJoCo with ``disturbance``; closed loop when ``stabilizer_params``."""
    from wpg_core.physics.sim import NaoSim, replay
    from wpg_core.stabilizer import Stabilizer

    sim = NaoSim(nao, physics, landmark=result.landmark, disturbance=disturbance)
    stabilizer = None
    if stabilizer_params is not None:
        stabilizer = Stabilizer(stabilizer_params, nao, float(result.timeline.sample_time))
    return replay(result, sim=sim, hold=hold, progress=progress, stabilizer=stabilizer)


def run(args) -> int:
    from wpg_core.model import NaoModel
    from wpg_core.physics.config import PhysicsParamsError, load_physics_params
    from wpg_ros.cli.errors import CliError
    from wpg_ros.cli.generate import FILE_ERRORS, file_error
    from wpg_ros.recording.progress import ProgressBar
    from wpg_ros.recording.summary import simulate_text

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {out}: exists and is not a directory")
    try:
        physics = load_physics_params(args.physics)
    except (PhysicsParamsError, KeyError) as exc:
        raise CliError(f"--physics: {exc}") from None
    except FILE_ERRORS as exc:
        raise CliError(file_error(args.physics, exc)) from None
    disturbance, stabilizer_params = load_loop_options(args)
    try:
        if args.run is not None:
            nao = NaoModel()
            result = walk_from_run(Path(args.run), nao)
            title, source = Path(args.run).name, f"{args.run}/run.mcap"
        else:
            result, nao, title = planned_walk(args)
            source = args.scenario or args.footsteps
    except SimulateError as exc:
        raise CliError(str(exc)) from None
    sim_run = simulate_walk(
        result, nao, physics, disturbance, stabilizer_params, args.hold, ProgressBar()
    )
    extra = {
        "closed_loop": stabilizer_params is not None,
        "disturbance": disturbance.source or None,
    }
    summary = write_outputs(result, sim_run, nao, out, title, source, extra)
    print(simulate_text(title, summary, out))
    if args.video:  # the simulated walk: its measured configurations and FSR ZMP
        from wpg_ros.recording.video import sim_view, write_walk_video

        view = sim_view(result, sim_run, nao, title=f"{title} (MuJoCo)")
        used = write_walk_video(view, out / "walk.mp4", progress=ProgressBar(), nao=nao)
        print(f"  wrote {out}/walk.mp4 ({used})")
    return 0


def add_parser(sub) -> None:
    from wpg_ros.cli.generate import add_walk_arguments

    p = sub.add_parser("simulate", help="play a walk in MuJoCo physics (FSR ZMP, falls)")
    src = add_walk_arguments(p)
    src.add_argument("--run", help="a previous run's directory (its run.mcap)")
    p.add_argument("--physics", help="physics parameters YAML (default params/physics.yaml)")
    p.add_argument(
        "--hold",
        type=float,
        default=1.0,
        help="seconds the last posture is held after the walk (default 1)",
    )
    loop = p.add_mutually_exclusive_group()
    loop.add_argument(
        "--closed-loop",
        dest="closed_loop",
        action="store_true",
        help="correct the commands with the balance stabilizer (params/stabilizer.yaml)",
    )
    loop.add_argument(
        "--open-loop",
        dest="closed_loop",
        action="store_false",
        help="replay the feed-forward commands (default)",
    )
    p.set_defaults(closed_loop=False)
    p.add_argument(
        "--disturbance",
        help="disturbance YAML: pushes, latency_ticks, kp_scale, slope, noise, friction "
        "(examples in params/disturbances/)",
    )
    p.add_argument(
        "--stabilizer", help="stabilizer parameters YAML (default params/stabilizer.yaml)"
    )
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--video",
        action="store_true",
        help="also write OUT/walk.mp4: the simulated walk (measured base and joints) with its "
        "footsteps, measured and reference ZMP, gaze ray",
    )
    p.set_defaults(func=run)
