"""Every bad input is a one-line error in bounded time (wpg_core): one YAML reader
(config.read_yaml), the reachable-target rule of the head (gaze_tracking), the landmark check
before any IK, the IK's time bounds, the /cmd_vel clip report and the progress bar's 100 %."""

from __future__ import annotations

import io
import math
import time

import numpy as np
import pytest

from wpg_core.config import ParamsError, load_pattern_params, read_yaml
from wpg_core.footsteps import (
    FootstepError,
    FootstepPlan,
    initial_stance,
    load_footstep_table,
    plan_from_table,
    scenario_path,
)
from wpg_core.gaze_tracking import (
    GazeSmoother,
    LandmarkError,
    check_landmark,
    head_ranges,
    reachable_target,
)

BINARY = bytes([0xB7, 0x00, 0xFF, 0xFE, 0x80]) * 60
YAW = (-2.0, 2.0)  # rad, for the hand-computed cases
PITCH = (-0.6, 0.5)


def _one_line(exc) -> str:
    msg = str(exc)
    assert "\n" not in msg and "np.float64" not in msg, msg
    return msg


# -- read_yaml --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "content, message",
    [
        (BINARY, r"not a UTF-8 text file \(byte 0xb7 at offset 0\)$"),
        (b"foo: [\n", r"not valid YAML \(.* at line 2, column 1\)$"),
        (b"- 1\n- 2\n", r"expected a mapping, got \[1, 2\]$"),
        (b"a: 1\n\tb: 2\n", r"not valid YAML"),
        (b"a: !!python/object:os.system x\n", r"not valid YAML"),
        (b"[" * 5000, r"not valid YAML"),
    ],
)
def test_read_yaml_refuses_a_bad_file_in_one_line_naming_it(tmp_path, content, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(ParamsError, match=message) as info:
        read_yaml(path)
    assert _one_line(info.value).startswith(f"{path}: ")


def test_read_yaml_missing_file_and_empty_file(tmp_path):
    with pytest.raises(ParamsError, match=r"nothere\.yaml: cannot read \(No such file"):
        read_yaml(tmp_path / "nothere.yaml")
    (tmp_path / "e.yaml").write_text("")
    assert read_yaml(tmp_path / "e.yaml", empty={}) == {}
    with pytest.raises(ParamsError, match=r"e\.yaml: expected a mapping, got None$"):
        read_yaml(tmp_path / "e.yaml")


@pytest.mark.parametrize("content", [BINARY, b"timing: [\n", b"- 1\n", b"bogus: 1\n"])
def test_pattern_params_bad_file_is_a_params_error(tmp_path, content):
    path = tmp_path / "p.yaml"
    path.write_bytes(content)
    with pytest.raises(ParamsError) as info:
        load_pattern_params(path)
    assert _one_line(info.value).startswith(f"{path}: ")


@pytest.mark.parametrize("content", [BINARY, b"steps: [\n"])
def test_footstep_table_bad_file_is_a_footstep_error(tmp_path, content):
    path = tmp_path / "f.yaml"
    path.write_bytes(content)
    with pytest.raises(FootstepError) as info:
        load_footstep_table(path)
    assert _one_line(info.value).startswith(f"{path}: ")


def test_the_limits_are_in_pattern_yaml():
    lim = load_pattern_params().limits
    assert lim.max_steps == 2500 and lim.max_duration == 2000.0
    assert lim.min_landmark_distance == 0.15


def test_the_gaze_section_equals_the_head_tracker_parameters():
    from wpg_core.paths import PARAMS_DIR

    node = read_yaml(PARAMS_DIR / "nodes.yaml")["head_tracker"]["ros__parameters"]
    gaze = load_pattern_params().gaze
    assert (gaze.head_height, gaze.angular_speed, gaze.range_margin) == (
        node["head_height"],
        node["angular_speed"],
        node["range_margin"],
    )


# -- the reachable-target rule (hand-computed) ----------------------------------------------------
def test_reachable_landmark_is_the_landmark_itself():
    lm = np.array([1.0, 1.0, 0.5])
    target, warning = reachable_target(lm, np.array([0.0, 0.05, 0.42]), 0.0, YAW, PITCH)
    assert target is lm and warning is None


def test_landmark_straight_behind_at_head_height_aims_at_the_yaw_limit():
    head = np.array([0.0, 0.0, 0.42])
    lm = np.array([-1.0, 0.0, 0.42])  # yaw pi (wrapped to +pi), pitch 0, distance 1
    target, warning = reachable_target(lm, head, 0.0, YAW, PITCH)
    np.testing.assert_allclose(target, head + [math.cos(2.0), math.sin(2.0), 0.0], atol=1e-15)
    assert "outside the head's range" in warning and "yaw 180 deg" in warning
    # facing +90 deg: the landmark is 90 deg to the left... of a heading of -pi/2, it is behind
    # on the right: yaw -pi/2 - ... = clamp to the lower limit, heading added back
    target, _ = reachable_target(np.array([0.0, 1.0, 0.42]), head, -math.pi / 2, YAW, PITCH)
    a = -math.pi / 2 + 2.0  # wrap(pi/2 + pi/2) = pi -> upper limit
    np.testing.assert_allclose(target, head + [math.cos(a), math.sin(a), 0.0], atol=1e-15)


def test_landmark_below_aims_at_the_pitch_limit():
    head = np.array([0.0, 0.0, 0.42])
    lm = np.array([1.0, 0.0, 0.42 - 1.0])  # 45 deg below: pitch +pi/4 > 0.5
    target, warning = reachable_target(lm, head, 0.0, YAW, PITCH)
    d = math.sqrt(2.0)
    np.testing.assert_allclose(
        target, head + d * np.array([math.cos(0.5), 0.0, -math.sin(0.5)]), atol=1e-15
    )
    assert "pitch 45 deg" in warning
    above = np.array([1.0, 0.0, 0.42 + 1.0])  # 45 deg above: pitch -pi/4 < -0.6
    target, _ = reachable_target(above, head, 0.0, YAW, PITCH)
    np.testing.assert_allclose(
        target, head + d * np.array([math.cos(-0.6), 0.0, -math.sin(-0.6)]), atol=1e-15
    )


def test_smoother_turns_from_one_yaw_limit_to_the_other_through_the_front():
    """A landmark behind that crosses from right to left (the robot turns): the aim turns
    through the directions the head can face, never behind it, <= angular_speed T a sample."""
    s = GazeSmoother([-1.0, -0.1, 0.42], 0.01, 1.0, 0.42, YAW, PITCH, 0.0)
    head = np.array([0.0, 0.0, 0.42])
    s.aim = s.reachable_target(head, 0.0).copy()  # at the lower yaw limit (behind, right)
    s.landmark = np.array([-1.0, 0.1, 0.42])  # now behind on the left
    dirs = [s.aim - head]
    for _ in range(500):
        dirs.append(s.next(head[:2], 0.0) - head)
    yaws = [math.atan2(d[1], d[0]) for d in dirs]
    assert min(yaws) >= YAW[0] - 1e-9 and max(yaws) <= YAW[1] + 1e-9
    assert yaws[-1] == pytest.approx(YAW[1])  # arrived at the upper limit
    for u, v in zip(dirs, dirs[1:]):
        ang = math.acos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1, 1))
        assert ang <= s.step + 1e-9
    assert all(abs(d[2]) < 1e-12 for d in dirs)  # at head height all along


# -- the landmark check before any IK --------------------------------------------------------
@pytest.fixture(scope="module")
def forward(nao_model):
    from wpg_core.footsteps import load_footstep_table as load

    return plan_from_table(load(scenario_path("forward")))


@pytest.fixture(scope="module")
def nao_model():
    from wpg_core.model import NaoModel

    return NaoModel()


def _check(landmark, plan, nao):
    p = load_pattern_params()
    return check_landmark(
        landmark,
        plan,
        p.gaze,
        head_ranges(nao, 0.0),
        p.limits.min_landmark_distance,
        p.limits.landmark_pitch_margin,
    )


def test_check_landmark(forward, nao_model):
    assert _check([1.0, 1.0, 0.5], forward, nao_model) is None
    assert "beyond the head's yaw range" in _check([-1.0, 0.0, 0.5], forward, nao_model)
    for lm, what in [
        ([-0.0372, 0.0492, 0.4713], "from the head's path"),
        ([0.3, 0.05, 0.42], "from the head's path"),  # on the path, after a few steps
        ([0.0, 0.0, -5.0], "below the head's horizon"),
        ([1.0, 0.0, 5.0], "above the head's horizon"),
    ]:
        with pytest.raises(LandmarkError, match=what) as info:
            _check(lm, forward, nao_model)
        _one_line(info.value)
    standing = FootstepPlan(initial=initial_stance(), steps=[])
    with pytest.raises(LandmarkError):
        _check([0.0, 0.05, 0.42], standing, nao_model)


# -- the IK's time bounds ---------------------------------------------------------------------
def test_an_ik_past_its_deadline_stops_at_once(nao_model):
    from wpg_core.ik import IKError, IKTargets, PrioritizedIK, crouched_guess

    ik = PrioritizedIK(nao_model)
    q = crouched_guess(nao_model)
    feet = {s: f.se3() for s, f in initial_stance().items()}
    targets = IKTargets(np.array([0.0, 0.05, 0.25]), "right", feet, (0.0, 0.0))
    # past its deadline before the first step: not one Newton step is taken
    with pytest.raises(IKError, match="time limit after 0 steps"):
        ik.solve(q, targets, deadline=time.perf_counter() - 1.0)


def test_start_configuration_fails_in_its_time_limit(nao_model, monkeypatch):
    from wpg_core.ik import IKError, PrioritizedIK
    from wpg_core.pattern import PikStream, start_configuration

    p = load_pattern_params()
    feet = {s: np.array([f.x, f.y, 0.0, f.theta]) for s, f in initial_stance().items()}
    calls = []
    solve = PikStream.solve

    def counted(self, *args, **kwargs):
        calls.append(1)
        return solve(self, *args, **kwargs)

    monkeypatch.setattr(PikStream, "solve", counted)
    with pytest.raises(IKError, match="did not settle") as info:
        start_configuration(
            nao_model, PrioritizedIK(nao_model, p.ik), p, feet, p.landmark, time_limit=0.0
        )
    _one_line(info.value)
    assert len(calls) == 1  # the first standing sample is already past the limit: it stops there


def test_proxsuite_iterations_are_bounded(nao_model):
    from wpg_core.ik import PrioritizedIK

    qp = PrioritizedIK(nao_model).solver._qp(0)
    assert qp.settings.max_iter * (qp.settings.max_iter_in + 1) <= 5000


# -- /cmd_vel clipping, progress ----------------------------------------------------------------
def test_clip_report_says_what_is_clipped():
    from wpg_core.planner import PlannerLimits
    from wpg_core.velocity import Twist, clip_report

    lim = PlannerLimits()
    assert clip_report(Twist(0.05, 0.0, 0.1), lim, 0.7) is None
    msg = clip_report(Twist(10.0, 0.0, -1.0), lim, 0.7)
    assert "vx 10 -> 0.07143 m/s" in msg and "wz -1 -> -0.2143 rad/s" in msg
    assert "vy" not in msg.split(";")[0] and "\n" not in msg


@pytest.mark.parametrize("tty", [False, True])
def test_progress_never_above_100_percent(tty):
    from wpg_ros.recording.progress import ProgressBar

    stream = io.StringIO()
    stream.isatty = lambda: tty  # type: ignore[method-assign]
    bar = ProgressBar(stream)
    for done in (1, 50, 100, 101, 250):
        bar("stage 1", done, 100)
    percents = [float(x) for x in __import__("re").findall(r"([\d.]+)%", stream.getvalue())]
    assert percents and max(percents) <= 100.0
    assert "101/100" not in stream.getvalue() and "250/100" not in stream.getvalue()
