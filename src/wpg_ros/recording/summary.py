"""Summaries of a walk: ``summary.json`` of a recorded suite run, and the text each command prints.

:func:`summary_from_mcap` computes the contract's ``summary.json`` of a ``wpg demo`` run from its
``run.mcap`` (read by :func:`wpg_ros.recording.run_reader.read_run`). :func:`generate_text`,
:func:`simulate_text` and :func:`demo_text` are the short summaries ``wpg generate``,
``wpg simulate`` and ``wpg demo`` print on stdout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wpg_ros.recording.run_reader import RecordedRun, RecordingError, read_run

# --------------------------------------------------------------------------- summary.json


def _measured_figures(run: RecordedRun, result, start: int) -> dict:
    """What the robot (or MuJoCo) measured: FSR ZMP vs ZMP_ref, and whether the base fell."""
    from wpg_core.metrics import error_stats

    out: dict = {}
    n = len(result.times)
    measured = run.topic("/wpg/zmp/measured")
    got = [k for k in range(start, start + n) if k in measured]
    if got:
        err = np.array([measured[k][:2] for k in got]) - result.zmp_ref[[k - start for k in got]]
        out["zmp_measured_error"] = error_stats(err)
        out["zmp_measured_samples"] = len(got)
    base = run.topic("/wpg/base_pose/measured")
    if base:
        from wpg_core.physics.config import load_physics_params

        fall_height = load_physics_params().fall_base_height
        z = np.array([b[2] for b in base.values()])
        out["base_height_min_measured"] = float(z.min())
        out["fell"] = bool(z.min() < fall_height)
    return out


def summary_from_run(run: RecordedRun, plots_dir: Path | None = None, pattern=None) -> dict:
    """The contract's summary.json of a recorded suite run (over the executed plan);
    ``plots_dir``: also the offline figures, drawn from what was recorded; ``pattern``: the
    run's pattern parameters (default params/pattern.yaml). Raises :class:`RecordingError`
    when the plan or a sample of the walk is missing."""
    from wpg_core.config import load_pattern_params
    from wpg_core.metrics import joint_limit_violations, summarize
    from wpg_core.model import NaoModel
    from wpg_core.pattern import StageResult, WalkResult
    from wpg_core.swing import feet_trajectories
    from wpg_core.zmp_reference import build_timeline, phase_kinds, support_sides, zmp_reference

    p = pattern if pattern is not None else load_pattern_params(None)
    nao = NaoModel()
    path, plan, start = run.path, run.plan, run.plan_start
    if plan is None or start is None:
        raise RecordingError(f"{path}: no /wpg/footsteps recorded")
    tl = build_timeline(plan, p.timing, p.sample_time)
    n = tl.n_samples
    ks = range(start, start + n)

    def arr(topic, dim=None):
        d = run.topic(topic)
        missing = [k for k in ks if k not in d]
        if missing:
            raise RecordingError(
                f"{path}: {topic} misses {len(missing)} samples of the walk (first {missing[0]})"
            )
        a = np.array([d[k] for k in ks])
        return a[:, :dim] if dim else a

    # the stage-2 motion: the feed-forward where a stabilizer corrected /joint_commands
    final = "/wpg/joint_commands/feedforward"
    q = np.hstack([arr("/wpg/base_pose"), arr(final if run.topic(final) else "/joint_commands")])
    ones = np.ones(n, dtype=bool)
    s1, s2 = (
        StageResult(
            com=arr(com),
            q=q,
            zmp_real=arr(zmp, 2),
            iterations=np.zeros(n, int),
            converged=ones,
            compute_time=0.0,
        )  # fmt: skip
        for com, zmp in (
            ("/wpg/com/reference", "/wpg/zmp/real_stage1"),
            ("/wpg/com/corrected", "/wpg/zmp/real"),
        )
    )
    feet = feet_trajectories(tl, p.swing.elevation_ratio * p.com_height, p.swing.profile)
    result = WalkResult(
        timeline=tl,
        landmark=run.landmark if run.landmark is not None else np.asarray(p.landmark),
        times=tl.times(),
        zmp_ref=zmp_reference(tl),
        zmp_pc=arr("/wpg/zmp/preview", 2),
        feet=feet,
        support=support_sides(tl),
        phase=phase_kinds(tl),
        stages=[s1, s2],
    )
    summary = summarize(result, nao)
    summary.update(_measured_figures(run, result, start))
    if plots_dir is not None:
        from wpg_ros.recording.plots import write_all

        write_all(result, nao, Path(plots_dir), "wpg demo", list(run.obstacles))
    for key in ("ik_converged_fraction", "ik_iterations_mean", "compute_time_per_sample_ms"):
        summary.pop(key, None)
    all_cmd = np.array(list(run.topic("/joint_commands").values()))
    summary["joint_limit_violations"] = (
        int(joint_limit_violations(nao, np.hstack([np.zeros((len(all_cmd), 7)), all_cmd])))
        if len(all_cmd)
        else 0
    )
    summary["plan_start_sample"] = int(start)
    summary["joint_commands"] = len(all_cmd)
    return summary


def summary_from_mcap(path, plots_dir: Path | None = None, pattern=None) -> dict:
    """:func:`summary_from_run` of the recording at ``path``."""
    return summary_from_run(read_run(path), plots_dir, pattern)


# --------------------------------------------------------------------------- printed text


def _mm(e: dict) -> str:
    return f"rms {1e3 * e['rms']:.2f} mm, max {1e3 * e['max']:.2f} mm"


def _walk_figures(s: dict) -> str:
    return (
        f"  support margin min {1e3 * s['support_margin_min']:.1f} mm, gaze error max "
        f"{s['gaze_error_max_deg']:.2f} deg, foot placement max "
        f"{1e3 * s['foot_placement_error_max']:.2f} mm, joint-limit violations "
        f"{s['joint_limit_violations']}"
    )


def generate_text(title: str, s: dict, out: Path) -> str:
    """What ``wpg generate`` prints: the walk's figures of ``summary.json`` ``s``."""
    e1, e2 = s["zmp_error_stage1"], s["zmp_error_stage2"]
    lines = [
        f"{title}: {s['samples']} samples at {s['sample_time']} s, "
        f"computed in {s['compute_time_s']:.2f} s",
        f"  ZMP error stage 1: {_mm(e1)}",
    ]
    if e2 is not None:
        lines.append(
            f"  ZMP error stage 2: {_mm(e2)}  ({e1['max'] / max(e2['max'], 1e-12):.1f}x lower max)"
        )
    lines += [_walk_figures(s), f"  wrote {out}/run.mcap, summary.json, plots/"]
    return "\n".join(lines)


def simulate_text(title: str, s: dict, out: Path) -> str:
    """What ``wpg simulate`` prints: the figures of ``sim.json``'s ``summary`` ``s``."""
    f = s["final_pose_error"]
    e = s["zmp_error_vs_reference"]
    fell = f"FELL at {s['fell_time']:.2f} s" if s["fell"] else "did not fall"
    lines = [
        f"{title}: {fell}; "
        f"final pose error {100 * f['mid_stance_position']:.1f} cm, "
        f"{f['mid_stance_yaw_deg']:.1f} deg (mid-stance frame)"
    ]
    if e is not None:
        lines.append(
            f"  measured ZMP (FSR) vs reference: rms {1e3 * e['rms']:.1f} mm, "
            f"max {1e3 * e['max']:.1f} mm; support margin min "
            f"{1e3 * (s['support_margin_min'] or float('nan')):.1f} mm; single support "
            f"inside {s['single_support_inside_pct']:.0f} %"
        )
    lines.append(f"  wrote {out}/sim.json, plots/zmp_x.png, zmp_y.png, walk.png ({s['pictures']})")
    return "\n".join(lines)


def demo_text(s: dict, out: Path) -> str:
    """What ``wpg demo`` prints: the figures of ``summary.json`` ``s``."""
    e1, e2 = s["zmp_error_stage1"], s["zmp_error_stage2"]
    lines = [
        f"wpg demo: walked {s['samples']} samples at {s['sample_time']} s in "
        f"{s['compute_time_s']:.1f} s wall",
        f"  ZMP error stage 1: {_mm(e1)}; stage 2: {_mm(e2)}",
        _walk_figures(s),
    ]
    if "zmp_measured_error" in s:
        m = s["zmp_measured_error"]
        lines.append(
            f"  measured (FSR) ZMP vs ZMP_ref: rms {1e3 * m['rms']:.1f} mm, "
            f"max {1e3 * m['max']:.1f} mm; fell: {s.get('fell')}"
        )
    lines.append(f"  wrote {out}/run.mcap, {out}/summary.json, {out}/plots/")
    return "\n".join(lines)
