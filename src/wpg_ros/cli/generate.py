"""``wpg generate``: the whole pattern generator offline -> run.mcap, summary.json, plots/.

Every input is checked before any file is written; the outputs are written into a temporary
directory beside ``--out`` and moved into place only when complete, so a failed run leaves no
half-written file.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
import yaml

from wpg_core.config import ParamsError, load_pattern_params, read_yaml
from wpg_core.footsteps import (
    SCENARIOS,
    FootstepError,
    apply_overrides,
    load_footstep_table,
    scenario_path,
)
from wpg_core.gaze_tracking import LandmarkError, check_landmark, head_ranges
from wpg_core.ik import IKError
from wpg_core.metrics import summarize
from wpg_core.model import NaoModel
from wpg_core.pattern import PatternGenerator, WalkResult
from wpg_core.zmp_reference import build_timeline


class GenerateError(ValueError):
    """Bad input to ``wpg generate`` (one line)."""


def file_error(path, exc: BaseException) -> str:
    """One line ``path: reason`` for a file a loader could not read or parse (for loaders that
    do not read through :func:`wpg_core.config.read_yaml` yet: it says why)."""
    try:
        read_yaml(path, mapping=False)
    except ParamsError as err:
        return str(err)
    return f"{path}: {type(exc).__name__}: {(str(exc).splitlines() or [''])[0]}"


#: what a loader that does not read through read_yaml lets out on a bad file
FILE_ERRORS = (OSError, UnicodeDecodeError, yaml.YAMLError, RecursionError)


def check_walk_limits(n_steps: int, duration: float | None, params, what: str) -> None:
    """GenerateError if a walk has more steps or lasts longer than ``params.limits`` allows
    (params/pattern.yaml ``limits``; docs/interfaces.md, CLI)."""
    lim = params.limits
    if n_steps > lim.max_steps:
        raise GenerateError(
            f"{what}: {n_steps} steps, more than the limit of {lim.max_steps} "
            f"(params/pattern.yaml limits.max_steps)"
        )
    if duration is not None and duration > lim.max_duration:
        raise GenerateError(
            f"{what}: the walk lasts {duration:.0f} s, longer than the limit of "
            f"{lim.max_duration:g} s (params/pattern.yaml limits.max_duration)"
        )


def check_landmark_along(landmark, plan, params, nao) -> str | None:
    """:func:`wpg_core.gaze_tracking.check_landmark` with the pattern's limits: GenerateError
    for a landmark the head cannot aim at, the warning (or None) for one behind the robot."""
    try:
        return check_landmark(
            landmark,
            plan,
            params.gaze,
            head_ranges(nao, 0.0),
            params.limits.min_landmark_distance,
            params.limits.landmark_pitch_margin,
        )
    except LandmarkError as exc:
        raise GenerateError(f"--landmark: {exc}") from None


def prepare(
    scenario: str | None,
    footsteps: str | None,
    params_file: str | None,
    landmark,
    solver: str | None,
):
    """Load and check everything; returns (generator, table, landmark, title). A landmark
    the head can face from some stances only is accepted (``warning_of(landmark)`` says so)."""
    if (scenario is None) == (footsteps is None):
        raise GenerateError("give exactly one of --scenario or --footsteps")
    if scenario is not None and scenario not in SCENARIOS:
        raise GenerateError(f"--scenario {scenario!r}: choose one of {', '.join(SCENARIOS)}")
    path = Path(footsteps) if footsteps is not None else scenario_path(scenario)
    if not path.is_file():
        raise GenerateError(f"--footsteps {path}: no such file")
    try:
        params = load_pattern_params(params_file)
    except ParamsError as exc:  # names the file
        raise GenerateError(str(exc)) from None
    try:
        table = load_footstep_table(path)
    except FootstepError as exc:  # names the file
        raise GenerateError(str(exc)) from None
    try:
        params = apply_overrides(params, table)
    except ParamsError as exc:
        raise GenerateError(f"{path}: {exc}") from None
    check_walk_limits(len(table.steps), None, params, str(path))
    if landmark is not None:
        landmark = np.asarray(landmark, dtype=float)
        if landmark.shape != (3,) or not np.all(np.isfinite(landmark)):
            raise GenerateError(
                f"--landmark {np.ravel(landmark).tolist()}: expected three finite numbers"
            )
    elif table.landmark is not None:
        landmark = np.asarray(table.landmark, dtype=float)
    else:
        landmark = np.asarray(params.landmark, dtype=float)
    if solver is not None and solver not in ("qp", "nullspace"):
        raise GenerateError(f"--solver {solver!r}: choose qp or nullspace")
    nao = NaoModel()
    generator = PatternGenerator(nao, params, solver=solver)
    try:
        plan = generator.plan(table)  # refuse bad tables before any work or file
    except FootstepError as exc:
        raise GenerateError(f"{path}: {exc}") from None
    timeline = build_timeline(plan, params.timing, params.sample_time)
    check_walk_limits(len(table.steps), timeline.duration, params, str(path))
    generator.landmark_warning = check_landmark_along(landmark, plan, params, nao)
    return generator, table, landmark, scenario or path.stem


def walk(generator: PatternGenerator, table, landmark, stages: int, progress) -> WalkResult:
    """``generator.generate`` with the IK's failure as a GenerateError (one line)."""
    try:
        return generator.generate(table, landmark=landmark, stages=stages, progress=progress)
    except IKError as exc:
        raise GenerateError(f"the pattern generator failed: {exc}") from None


def gaze_warning(generator: PatternGenerator, result: WalkResult) -> str | None:
    """The one warning of a walk whose landmark the head cannot face from every stance."""
    return generator.landmark_warning or result.gaze_warning


def write_outputs(
    result: WalkResult, nao: NaoModel, out: Path, title: str, warning: str | None = None
) -> dict:
    """run.mcap, summary.json and plots/ into ``out`` (atomically per file); ``warning``: the
    gaze warning, in summary.json as ``gaze_warning``."""
    from wpg_ros.recording.plots import write_all
    from wpg_ros.recording.walk_recording import write_walk_mcap

    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(result, nao)
    if warning is not None:
        summary["gaze_warning"] = warning
    with tempfile.TemporaryDirectory(dir=out, prefix=".partial-") as tmp:
        tmp = Path(tmp)
        write_walk_mcap(result, nao, tmp / "run.mcap")
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        write_all(result, nao, tmp / "plots", title)
        (out / "plots").mkdir(exist_ok=True)
        for png in (tmp / "plots").iterdir():
            png.replace(out / "plots" / png.name)
        (tmp / "run.mcap").replace(out / "run.mcap")
        (tmp / "summary.json").replace(out / "summary.json")
    return summary


def run(args) -> int:
    import sys

    from wpg_ros.cli.errors import CliError
    from wpg_ros.recording.progress import ProgressBar
    from wpg_ros.recording.summary import generate_text

    try:
        generator, table, landmark, title = prepare(
            args.scenario, args.footsteps, args.params, args.landmark, args.solver
        )
    except GenerateError as exc:
        raise CliError(str(exc)) from None
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {out}: exists and is not a directory")
    warning = generator.landmark_warning
    if warning:
        print(f"wpg: warning: {warning}", file=sys.stderr, flush=True)
    try:
        result = walk(generator, table, landmark, args.stages, ProgressBar())
    except GenerateError as exc:
        raise CliError(str(exc)) from None
    if result.gaze_warning and not warning:  # (the smoother's, between the stances)
        warning = result.gaze_warning
        print(f"wpg: warning: {warning}", file=sys.stderr, flush=True)
    summary = write_outputs(result, generator.nao, out, title, warning)
    print(generate_text(title, summary, out))
    if args.video:
        from wpg_ros.recording.video import walk_view, write_walk_video

        view = walk_view(result, generator.nao, title=title)
        used = write_walk_video(view, out / "walk.mp4", progress=ProgressBar(), nao=generator.nao)
        print(f"  wrote {out}/walk.mp4 ({used})")
    return 0


def add_walk_arguments(p) -> argparse._MutuallyExclusiveGroup:
    """The options that choose and shape the offline walk (``generate`` and ``simulate``);
    returns the group of its sources (``--scenario`` | ``--footsteps``)."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenario", help=f"one of the seed's ch. 4 walks: {', '.join(SCENARIOS)}")
    src.add_argument("--footsteps", help="a footstep table file (YAML, see docs/interfaces.md)")
    p.add_argument(
        "--landmark",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="world point the head keeps aiming at (default: the file's, or params)",
    )
    p.add_argument("--params", help="pattern parameters YAML (default params/pattern.yaml)")
    p.add_argument("--solver", choices=("nullspace", "qp"), help="PIK solver (default params)")
    p.add_argument(
        "--stages",
        type=int,
        choices=(1, 2),
        default=2,
        help="1: preview + PIK only; 2: with the ZMP correction stage (default)",
    )
    return src


def add_parser(sub) -> None:
    p = sub.add_parser("generate", help="run the two-stage pattern generator offline")
    add_walk_arguments(p)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--video",
        action="store_true",
        help="also write OUT/walk.mp4: the walk with its footsteps, ZMP and gaze ray (MuJoCo "
        "offscreen where OpenGL works, else a stick figure)",
    )
    p.set_defaults(func=run)
