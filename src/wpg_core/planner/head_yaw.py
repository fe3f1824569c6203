"""The landmark in view: the head yaw a stance needs to face it, and the step cost of yaw beyond
the HeadYaw range."""

from __future__ import annotations

import math

import numpy as np

from ..footsteps import FootstepPlan, wrap_angle
from .feet import mid_stance


def head_yaw_needed(mid_xy, yaw, landmark) -> np.ndarray:
    """Head yaw (rad) relative to the mid-stance heading that faces the landmark."""
    mid_xy = np.asarray(mid_xy, dtype=float)
    d = np.asarray(landmark, dtype=float)[:2] - mid_xy
    return wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - yaw)


def head_yaw_along(plan: FootstepPlan, landmark) -> np.ndarray:
    """Head yaw needed at the initial stance and after every step (mid-stance frame)."""
    feet = dict(plan.initial)
    out = []
    for foot in [None, *plan.steps]:
        if foot is not None:
            feet[foot.side] = foot
        mid, yaw = mid_stance(feet)
        out.append(float(head_yaw_needed(mid, yaw, landmark)))
    return np.array(out)


def head_yaw_limit(cfg, nao) -> float:
    """|HeadYaw| usable (rad): the config's ``head_yaw_range``, else the joint's limits."""
    if cfg.head_yaw_range is not None:
        return cfg.head_yaw_range
    for b in nao.params.bodies:
        if b.joint == "HeadYaw":
            return float(min(-b.limits[0], b.limits[1]))
    return math.radians(120.0)


class HeadYawCost:
    """Cost ``weight`` per rad of head yaw beyond what is allowed: the HeadYaw range, or the yaw
    the goal pose itself needs if more (unavoidable at the end: charging it would put a cost
    plateau near the goal). Without a landmark, 0."""

    def __init__(self, landmark, head_range: float, goal_xy, goal_yaw: float, weight: float):
        self.landmark = None if landmark is None else np.asarray(landmark, dtype=float)
        self.head_range = head_range
        self.allowed = (
            head_range
            if self.landmark is None
            else max(head_range, abs(float(head_yaw_needed(goal_xy, goal_yaw, self.landmark))))
        )
        self.weight = weight

    def at(self, mid, yaw):
        """Cost at mid-stance points (K, 2), yaws (K,)."""
        if self.landmark is None:
            return 0.0
        excess = np.maximum(0.0, np.abs(head_yaw_needed(mid, yaw, self.landmark)) - self.allowed)
        return self.weight * excess

    def of_step(self, support_xy, support_yaw, landing_xy, landing_yaw):
        """Cost at the mid-stance frame between a support foot and a landing one."""
        return self.at(
            0.5 * (support_xy + landing_xy),
            support_yaw + 0.5 * wrap_angle(landing_yaw - support_yaw),
        )
