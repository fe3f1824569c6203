"""footstep_planner: goals -> ``/wpg/footsteps`` (latched), the full plan being executed.

Inputs:

* ``/goal_pose``: the mid-stance frame's goal, planned by the A* of :mod:`wpg_core.planner`
  around the obstacles of ``/wpg/obstacles`` and keeping ``/landmark`` in the head's range. The
  search runs in a worker thread (the node keeps its ticks and diagnostics); the plan is cut at
  a boundary ``planning_lead_samples`` ahead, and the search starts again from a later boundary
  if it finished too late for it.
* ``/wpg/footstep_goals``: explicit sole poses in ``world`` (step 1, step 2, …; the side of step 1
  is the foot whose sole is nearer to it, then they alternate).
* ``/cmd_vel``: velocity walking (:mod:`wpg_core.velocity`): ``cmd_vel_steps`` steps of the
  twist then the steps that close the stance, replanned at every footstep boundary with the
  newest twist (a twist that changes while walking waits for that boundary: one replan per
  step at most); a zero twist closes the stance and stops at once. A goal or explicit footsteps end the
  velocity walk (and a twist ends a goal walk), from the next boundary.
* ``/wpg/obstacles`` (visualization_msgs/MarkerArray, latched) and ``/landmark``: used by the
  next goal.

The stage-1 frontier (tick of ``/joint_states`` + N_L + 1) tells which samples are already
computed.

Output ``/wpg/footsteps`` = [stance sole that does not move first, stance sole that moves first,
step 1, step 2, …], header.stamp = the plan's start (a sample ≥ frontier + ``margin_samples``).
A goal while walking keeps the walked prefix (same start stamp): the plan is cut at the first
footstep boundary (end of a single support) after the frontier + margin and new steps are
planned from the stance there; if the last single support has already begun, the goal waits
until the walk has ended. Bad goals (NaN, steps the legs cannot make): ERROR with the one-line
reason, nothing published, the robot keeps doing what it did.
"""

from __future__ import annotations

import struct
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from wpg_msgs_py.convert import (obstacles_from_markers, point_from_msg, pose_array_from_soles,
                                 soles_from_pose_array, twist_from_msg, xytheta_from_pose)
from wpg_msgs_py.topics import (CMD_VEL, FOOTSTEP_GOALS, FOOTSTEPS, GOAL_POSE, JOINT_COMMANDS,
                                JOINT_STATES, LANDMARK, OBSTACLES)

from wpg_ros.runtime.node_base import WpgNode, run_node
from wpg_msgs_py.pipeline import NODES_PARAMS, load_pattern, period_ns, stamp_of


class PlannerState:
    """The plan being executed and the replanning rules (no ROS)."""

    def __init__(self, pattern, nao, limits, margin: int):
        from wpg_core.footsteps import initial_stance

        self.pattern, self.nao, self.limits, self.margin = pattern, nao, limits, int(margin)
        self.stance = initial_stance()
        self.plan = None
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
        from wpg_core.footsteps import other

        if self._idle(frontier):
            return Cut(dict(self.stance), None, [], frontier + self.margin + lead, None,
                       self.plan_id)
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
        from wpg_core.footsteps import FootstepPlan, validate_plan
        from wpg_core.zmp_reference import build_timeline

        if cut.boundary is None and not steps:
            return "at_goal"
        initial = dict(self.stance) if cut.boundary is None else dict(self.plan.initial)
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


def footsteps_msg(plan, start: int, t_ns: int):
    first = plan.first_support
    from wpg_core.footsteps import other

    rows = [plan.initial[first], plan.initial[other(first)], *plan.steps]
    return pose_array_from_soles([(f.x, f.y, f.theta) for f in rows], stamp_of(start, t_ns))


@dataclass
class Request:
    """A plan request: ``make(stance, first) -> steps``; ``slow``: run it in the worker thread."""

    label: str
    make: object
    slow: bool = False
    velocity: bool = False


class FootstepPlannerNode(WpgNode):
    def __init__(self, params_file=NODES_PARAMS, **kwargs):
        super().__init__("footstep_planner", params_file=params_file,
                         section="footstep_planner", **kwargs)
        from wpg_core.model import NaoModel
        from wpg_core.planner import PlannerLimits

        p = self.params
        self.pattern = load_pattern(p["pattern_params"])
        self.t_ns = period_ns(self.pattern)
        self.nao = NaoModel(p["model_params"] or None)
        self.limits = PlannerLimits.from_dict(p)
        self.state = PlannerState(self.pattern, self.nao, self.limits, p["margin_samples"])
        self.planning_lead = int(p["planning_lead_samples"])
        self.cmd_vel_steps = int(p["cmd_vel_steps"])
        if self.planning_lead < 0 or self.cmd_vel_steps < 1:
            raise ValueError("planning_lead_samples must be >= 0 and cmd_vel_steps >= 1, got "
                             f"{self.planning_lead}, {self.cmd_vel_steps}")
        timing = self.pattern.timing
        self.step_period = timing.t_ss + timing.t_ds
        self.frontier: int | None = None
        self._pending: Request | None = None      # waiting for the pipeline / a boundary
        self._inflight: tuple[Request, Cut, Future] | None = None   # in the worker thread
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="footstep_search")
        # the worker wakes the executor when a search ends (trigger() is thread-safe)
        self._search_done = self.create_guard_condition(self._on_search_done)
        self.twist = None                         # the velocity walk's twist (None: not one)
        self._velocity_fresh = 0                  # steps kept before the velocity walk's last plan
        self.obstacles: list = []
        self.landmark = None
        self.pub = self.publisher(FOOTSTEPS)
        self.subscription(GOAL_POSE, self._on_goal)
        self.subscription(FOOTSTEP_GOALS, self._on_footstep_goals)
        self.subscription(CMD_VEL, self._on_cmd_vel)
        self.subscription(OBSTACLES, self._on_obstacles)
        self.subscription(LANDMARK, self._on_landmark)
        # the tick (raw CDR: only the header stamp is read, the cheapest subscription)
        self.subscription(JOINT_STATES, self._on_tick, raw=True)
        # plans only once the pipeline runs (its first joint command)
        self.running = False
        self._first_cmd = self.subscription(JOINT_COMMANDS, self._on_first_command, raw=True)
        self.lead = self.pattern.preview.horizon + 1   # at least (see preview_controller)
        self.tick: int | None = None
        self.diagnostics.update("OK", "standing, waiting for a goal")

    def close(self) -> None:
        self._worker.shutdown(wait=False, cancel_futures=True)

    # ------------------------------------------------------------------ inputs
    def _on_goal(self, msg) -> None:
        from wpg_core.footsteps import FootstepError
        from wpg_core.planner import plan_to_goal

        try:
            goal = xytheta_from_pose(msg)
            if msg.header.frame_id not in ("", "world"):
                raise ValueError(f"frame_id {msg.header.frame_id!r} is not 'world'")
        except ValueError as exc:
            self.diagnostics.update("ERROR", f"/goal_pose refused: {exc}")
            return
        obstacles, landmark = list(self.obstacles), self.landmark

        def make(stance, first):
            try:
                return plan_to_goal(stance, goal, self.pattern, self.nao, self.limits,
                                    first=first, obstacles=obstacles, landmark=landmark).steps
            except FootstepError as exc:
                raise FootstepError(f"goal {np.round(goal, 4).tolist()}: {exc}") from None
        self.twist = None
        self._submit(Request(f"goal {np.round(goal, 3).tolist()}", make, slow=True))

    def _on_footstep_goals(self, msg) -> None:
        from wpg_core.footsteps import Footstep, other

        try:
            rows = soles_from_pose_array(msg)
            if len(rows) == 0:
                raise ValueError("no poses")
        except ValueError as exc:
            self.diagnostics.update("ERROR", f"/wpg/footstep_goals refused: {exc}")
            return

        def make(stance, first):
            if first is None:
                d = {s: np.linalg.norm(stance[s].position - rows[0, :2]) for s in stance}
                first = min(d, key=d.get)
            steps, side = [], first
            for r in rows:
                steps.append(Footstep(side, float(r[0]), float(r[1]), float(r[2])))
                side = other(side)
            return steps
        self.twist = None
        self._submit(Request(f"{len(rows)} footsteps", make))

    def _on_cmd_vel(self, msg) -> None:
        from wpg_core.footsteps import FootstepError
        from wpg_core.velocity import Twist

        try:
            twist = Twist(*map(float, twist_from_msg(msg)))
        except (ValueError, FootstepError) as exc:
            self.diagnostics.update("ERROR", f"/cmd_vel refused: {exc}")
            return
        if twist.is_zero:
            if self.twist is None and self.state.plan is None and self._inflight is None:
                return                               # standing already
            self.twist = None
            self._submit(self._velocity_request(twist, "cmd_vel stop"))
            return
        walking = self.twist is not None and self.state.plan is not None
        self.twist = twist
        if not walking:
            self._submit(self._velocity_request(
                twist, f"cmd_vel ({twist.vx:.3f}, {twist.vy:.3f}, {twist.wz:.3f})"))
        # else: the replan at the next footstep boundary takes the newest twist (at most one
        # replan per step however fast a teleop publishes; the cut is >= margin ahead anyway)

    def _velocity_request(self, twist, label: str) -> Request:
        from wpg_core.velocity import twist_steps

        def make(stance, first):
            return twist_steps(stance, twist, self.step_period, self.limits,
                               self.cmd_vel_steps, first=first)
        return Request(label, make, velocity=not twist.is_zero)

    def _on_obstacles(self, msg) -> None:
        from wpg_core.planner import PlannerError, obstacles_from_dict

        try:
            self.obstacles = obstacles_from_dict({"obstacles": obstacles_from_markers(msg)},
                                                 OBSTACLES.name)
        except (ValueError, PlannerError) as exc:
            self.diagnostics.update("ERROR", f"/wpg/obstacles refused (keeping the "
                                    f"{len(self.obstacles)} known): {exc}")
            return
        self.diagnostics.update("OK", f"{len(self.obstacles)} obstacles",
                                obstacles=len(self.obstacles))

    def _on_landmark(self, msg) -> None:
        try:
            self.landmark = point_from_msg(msg)
        except ValueError:
            pass                                     # head_tracker reports a bad landmark

    def _on_first_command(self, data: bytes) -> None:
        if not self.running:
            self.running = True
            self.destroy_subscription(self._first_cmd)

    def _on_tick(self, data: bytes) -> None:
        # CDR: 4-byte encapsulation, then header.stamp (int32 sec, uint32 nanosec)
        sec, nsec = struct.unpack_from("<iI", data, 4)
        self.tick = (sec * 1_000_000_000 + nsec + self.t_ns // 2) // self.t_ns
        if not self.running:
            return
        # the stage-1 frontier: at tick k preview_controller has computed up to k + lead
        self.frontier = self.tick + self.lead
        if self._pending is not None and self._inflight is None:
            self._try(self._pending)
        elif self.twist is not None and self._pending is None and self._inflight is None:
            self._velocity_replan()

    def _on_search_done(self) -> None:
        if self._inflight is not None and self._inflight[2].done():
            if self.frontier is not None:
                self._finish_search()

    def _velocity_replan(self) -> None:
        """Replan the velocity walk once its first new step is under way (every step)."""
        if self.state.plan is not None:
            b = self.state.boundary_of_step(self._velocity_fresh + 1)
            if b is None or b >= self.frontier + 1 + self.state.margin:
                return
        self._try(self._velocity_request(self.twist, "cmd_vel replan"))

    # ------------------------------------------------------------------ planning
    def _submit(self, req: Request) -> None:
        self._pending = req          # supersedes a waiting request and a search in flight
        if self._inflight is not None:
            self._inflight[2].cancel()
            self._inflight = None
        if self.frontier is None:
            self.diagnostics.update("OK", f"{req.label}: waiting for the pipeline to start")
            return
        self._try(req)

    def _try(self, req: Request) -> None:
        from wpg_core.footsteps import FootstepError

        cut = self.state.prepare(self.frontier + 1, self.planning_lead if req.slow else 0)
        if cut is None:
            if self._pending is not req:
                self.diagnostics.update("OK", f"{req.label}: waiting for the walk to end")
            self._pending = req
            return
        self._pending = None
        if req.slow:
            future = self._worker.submit(req.make, cut.stance, cut.first)
            self._inflight = (req, cut, future)
            future.add_done_callback(lambda _: self._search_done.trigger())
            self.diagnostics.update("OK", f"{req.label}: planning")
            return
        try:
            steps = req.make(cut.stance, cut.first)
        except (FootstepError, ValueError) as exc:
            self.diagnostics.update("ERROR", f"{req.label} refused: {exc}")
            return
        self._commit(req, cut, steps)

    def _finish_search(self) -> None:
        from wpg_core.footsteps import FootstepError

        req, cut, future = self._inflight
        self._inflight = None
        try:
            steps = future.result()
        except (FootstepError, ValueError) as exc:
            self.diagnostics.update("ERROR", f"{req.label} refused: {exc}")
            return
        if not self.state.still_valid(cut, self.frontier + 1):
            later = self.state.prepare(self.frontier + 1)
            if (cut.boundary is None and later is not None and later.boundary is None
                    and later.plan_id == cut.plan_id):
                self._commit(req, later, steps)      # still standing: same stance, later start
                return
            # the search outlasted its boundary: again from a later one
            self.diagnostics.update("WARN", f"{req.label}: the search missed its footstep "
                                    "boundary, planning again from a later one")
            self._pending = req
            self._try(req)
            return
        self._commit(req, cut, steps)

    def _commit(self, req: Request, cut: Cut, steps) -> None:
        from wpg_core.footsteps import FootstepError

        try:
            out = self.state.commit(cut, steps)
        except (FootstepError, ValueError) as exc:
            self.diagnostics.update("ERROR", f"{req.label} refused: {exc}")
            if req.velocity:
                self.twist = None
            return
        if out == "at_goal":
            if req.velocity:
                self.twist = None
            self.diagnostics.update("OK", f"{req.label}: standing still")
            return
        plan, start = out
        if req.velocity:
            self._velocity_fresh = len(cut.kept)
        self.pub.publish(footsteps_msg(plan, start, self.t_ns))
        self.diagnostics.update("OK", f"{req.label}: planned {len(plan.steps)} steps",
                                plan_start=start, plan_end=self.state.end,
                                steps=len(plan.steps))


def main(args=None) -> int:
    return run_node(FootstepPlannerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
