"""Head orientation towards a landmark (sec. 3.4.2, eq. 3.20 corrected)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wpg_core.gaze import gaze_angles, gaze_error, rotation_zyx


def _zyx(yaw, pitch, roll=0.0):
    """R = Rz(ψ) Ry(θ) Rx(φ): scipy's intrinsic 'ZYX' (independent of the module)."""
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


@pytest.mark.parametrize(
    "landmark, yaw, pitch",
    [
        ((1, 0, 0), 0.0, 0.0),  # straight ahead
        ((0, 1, 0), math.pi / 2, 0.0),  # to the left
        ((0, -2, 0), -math.pi / 2, 0.0),  # to the right
        ((1, 0, 1), 0.0, -math.pi / 4),  # up at 45 deg: θ < 0 looks up
        ((1, 0, -1), 0.0, math.pi / 4),  # down at 45 deg
        ((0, 0, 1), 0.0, -math.pi / 2),  # straight up
        ((-1, 0, 0), math.pi, 0.0),  # behind (arctan alone gives 0)
        ((-1, 1, 0), 3 * math.pi / 4, 0.0),  # behind on the left (arctan: -45 deg)
        ((1, 2, 1), math.atan2(2, 1), -math.atan2(1, math.sqrt(5))),  # |d_y| > |d_x|: the seed's
    ],
)  # √(dx² − dy²) is not real
def test_hand_cases(landmark, yaw, pitch):
    psi, theta = gaze_angles(np.zeros(3), np.array(landmark, dtype=float))
    assert psi == pytest.approx(yaw, abs=1e-15)
    assert theta == pytest.approx(pitch, abs=1e-15)


def test_relative_to_head_and_vectorised():
    head = np.array([[0.1, 0.05, 0.45], [0.2, 0.05, 0.45], [1.0, 0.0, 0.5]])
    landmark = np.array([1.0, 1.0, 0.5])
    yaw, pitch = gaze_angles(head, landmark)
    assert yaw.shape == pitch.shape == (3,)
    d0 = landmark - head[0]
    assert yaw[0] == pytest.approx(math.atan2(0.95, 0.9))
    assert pitch[0] == pytest.approx(-math.atan2(0.05, math.hypot(0.9, 0.95)))
    assert yaw[2] == pytest.approx(math.pi / 2) and pitch[2] == pytest.approx(0.0)
    # the x axis of Rz(ψ)Ry(θ) points at the landmark
    x = _zyx(yaw[0], pitch[0])[:, 0]
    np.testing.assert_allclose(x, d0 / np.linalg.norm(d0), atol=1e-15)


def test_error_zero_for_gaze_rotation(rng):
    landmark = np.array([1.0, 1.0, 0.5])
    for _ in range(20):
        head = rng.uniform([-0.5, -0.5, 0.3], [0.5, 0.5, 0.6])
        yaw, pitch = gaze_angles(head, landmark)
        roll = rng.uniform(-math.pi, math.pi)  # φ is free
        assert gaze_error(_zyx(yaw, pitch, roll), head, landmark) < 1e-7
        np.testing.assert_allclose(
            rotation_zyx(yaw, pitch, roll), _zyx(yaw, pitch, roll), atol=1e-15
        )


@pytest.mark.parametrize("axis", ["y", "z"])
def test_error_of_perturbed_rotation(axis):
    head = np.array([0.0, 0.05, 0.45])
    landmark = np.array([1.0, 1.0, 0.5])
    yaw, pitch = gaze_angles(head, landmark)
    delta = math.radians(7.0)
    # turning the head frame about its own y or z axis by δ turns its x axis by δ
    R = _zyx(yaw, pitch) @ Rotation.from_euler(axis, delta).as_matrix()
    assert gaze_error(R, head, landmark) == pytest.approx(delta, rel=1e-9)
    assert gaze_error(-np.eye(3), np.zeros(3), np.array([2.0, 0, 0])) == pytest.approx(math.pi)


def test_landmark_at_head_refused():
    with pytest.raises(ValueError, match="landmark"):
        gaze_angles(np.ones(3), np.ones(3))
    with pytest.raises(ValueError, match="landmark"):
        gaze_error(np.eye(3), np.ones(3), np.ones(3))
