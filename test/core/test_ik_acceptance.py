"""wpg_core.ik.acceptance: which PIK results may reach the robot (hand-made cases)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from wpg_core.ik.acceptance import Accuracy, solution_fault
from wpg_core.joints import JOINT_NAMES
from wpg_core.model import NaoModel

NAO = NaoModel()
ACC = Accuracy(position=1e-3, orientation=0.0087, gaze=0.0175)


def result(joints=None, converged=True, errors=None):
    q = np.zeros(29)
    q[6] = 1.0  # identity base quaternion
    q[7:] = np.clip(0.0, NAO.lower, NAO.upper) if joints is None else joints
    return SimpleNamespace(q=q, converged=converged, iterations=3, errors=errors or {})


def test_a_converged_result_within_limits_is_used():
    assert solution_fault(NAO, result(), ACC) is None


def test_non_finite_and_out_of_limit_results_are_refused():
    joints = np.clip(0.0, NAO.lower, NAO.upper)
    joints[0] = np.nan
    assert "non-finite" in solution_fault(NAO, result(joints), ACC)
    joints = np.clip(0.0, NAO.lower, NAO.upper)
    k = JOINT_NAMES.index("RKneePitch")
    joints[k] = NAO.upper[k] + 0.1
    assert solution_fault(NAO, result(joints), ACC).endswith("limits of RKneePitch")


@pytest.mark.parametrize(
    "errors, usable",
    [
        ({"com": 0.9e-3, "r_sole orientation": 0.008, "gaze": 0.017, "posture": 9.0}, True),
        ({"com": 1.1e-3}, False),  # 1.1 mm > 1 mm
        ({"l_sole orientation": 0.0088}, False),  # > 0.5 deg
        ({"gaze": 0.018}, False),  # > 1 deg
        ({"com": float("nan")}, False),  # NaN is not within anything
    ],
)
def test_a_near_miss_is_used_within_the_accuracy_targets(errors, usable):
    fault = solution_fault(NAO, result(converged=False, errors=errors), ACC)
    assert (fault is None) == usable
    if not usable:
        assert fault.startswith("IK did not converge in 3 iterations")
