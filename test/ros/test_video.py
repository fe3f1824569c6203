"""wpg_ros.recording.video: the video of a short walk has the walk's duration and frame rate
(read back with PyAV) and is not blank, from MuJoCo (when a GL context renders here) and from
the matplotlib stick figure; write_video's progress, atomic output and refusals."""

import io

import numpy as np
import pytest

from wpg_ros.recording.progress import ProgressBar
from wpg_ros.recording.video import (
    WalkView,
    gl_backend,
    walk_view,
    write_video,
    write_walk_video,
)

FPS = 10
SIZE = (160, 120)


def _read(path):
    import av

    with av.open(str(path)) as c:
        s = c.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(s)]
        return (
            frames,
            s.average_rate,
            float(s.duration * s.time_base),
            (s.codec_context.width, s.codec_context.height),
        )


def _check(path, view, fps):
    frames, rate, duration, size = _read(path)
    assert rate == fps
    assert size == SIZE
    assert len(frames) == len(view.frame_samples(fps)) == round(view.duration * fps)
    assert duration == pytest.approx(view.duration, abs=1.0 / fps)
    stack = np.array(frames, dtype=float)
    assert stack.std() > 5.0  # not a constant picture
    # frames differ: the robot moves through the walk
    assert np.abs(stack[-1] - stack[0]).mean() > 0.5
    assert min(np.abs(f - stack[0]).max() for f in stack[len(stack) // 2 :]) > 20


@pytest.fixture(scope="module")
def view(offline, nao):
    return walk_view(offline, nao, title="short")


def test_frame_samples(view):
    ks = view.frame_samples(FPS)
    assert ks[0] == 0 and np.all(np.diff(ks) > 0)
    np.testing.assert_allclose(view.times[ks], np.arange(len(ks)) / FPS, atol=0.005 + 1e-12)


@pytest.mark.parametrize("renderer", ["mujoco", "matplotlib"])
def test_walk_video(tmp_path, view, nao, renderer):
    if renderer == "mujoco" and gl_backend() is None:
        pytest.skip("no OpenGL context for MuJoCo here")
    out = io.StringIO()
    path = tmp_path / "walk.mp4"
    used = write_walk_video(
        view,
        path,
        fps=FPS,
        width=SIZE[0],
        height=SIZE[1],
        renderer=renderer,
        progress=ProgressBar(stream=out),
        nao=nao,
    )
    assert used == renderer
    assert path.is_file() and not path.with_name("walk.mp4.tmp").exists()
    assert f"video ({renderer}): 100%" in out.getvalue()
    _check(path, view, FPS)


def test_auto_renderer_falls_back(tmp_path, nao):
    q = np.zeros((21, 29))
    q[:, 2], q[:, 6] = 0.33, 1.0
    q[:, 7 + 14] = np.linspace(-1.0, 1.0, 21)  # RShoulderPitch swings
    v = WalkView(times=np.arange(21) * 0.05, q=q)
    path = tmp_path / "v.mp4"
    used = write_walk_video(v, path, fps=20, width=SIZE[0], height=SIZE[1], nao=nao)
    assert used in ("mujoco", "matplotlib")
    frames, rate, _, _ = _read(path)
    assert rate == 20 and len(frames) == 20


def test_write_video_refuses_and_leaves_nothing(tmp_path):
    path = tmp_path / "x.mp4"
    with pytest.raises(ValueError, match="no frames"):
        write_video([], path, 10)
    with pytest.raises(ValueError, match="fps"):
        write_video([np.zeros((8, 8, 3), np.uint8)], path, 0)

    def frames():
        yield np.zeros((16, 16, 3), np.uint8)
        yield np.zeros((8, 8, 3), np.uint8)

    with pytest.raises(ValueError, match="8x8"):
        write_video(frames(), path, 10)
    assert list(tmp_path.iterdir()) == []
    # odd sizes are cropped to even ones
    n = write_video((np.full((11, 13, 3), k * 20, np.uint8) for k in range(5)), path, 5)
    got, rate, _, size = _read(path)
    assert n == len(got) == 5 and size == (12, 10) and rate == 5
