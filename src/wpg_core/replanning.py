"""The footstep plan being executed, where a new plan may cut it, and when each request is
planned (footstep_planner's rules, no ROS).

A plan starts at an absolute sample; a new one keeps the walked prefix and replaces the rest
from the first footstep boundary (end of a single support) at least ``margin`` samples after the
stage-1 frontier, or from the still stance once the walk has ended.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

from .footsteps import FootstepError, FootstepPlan, initial_stance, other, validate_plan
from .velocity import Twist, twist_steps
from .zmp_reference import build_timeline


class PlannerState:
    """The plan being executed and the replanning rules (no ROS)."""

    def __init__(self, pattern, nao, limits, margin: int):
        self.pattern, self.nao, self.limits, self.margin = pattern, nao, limits, int(margin)
        self.stance = initial_stance()
        self.plan: FootstepPlan | None = None
        self.start: int | None = None  # absolute sample of the plan's start
        self.end: int | None = None  # first sample after it
        self.boundaries: list[int] = []  # sample at the end of each step's single support
        self.plan_id = 0  # bumped by every commit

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
            start = frontier + self.margin + lead
            return Cut(dict(self.stance), None, [], start, None, self.plan_id, dict(self.stance))
        assert self.plan is not None and self.start is not None  # not idle: walking
        for n, boundary in enumerate(self.boundaries, start=1):  # keep steps 1..n: p_0 .. p_n
            if boundary >= frontier + self.margin + lead:
                soles = self.plan.soles()[: n + 1]
                stance = {soles[-1].side: soles[-1], soles[-2].side: soles[-2]}
                return Cut(
                    stance,
                    other(soles[-1].side),
                    self.plan.steps[:n],
                    self.start,
                    boundary,
                    self.plan_id,
                    dict(self.plan.initial),
                )
        return None

    def still_valid(self, cut: Cut, frontier: int) -> bool:
        """The plan has not changed since ``cut`` and its boundary is still ahead."""
        if cut.plan_id != self.plan_id:
            return False
        if cut.boundary is None:
            return self._idle(frontier) and cut.start >= frontier + self.margin
        return cut.boundary >= frontier + self.margin

    def build(self, cut: Cut, steps) -> NewPlan | None:
        """The plan of ``cut`` + ``steps``, validated, with its timing; None when standing with
        nothing to walk. Reads only ``cut``: safe in a worker thread."""
        if cut.boundary is None and not steps:
            return None
        plan = FootstepPlan(initial=dict(cut.initial), steps=list(cut.kept) + list(steps))
        validate_plan(plan, self.nao, self.pattern.com_height)
        tl = build_timeline(plan, self.pattern.timing, self.pattern.sample_time)
        T = self.pattern.sample_time
        ends = tuple(int(round(seg.t1 / T)) for seg in tl.segments if seg.kind == "single")
        return NewPlan(plan, tl.n_samples, ends)

    def adopt(self, new: NewPlan, start: int) -> None:
        """``new`` is the plan being executed from sample ``start`` on."""
        self.plan, self.start = new.plan, start
        self.end = start + new.n_samples
        self.boundaries = [start + b for b in new.boundaries]
        self.plan_id += 1

    def commit(self, cut: Cut, steps):
        """:meth:`build` and :meth:`adopt` at the cut's start: ``(plan, start)`` to publish, or
        ``"at_goal"`` when standing and there is nothing to walk."""
        new = self.build(cut, steps)
        if new is None:
            return "at_goal"
        self.adopt(new, cut.start)
        return new.plan, cut.start

    def boundary_of_step(self, n: int) -> int | None:
        """Sample at the end of the single support of step n (1-based) of the plan."""
        return self.boundaries[n - 1] if 1 <= n <= len(self.boundaries) else None


@dataclass(frozen=True)
class Cut:
    """Where a new plan starts: the stance there, the foot to move first (None: free), the
    walked steps kept, the plan's start sample, the boundary sample (None: from standing), the
    plan it cuts (its id) and the initial stance of the new plan."""

    stance: dict
    first: str | None
    kept: list
    start: int
    boundary: int | None
    plan_id: int
    initial: dict


@dataclass(frozen=True)
class NewPlan:
    """A validated plan and its timing from its start: samples, ends of its single supports."""

    plan: FootstepPlan
    n_samples: int
    boundaries: tuple[int, ...]


@dataclass
class PlanRequest:
    """A plan request: ``make(stance, first) -> steps``; ``slow``: a search, run in the worker
    thread; ``velocity``: a step of a /cmd_vel walk."""

    label: str
    make: Callable
    slow: bool = False
    velocity: bool = False


#: report(level, message, **values): the node's /diagnostics
Report = Callable[..., None]


class Replanner:
    """When each plan request is planned and its plan committed (footstep_planner's rules).

    A request waits for the pipeline (the first frontier) and for a cut (:meth:`PlannerState.
    prepare`); a slow one (a goal's search) runs in a worker thread from a cut
    ``planning_lead`` samples later, and if it ends after its cut it starts again from a later
    one. A /cmd_vel walk replans once every step, from the first boundary after its newest
    step began, with the newest twist. ``publish(plan, start)`` sends a committed plan;
    ``wake()`` is called from the worker thread when a search ends (then call
    :meth:`search_done`).
    """

    def __init__(
        self,
        state: PlannerState,
        planning_lead: int,
        step_period: float,
        cmd_vel_steps: int,
        report: Report,
        publish: Callable,
        wake: Callable,
    ):
        self.state, self.planning_lead = state, planning_lead
        self.step_period, self.cmd_vel_steps = step_period, cmd_vel_steps
        self.report, self.publish, self.wake = report, publish, wake
        self.frontier: int | None = None
        self.twist: Twist | None = None  # the velocity walk's twist (None: not one)
        self._velocity_fresh = 0  # steps kept before the velocity walk's last plan
        self._pending: PlanRequest | None = None  # waiting for the pipeline / a boundary
        self._inflight: tuple[PlanRequest, Cut, Future] | None = None  # in the worker thread
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="footstep_search")

    def close(self) -> None:
        self._worker.shutdown(wait=False, cancel_futures=True)

    # ------------------------------------------------------------------ inputs
    def submit(self, req: PlanRequest) -> None:
        """A new request: supersedes a waiting one and a search in flight (and ends a velocity
        walk unless it is one)."""
        if not req.velocity:
            self.twist = None
        self._pending = req
        if self._inflight is not None:
            self._inflight[2].cancel()
            self._inflight = None
        if self.frontier is None:
            self.report("OK", f"{req.label}: waiting for the pipeline to start")
            return
        self._try(req)

    def cmd_vel(self, twist: Twist) -> None:
        """A /cmd_vel twist: start, steer (at the next footstep boundary) or stop a walk."""
        if twist.is_zero:
            if self.twist is None and self.state.plan is None and self._inflight is None:
                return  # standing already
            self.submit(self._velocity_request(twist, "cmd_vel stop"))
            return
        walking = self.twist is not None and self.state.plan is not None
        self.twist = twist
        if not walking:
            self.submit(
                self._velocity_request(
                    twist, f"cmd_vel ({twist.vx:.3f}, {twist.vy:.3f}, {twist.wz:.3f})"
                )
            )
        # else: the replan at the next footstep boundary takes the newest twist (at most one
        # replan per step however fast a teleop publishes; the cut is >= margin ahead anyway)

    def tick(self, frontier: int) -> None:
        """The stage-1 frontier of this tick (the pipeline runs)."""
        self.frontier = frontier
        if self._pending is not None and self._inflight is None:
            self._try(self._pending)
        elif self.twist is not None and self._pending is None and self._inflight is None:
            self._velocity_replan()

    def search_done(self) -> None:
        if self._inflight is not None and self._inflight[2].done() and self.frontier is not None:
            self._finish_search()

    # ------------------------------------------------------------------ planning
    def _velocity_request(self, twist: Twist, label: str) -> PlanRequest:
        def make(stance, first):
            return twist_steps(
                stance, twist, self.step_period, self.state.limits, self.cmd_vel_steps, first=first
            )

        return PlanRequest(label, make, velocity=not twist.is_zero)

    def _velocity_replan(self) -> None:
        """Replan the velocity walk once its first new step is under way (every step)."""
        assert self.twist is not None and self.frontier is not None
        if self.state.plan is not None:
            b = self.state.boundary_of_step(self._velocity_fresh + 1)
            if b is None or b >= self.frontier + 1 + self.state.margin:
                return
        self._try(self._velocity_request(self.twist, "cmd_vel replan"))

    def _try(self, req: PlanRequest) -> None:
        assert self.frontier is not None
        cut = self.state.prepare(self.frontier + 1, self.planning_lead if req.slow else 0)
        if cut is None:
            if self._pending is not req:
                self.report("OK", f"{req.label}: waiting for the walk to end")
            self._pending = req
            return
        self._pending = None
        if req.slow:  # the search and the plan's validation, off the executor's thread
            future = self._worker.submit(
                lambda: self.state.build(cut, req.make(cut.stance, cut.first))
            )
            self._inflight = (req, cut, future)
            future.add_done_callback(lambda _: self.wake())
            self.report("OK", f"{req.label}: planning")
            return
        try:
            steps = req.make(cut.stance, cut.first)
        except (FootstepError, ValueError) as exc:
            self.report("ERROR", f"{req.label} refused: {exc}")
            return
        self._commit(req, cut, steps)

    def _finish_search(self) -> None:
        assert self._inflight is not None and self.frontier is not None
        req, cut, future = self._inflight
        self._inflight = None
        try:
            new = future.result()
        except (FootstepError, ValueError) as exc:
            self.report("ERROR", f"{req.label} refused: {exc}")
            return
        if not self.state.still_valid(cut, self.frontier + 1):
            later = self.state.prepare(self.frontier + 1)
            if (
                cut.boundary is None
                and later is not None
                and later.boundary is None
                and later.plan_id == cut.plan_id
            ):
                # still standing: the same plan from a later start, however long the search took
                self._adopt(req, later, new)
                return
            # the search outlasted its boundary: again from a later one
            self.report(
                "WARN",
                f"{req.label}: the search missed its footstep boundary, "
                "planning again from a later one",
            )
            self._pending = req
            self._try(req)
            return
        self._adopt(req, cut, new)

    def _adopt(self, req: PlanRequest, cut: Cut, new: NewPlan | None) -> None:
        if new is None:
            self.report("OK", f"{req.label}: standing still")
            return
        self.state.adopt(new, cut.start)
        self._published(req, cut, new.plan, cut.start)

    def _commit(self, req: PlanRequest, cut: Cut, steps) -> None:
        try:
            out = self.state.commit(cut, steps)
        except (FootstepError, ValueError) as exc:
            self.report("ERROR", f"{req.label} refused: {exc}")
            if req.velocity:
                self.twist = None
            return
        if out == "at_goal":
            if req.velocity:
                self.twist = None
            self.report("OK", f"{req.label}: standing still")
            return
        plan, start = out
        self._published(req, cut, plan, start)

    def _published(self, req: PlanRequest, cut: Cut, plan: FootstepPlan, start: int) -> None:
        if req.velocity:
            self._velocity_fresh = len(cut.kept)
        self.publish(plan, start)
        self.report(
            "OK",
            f"{req.label}: planned {len(plan.steps)} steps",
            plan_start=start,
            plan_end=self.state.end,
            steps=len(plan.steps),
        )
