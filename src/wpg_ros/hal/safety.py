"""nao_hal's safety filter: every command is clamped into the joint limits and rate-limited by
the velocity limits before a backend sees it (numpy only)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wpg_core.joints import JOINT_NAMES


@dataclass
class FilterResult:
    """What the safety filter did in one tick."""

    sent: np.ndarray
    clamped: list[str] = field(default_factory=list)
    rate_limited: list[str] = field(default_factory=list)


class SafetyFilter:
    """Position clamp + velocity rate limit on the commands sent to the backend (numpy only)."""

    def __init__(self, lower, upper, velocity_limit, q0, names=JOINT_NAMES):
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.vmax = np.asarray(velocity_limit, dtype=float)
        self.names = tuple(names)
        self.last_sent = np.clip(np.asarray(q0, dtype=float), self.lower, self.upper)

    def step(self, target: np.ndarray | None, dt: float) -> FilterResult:
        """Next command for the backend; ``target=None`` holds the last safe command."""
        if target is None:
            return FilterResult(self.last_sent.copy())
        clamped = np.clip(target, self.lower, self.upper)
        clamped_names = [self.names[i] for i in np.flatnonzero(clamped != target)]
        step = self.vmax * dt
        delta = clamped - self.last_sent
        limited = np.clip(delta, -step, step)
        limited_names = [self.names[i] for i in np.flatnonzero(np.abs(delta) > step * (1 + 1e-9))]
        self.last_sent = self.last_sent + limited
        return FilterResult(self.last_sent.copy(), clamped_names, limited_names)
