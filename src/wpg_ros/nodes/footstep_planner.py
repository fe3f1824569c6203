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

from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from wpg_core.footsteps import Footstep, FootstepError, other
from wpg_core.planner import PlannerError, PlannerLimits, obstacles_from_dict, plan_to_goal
from wpg_core.replanning import Cut, PlannerState
from wpg_core.velocity import Twist, twist_steps
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import (obstacles_from_markers, point_from_msg, soles_from_pose_array,
                                 twist_from_msg, xytheta_from_pose)
from wpg_msgs_py.pipeline import footsteps_msg, sample_index
from wpg_msgs_py.topics import (CMD_VEL, FOOTSTEP_GOALS, FOOTSTEPS, GOAL_POSE, JOINT_COMMANDS,
                                JOINT_STATES, LANDMARK, OBSTACLES)
from wpg_ros.runtime.node_base import WpgNode


@dataclass
class Request:
    """A plan request: ``make(stance, first) -> steps``; ``slow``: run it in the worker thread."""

    label: str
    make: object
    slow: bool = False
    velocity: bool = False


class FootstepPlannerNode(WpgNode):
    NAME = "footstep_planner"

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, **kwargs)
        p = self.params
        self.limits = PlannerLimits.from_dict(p)
        self.state = PlannerState(self.pattern, self.nao, self.limits, p["margin_samples"])
        self.planning_lead = p["planning_lead_samples"]
        self.cmd_vel_steps = p["cmd_vel_steps"]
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
        def make(stance, first):
            return twist_steps(stance, twist, self.step_period, self.limits,
                               self.cmd_vel_steps, first=first)
        return Request(label, make, velocity=not twist.is_zero)

    def _on_obstacles(self, msg) -> None:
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
        self.tick = sample_index(cdr.header_of(data)[0], self.t_ns)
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


main = FootstepPlannerNode.main

if __name__ == "__main__":
    raise SystemExit(main())
