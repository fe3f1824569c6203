"""The planner's one error."""

from __future__ import annotations

from ..footsteps import FootstepError


class PlannerError(FootstepError):
    """No plan: the goal is inside an obstacle, unreachable, or the input is bad (one line)."""
