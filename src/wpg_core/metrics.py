"""Figures of merit of a walk: the keys of ``summary.json`` (docs/interfaces.md).

- ZMP error of stage N: |ZMP_realN − ZMP_pc| over the run (rms, max).
- Support margin: signed distance (positive inside) from the final multibody ZMP to the edge of
  the support polygon of the sample (Appendix C: the convex hull of the soles in contact).
- Gaze error: angle between the head frame's x axis and the direction to the landmark.
- Foot placement error: distance between a planned footstep and its sole frame while it supports.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .gaze import gaze_error
from .model import NaoModel
from .zmp_reference import signed_distance_to_polygon, support_polygon


def error_stats(error: np.ndarray) -> dict[str, float]:
    """rms and max of the norms of (K, 2) errors."""
    norm = np.linalg.norm(error, axis=1)
    return {"rms": float(np.sqrt(np.mean(norm**2))), "max": float(norm.max())}


def joint_limit_violations(nao: NaoModel, q: np.ndarray, tol: float = 1e-9) -> int:
    """Number of (sample, joint) pairs outside [lower, upper]."""
    joints = q[:, 7:]
    return int(np.sum((joints < nao.lower - tol) | (joints > nao.upper + tol)))


def joint_velocity_violations(
    nao: NaoModel, q: np.ndarray, sample_time: float, tol: float = 1e-9
) -> int:
    """Number of (sample, joint) pairs whose finite-difference rate exceeds the limit."""
    rate = np.abs(np.diff(q[:, 7:], axis=0)) / sample_time
    return int(np.sum(rate > nao.velocity_limit + tol))


def frame_trajectories(nao: NaoModel, q: np.ndarray, frames: tuple[str, ...]):
    """World poses (K,) of the named frames along a joint trajectory."""
    model = nao.model
    data = model.createData()
    ids = [nao.frame_id[f] for f in frames]
    out: dict[str, list[pin.SE3]] = {f: [] for f in frames}
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        for f, i in zip(frames, ids):
            out[f].append(pin.SE3(data.oMf[i]))
    return out


def summarize(result, nao: NaoModel) -> dict:
    """The contract's summary.json of a :class:`wpg_core.pattern.WalkResult`."""
    final = result.final
    times = result.times
    n = len(times)
    poses = frame_trajectories(nao, final.q, ("r_sole", "l_sole", "head"))
    margin = np.array(
        [
            signed_distance_to_polygon(final.zmp_real[k], support_polygon(result.timeline, k, nao))
            for k in range(n)
        ]
    )
    gaze = np.array(
        [
            gaze_error(poses["head"][k].rotation, poses["head"][k].translation, result.landmark)
            for k in range(n)
        ]
    )
    placement = 0.0
    for k in range(n):
        seg_support = result.support[k]
        if result.phase[k] != "single":
            continue
        planned = result.feet[seg_support][k, :3]
        frame = "r_sole" if seg_support == "right" else "l_sole"
        placement = max(placement, float(np.linalg.norm(poses[frame][k].translation - planned)))
    summary = {
        "samples": int(n),
        "sample_time": float(result.timeline.sample_time),
        "compute_time_s": float(result.compute_time),
        "zmp_error_stage1": error_stats(result.stages[0].zmp_real - result.zmp_pc),
        "zmp_error_stage2": (
            error_stats(result.stages[1].zmp_real - result.zmp_pc)
            if len(result.stages) > 1
            else None
        ),
        "support_margin_min": float(margin.min()),
        "joint_limit_violations": joint_limit_violations(nao, final.q),
        "joint_velocity_violations": joint_velocity_violations(
            nao, final.q, result.timeline.sample_time
        ),
        "gaze_error_max_deg": float(np.rad2deg(gaze.max())),
        "foot_placement_error_max": placement,
        "ik_converged_fraction": float(np.mean(final.converged)),
        "ik_iterations_mean": float(np.mean(final.iterations)),
        # per PIK sample solved (a stage also solves its run-up and run-out samples, see
        # wpg_core.pattern.generate), the multibody ZMP of the stage included
        "compute_time_per_sample_ms": {
            f"stage{i + 1}": 1e3 * s.compute_time / (s.solved or len(s.q))
            for i, s in enumerate(result.stages)
        },
    }
    return summary
