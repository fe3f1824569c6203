"""Whether a PIK result may be sent to the robot: finite, within the joint limits, and converged
or at least within the accuracy targets (a near miss is used)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..joints import JOINT_NAMES


@dataclass(frozen=True)
class Accuracy:
    """Largest task errors of a usable non-converged result: position (m), orientation (rad),
    gaze (rad)."""

    position: float
    orientation: float
    gaze: float

    def admits(self, errors: dict[str, float]) -> bool:
        """Every task error (but the posture's) within its target."""
        for task, err in errors.items():
            if task == "posture":
                continue
            limit = (
                self.gaze
                if task == "gaze"
                else self.orientation
                if task.endswith("orientation")
                else self.position
            )
            if not err <= limit:
                return False
        return True


def solution_fault(nao, result, accuracy: Accuracy) -> str | None:
    """Why ``result`` (an ``IKResult``) must not be used, or None if it may."""
    if not np.all(np.isfinite(result.q)):
        return "IK gave a non-finite configuration"
    inside = nao.within_limits(result.q[7:])
    if not np.all(inside):
        bad = [JOINT_NAMES[i] for i in np.flatnonzero(~inside)]
        return f"IK solution outside the limits of {', '.join(bad)}"
    if not result.converged and not accuracy.admits(result.errors):
        errs = ", ".join(f"{k} {v:.2g}" for k, v in result.errors.items())
        return f"IK did not converge in {result.iterations} iterations ({errs})"
    return None
