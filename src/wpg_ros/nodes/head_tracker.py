"""head_tracker: ``/landmark`` -> ``/wpg/gaze/target``, the point the head aims at, per sample.

For every stage-1 sample j (``/wpg/stage1/tasks``) it publishes the aim point of sample j + 1
(computed from sample j's stance: off the critical path of the tick), which both PIK stages use
as the gaze landmark of eq. 3.20. It starts at the default
landmark of params/pattern.yaml (the one the PIK stages' still stance faces). When a new
``/landmark`` arrives the aim turns towards it at most ``angular_speed`` rad/s, seen from the head
(approximately above the CoM target at ``head_height``), and lands on it exactly.

A landmark outside the head's reach for the current stance (HeadYaw / HeadPitch limits, relative
to the mid-stance heading, less ``range_margin``) -> WARN on /diagnostics and the aim goes to the
nearest direction the head can face. A non-finite landmark -> ERROR, ignored.
"""

from __future__ import annotations

import numpy as np

from wpg_core.footsteps import wrap_angle
from wpg_core.gaze_tracking import GazeSmoother
from wpg_msgs_py.convert import point_stamped_cdr
from wpg_msgs_py.pipeline import PipelineError, tasks_from_msg
from wpg_msgs_py.topics import GAZE_TARGET, LANDMARK, STAGE1_TASKS
from wpg_ros.runtime.node_base import WpgNode


class HeadTrackerNode(WpgNode):
    NAME = "head_tracker"

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, **kwargs)
        nao, p = self.nao, self.params
        iy, ip = nao.joint_index["HeadYaw"], nao.joint_index["HeadPitch"]
        self.gaze = GazeSmoother(
            self.pattern.landmark,
            self.pattern.sample_time,
            p["angular_speed"],
            p["head_height"],
            (nao.lower[iy], nao.upper[iy]),
            (nao.lower[ip], nao.upper[ip]),
            p["range_margin"],
        )
        self.pub = self.publisher(GAZE_TARGET)
        self._next: int | None = None
        self.subscription(LANDMARK, self._on_landmark)
        self.subscription(STAGE1_TASKS, self._on_tasks, raw=True)  # CDR bytes (wpg_msgs_py.cdr)
        self.diagnostics.update(
            "OK", "aiming at the default landmark", landmark=self.gaze.landmark.tolist()
        )

    def _on_landmark(self, msg) -> None:
        p = np.array([msg.point.x, msg.point.y, msg.point.z])
        if not np.all(np.isfinite(p)):
            self.diagnostics.update(
                "ERROR",
                f"/landmark refused: {p.tolist()} is not finite; keeping the previous landmark",
            )
            return
        self.gaze.landmark = p
        self.diagnostics.update("OK", "tracking a new landmark", landmark=p.tolist())

    def _on_tasks(self, msg) -> None:
        with self.tick_timer:
            self._tasks(msg)

    def _tasks(self, msg) -> None:
        """Tasks of sample j -> the aim of sample j + 1 (and of j itself for the first one), so
        that the aim a PIK stage waits for is ready one sample before its task stack."""
        try:
            j, com, support, feet = tasks_from_msg(msg, self.t_ns)
        except PipelineError as exc:
            self.diagnostics.update("ERROR", f"stage-1 tasks refused: {exc}")
            return
        if self._next is None:
            self.pub.publish(point_stamped_cdr(self.gaze.aim, j * self.t_ns))
        elif j != self._next:
            self.diagnostics.update(
                "ERROR", f"stage-1 tasks of sample {j} arrived, expected {self._next}"
            )
        self._next = j + 1
        yl, yr = feet["left"][3], feet["right"][3]
        heading = yr + 0.5 * float(wrap_angle(yl - yr))
        before = self.gaze.warning
        aim = self.gaze.next(com, heading)
        if self.gaze.warning != before:
            if self.gaze.warning:
                self.diagnostics.update("WARN", self.gaze.warning)
            else:
                self.diagnostics.update(
                    "OK", "tracking the landmark", landmark=self.gaze.landmark.tolist()
                )
        self.pub.publish(point_stamped_cdr(aim, (j + 1) * self.t_ns))
        if j % 100 == 0 and self.gaze.warning is None:
            self.diagnostics.update(
                "OK",
                "tracking the landmark",
                landmark=self.gaze.landmark.tolist(),
                **self.tick_timer.values(),
            )


main = HeadTrackerNode.main

if __name__ == "__main__":
    raise SystemExit(main())
