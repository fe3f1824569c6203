"""The footstep plan being executed and where a new plan may cut it (footstep_planner's rules).

A plan starts at an absolute sample; a new one keeps the walked prefix and replaces the rest
from the first footstep boundary (end of a single support) at least ``margin`` samples after the
stage-1 frontier, or from the still stance once the walk has ended.
"""

from __future__ import annotations

from dataclasses import dataclass

from .footsteps import FootstepPlan, initial_stance, other, validate_plan
from .zmp_reference import build_timeline


class PlannerState:
    """The plan being executed and the replanning rules (no ROS)."""

    def __init__(self, pattern, nao, limits, margin: int):
        self.pattern, self.nao, self.limits, self.margin = pattern, nao, limits, int(margin)
        self.stance = initial_stance()
        self.plan: FootstepPlan | None = None
        self.start: int | None = None     # absolute sample of the plan's start
        self.end: int | None = None       # first sample after it
        self.boundaries: list[int] = []   # sample at the end of each step's single support
        self.plan_id = 0                  # bumped by every commit

    def _idle(self, frontier: int) -> bool:
        if self.plan is not None and self.end is not None and self.end <= frontier:
            soles = self.plan.soles()
            self.stance = {soles[-1].side: soles[-1], soles[-2].side: soles[-2]}
            self.plan = self.start = self.end = None
            self.boundaries = []
        return self.plan is None

    def prepare(self, frontier: int, lead: int = 0):
        """Where a new plan would start: a :class:`Cut` (``lead`` extra samples of margin, e.g.
        for a slow search), or None if it must wait (the walk's last single support began)."""
        if self._idle(frontier):
            return Cut(dict(self.stance), None, [], frontier + self.margin + lead, None,
                       self.plan_id)
        assert self.plan is not None and self.start is not None      # not idle: walking
        for n, boundary in enumerate(self.boundaries, start=1):   # keep steps 1..n: p_0 .. p_n
            if boundary >= frontier + self.margin + lead:
                soles = self.plan.soles()[:n + 1]
                stance = {soles[-1].side: soles[-1], soles[-2].side: soles[-2]}
                return Cut(stance, other(soles[-1].side), self.plan.steps[:n], self.start,
                           boundary, self.plan_id)
        return None

    def still_valid(self, cut: "Cut", frontier: int) -> bool:
        """The plan has not changed since ``cut`` and its boundary is still ahead."""
        if cut.plan_id != self.plan_id:
            return False
        if cut.boundary is None:
            return self._idle(frontier) and cut.start >= frontier + self.margin
        return cut.boundary >= frontier + self.margin

    def commit(self, cut: "Cut", steps):
        """The plan of ``cut`` + ``steps`` (validated): ``(plan, start)`` to publish, or
        ``"at_goal"`` when standing and there is nothing to walk."""
        if cut.boundary is None and not steps:
            return "at_goal"
        if cut.boundary is None:
            initial = dict(self.stance)
        else:
            assert self.plan is not None           # a cut at a boundary is of the plan walked
            initial = dict(self.plan.initial)
        plan = FootstepPlan(initial=initial, steps=list(cut.kept) + list(steps))
        validate_plan(plan, self.nao, self.pattern.com_height)
        tl = build_timeline(plan, self.pattern.timing, self.pattern.sample_time)
        self.plan, self.start = plan, cut.start
        self.end = cut.start + tl.n_samples
        self.boundaries = [cut.start + int(round(seg.t1 / self.pattern.sample_time))
                           for seg in tl.segments if seg.kind == "single"]
        self.plan_id += 1
        return plan, cut.start

    def boundary_of_step(self, n: int) -> int | None:
        """Sample at the end of the single support of step n (1-based) of the plan."""
        return self.boundaries[n - 1] if 1 <= n <= len(self.boundaries) else None


@dataclass(frozen=True)
class Cut:
    """Where a new plan starts: the stance there, the foot to move first (None: free), the
    walked steps kept, the plan's start sample, the boundary sample (None: from standing)."""

    stance: dict
    first: str | None
    kept: list
    start: int
    boundary: int | None
    plan_id: int
