"""wpg_core.leg_offsets: the 5 lower leg joints' δq for a sole displacement in the base frame,
checked by pinocchio forward kinematics (the sole moves by δp to first order, its roll and pitch
kept, the other leg and the hip yaw-pitch untouched)."""

import numpy as np
import pinocchio as pin
import pytest

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import initial_stance
from wpg_core.ik import initial_configuration
from wpg_core.leg_offsets import LEG_JOINTS, LegOffsets


@pytest.fixture(scope="module")
def walking_joints(nao):
    """The still stance at the walks' CoM height (knees bent ~1 rad)."""
    feet = {s: f.se3() for s, f in initial_stance().items()}
    return initial_configuration(nao, load_pattern_params().com_height, feet)[7:]


def _sole(nao, joints, frame):
    q = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], joints])
    data = nao.model.createData()
    pin.framesForwardKinematics(nao.model, data, q)
    return data.oMf[nao.frame_id[frame]].copy()


@pytest.mark.parametrize("side, frame", [("right", "r_sole"), ("left", "l_sole")])
def test_the_sole_moves_by_the_displacement_to_first_order(nao, walking_joints, rng, side, frame):
    joints = walking_joints
    legs = LegOffsets(nao)
    other = "l_sole" if frame == "r_sole" else "r_sole"
    for _ in range(3):
        u = rng.uniform(-1.0, 1.0, 3)
        errors = []
        for h in (2e-3, 1e-3, 5e-4):  # a first-order solve: the error falls as h^2
            dp = h * u
            dq = legs.offsets(joints, {side: dp})
            before, after = _sole(nao, joints, frame), _sole(nao, joints + dq, frame)
            errors.append(np.linalg.norm(after.translation - before.translation - dp))
            rel = pin.rpy.matrixToRpy(before.rotation.T @ after.rotation)
            assert np.abs(rel[:2]).max() < 20.0 * h * h  # roll and pitch kept to second order
            np.testing.assert_array_equal(  # the other leg does not move
                _sole(nao, joints + dq, other).translation, _sole(nao, joints, other).translation
            )
            names = {f"{side[0].upper()}{j}" for j in LEG_JOINTS}
            assert {nao.joint_names[i] for i in np.flatnonzero(dq)} <= names
        assert errors[0] < 0.05 * 2e-3  # < 5 % of the displacement at 2 mm
        for big, small in zip(errors, errors[1:]):
            assert 3.0 < big / small < 5.0  # ~4: quadratic


def test_the_displacement_is_linear_in_dp(nao, walking_joints):
    legs = LegOffsets(nao)
    a = legs.offsets(walking_joints, {"left": np.array([0.0, 0.0, 1e-3])})
    b = legs.offsets(walking_joints, {"left": np.array([0.0, 0.0, 2e-3])})
    np.testing.assert_allclose(b, 2.0 * a, rtol=1e-12, atol=1e-15)
