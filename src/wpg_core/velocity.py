"""Velocity walking: a twist (forward, side, turn rate) -> the next footsteps, within step limits.

The interface NAO users know from naoqi's ``moveToward`` and ROS walkers' ``/cmd_vel``. The
mid-stance frame M (docs/interfaces.md) is to move by the twist over one step period
T_step = T_ss + T_ds:

    d = (v_x T_step, v_y T_step, ω T_step), each clipped to the per-step limits
        (max_forward / max_backward, max_lateral, max_turn of
        :class:`~wpg_core.planner.PlannerLimits`).

Step i of swing side σ (+1 left, −1 right) moves M to M' = M ⊕ d and lands the swing sole at

    M' ⊕ (0, σ (sep/2 + o_y), σ o_θ),   o_y = max(σ d_y, 0),  o_θ = max(σ d_θ, 0).

A step of the foot on the side of the motion *opens* (the soles spread by 2|d_y| and splay by
2|d_θ| for one step), the next one *closes* (the feet come back to ``sep`` apart and parallel), so
M advances by d on every step and across the support sole the origins stay at least
``sep``·cos d_θ apart (never crossing) — the omnidirectional scheme of RoboCup walkers.
Forward motion is shared by both steps (the swing sole lands d_x ahead of the support sole on a
straight walk, as in the seed's tables).

M is not the mean of the two soles (on a forward walk it sits level with the last landed
sole); it is recovered from the support sole by the inverse of the landing rule, so a plan
replanned at any footstep boundary continues the same chain of steps.

``twist_steps`` returns ``n_steps`` such steps followed by the steps that bring the feet side
by side, so every plan ends in a still stance: if the twist stream stops, the robot stops.
A zero twist gives only the closing steps (none if the feet already stand side by side).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .footsteps import Footstep, FootstepError, other, wrap_angle

#: Below this per-step motion (m, rad) a component counts as zero.
STILL = 1e-6


@dataclass(frozen=True)
class Twist:
    """A velocity command in the mid-stance frame: m/s forward and left, rad/s yaw rate."""

    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0

    def __post_init__(self):
        for name in ("vx", "vy", "wz"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise FootstepError(f"twist {name} = {v} is not finite")

    @property
    def is_zero(self) -> bool:
        return max(abs(self.vx), abs(self.vy), abs(self.wz)) <= STILL


def clip_report(twist: Twist, limits, step_period: float) -> str | None:
    """One line saying which components of ``twist`` :func:`step_motion` clips to the per-step
    ``limits`` (a :class:`~wpg_core.planner.PlannerLimits`) over ``step_period`` s, and to
    what; None if none is clipped."""
    asked = np.array([twist.vx, twist.vy, twist.wz]) * step_period
    got = step_motion(twist, step_period, limits)
    parts = []
    for name, unit, a, g in zip(("vx", "vy", "wz"), ("m/s", "m/s", "rad/s"), asked, got):
        if abs(a) > STILL and abs(a - g) > 1e-12:
            parts.append(f"{name} {a / step_period:g} -> {g / step_period:.4g} {unit}")
    if not parts:
        return None
    return (
        f"twist clipped to the step limits ({', '.join(parts)}; per {step_period:g} s step: "
        f"forward {limits.max_forward:g} m, backward {limits.max_backward:g} m, lateral "
        f"{limits.max_lateral:g} m, turn {limits.max_turn:g} rad)"
    )


def step_motion(twist: Twist, step_period: float, limits) -> np.ndarray:
    """d = twist · T_step clipped to the per-step limits: (d_x, d_y, d_θ) of M per step."""
    d = np.array([twist.vx, twist.vy, twist.wz]) * step_period
    d[0] = np.clip(d[0], -limits.max_backward, limits.max_forward)
    d[1] = np.clip(d[1], -limits.max_lateral, limits.max_lateral)
    d[2] = np.clip(d[2], -limits.max_turn, limits.max_turn)
    d[np.abs(d) <= STILL] = 0.0
    return d


def _offset(side: str, d, sep: float) -> tuple[float, float]:
    """The sole of ``side`` in the frame M it lands on: lateral σ (sep/2 + o_y), yaw σ o_θ
    (module docstring: it opens when it moves towards the motion)."""
    sigma = 1.0 if side == "left" else -1.0
    return (sigma * (0.5 * sep + max(sigma * d[1], 0.0)), sigma * max(sigma * d[2], 0.0))


def _frame_from_support(support: Footstep, d, sep: float) -> tuple[np.ndarray, float]:
    """M recovered from the support sole as if the twist had placed it (inverse of the
    landing rule), so a replan from any boundary continues the same chain: the swing sole
    lands d_x ahead of the support sole, never at the mean of a staggered stance."""
    lat, turn = _offset(support.side, d, sep)
    yaw = support.theta - turn
    c, s = math.cos(yaw), math.sin(yaw)
    return support.position - lat * np.array([-s, c]), yaw


def _landing(side: str, mid, yaw: float, d, sep: float) -> tuple[Footstep, np.ndarray, float]:
    """M' = M ⊕ d and the swing sole's landing pose on it (module docstring)."""
    c, s = math.cos(yaw), math.sin(yaw)
    mid2 = mid + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    yaw2 = yaw + d[2]
    lat, turn = _offset(side, d, sep)
    c2, s2 = math.cos(yaw2), math.sin(yaw2)
    foot = Footstep(
        side, float(mid2[0] - s2 * lat), float(mid2[1] + c2 * lat), float(wrap_angle(yaw2 + turn))
    )
    return foot, mid2, yaw2


def closing_steps(
    stance: dict[str, Footstep], first: str, separation: float, tol: float = 1e-4
) -> list[Footstep]:
    """Steps that put the feet side by side (``separation`` apart, parallel): the ``first``
    foot next to the other one; none if it already stands there (to ``tol`` m / rad)."""
    support = stance[other(first)]
    sigma = 1.0 if first == "left" else -1.0
    target = support.compose(first, 0.0, sigma * separation, 0.0)
    now = stance[first]
    if (
        np.linalg.norm(now.position - target.position) <= tol
        and abs(float(wrap_angle(now.theta - target.theta))) <= tol
    ):
        return []
    return [target]


def first_side(twist: Twist) -> str:
    """The foot that opens first: towards the side motion, else towards the turn, else left."""
    for v in (twist.vy, twist.wz):
        if abs(v) > STILL:
            return "left" if v > 0 else "right"
    return "left"


def twist_steps(
    stance: dict[str, Footstep],
    twist: Twist,
    step_period: float,
    limits,
    n_steps: int,
    first: str | None = None,
) -> list[Footstep]:
    """``n_steps`` steps of the twist from ``stance`` (then the closing steps).

    ``first``: the foot that must step first (the one not supporting at a replanning
    boundary); None: :func:`first_side`. A zero twist: only the closing steps.
    """
    if step_period <= 0.0:
        raise FootstepError(f"step period {step_period} s must be > 0")
    side = first or first_side(twist)
    d = step_motion(twist, step_period, limits)
    steps: list[Footstep] = []
    stance = dict(stance)
    if np.any(d != 0.0):  # a zero twist gives d = 0
        mid, yaw = _frame_from_support(stance[other(side)], d, limits.separation)
        for _ in range(int(n_steps)):
            foot, mid, yaw = _landing(side, mid, yaw, d, limits.separation)
            steps.append(foot)
            stance[side] = foot
            side = other(side)
    return steps + closing_steps(stance, side, limits.separation)


def relative_rows(initial: dict[str, Footstep], steps: list[Footstep]) -> list[list[float]]:
    """The footstep-table rows [s_x (m), s_y (m), s_θ (deg)] of ``steps`` from ``initial`` (the
    inverse of :func:`wpg_core.footsteps.plan_from_table`: each step in the frame of the one
    before, step 1 in that of the sole that does not move first)."""
    previous = initial[other(steps[0].side)] if steps else None
    rows = []
    for foot in steps:
        assert previous is not None
        sx, sy = previous.to_local(foot.position)
        rows.append([float(sx), float(sy), math.degrees(foot.theta - previous.theta)])
        previous = foot
    return rows


def twist_table(
    stance: dict[str, Footstep],
    twist: Twist,
    step_period: float,
    limits,
    n_steps: int,
    overrides: dict | None = None,
    landmark=None,
) -> dict:
    """A /cmd_vel walk offline: the footstep table (the contract's YAML layout, as a dict) of
    :func:`twist_steps` from ``stance``, with the pace's table ``overrides`` (t_ss, t_ds, ...;
    :meth:`wpg_core.planner.config.WalkPace.overrides`, whose step period ``step_period`` must
    be) and ``landmark``. :class:`FootstepError` if the twist gives no step."""
    steps = twist_steps(stance, twist, step_period, limits, n_steps)
    if not steps:
        raise FootstepError(f"twist {twist} gives no step from this stance")
    table: dict = dict(overrides or {})
    if landmark is not None:
        table["landmark"] = [float(v) for v in landmark]
    table["steps"] = relative_rows(stance, steps)
    return table
