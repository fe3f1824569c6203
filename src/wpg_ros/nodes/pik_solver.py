"""pik_solver: one prioritized-IK stage (wpg_core.pattern.PikStream) sample by sample.

``stage`` 1: ``/wpg/stage1/tasks`` -> ``/wpg/stage1/joint_positions`` + ``/wpg/stage1/base_pose``;
``stage`` 2: ``/wpg/stage2/tasks`` -> ``/joint_commands`` + ``/wpg/base_pose`` (contract). The gaze
target of sample j comes from ``/wpg/gaze/target`` (head_tracker) with the same stamp; a task
waits for it. Both stages start from the same still stance
(:func:`wpg_core.pattern.start_configuration` of the initial soles, gaze at the default
landmark of params/pattern.yaml, as the offline generator), warm-start every sample from the
previous solution.

Faults: a task stack with a non-finite target, an IK that does not converge (and ends with a task
error above the accuracy targets ``accept_*``: 1 mm, 0.5 deg, 1 deg; a near miss is used and
counted), or a non-finite or out-of-limits solution -> the previous safe solution is published again, ERROR on /diagnostics,
and the node holds that posture for the rest of the run (the walk stops; restart to walk again).
Stage 2 also holds when a stage-1 node reports ERROR. No published joint angle is ever outside
the model's limits.

Run one stage: ``python -m wpg_ros.nodes.pik_solver --stage 2 [--ros-args ...]`` or ``wpg node pik_stage2``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.utilities import remove_ros_args

from wpg_msgs_py import cdr
from wpg_msgs_py.convert import JOINT_NAMES, joint_state_cdr
from wpg_msgs_py.topics import (BASE_POSE, DIAGNOSTICS, GAZE_TARGET, JOINT_COMMANDS,
                                STAGE1_BASE, STAGE1_JOINTS, STAGE1_TASKS, STAGE2_TASKS)

from wpg_ros.runtime.node_base import WpgNode, run_node
from wpg_msgs_py.pipeline import (NODES_PARAMS, PipelineError, TickTimer, base_pose_cdr, deep_publisher,
                       load_pattern, period_ns, sample_index, tasks_from_msg)

#: stage-2 holds when one of these reports ERROR (their faults make stage-2 input unsafe)
UPSTREAM = ("pik_stage1", "zmp_estimator", "preview_controller")


class PikSolverNode(WpgNode):
    def __init__(self, stage: int = 1, params_file=NODES_PARAMS, **kwargs):
        if stage not in (1, 2):
            raise ValueError(f"stage must be 1 or 2, got {stage}")
        name = f"pik_stage{stage}"
        super().__init__(name, params_file=params_file, section=name, **kwargs)
        from wpg_core.footsteps import initial_stance
        from wpg_core.ik import PrioritizedIK
        from wpg_core.model import NaoModel
        from wpg_core.pattern import PikStream, start_configuration

        if int(self.params["stage"]) != stage:
            raise ValueError(f"{name}: parameter stage = {self.params['stage']} != {stage}")
        self.stage = stage
        self.pattern = load_pattern(self.params["pattern_params"])
        self.t_ns = period_ns(self.pattern)
        self.nao = NaoModel(self.params["model_params"] or None)
        self.ik = PrioritizedIK(self.nao, self.pattern.ik, solver=self.params["solver"] or None)
        st = initial_stance()
        feet = {s: np.array([st[s].x, st[s].y, 0.0, st[s].theta]) for s in st}
        q0 = start_configuration(self.nao, self.ik, self.pattern, feet,
                                 np.asarray(self.pattern.landmark, dtype=float))
        try_max = int(self.params["ik_try_max"])
        if try_max >= 0:
            self.ik.params = dataclasses.replace(self.ik.params, try_max=try_max)
        self.accept = {k: float(self.params[f"accept_{k}"])
                       for k in ("position", "orientation", "gaze")}
        self.stream = PikStream(self.nao, self.ik, q0)
        self.safe_q = q0.copy()
        self.fault: str | None = None
        self.counts = {"samples": 0, "not_converged": 0, "iterations": 0}
        self._tasks: dict[int, tuple] = {}
        self._gaze: dict[int, np.ndarray] = {}
        self.timer_tick = TickTimer()
        if stage == 1:
            self.pub_q = self.publisher(STAGE1_JOINTS)
            self.pub_base = self.publisher(STAGE1_BASE)
            self.subscription(STAGE1_TASKS, self._on_tasks, raw=True)
        else:
            self.pub_q = deep_publisher(self, JOINT_COMMANDS)
            self.pub_base = deep_publisher(self, BASE_POSE)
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
            with self.timer_tick:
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
                joints = res.q[7:]
                if not np.all(np.isfinite(res.q)):
                    self._set_fault(f"sample {j}: IK gave a non-finite configuration")
                elif not np.all(self.nao.within_limits(joints)):
                    bad = [JOINT_NAMES[i] for i in np.flatnonzero(~self.nao.within_limits(joints))]
                    self._set_fault(f"sample {j}: IK solution outside the limits of "
                                    f"{', '.join(bad)}")
                elif not res.converged and not self._acceptable(res.errors):
                    self.counts["not_converged"] += 1
                    errs = ", ".join(f"{k} {v:.2g}" for k, v in res.errors.items())
                    self._set_fault(f"sample {j}: IK did not converge in {res.iterations} "
                                    f"iterations ({errs})")
                else:
                    if not res.converged:     # within the accuracy targets: use it, count it
                        self.counts["not_converged"] += 1
                    q = res.q
        if q is None:                      # hold the last safe solution
            q = self.safe_q
            self.stream.q = self.safe_q.copy()
        else:
            self.safe_q = q
        self.pub_q.publish(joint_state_cdr(q[7:], j * self.t_ns))
        self.pub_base.publish(base_pose_cdr(q, j, self.t_ns))
        if j % 100 == 0 and self.fault is None:
            self.diagnostics.update("OK", "solving", sample=j, **self.counts,
                                    **self.timer_tick.values())

    def _acceptable(self, errors: dict) -> bool:
        """A non-converged IK result still within the accuracy targets (params accept_*)."""
        for task, err in errors.items():
            if task == "posture":
                continue
            limit = (self.accept["gaze"] if task == "gaze" else self.accept["orientation"]
                     if task.endswith("orientation") else self.accept["position"])
            if not err <= limit:
                return False
        return True

    def _set_fault(self, message: str) -> None:
        if self.fault is None:
            self.fault = message
            self.diagnostics.update("ERROR", f"{message}; holding the last safe posture",
                                    **self.counts)


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="python -m wpg_ros.nodes.pik_solver")
    parser.add_argument("--stage", type=int, choices=(1, 2), default=1)
    parser.add_argument("--params", default=None, help="nodes YAML (default params/nodes.yaml)")
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    return run_node(lambda: PikSolverNode(opts.stage, opts.params or NODES_PARAMS), argv)


if __name__ == "__main__":
    raise SystemExit(main())
