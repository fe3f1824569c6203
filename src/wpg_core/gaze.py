"""Head orientation towards a fixed landmark (seed sec. 3.4.2, eqs. 3.19–3.20).

With d = L − H (landmark minus head position, in ``world``) and the head orientation written in
ZYX Euler angles, R = R_z(ψ) R_y(θ) R_x(φ), the head's x axis is

    R e_x = (cos ψ cos θ, sin ψ cos θ, −sin θ),

so it points along d for

    ψ_des = atan2(d_y, d_x),    θ_des = −atan2(d_z, √(d_x² + d_y²)),   φ free.

Departures from the printed eq. 3.20, each on purpose:

- the seed writes √((L_x − H_x)² − (L_y − H_y)²) under the pitch's arctan: the horizontal
  distance is √(d_x² + d_y²) (a plus; the minus is not even real when |d_y| > |d_x|);
- atan2 instead of arctan(d_y / d_x), so that a landmark behind the head (d_x < 0) gets the
  right quadrant;
- the sign of θ: eq. 3.20 gives θ > 0 for a landmark above the head, but with the seed's ZYX
  convention a positive rotation about y turns the x axis *down* (−sin θ above); looking up is
  θ < 0, hence the minus.
"""

from __future__ import annotations

import numpy as np


def gaze_angles(head_position, landmark) -> tuple[np.ndarray, np.ndarray]:
    """ZYX yaw ψ and pitch θ (rad) of a frame at ``head_position`` (..., 3) whose x axis points
    at ``landmark`` (3,). Scalars for a single position, arrays (...) otherwise."""
    d = np.asarray(landmark, dtype=float) - np.asarray(head_position, dtype=float)
    horizontal = np.hypot(d[..., 0], d[..., 1])  # seed eq. 3.20 prints a minus here
    if np.any(horizontal + np.abs(d[..., 2]) == 0.0):
        raise ValueError("the landmark is at the head position: no gaze direction")
    yaw = np.arctan2(d[..., 1], d[..., 0])  # eq. 3.20, atan2 for the quadrant
    pitch = -np.arctan2(d[..., 2], horizontal)  # eq. 3.20 with the ZYX sign: up < 0
    return yaw, pitch


def rotation_zyx(yaw, pitch, roll=0.0) -> np.ndarray:
    """R = R_z(ψ) R_y(θ) R_x(φ) (3, 3) for scalar angles."""
    cz, sz = np.cos(yaw), np.sin(yaw)
    cy, sy = np.cos(pitch), np.sin(pitch)
    cx, sx = np.cos(roll), np.sin(roll)
    Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return Rz @ Ry @ Rx


def gaze_error(head_rotation, head_position, landmark) -> float:
    """Angle (rad, in [0, π]) between the head's x axis (first column of ``head_rotation``) and
    the direction from ``head_position`` to ``landmark``."""
    x_axis = np.asarray(head_rotation, dtype=float)[:, 0]
    d = np.asarray(landmark, dtype=float) - np.asarray(head_position, dtype=float)
    if not np.any(d):
        raise ValueError("the landmark is at the head position: no gaze direction")
    # atan2(|a × b|, a · b): accurate for small and large angles alike
    return float(np.arctan2(np.linalg.norm(np.cross(x_axis, d)), x_axis @ d))
