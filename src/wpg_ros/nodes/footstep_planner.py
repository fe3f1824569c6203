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
  step at most); a zero twist closes the stance and stops at once. A goal or explicit
  footsteps end the velocity walk (and a twist ends a goal walk), from the next boundary.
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

import numpy as np

from wpg_core.footsteps import Footstep, FootstepError, other
from wpg_core.planner import PlannerError, PlannerLimits, obstacles_from_dict, plan_to_goal
from wpg_core.replanning import PlannerState, PlanRequest, Replanner
from wpg_core.velocity import Twist, clip_report
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import (
    obstacles_from_markers,
    point_from_msg,
    soles_from_pose_array,
    twist_from_msg,
    xytheta_from_pose,
)
from wpg_msgs_py.pipeline import footsteps_cdr, sample_index
from wpg_msgs_py.topics import (
    CMD_VEL,
    FOOTSTEP_GOALS,
    FOOTSTEPS,
    GOAL_POSE,
    JOINT_COMMANDS,
    JOINT_STATES,
    LANDMARK,
    OBSTACLES,
)
from wpg_ros.runtime.node_base import WpgNode, normal_scheduler


class FootstepPlannerNode(WpgNode):
    NAME = "footstep_planner"

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, **kwargs)
        p = self.params
        self.limits = PlannerLimits.from_dict(p)
        self.state = PlannerState(self.pattern, self.nao, self.limits, p["margin_samples"])
        self.step_period = self.pattern.timing.t_ss + self.pattern.timing.t_ds
        self.cmd_vel_steps = p["cmd_vel_steps"]
        self.pub = self.publisher(FOOTSTEPS)
        # the worker thread wakes the executor when a search ends (trigger() is thread-safe)
        search_done = self.create_guard_condition(lambda: self.replanner.search_done())
        self.replanner = Replanner(
            self.state,
            p["planning_lead_samples"],
            self.step_period,
            self.cmd_vel_steps,
            report=self.diagnostics.update,
            wake=search_done.trigger,
            publish=lambda plan, start: self.pub.publish(footsteps_cdr(plan, start, self.t_ns)),
        )
        self.obstacles: list = []
        self.landmark = None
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
        self.lead = self.pattern.preview.horizon + 1  # at least (see preview_controller)
        self.tick: int | None = None
        self.diagnostics.update("OK", "standing, waiting for a goal")

    @property
    def frontier(self) -> int | None:
        return self.replanner.frontier

    @property
    def twist(self) -> Twist | None:
        return self.replanner.twist

    def close(self) -> None:
        self.replanner.close()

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

        def make(stance, first):  # (in the search thread)
            normal_scheduler()  # never at the SCHED_FIFO priority of the thread that made it
            try:
                return plan_to_goal(
                    stance,
                    goal,
                    self.pattern,
                    self.nao,
                    self.limits,
                    first=first,
                    obstacles=obstacles,
                    landmark=landmark,
                ).steps
            except FootstepError as exc:
                raise FootstepError(f"goal {np.round(goal, 4).tolist()}: {exc}") from None

        self.replanner.submit(PlanRequest(f"goal {np.round(goal, 3).tolist()}", make, slow=True))

    def _on_footstep_goals(self, msg) -> None:
        try:
            rows = soles_from_pose_array(msg)
            if len(rows) == 0:
                raise ValueError("no poses")
        except ValueError as exc:
            self.diagnostics.update("ERROR", f"/wpg/footstep_goals refused: {exc}")
            return

        def make(stance, first):
            if first is None:  # the foot whose sole is nearer to step 1
                d = {s: np.linalg.norm(stance[s].position - rows[0, :2]) for s in stance}
                first = min(d, key=d.get)
            steps, side = [], first
            for r in rows:
                steps.append(Footstep(side, float(r[0]), float(r[1]), float(r[2])))
                side = other(side)
            return steps

        self.replanner.submit(PlanRequest(f"{len(rows)} footsteps", make))

    def _on_cmd_vel(self, msg) -> None:
        try:
            twist = Twist(*map(float, twist_from_msg(msg)))
        except (ValueError, FootstepError) as exc:
            self.diagnostics.update("ERROR", f"/cmd_vel refused: {exc}")
            return
        clipped = clip_report(twist, self.limits, self.step_period)
        if clipped:
            self.diagnostics.update("WARN", f"/cmd_vel {clipped}")
        self.replanner.cmd_vel(twist)

    def _on_obstacles(self, msg) -> None:
        try:
            self.obstacles = obstacles_from_dict(
                {"obstacles": obstacles_from_markers(msg)}, OBSTACLES.name
            )
        except (ValueError, PlannerError) as exc:
            self.diagnostics.update(
                "ERROR", f"/wpg/obstacles refused (keeping the {len(self.obstacles)} known): {exc}"
            )
            return
        self.diagnostics.update(
            "OK", f"{len(self.obstacles)} obstacles", obstacles=len(self.obstacles)
        )

    def _on_landmark(self, msg) -> None:
        try:
            self.landmark = point_from_msg(msg)
        except ValueError:
            pass  # head_tracker reports a bad landmark

    def _on_first_command(self, data: bytes) -> None:
        if not self.running:
            self.running = True
            self.destroy_subscription(self._first_cmd)

    def _on_tick(self, data: bytes) -> None:
        self.tick = sample_index(cdr.header_of(data)[0], self.t_ns)
        if self.running:
            # the stage-1 frontier: at tick k preview_controller has computed up to k + lead
            self.replanner.tick(self.tick + self.lead)


main = FootstepPlannerNode.main

if __name__ == "__main__":
    raise SystemExit(main())
