"""A video (MP4, H.264) of a walk: the robot with its footsteps, ZMPs and gaze ray drawn in.

    view = walk_view(result)                         # a WalkResult (wpg generate / simulate)
    write_walk_video(view, "runs/forward/walk.mp4", progress=ProgressBar())   # -> 'mujoco'

:class:`WalkView` is what a video shows: the configurations (pinocchio q, 29) at their times,
the footsteps, ZMP series, the landmark and the support polygon of each sample. Build one by
hand for a simulated or a recorded walk (``WalkView(times=run.times, q=run.q, ...)``).

Frames are rendered at ``fps`` over the walk's duration (the sample nearest each frame time):

* MuJoCo offscreen (the model of :mod:`wpg_core.physics.mjcf`, the footsteps, ZMPs, support
  polygon and gaze ray added as scene geoms) with an OpenGL context: ``MUJOCO_GL`` as set, else
  EGL, else OSMesa, probed once in a child process (the GL backend is fixed when ``mujoco`` is
  first imported, so in a process that already imported it the backend is the one it has);
* else a matplotlib (Agg) 3-D stick figure (:func:`wpg_ros.recording.plots._skeleton`) with the
  same overlays.

:func:`write_video` encodes any iterable of HxWx3 uint8 frames with PyAV (``libx264``, yuv420p;
``mpeg4`` where x264 is missing), into ``<path>.tmp`` renamed when complete.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import pickle
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wpg_core.model import NaoModel

#: ZMP series drawn, name -> RGBA (the plots' and markers' colours)
ZMP_COLORS: dict[str, tuple[float, float, float, float]] = {
    "reference": (0.2, 0.2, 0.2, 1.0),
    "preview": (0.12, 0.47, 0.71, 1.0),
    "real": (0.17, 0.63, 0.17, 1.0),
    "measured": (0.84, 0.15, 0.16, 1.0),
}
SIDE_COLORS = {"right": (0.85, 0.35, 0.30, 0.55), "left": (0.30, 0.50, 0.85, 0.55)}
GAZE_COLOR = (0.55, 0.1, 0.75, 1.0)
SUPPORT_COLOR = (0.1, 0.6, 0.1, 1.0)
GL_BACKENDS = ("egl", "osmesa")


@dataclass
class WalkView:
    """What a walk video shows. ``times`` (K,) s, ``q`` (K, 29) pinocchio configurations;
    ``footsteps``: objects with ``side``, ``x``, ``y``, ``theta``
    (:class:`wpg_core.footsteps.Footstep`); ``zmp``: {name of :data:`ZMP_COLORS`: (K, 2)} (NaN
    rows are not drawn); ``support``: k -> (M, 2) support polygon of sample k, or None."""

    times: np.ndarray
    q: np.ndarray
    footsteps: Sequence = ()
    zmp: Mapping[str, np.ndarray] = field(default_factory=dict)
    landmark: np.ndarray | None = None
    support: Callable[[int], np.ndarray] | None = None
    title: str = ""

    def __post_init__(self):
        self.times = np.asarray(self.times, dtype=float)
        self.q = np.asarray(self.q, dtype=float)
        if self.q.ndim != 2 or self.q.shape[1] != 29 or len(self.q) != len(self.times):
            raise ValueError(f"q must be (K, 29) with K = len(times), got {self.q.shape}")
        if len(self.times) == 0:
            raise ValueError("a walk view needs at least one sample")

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    def frame_samples(self, fps: float) -> np.ndarray:
        """Sample index shown by each frame: ``round(duration * fps)`` frames (at least 1) at
        t0 + i / fps, each the nearest sample."""
        n = max(1, int(round(self.duration * fps)))
        t = self.times[0] + np.arange(n) / fps
        k = np.searchsorted(self.times, t)
        k = np.clip(k, 1, len(self.times) - 1) if len(self.times) > 1 else np.zeros(n, int)
        if len(self.times) > 1:
            left = self.times[k - 1]
            k = np.where(np.abs(t - left) <= np.abs(self.times[k] - t), k - 1, k)
        return k.astype(int)


def walk_view(result, nao: NaoModel | None = None, zmp_measured=None, title: str = "") -> WalkView:
    """The view of a :class:`wpg_core.pattern.WalkResult`: its final motion, its footsteps
    (both initial soles, then the steps), ZMP reference / preview / real (and ``zmp_measured``
    (K, 2) if given), its landmark and support polygons."""
    from wpg_core.zmp_reference import support_polygon

    nao = nao if nao is not None else NaoModel()
    plan = result.timeline.plan
    steps = [plan.initial["right"], plan.initial["left"], *plan.steps]
    zmp = {"reference": result.zmp_ref, "preview": result.zmp_pc, "real": result.final.zmp_real}
    if zmp_measured is not None:
        zmp["measured"] = np.asarray(zmp_measured, dtype=float)
    return WalkView(
        times=result.times,
        q=result.final.q,
        footsteps=steps,
        zmp=zmp,
        landmark=np.asarray(result.landmark, dtype=float),
        support=lambda k: support_polygon(result.timeline, int(k), nao),
        title=title,
    )


def _padded(series, n: int) -> np.ndarray:
    """``series`` (K, >= 2) as (n, 2): cut or padded with NaN rows (not drawn)."""
    out = np.full((n, 2), np.nan)
    a = np.asarray(series, dtype=float)[:n, :2]
    out[: len(a)] = a
    return out


def sim_view(result, run, nao: NaoModel | None = None, title: str = "") -> WalkView:
    """The view of a walk played in MuJoCo (``wpg simulate``): ``run`` (a
    :class:`wpg_core.physics.sim.SimRun`)'s measured configurations (the simulator's base and
    joints), the plan's footsteps, ZMP reference and preview of the plan and the measured
    (FSR) ZMP, the landmark and the plan's support polygons (a planned walk's)."""
    from wpg_core.zmp_reference import support_polygon

    nao = nao if nao is not None else NaoModel()
    n = len(run.q)
    timeline = result.timeline
    plan = getattr(timeline, "plan", None)
    steps = [plan.initial["right"], plan.initial["left"], *plan.steps] if plan is not None else []
    zmp = {
        "reference": _padded(result.zmp_ref, n),
        "preview": _padded(result.zmp_pc, n),
        "measured": _padded(run.zmp_measured, n),
    }

    def support(k: int):
        if plan is None or not 0 <= int(k) < timeline.n_samples:
            return None
        return support_polygon(timeline, int(k), nao)

    return WalkView(
        times=np.asarray(run.times, dtype=float),
        q=run.q,
        footsteps=steps,
        zmp=zmp,
        landmark=np.asarray(result.landmark, dtype=float),
        support=support,
        title=title,
    )


def run_view(run, nao: NaoModel | None = None, title: str = "") -> WalkView:
    """The view of a recorded walk (:class:`wpg_ros.recording.run_reader.RecordedRun` of a
    ``run.mcap``, ``wpg demo``'s): the commanded configurations (``/wpg/base_pose`` and
    ``/joint_commands``) of every sample that has both, the last plan's footsteps and support
    polygons, ZMP reference / preview / real / measured, the landmark."""
    from wpg_core.config import load_pattern_params
    from wpg_core.zmp_reference import build_timeline, support_polygon

    nao = nao if nao is not None else NaoModel()
    joints, base = run.topic("/joint_commands"), run.topic("/wpg/base_pose")
    samples = sorted(set(joints) & set(base))
    if not samples:
        raise ValueError(f"{run.path}: no sample with both /joint_commands and /wpg/base_pose")
    q = np.array([np.concatenate([base[k], joints[k]]) for k in samples])
    zmp = {}
    for name in ("reference", "preview", "real", "measured"):
        got = run.topic(f"/wpg/zmp/{name}")
        if got:
            zmp[name] = np.array([got[k][:2] if k in got else (np.nan, np.nan) for k in samples])
    steps: list = []
    support: Callable[[int], np.ndarray | None] | None = None
    if run.plan is not None:
        plan, start = run.plan, int(run.plan_start or 0)
        steps = [plan.initial["right"], plan.initial["left"], *plan.steps]
        p = load_pattern_params(None)
        timeline = build_timeline(plan, p.timing, p.sample_time)

        def polygon(i: int):
            k = samples[int(i)] - start
            return support_polygon(timeline, k, nao) if 0 <= k < timeline.n_samples else None

        support = polygon

    return WalkView(
        times=np.array(samples, dtype=float) * run.sample_ns * 1e-9,
        q=q,
        footsteps=steps,
        zmp=zmp,
        landmark=None if run.landmark is None else np.asarray(run.landmark, dtype=float)[:3],
        support=support,
        title=title,
    )


# --------------------------------------------------------------------------- encoding


def write_video(
    frames: Iterable[np.ndarray],
    path: str | os.PathLike,
    fps: float,
    progress=None,
    total: int | None = None,
    label: str = "video",
) -> int:
    """Encode HxWx3 uint8 ``frames`` to an MP4 at ``fps``; returns the frame count.

    ``progress(label, done, total)`` (a :class:`~wpg_ros.recording.progress.ProgressBar`) is
    called after each frame when the total is known (``total``, or ``len(frames)``). Odd
    sizes are cropped to even ones (yuv420p). Written to ``<path>.tmp``, renamed when done."""
    import av

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    if total is None and hasattr(frames, "__len__"):
        total = len(frames)  # type: ignore[arg-type]
    rate = _rate(fps)
    n = 0
    try:
        with av.open(str(tmp), mode="w", format="mp4") as container:
            stream, size = None, (0, 0)
            for img in frames:
                img = np.ascontiguousarray(np.asarray(img, dtype=np.uint8)[..., :3])
                h, w = img.shape[0] & ~1, img.shape[1] & ~1
                img = img[:h, :w]
                if stream is None:
                    stream, size = _open_stream(container, rate, w, h), (w, h)
                elif (w, h) != size:
                    raise ValueError(f"frame {n} is {w}x{h}, the video {size[0]}x{size[1]}")
                frame = av.VideoFrame.from_ndarray(img, format="rgb24")
                container.mux(stream.encode(frame))
                n += 1
                if progress is not None and total:
                    progress(label, n, total)
            if stream is None:
                raise ValueError("no frames to write")
            container.mux(stream.encode(None))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return n


def _rate(fps: float):
    from fractions import Fraction

    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    return Fraction(fps).limit_denominator(1001)


def _open_stream(container, rate, w: int, h: int):
    import av

    for codec, options in (("libx264", {"crf": "23", "preset": "veryfast"}), ("mpeg4", {})):
        try:
            av.codec.Codec(codec, "w")
        except Exception:
            continue
        stream = container.add_stream(codec, rate=rate, options=options)
        stream.codec_context.width, stream.codec_context.height = w, h
        stream.codec_context.pix_fmt = "yuv420p"
        return stream
    raise RuntimeError("PyAV has neither libx264 nor mpeg4 encoders")


# --------------------------------------------------------------------------- rendering


#: longest a child may take to render a walk (a 60 s walk at 30 fps on software GL: ~4 min)
CHILD_TIMEOUT_S = 900


@functools.cache
def gl_backend() -> str | None:
    """The OpenGL backend MuJoCo renders with here (``MUJOCO_GL``), or None if none works.

    Without ``MUJOCO_GL`` and before ``mujoco`` is imported, EGL then OSMesa are tried in a
    child process and the first that renders is set in ``os.environ``."""
    if "mujoco" in sys.modules or os.environ.get("MUJOCO_GL"):
        candidates: tuple[str, ...] = (os.environ.get("MUJOCO_GL", "egl"),)
        fixed = True
    else:
        candidates, fixed = GL_BACKENDS, False
    probe = (
        "import mujoco\n"
        'm = mujoco.MjModel.from_xml_string(\'<mujoco><worldbody><geom size=".1"/>'
        "</worldbody></mujoco>')\n"
        "r = mujoco.Renderer(m, 8, 8); r.render(); r.close()\n"
    )
    for backend in candidates:
        env = {**os.environ, "MUJOCO_GL": backend}
        if backend == "osmesa":
            env.setdefault("PYOPENGL_PLATFORM", "osmesa")
        try:
            ok = (
                subprocess.run(
                    [sys.executable, "-c", probe], env=env, capture_output=True, timeout=60
                ).returncode
                == 0
            )
        except (OSError, subprocess.TimeoutExpired):
            ok = False
        if ok:
            if not fixed:
                os.environ["MUJOCO_GL"] = backend
                if backend == "osmesa":
                    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            return backend
    return None


def _software_gl() -> bool:
    """Whether the current GL context renders in software (Mesa llvmpipe, softpipe, swrast)."""
    try:
        from OpenGL import GL

        name = (GL.glGetString(GL.GL_RENDERER) or b"").decode(errors="replace").lower()
    except Exception:
        return True
    return any(s in name for s in ("llvmpipe", "softpipe", "swrast", "software"))


def _yaw_mat(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0])


def mujoco_frames(
    view: WalkView,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    nao: NaoModel | None = None,
    shadows: bool | None = None,
) -> Iterator[np.ndarray]:
    """MuJoCo offscreen frames of ``view`` (raises if there is no GL context). ``shadows``:
    None = on unless the GL is a software one (llvmpipe: ~4x the time of a frame)."""
    if gl_backend() is None:
        raise RuntimeError("no OpenGL context for MuJoCo (EGL, OSMesa)")
    import mujoco

    from wpg_core.physics.sim import NaoSim

    nao = nao if nao is not None else NaoModel()
    sim = NaoSim(nao, landmark=view.landmark)
    renderer = mujoco.Renderer(sim.model, height, width)
    if shadows is None:
        shadows = not _software_gl()
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation, cam.distance = -125.0, -15.0, 1.3
    data = nao.model.createData()
    head_id = nao.frame_id["head"]
    sole = nao.sole
    eye = np.eye(3).ravel()
    G = mujoco.mjtGeom

    def add(scene, gtype, size, pos, mat, rgba):
        if scene.ngeom >= scene.maxgeom:
            return None
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            g,
            gtype,
            np.asarray(size, float),
            np.asarray(pos, float),
            mat,
            np.asarray(rgba, np.float32),
        )
        scene.ngeom += 1
        return g

    def line(scene, a, b, width_m, rgba):
        g = add(scene, G.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), eye, rgba)
        if g is not None:
            mujoco.mjv_connector(
                g, G.mjGEOM_CAPSULE, width_m, np.asarray(a, float), np.asarray(b, float)
            )

    try:
        for k in view.frame_samples(fps):
            qk = view.q[k]
            sim.data.qpos[:] = sim.qpos_from_pin(qk)
            mujoco.mj_forward(sim.model, sim.data)
            base = qk[:3]
            cam.lookat[:] = [base[0], base[1], 0.22]
            renderer.update_scene(sim.data, camera=cam)
            scene = renderer.scene
            # the floor's reflection is a second pass of the whole scene: ~3x the time of a
            # frame with a software GL (llvmpipe), for little
            scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
            for f in view.footsteps:
                lo, hi = sole.corners(f.side).min(axis=0), sole.corners(f.side).max(axis=0)
                c = 0.5 * (lo + hi)
                ct, st = np.cos(f.theta), np.sin(f.theta)
                center = [f.x + ct * c[0] - st * c[1], f.y + st * c[0] + ct * c[1], 0.0008]
                half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.0008]
                add(scene, G.mjGEOM_BOX, half, center, _yaw_mat(f.theta), SIDE_COLORS[f.side])
            poly = view.support(k) if view.support is not None else None
            if poly is not None:  # (none beyond the plan)
                poly = np.asarray(poly, dtype=float)
                for a, b in zip(poly, np.roll(poly, -1, axis=0)):
                    line(scene, [*a, 0.002], [*b, 0.002], 0.002, SUPPORT_COLOR)
            for name, series in view.zmp.items():
                p = np.asarray(series[k], dtype=float)
                if np.all(np.isfinite(p)):
                    add(
                        scene,
                        G.mjGEOM_SPHERE,
                        [0.009, 0, 0],
                        [p[0], p[1], 0.004],
                        eye,
                        ZMP_COLORS.get(name, (0, 0, 0, 1)),
                    )
            if view.landmark is not None:
                import pinocchio as pin

                pin.framesForwardKinematics(nao.model, data, qk)
                line(scene, data.oMf[head_id].translation, view.landmark, 0.0012, GAZE_COLOR)
            yield renderer.render().copy()
    finally:
        renderer.close()


def stick_frames(
    view: WalkView,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    nao: NaoModel | None = None,
) -> Iterator[np.ndarray]:
    """matplotlib (Agg) 3-D stick-figure frames of ``view``: one figure, artists updated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pinocchio as pin

    from wpg_ros.recording.plots import _skeleton

    nao = nao if nao is not None else NaoModel()
    data = nao.model.createData()
    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=15, azim=-125)
    ax.set_box_aspect((1, 1, 0.6))
    for f in view.footsteps:
        pts = f.to_world(nao.sole.corners(f.side)) if hasattr(f, "to_world") else None
        if pts is None:
            c, s = np.cos(f.theta), np.sin(f.theta)
            pts = nao.sole.corners(f.side) @ np.array([[c, -s], [s, c]]).T + [f.x, f.y]
        loop = np.vstack([pts, pts[:1]])
        ax.plot(loop[:, 0], loop[:, 1], 0.0, color=SIDE_COLORS[f.side][:3], lw=1.2)
    if view.landmark is not None:
        lm = view.landmark
        ax.plot([lm[0]], [lm[1]], [lm[2]], "o", color=GAZE_COLOR[:3], ms=7)
    bones: list = []
    zmp_art = {
        name: ax.plot([], [], [], "o", color=ZMP_COLORS.get(name, (0, 0, 0, 1))[:3], ms=4)[0]
        for name in view.zmp
    }
    (support_art,) = ax.plot([], [], [], color=SUPPORT_COLOR[:3], lw=1.0)
    (gaze_art,) = ax.plot([], [], [], color=GAZE_COLOR[:3], lw=0.8, ls=":")
    title = ax.set_title("", fontsize=9)
    try:
        for k in view.frame_samples(fps):
            qk = view.q[k]
            pin.framesForwardKinematics(nao.model, data, qk)
            lines = _skeleton(nao, data)
            while len(bones) < len(lines):
                bones.append(ax.plot([], [], [], color="0.25", lw=1.6)[0])
            for art, pts in zip(bones, lines):
                art.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])
            for name, art in zmp_art.items():
                p = np.asarray(view.zmp[name][k], dtype=float)
                if np.all(np.isfinite(p)):
                    art.set_data_3d([p[0]], [p[1]], [0.0])
                else:
                    art.set_data_3d([], [], [])
            poly = view.support(k) if view.support is not None else None
            if poly is not None:  # (none beyond the plan)
                poly = np.asarray(poly, dtype=float)
                loop = np.vstack([poly, poly[:1]])
                support_art.set_data_3d(loop[:, 0], loop[:, 1], np.zeros(len(loop)))
            else:
                support_art.set_data_3d([], [], [])
            if view.landmark is not None:
                head = data.oMf[nao.frame_id["head"]].translation
                ray = np.array([head, view.landmark])
                gaze_art.set_data_3d(ray[:, 0], ray[:, 1], ray[:, 2])
            base = qk[:3]
            ax.set_xlim(base[0] - 0.3, base[0] + 0.3)
            ax.set_ylim(base[1] - 0.3, base[1] + 0.3)
            ax.set_zlim(0.0, 0.36)
            title.set_text(f"{view.title}  t = {view.times[k]:.2f} s".strip())
            fig.canvas.draw()
            img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
            yield img
    finally:
        plt.close(fig)


def walk_frames(
    view: WalkView,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    renderer: str = "auto",
    nao: NaoModel | None = None,
) -> tuple[Iterator[np.ndarray], str]:
    """(frames, renderer used): ``renderer`` 'mujoco', 'matplotlib' or 'auto' (MuJoCo when a
    GL context renders its first frame, else matplotlib)."""
    if renderer not in ("auto", "mujoco", "matplotlib"):
        raise ValueError(f"renderer must be auto, mujoco or matplotlib, got {renderer!r}")
    if renderer != "matplotlib":
        try:
            frames = mujoco_frames(view, fps, width, height, nao)
            first = next(frames)
        except Exception:
            if renderer == "mujoco":
                raise
        else:

            def chained() -> Iterator[np.ndarray]:
                yield first
                yield from frames

            return chained(), "mujoco"
    return stick_frames(view, fps, width, height, nao), "matplotlib"


class _SupportTable:
    """A view's support polygons at the samples a video shows (a picklable ``support``)."""

    def __init__(self, polygons: dict[int, np.ndarray | None]):
        self.polygons = polygons

    def __call__(self, k: int) -> np.ndarray | None:
        return self.polygons.get(int(k))


def _mujoco_in_child(
    view: WalkView, path: Path, fps: float, width: int, height: int, progress=None
) -> bool:
    """Render ``view`` with MuJoCo and write ``path`` in a child process, so that a GL driver
    that aborts (seen with EGL in a process that had rendered before) cannot take this process
    and its outputs down; its progress comes back as lines ``done total`` on its stdout. True
    if the video was written."""
    if view.support is not None and not isinstance(view.support, _SupportTable):
        samples = {int(k) for k in view.frame_samples(fps)}
        table = _SupportTable({k: view.support(k) for k in samples})
        view = dataclasses.replace(view, support=table)
    with tempfile.TemporaryDirectory(prefix="wpg-video-") as tmp:
        job = Path(tmp) / "job.pkl"
        with open(job, "wb") as f:
            pickle.dump((view, float(fps), int(width), int(height)), f)
        argv = [sys.executable, "-m", "wpg_ros.recording.video", str(job), str(path)]
        with subprocess.Popen(argv, stdout=subprocess.PIPE, text=True) as child:
            assert child.stdout is not None
            for line in child.stdout:
                done, _, total = line.partition(" ")
                if progress is not None and done.isdigit() and total.strip().isdigit():
                    progress("video (mujoco)", int(done), int(total))
            try:
                child.wait(timeout=CHILD_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                child.kill()
                return False
    return child.returncode == 0 and Path(path).is_file()


def write_walk_video(
    view: WalkView,
    path: str | os.PathLike,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    renderer: str = "auto",
    progress=None,
    nao: NaoModel | None = None,
) -> str:
    """Render ``view`` and write it (:func:`write_video`) to ``path``: MuJoCo in a child process
    (:func:`_mujoco_in_child`), else the matplotlib stick figure (``renderer`` 'auto'); returns
    the renderer used ('mujoco' or 'matplotlib')."""
    if renderer not in ("auto", "mujoco", "matplotlib"):
        raise ValueError(f"renderer must be auto, mujoco or matplotlib, got {renderer!r}")
    if renderer != "matplotlib" and gl_backend() is not None:
        if _mujoco_in_child(view, Path(path), fps, width, height, progress):
            return "mujoco"
    if renderer == "mujoco":
        raise RuntimeError("MuJoCo could not render the video here (no working OpenGL)")
    frames = stick_frames(view, fps, width, height, nao)
    total = len(view.frame_samples(fps))
    write_video(frames, path, fps, progress=progress, total=total, label="video (matplotlib)")
    return "matplotlib"


def _child(job: str, path: str) -> int:
    """``python -m wpg_ros.recording.video JOB PATH``: the MuJoCo renderer's process."""
    with open(job, "rb") as f:
        view, fps, width, height = pickle.load(f)

    def report(_label: str, done: int, total: int) -> None:
        print(done, total, flush=True)  # to the parent's progress bar

    frames = mujoco_frames(view, fps, width, height, None)
    total = len(view.frame_samples(fps))
    write_video(frames, path, fps, progress=report, total=total, label="video (mujoco)")
    return 0


if __name__ == "__main__":
    sys.exit(_child(*sys.argv[1:3]))
