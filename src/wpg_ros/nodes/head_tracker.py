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

import math

import numpy as np

from wpg_core.footsteps import wrap_angle
from wpg_msgs_py.convert import point_stamped_cdr
from wpg_msgs_py.topics import GAZE_TARGET, LANDMARK, STAGE1_TASKS

from wpg_ros.runtime.node_base import WpgNode, run_node
from wpg_msgs_py.pipeline import (NODES_PARAMS, PipelineError, TickTimer, load_pattern, period_ns,
                       tasks_from_msg)


class GazeSmoother:
    """The aim point, sample by sample (numpy only)."""

    def __init__(self, start, sample_time: float, angular_speed: float, head_height: float,
                 yaw_range, pitch_range, margin: float):
        self.aim = np.array(start, dtype=float)
        self.landmark = self.aim.copy()
        self.step = float(angular_speed) * float(sample_time)
        self.h = float(head_height)
        self.yaw_range = (yaw_range[0] + margin, yaw_range[1] - margin)
        self.pitch_range = (pitch_range[0] + margin, pitch_range[1] - margin)
        self.warning: str | None = None

    def reachable_target(self, head: np.ndarray, heading: float) -> np.ndarray:
        """The landmark, or the nearest point the head can face (and set ``warning``)."""
        d = self.landmark - head
        dist = float(np.linalg.norm(d))
        yaw = float(wrap_angle(math.atan2(d[1], d[0]) - heading))
        pitch = -math.atan2(d[2], math.hypot(d[0], d[1]))      # ZYX: looking up is < 0
        cy = min(max(yaw, self.yaw_range[0]), self.yaw_range[1])
        cp = min(max(pitch, self.pitch_range[0]), self.pitch_range[1])
        if cy == yaw and cp == pitch:
            self.warning = None
            return self.landmark
        self.warning = (f"landmark {self.landmark.round(3).tolist()} is outside the head's range "
                        f"(yaw {math.degrees(yaw):.0f} deg, pitch {math.degrees(pitch):.0f} deg "
                        f"from the stance; limits yaw {math.degrees(self.yaw_range[0]):.0f}.."
                        f"{math.degrees(self.yaw_range[1]):.0f}, pitch "
                        f"{math.degrees(self.pitch_range[0]):.0f}.."
                        f"{math.degrees(self.pitch_range[1]):.0f} deg): aiming at the nearest "
                        f"reachable direction")
        a = heading + cy
        u = np.array([math.cos(a) * math.cos(cp), math.sin(a) * math.cos(cp), -math.sin(cp)])
        return head + dist * u

    def next(self, com: np.ndarray, heading: float) -> np.ndarray:
        head = np.array([com[0], com[1], self.h])
        target = self.reachable_target(head, heading)
        if np.array_equal(target, self.aim):
            return self.aim
        u, v = self.aim - head, target - head
        nu, nv = np.linalg.norm(u), np.linalg.norm(v)
        if nu < 1e-9 or nv < 1e-9:
            self.aim = target.copy()
            return self.aim
        cos = float(np.clip(u @ v / (nu * nv), -1.0, 1.0))
        angle = math.acos(cos)
        if angle <= self.step:
            self.aim = target.copy()
            return self.aim
        # slerp of the direction by `step`, distance interpolated alike
        s = self.step / angle
        uu, vv = u / nu, v / nv
        w = vv - cos * uu
        nw = np.linalg.norm(w)
        if nw < 1e-12:                      # opposite directions: turn about z
            w = np.array([-uu[1], uu[0], 0.0])
            nw = np.linalg.norm(w) or 1.0
        direction = math.cos(self.step) * uu + math.sin(self.step) * (w / nw)
        self.aim = head + direction * (nu + s * (nv - nu))
        return self.aim


class HeadTrackerNode(WpgNode):
    def __init__(self, params_file=NODES_PARAMS, **kwargs):
        super().__init__("head_tracker", params_file=params_file, section="head_tracker",
                         **kwargs)
        from wpg_core.model import NaoModel

        self.pattern = load_pattern(self.params["pattern_params"])
        self.t_ns = period_ns(self.pattern)
        nao = NaoModel(self.params["model_params"] or None)
        iy, ip = nao.joint_index["HeadYaw"], nao.joint_index["HeadPitch"]
        self.gaze = GazeSmoother(self.pattern.landmark, self.pattern.sample_time,
                                 float(self.params["angular_speed"]),
                                 float(self.params["head_height"]),
                                 (nao.lower[iy], nao.upper[iy]), (nao.lower[ip], nao.upper[ip]),
                                 float(self.params["range_margin"]))
        self.pub = self.publisher(GAZE_TARGET)
        self._next: int | None = None
        self.timer_tick = TickTimer()
        self.subscription(LANDMARK, self._on_landmark)
        self.subscription(STAGE1_TASKS, self._on_tasks, raw=True)   # CDR bytes (wpg_msgs_py.cdr)
        self.diagnostics.update("OK", "aiming at the default landmark",
                                landmark=self.gaze.landmark.tolist())

    def _on_landmark(self, msg) -> None:
        p = np.array([msg.point.x, msg.point.y, msg.point.z])
        if not np.all(np.isfinite(p)):
            self.diagnostics.update("ERROR", f"/landmark refused: {p.tolist()} is not finite; "
                                    "keeping the previous landmark")
            return
        self.gaze.landmark = p
        self.diagnostics.update("OK", "tracking a new landmark", landmark=p.tolist())

    def _on_tasks(self, msg) -> None:
        with self.timer_tick:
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
            self.diagnostics.update("ERROR", f"stage-1 tasks of sample {j} arrived, expected "
                                    f"{self._next}")
        self._next = j + 1
        yl, yr = feet["left"][3], feet["right"][3]
        heading = yr + 0.5 * float(wrap_angle(yl - yr))
        before = self.gaze.warning
        aim = self.gaze.next(com, heading)
        if self.gaze.warning != before:
            if self.gaze.warning:
                self.diagnostics.update("WARN", self.gaze.warning)
            else:
                self.diagnostics.update("OK", "tracking the landmark",
                                        landmark=self.gaze.landmark.tolist())
        self.pub.publish(point_stamped_cdr(aim, (j + 1) * self.t_ns))
        if j % 100 == 0 and self.gaze.warning is None:
            self.diagnostics.update("OK", "tracking the landmark",
                                    landmark=self.gaze.landmark.tolist(), **self.timer_tick.values())


def main(args=None) -> int:
    return run_node(HeadTrackerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
