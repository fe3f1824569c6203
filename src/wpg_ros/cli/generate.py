"""``wpg generate``: the whole pattern generator offline -> run.mcap, summary.json, plots/.

Every input is checked before any file is written; the outputs are written into a temporary
directory beside ``--out`` and moved into place only when complete, so a failed run leaves no
half-written file.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

from wpg_core.config import ParamsError, load_pattern_params
from wpg_core.footsteps import (
    SCENARIOS,
    FootstepError,
    apply_overrides,
    load_footstep_table,
    scenario_path,
)
from wpg_core.metrics import summarize
from wpg_core.model import NaoModel
from wpg_core.pattern import PatternGenerator, WalkResult


class GenerateError(ValueError):
    """Bad input to ``wpg generate`` (one line)."""


def prepare(
    scenario: str | None,
    footsteps: str | None,
    params_file: str | None,
    landmark,
    solver: str | None,
):
    """Load and check everything; returns (generator, table, landmark, title)."""
    if (scenario is None) == (footsteps is None):
        raise GenerateError("give exactly one of --scenario or --footsteps")
    if scenario is not None and scenario not in SCENARIOS:
        raise GenerateError(f"--scenario {scenario!r}: choose one of {', '.join(SCENARIOS)}")
    path = Path(footsteps) if footsteps is not None else scenario_path(scenario)
    if not path.is_file():
        raise GenerateError(f"--footsteps {path}: no such file")
    try:
        params = load_pattern_params(params_file)
    except (OSError, ParamsError) as exc:
        raise GenerateError(f"--params {params_file}: {exc}") from None
    try:
        table = load_footstep_table(path)
    except FootstepError as exc:
        raise GenerateError(f"{path.name}: {exc}") from None
    try:
        params = apply_overrides(params, table)
    except ParamsError as exc:
        raise GenerateError(f"{path.name}: {exc}") from None
    if landmark is not None:
        landmark = np.asarray(landmark, dtype=float)
        if landmark.shape != (3,) or not np.all(np.isfinite(landmark)):
            raise GenerateError(f"--landmark {list(landmark)}: expected three finite numbers")
    elif table.landmark is not None:
        landmark = np.asarray(table.landmark, dtype=float)
    else:
        landmark = np.asarray(params.landmark, dtype=float)
    if solver is not None and solver not in ("qp", "nullspace"):
        raise GenerateError(f"--solver {solver!r}: choose qp or nullspace")
    nao = NaoModel()
    generator = PatternGenerator(nao, params, solver=solver)
    try:
        generator.plan(table)  # refuse bad tables before any work or file
    except FootstepError as exc:
        raise GenerateError(f"{path.name}: {exc}") from None
    return generator, table, landmark, scenario or path.stem


def write_outputs(result: WalkResult, nao: NaoModel, out: Path, title: str) -> dict:
    """run.mcap, summary.json and plots/ into ``out`` (atomically per file)."""
    from wpg_ros.recording.plots import write_all
    from wpg_ros.recording.walk_recording import write_walk_mcap

    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(result, nao)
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
    result = generator.generate(
        table, landmark=landmark, stages=args.stages, progress=ProgressBar()
    )
    summary = write_outputs(result, generator.nao, out, title)
    print(generate_text(title, summary, out))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("generate", help="run the two-stage pattern generator offline")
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
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=run)
