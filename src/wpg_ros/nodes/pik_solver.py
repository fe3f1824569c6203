"""pik_solver: one prioritized-IK stage (wpg_core.pattern.PikStream) sample by sample.

``stage`` 1: ``/wpg/stage1/tasks`` -> ``/wpg/stage1/joint_positions`` + ``/wpg/stage1/base_pose``;
``stage`` 2: ``/wpg/stage2/tasks`` -> ``/joint_commands`` + ``/wpg/base_pose`` (contract;
``output_topic`` ``/wpg/joint_commands/feedforward`` in closed loop, where the stabilizer node
makes /joint_commands of them). The gaze
target of sample j comes from ``/wpg/gaze/target`` (head_tracker) with the same stamp; a task
waits for it. Both stages start from the same still stance
(:func:`wpg_core.pattern.start_configuration` of the initial soles, gaze at the default
landmark of params/pattern.yaml, as the offline generator), warm-start every sample from the
previous solution.

Faults: a task stack with a non-finite target, an IK that does not converge (and ends with a task
error above the accuracy targets ``accept_*``: 1 mm, 0.5 deg, 1 deg; a near miss is used and
counted), or a non-finite or out-of-limits solution -> the previous safe solution is
published again, ERROR on /diagnostics, and the node holds that posture for the rest of the run
(the walk stops; restart to walk again).
Stage 2 also holds when a stage-1 node reports ERROR. No published joint angle is ever outside
the model's limits.

Run one stage: ``python -m wpg_ros.nodes.pik_solver --stage 2 [--ros-args ...]`` or
``wpg node pik_stage2``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.utilities import remove_ros_args

from wpg_core.ik import PrioritizedIK
from wpg_core.ik.acceptance import Accuracy, solution_fault
from wpg_core.pattern import PikStream, standing_configuration
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import joint_state_cdr
from wpg_msgs_py.pipeline import PipelineError, base_pose_cdr, sample_index, tasks_from_msg
from wpg_msgs_py.topics import (
    BASE_POSE,
    DIAGNOSTICS,
    GAZE_TARGET,
    JOINT_COMMANDS,
    JOINT_COMMANDS_FEEDFORWARD,
    STAGE1_BASE,
    STAGE1_JOINTS,
    STAGE1_TASKS,
    STAGE2_TASKS,
)
from wpg_ros.runtime.node_base import WpgNode, run_node
from wpg_ros.runtime.parameters import ParameterError

#: stage-2 holds when one of these reports ERROR (their faults make stage-2 input unsafe)
UPSTREAM = ("pik_stage1", "zmp_estimator", "preview_controller")


class PikSolverNode(WpgNode):
    def __init__(self, stage: int = 1, params_file=None, **kwargs):
        if stage not in (1, 2):
            raise ValueError(f"stage must be 1 or 2, got {stage}")
        super().__init__(f"pik_stage{stage}", params_file=params_file, **kwargs)
        p = self.params
        if p["stage"] != stage:
            raise ParameterError(f"{self.get_name()}: parameter stage = {p['stage']} != {stage}")
        self.stage = stage
        self.ik = PrioritizedIK(self.nao, self.pattern.ik, solver=p["solver"] or None)
        q0 = standing_configuration(self.nao, self.ik, self.pattern)
        if p["ik_try_max"] >= 0:
            self.ik.params = dataclasses.replace(self.ik.params, try_max=p["ik_try_max"])
        self.accuracy = Accuracy(p["accept_position"], p["accept_orientation"], p["accept_gaze"])
        self.stream = PikStream(self.nao, self.ik, q0)
        self.safe_q = q0.copy()
        self.fault: str | None = None
        self.counts = {"samples": 0, "not_converged": 0, "iterations": 0}
        self._tasks: dict[int, tuple | None] = {}
        self._gaze: dict[int, np.ndarray] = {}
        if stage == 1:
            self.pub_q = self.publisher(STAGE1_JOINTS)
            self.pub_base = self.publisher(STAGE1_BASE)
            self.subscription(STAGE1_TASKS, self._on_tasks, raw=True)
        else:
            out = {t.name: t for t in (JOINT_COMMANDS, JOINT_COMMANDS_FEEDFORWARD)}
            self.pub_q = self.publisher(out[p["output_topic"]], deep_history=True)
            self.pub_base = self.publisher(BASE_POSE, deep_history=True)
            self.subscription(STAGE2_TASKS, self._on_tasks, raw=True)
            self.subscription(DIAGNOSTICS, self._on_diagnostics)
        self.subscription(GAZE_TARGET, self._on_gaze, raw=True)
        self.diagnostics.update("OK", "ready")

    # ------------------------------------------------------------------ inputs
    # (the streams arrive as CDR bytes, raw=True: wpg_msgs_py.cdr)
    def _on_gaze(self, data: bytes) -> None:
        stamp, _frame, p = cdr.point_stamped_from(data)
        self._gaze[sample_index(stamp, self.t_ns)] = p
        self._drain()

    def _on_tasks(self, data: bytes) -> None:
        try:
            j, com, support, feet = tasks_from_msg(data, self.t_ns)
        except PipelineError as exc:
            try:
                j = sample_index(cdr.header_of(data)[0], self.t_ns)
            except cdr.CdrError:
                j = max(self._tasks, default=-1) + 1
            self._tasks[j] = None
            self._set_fault(f"sample {j}: {exc}")
        else:
            self._tasks[j] = (com, support, feet)
        self._drain()

    def _on_diagnostics(self, msg) -> None:
        for st in msg.status:
            if st.level == DiagnosticStatus.ERROR and st.name.lstrip("/") in UPSTREAM:
                self._set_fault(f"{st.name.lstrip('/')} reported: {st.message}")

    # ------------------------------------------------------------------ solving
    def _drain(self) -> None:
        for j in sorted(self._tasks):
            if j not in self._gaze:
                break
            task = self._tasks.pop(j)
            with self.tick_timer:
                self._solve(j, task, self._gaze[j])
            for old in [g for g in self._gaze if g < j - 2]:
                del self._gaze[old]

    def _solve(self, j: int, task, gaze) -> None:
        q = None
        if self.fault is None and task is not None:
            com, support, feet = task
            try:
                res = self.stream.solve(com, support, feet, gaze)
            except Exception as exc:  # a singular target, NaN inside the solver, ...
                self._set_fault(f"sample {j}: IK failed ({type(exc).__name__}: {exc})")
            else:
                self.counts["samples"] += 1
                self.counts["iterations"] += res.iterations
                self.counts["not_converged"] += not res.converged
                fault = solution_fault(self.nao, res, self.accuracy)
                if fault is not None:
                    self._set_fault(f"sample {j}: {fault}")
                else:
                    q = res.q
        if q is None:  # hold the last safe solution
            q = self.safe_q
            self.stream.q = self.safe_q.copy()
        else:
            self.safe_q = q
        self.pub_q.publish(joint_state_cdr(q[7:], j * self.t_ns))
        self.pub_base.publish(base_pose_cdr(q, j, self.t_ns))
        if j % 100 == 0 and self.fault is None:
            self.diagnostics.update(
                "OK", "solving", sample=j, **self.counts, **self.tick_timer.values()
            )

    def _set_fault(self, message: str) -> None:
        if self.fault is None:
            self.fault = message
            self.diagnostics.update(
                "ERROR", f"{message}; holding the last safe posture", **self.counts
            )


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="python -m wpg_ros.nodes.pik_solver")
    parser.add_argument("--stage", type=int, choices=(1, 2), default=1)
    parser.add_argument("--params", default=None, help="nodes YAML (default params/nodes.yaml)")
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    return run_node(lambda: PikSolverNode(opts.stage, opts.params), argv)


if __name__ == "__main__":
    raise SystemExit(main())
