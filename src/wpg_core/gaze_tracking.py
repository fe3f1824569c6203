"""The head tracker's aim point, sample by sample: it turns towards a new landmark at a bounded
angular speed seen from the head and stays within the head's reach (HeadYaw / HeadPitch)."""

from __future__ import annotations

import math

import numpy as np

from .footsteps import wrap_angle


class GazeSmoother:
    """The aim point, sample by sample (numpy only)."""

    def __init__(
        self,
        start,
        sample_time: float,
        angular_speed: float,
        head_height: float,
        yaw_range,
        pitch_range,
        margin: float,
    ):
        self.aim = np.array(start, dtype=float)
        self.landmark = self.aim.copy()
        self.step = float(angular_speed) * float(sample_time)
        self.h = float(head_height)
        self.yaw_range = (yaw_range[0] + margin, yaw_range[1] - margin)
        self.pitch_range = (pitch_range[0] + margin, pitch_range[1] - margin)
        self.warning: str | None = None

    def reachable_target(self, head: np.ndarray, heading: float) -> np.ndarray:
        """The landmark, or the nearest point the head can face (and set ``warning``)."""
        d = self.landmark - head
        dist = float(np.linalg.norm(d))
        yaw = float(wrap_angle(math.atan2(d[1], d[0]) - heading))
        pitch = -math.atan2(d[2], math.hypot(d[0], d[1]))  # ZYX: looking up is < 0
        cy = min(max(yaw, self.yaw_range[0]), self.yaw_range[1])
        cp = min(max(pitch, self.pitch_range[0]), self.pitch_range[1])
        if cy == yaw and cp == pitch:
            self.warning = None
            return self.landmark
        self.warning = (
            f"landmark {self.landmark.round(3).tolist()} is outside the head's range "
            f"(yaw {math.degrees(yaw):.0f} deg, pitch {math.degrees(pitch):.0f} deg "
            f"from the stance; limits yaw {math.degrees(self.yaw_range[0]):.0f}.."
            f"{math.degrees(self.yaw_range[1]):.0f}, pitch "
            f"{math.degrees(self.pitch_range[0]):.0f}.."
            f"{math.degrees(self.pitch_range[1]):.0f} deg): aiming at the nearest "
            f"reachable direction"
        )
        a = heading + cy
        u = np.array([math.cos(a) * math.cos(cp), math.sin(a) * math.cos(cp), -math.sin(cp)])
        return head + dist * u

    def next(self, com: np.ndarray, heading: float) -> np.ndarray:
        head = np.array([com[0], com[1], self.h])
        target = self.reachable_target(head, heading)
        if np.array_equal(target, self.aim):
            return self.aim
        u, v = self.aim - head, target - head
        nu, nv = np.linalg.norm(u), np.linalg.norm(v)
        if nu < 1e-9 or nv < 1e-9:
            self.aim = target.copy()
            return self.aim
        cos = float(np.clip(u @ v / (nu * nv), -1.0, 1.0))
        angle = math.acos(cos)
        if angle <= self.step:
            self.aim = target.copy()
            return self.aim
        # slerp of the direction by `step`, distance interpolated alike
        s = self.step / angle
        uu, vv = u / nu, v / nv
        w = vv - cos * uu
        nw = np.linalg.norm(w)
        if nw < 1e-12:  # opposite directions: turn about z
            w = np.array([-uu[1], uu[0], 0.0])
            nw = np.linalg.norm(w) or 1.0
        direction = math.cos(self.step) * uu + math.sin(self.step) * (w / nw)
        self.aim = head + direction * (nu + s * (nv - nu))
        return self.aim
