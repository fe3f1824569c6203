"""preview_controller: the two preview stages of Fig. 3.6 online (wpg_core.online.OnlinePattern).

Ticks on ``/joint_states`` (nao_hal publishes one per tick, lock-step or real time). The
pipeline starts on the first tick after the whole suite is on the graph (``wait_for_graph``):
that tick's stamp is sample 0's time. At start-up it pre-rolls stage-1 samples 0 … lead
(lead = N_L + 1), then at tick k it computes stage-1 sample k + lead. With
``start_delay_ticks`` D, sample 0 is D ticks after that first tick and the pre-roll is spread
over them (real time: the first command is then due when stage 1 is ready). For every
stage-1 sample j it publishes ``/wpg/stage1/tasks`` (j). (lead = N_L + 1 + ``extra_lead``:
with 1, stage 2 of tick k only needs the stage-1 chain of tick k − 1, which runs while the
tick's command is made; ``command_lead`` c: at tick k stage 2 makes the commands up to
k + c.) ``/wpg/zmp/real_stage1`` (from zmp_estimator) feeds stage 2; when stage 2 is ready
for sample k it publishes ``/wpg/stage2/tasks`` and, for that sample, the contract streams
``/wpg/zmp/reference``, ``/wpg/zmp/preview``, ``/wpg/com/reference`` and ``/wpg/com/corrected``
(one message per topic per tick, stamped with the sample time).

``/wpg/footsteps`` (latched, from footstep_planner) is the plan being executed; its stamp is the
plan's start sample. A plan that cannot replace the current one (it starts before the frontier,
from another stance, or changes samples already computed) is refused with an ERROR.
"""

from __future__ import annotations

import time

from wpg_core.footsteps import FootstepError, initial_stance
from wpg_core.online import OnlinePattern, ScheduleError, stage1_frontier
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import point_stamped_cdr
from wpg_msgs_py.pipeline import plan_from_footsteps, sample_index, tasks_cdr
from wpg_msgs_py.topics import (
    COM_CORRECTED,
    COM_REFERENCE,
    FOOTSTEPS,
    GAZE_TARGET,
    JOINT_COMMANDS,
    JOINT_STATES,
    STAGE1_BASE,
    STAGE1_JOINTS,
    STAGE1_TASKS,
    STAGE2_TASKS,
    ZMP_PREVIEW,
    ZMP_REAL_STAGE1,
    ZMP_REFERENCE,
)
from wpg_ros.runtime.node_base import WpgNode
from wpg_ros.runtime.parameters import ParameterError

#: (topic, publishers needed, subscribers needed) before the pipeline starts.
GRAPH = (
    (STAGE1_TASKS.name, 1, 2),
    (GAZE_TARGET.name, 1, 2),
    (STAGE2_TASKS.name, 1, 1),
    (STAGE1_JOINTS.name, 1, 1),
    (STAGE1_BASE.name, 1, 1),
    (ZMP_REAL_STAGE1.name, 1, 1),
    (JOINT_COMMANDS.name, 1, 1),
)


class PreviewControllerNode(WpgNode):
    NAME = "preview_controller"

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, **kwargs)
        p = self.params
        self.online = OnlinePattern(self.pattern, self.nao.gravity, initial_stance())
        # stage 1 runs `lead` samples ahead of stage 2: OnlinePattern's N_L + 1, plus
        # `extra_lead` so that stage 2 at tick k only needs what stage 1 gave at tick k - 1
        self.lead = self.online.lead + p["extra_lead"]
        self.command_lead, self.start_delay = p["command_lead"], p["start_delay_ticks"]
        if self.command_lead > p["extra_lead"] - 1:
            raise ParameterError(
                f"command_lead must be in 0 ... extra_lead - 1 (stage 2 needs the "
                f"stage-1 chain one tick ahead), got {self.command_lead}"
            )
        self.t0: int | None = None  # tick of sample 0
        self.tick: int | None = None  # latest tick seen
        self._graph_since: float | None = None
        self._figures: dict[int, tuple] = {}  # stage-1 sample -> (ZMP_ref, ZMP_pc)
        self._pending_plan = None
        self._was_walking: bool | None = None
        self.plans_accepted = 0
        self.pub_tasks1 = self.publisher(STAGE1_TASKS)
        self.pub_tasks2 = self.publisher(STAGE2_TASKS)
        self.pub_ref, self.pub_pc, self.pub_com1, self.pub_com2 = (
            self.publisher(t, deep_history=True)
            for t in (ZMP_REFERENCE, ZMP_PREVIEW, COM_REFERENCE, COM_CORRECTED)
        )
        # the per-tick streams as CDR bytes (raw=True, wpg_msgs_py.cdr): the tick needs only
        # the stamp of /joint_states
        self.subscription(JOINT_STATES, self._on_tick, raw=True)
        self.subscription(ZMP_REAL_STAGE1, self._on_zmp_real1, raw=True)
        self.subscription(FOOTSTEPS, self._on_footsteps, raw=True)  # a long plan parses in ms
        self.diagnostics.update(
            "OK", "waiting for the suite" if p["wait_for_graph"] else "waiting for /joint_states"
        )

    # ------------------------------------------------------------------ start-up
    def _graph_complete(self) -> bool:
        if not self.params["wait_for_graph"]:
            return True
        for name, pubs, subs in GRAPH:
            if self.count_publishers(name) < pubs or self.count_subscribers(name) < subs:
                self._graph_since = None
                return False
        now = time.monotonic()
        if self._graph_since is None:
            self._graph_since = now
        return now - self._graph_since >= self.params["settle_time"]

    def _on_tick(self, data: bytes) -> None:
        with self.tick_timer:
            self._tick(cdr.header_of(data)[0])

    def _tick(self, stamp_ns: int) -> None:
        self.tick = sample_index(stamp_ns, self.t_ns)
        if self.t0 is None:
            if not self._graph_complete():
                return
            self.t0 = self.tick + self.start_delay
            self.diagnostics.update("OK", "standing", t0=self.t0)
            if self._pending_plan is not None:
                self._apply_plan(self._pending_plan)
        k = self.tick - self.t0
        self._stage2()  # first: only needs stage-1 samples of earlier ticks
        while self.online.k1 <= stage1_frontier(k, self.lead, self.start_delay):
            self._stage1()
        self._stage2()

    def _stage1(self) -> None:
        s = self.online.next_stage1()
        j = s.targets.k
        self._figures[j] = (s.targets.zmp_ref, s.zmp_pc)
        self.pub_tasks1.publish(
            tasks_cdr(self.t0 + j, self.t_ns, s.com, s.targets.support, s.targets.feet)
        )

    def _stage2(self) -> None:
        if self.t0 is None:
            return
        # < 0 during the start delay: no command yet; command_lead: the commands of the next
        # ticks too (the pattern does not depend on the measured state, so nothing is lost)
        k_max = self.tick - self.t0 + self.command_lead
        while self.online.k2 <= k_max and self.online.stage2_ready():
            s = self.online.next_stage2()
            j = s.targets.k
            stamp = (self.t0 + j) * self.t_ns
            self.pub_tasks2.publish(
                tasks_cdr(self.t0 + j, self.t_ns, s.com, s.targets.support, s.targets.feet)
            )
            zmp_ref, zmp_pc = self._figures.pop(j)
            p_z = self.pattern.zmp_height
            self.pub_ref.publish(point_stamped_cdr([*zmp_ref, p_z], stamp))
            self.pub_pc.publish(point_stamped_cdr([*zmp_pc, p_z], stamp))
            self.pub_com1.publish(point_stamped_cdr(s.com_reference, stamp))
            self.pub_com2.publish(point_stamped_cdr(s.com, stamp))
            walking = self.online.schedule.walking(j)
            if j % 100 == 0 or walking != self._was_walking:
                self._was_walking = walking
                self.diagnostics.update(
                    "OK",
                    "walking" if walking else "standing",
                    sample=j,
                    t0=self.t0,
                    plans=self.plans_accepted,
                    **self.tick_timer.values(),
                )

    def _on_zmp_real1(self, data: bytes) -> None:
        if self.t0 is None:
            return
        try:
            stamp, _frame, p = cdr.point_stamped_from(data)
            j = sample_index(stamp, self.t_ns) - self.t0
            self.online.add_zmp_real1(j, p[:2])
        except ValueError as exc:
            self.diagnostics.update("ERROR", f"/wpg/zmp/real_stage1 refused: {exc}")
            return
        self._stage2()

    # ------------------------------------------------------------------ plans
    def _on_footsteps(self, msg) -> None:
        if self.t0 is None:
            self._pending_plan = msg
            return
        self._apply_plan(msg)

    def _apply_plan(self, msg) -> None:
        try:
            plan = plan_from_footsteps(msg)
            start = sample_index(cdr.header_of(msg)[0], self.t_ns) - self.t0
            self.online.schedule.set_plan(plan, start, self.online.k1)
        except (ValueError, FootstepError, ScheduleError) as exc:
            self.diagnostics.update("ERROR", f"plan refused: {exc}")
            return
        self.plans_accepted += 1
        self.diagnostics.update(
            "OK",
            "plan accepted",
            plan_start=start + self.t0,
            steps=len(plan.steps),
            plans=self.plans_accepted,
        )


main = PreviewControllerNode.main

if __name__ == "__main__":
    raise SystemExit(main())
