"""Planning to a goal pose: :func:`plan_to_goal` and the :class:`GoalPlan` it returns."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..footsteps import Footstep, FootstepError, FootstepPlan, validate_plan
from .config import PlannerConfig, PlannerLimits, load_planner_config
from .errors import PlannerError
from .head_yaw import head_yaw_along
from .search import FootstepSearch


@dataclass
class GoalPlan(FootstepPlan):
    """A planned FootstepPlan, with what the search found out."""

    cost: float = 0.0
    expansions: int = 0
    head_yaw: np.ndarray | None = None  # needed at the start and after every step
    head_yaw_range: float = math.pi
    landmark_visible: bool = True  # head yaw within range all along the walk
    seconds: dict = field(default_factory=dict)  # wall time: setup (floor grid), search


def goal_pose(goal) -> tuple[np.ndarray, float]:
    """The goal's (x, y) and θ, checked: three finite numbers (else a one-line PlannerError)."""
    g = np.asarray(goal, dtype=float)
    if g.shape != (3,):
        raise PlannerError(f"goal must be (x, y, theta), got {list(np.ravel(g))}")
    for name, v in zip(("x", "y", "theta"), g):
        if not math.isfinite(v):
            raise PlannerError(f"goal {name} = {v} is not a finite number")
    return g[:2], float(g[2])


def plan_to_goal(
    stance: dict[str, Footstep],
    goal_xytheta,
    params,
    nao,
    limits: PlannerLimits | None = None,
    first: str | None = None,
    obstacles=(),
    landmark=None,
    config: PlannerConfig | None = None,
) -> GoalPlan:
    """Footsteps from ``stance`` (side -> Footstep) to the goal pose (x, y, θ) of the mid-stance
    frame. ``limits``: clip the lattice of params/planner.yaml to these (the ROS node's
    parameters); ``first``: the foot that must move first (None: the search chooses);
    ``obstacles``: :class:`~.obstacles.Obstacle` s; ``landmark``: (x, y[, z]) to keep in the
    head's yaw range. A goal at the stance gives a plan without steps. Raises
    :class:`PlannerError` (one line)."""
    cfg = config or load_planner_config()
    if limits is not None:
        cfg = cfg.clipped(limits)
    goal_xy, goal_yaw = goal_pose(goal_xytheta)
    if first not in (None, "left", "right"):
        raise PlannerError(f"first = {first!r} is not 'left' or 'right'")
    stance = {s: stance[s] for s in ("right", "left")}
    t0 = time.perf_counter()
    search = FootstepSearch(stance, goal_xy, goal_yaw, params, nao, cfg, obstacles, landmark)
    t1 = time.perf_counter()
    search.field.check_goal_and_start(goal_xy, stance)
    if not search.field.goal_reachable(stance):
        raise PlannerError(
            f"goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) is unreachable: "
            f"obstacles close every way from the start to it"
        )
    t2 = time.perf_counter()
    steps, cost, expansions = search.run(first)
    plan = GoalPlan(
        initial=stance,
        steps=steps,
        cost=cost,
        expansions=expansions,
        head_yaw_range=search.head_yaw.head_range,
        seconds={"setup": t1 - t0, "search": time.perf_counter() - t2},
    )
    if steps:
        try:
            validate_plan(plan, nao, params.com_height)
        except FootstepError as exc:  # a bug: the lattice is checked against these bounds
            raise PlannerError(f"internal: the plan fails validate_plan ({exc})") from None
    if landmark is not None:
        plan.head_yaw = head_yaw_along(plan, landmark)
        plan.landmark_visible = bool(
            np.all(np.abs(plan.head_yaw) <= search.head_yaw.head_range + 1e-9)
        )
    return plan
