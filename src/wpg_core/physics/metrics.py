"""Figures of merit of a walk played in physics (``sim.json`` of ``wpg simulate``).

- ``fell`` (also at the top of ``sim.json``): base below ``fall.base_height`` or torso tilt
  above ``fall.tilt_deg`` (physics.yaml).
- ``final_error_m``, ``final_error_deg`` (also at the top of ``sim.json``): the measured
  mid-stance pose at the end (after the hold) against the plan's goal, the mid-stance pose of
  the plan's last sample: distance (m) and |yaw difference| (deg).
- ``final_pose_error``: where the robot stands after the walk and the final hold vs the plan's
  end: the mid-stance frame (contract: midway between the soles, mean yaw) and ``base``.
- ``zmp_error_vs_reference`` / ``_vs_preview`` / ``_vs_plan``: |FSR ZMP − ZMP_ref|,
  |FSR ZMP − ZMP_pc|, |FSR ZMP − the plan's multibody ZMP| over the planned samples with load.
- ``support_margin_min``: smallest signed distance (m, positive inside) from the FSR ZMP to the
  edge of the true support polygon (hull of the loaded soles at their simulated poses);
  ``contact_cop_margin_min`` the same for the true centre of pressure of the contact forces
  (the FSR ZMP cannot leave the sensors' quadrilateral, the true one reaches the sole's edge).
- ``single_support_inside_pct``: % of the planned single-support samples whose FSR ZMP is
  strictly inside the support polygon (``contact_cop_inside_pct``: the true centre of pressure
  at least 1 mm inside, i.e. the foot is not tipping over an edge).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wpg_core.footsteps import wrap_angle
from wpg_core.joints import SOLE_FRAME
from wpg_core.metrics import error_stats


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


def mid_stance(nao, q: np.ndarray) -> np.ndarray:
    """(x, y, yaw) of the mid-stance frame of configuration q."""
    data = nao.model.createData()
    pin.framesForwardKinematics(nao.model, data, q)
    poses = [data.oMf[nao.frame_id[f]] for f in SOLE_FRAME.values()]
    mid = 0.5 * (poses[0].translation + poses[1].translation)
    yaw = np.arctan2(
        sum(np.sin(_yaw(p.rotation)) for p in poses), sum(np.cos(_yaw(p.rotation)) for p in poses)
    )
    return np.array([mid[0], mid[1], yaw])


def pose_error(nao, q_sim: np.ndarray, q_plan: np.ndarray) -> dict:
    """Mid-stance and base errors (m, deg) between two configurations."""
    a, b = mid_stance(nao, q_sim), mid_stance(nao, q_plan)
    Ra = pin.Quaternion(q_sim[6], *q_sim[3:6]).toRotationMatrix()
    Rb = pin.Quaternion(q_plan[6], *q_plan[3:6]).toRotationMatrix()
    return {
        "mid_stance_position": float(np.linalg.norm(a[:2] - b[:2])),
        "mid_stance_yaw_deg": float(np.degrees(abs(wrap_angle(a[2] - b[2])))),
        "base_position": float(np.linalg.norm(q_sim[:3] - q_plan[:3])),
        "base_yaw_deg": float(np.degrees(abs(wrap_angle(_yaw(Ra) - _yaw(Rb))))),
        "base_rotation_deg": float(np.degrees(np.linalg.norm(pin.log3(Ra.T @ Rb)))),
    }


def _stats(err: np.ndarray) -> dict | None:
    ok = np.all(np.isfinite(err), axis=1)
    return error_stats(err[ok]) if ok.any() else None


def sim_summary(result, run, nao) -> dict:
    """The ``sim.json`` figures of a :class:`~wpg_core.physics.sim.SimRun` of ``result``."""
    n = run.n_plan
    zm = run.zmp_measured[:n]
    single = np.asarray(result.phase[:n]) == "single"
    margin = run.margin_measured[:n]
    margin_c = run.margin_contact[:n]
    final = pose_error(nao, run.q[-1], result.final.q[-1])
    inside = margin[single]
    inside_c = margin_c[single]
    return {
        "fell": bool(run.fell),
        "fell_time": run.fell_time,
        "final_error_m": final["mid_stance_position"],
        "final_error_deg": final["mid_stance_yaw_deg"],
        "samples": int(len(run.times)),
        "planned_samples": int(len(result.times)),
        "simulated_planned_samples": int(n),
        "final_pose_error": final,
        "zmp_error_vs_reference": _stats(zm - result.zmp_ref[:n]),
        "zmp_error_vs_preview": _stats(zm - result.zmp_pc[:n]),
        "zmp_error_vs_plan": _stats(zm - result.final.zmp_real[:n]),
        "contact_cop_error_vs_reference": _stats(run.zmp_contact[:n] - result.zmp_ref[:n]),
        "support_margin_min": float(np.nanmin(margin)) if np.isfinite(margin).any() else None,
        "contact_cop_margin_min": (
            float(np.nanmin(margin_c)) if np.isfinite(margin_c).any() else None
        ),
        "single_support_inside_pct": (
            float(100.0 * np.mean(np.nan_to_num(inside, nan=-1) > 0)) if single.any() else None
        ),
        "contact_cop_inside_pct": (
            float(100.0 * np.mean(np.nan_to_num(inside_c, nan=-1) > 1e-3)) if single.any() else None
        ),
        "base_height_min": float(run.base_height.min()),
        "tilt_max_deg": float(np.degrees(run.tilt.max())),
        "joint_tracking_error_max_deg": float(np.degrees(run.joint_error[:n].max())),
        "plan_zmp_error_vs_reference": error_stats(result.final.zmp_real - result.zmp_ref),
    }


#: the keys of ``sim.json``'s top level besides ``summary`` and ``series`` (the contract's)
TOP_LEVEL_KEYS = ("fell", "final_error_m", "final_error_deg")


def sim_document(summary: dict, series: dict) -> dict:
    """``sim.json``: the contract's keys at the top, then ``summary`` and ``series``."""
    doc = {key: summary[key] for key in TOP_LEVEL_KEYS}
    doc.update(
        {
            "closed_loop": summary.get("closed_loop", False),
            "summary": summary,
            "series": series,
        }
    )
    return doc


def stabilizer_summary(run) -> dict | None:
    """Figures of the stabilizer of a closed-loop run (None in open loop)."""
    status = run.extras.get("stab_status")
    if status is None:
        return None
    n = run.n_plan
    xi, xi_ref = run.extras["stab_dcm"][:n], run.extras["stab_dcm_ref"][:n]
    zc, zm = run.extras["stab_zmp_cmd"][:n], run.extras["stab_zmp_meas"][:n]
    ankle = run.extras["stab_ankle"]
    return {
        "fallback_ticks": int(np.sum(status == "fallback")),
        "clamped_ticks": int(np.sum(run.extras["stab_clamped"])),
        "dcm_error": _stats(xi - xi_ref),
        "zmp_error_vs_command": _stats(zm - zc),
        "ankle_correction_max_deg": (float(np.degrees(np.abs(ankle).max())) if len(ankle) else 0.0),
    }
