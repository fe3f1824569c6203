"""stabilizer: the balance stabilizer (wpg_core.stabilizer) in the node suite, closed loop.

In closed loop (``wpg demo --closed-loop``) pik_stage2 publishes its feed-forward commands on
``/wpg/joint_commands/feedforward`` (its ``output_topic``) and this node, nao_hal's one
``commander``, turns each sample into ``/joint_commands``: the feed-forward q_ff(j) corrected
from the robot's own sensors (``/joint_states``, ``/wpg/fsr``, ``/imu``) against the plan
(``/wpg/base_pose``, ``/wpg/zmp/preview`` = ZMP_pc, support and phase of ``/wpg/footsteps``).
Time alignment and readiness: :mod:`wpg_core.stabilizer_stream` (command j from the
measurement stamped jT, reference = the plan of sample j − 1, as ``wpg simulate
--closed-loop``; ``command_lead`` 1 in real time: command j from the measurement of tick j − 1,
so that it is made a period before it is due).

Published each tick beside /joint_commands (same stamp): ``/wpg/stabilizer/zmp_command``,
``zmp_measured``, ``dcm``, ``dcm_reference``, ``base_estimate``, ``ankle`` (when computed).

Faults: a sensor without a reading for ``sensor_timeout`` s of sample time (a dead IMU topic,
dead /joint_states), or an impossible reading (NaN FSR, a zero quaternion) -> ERROR on
/diagnostics naming it, and the command falls back to the feed-forward, reached under the
joint velocity limits (never a jump; wpg_core.stabilizer); OK again when the data returns.
``enabled: false`` in the stabilizer YAML: /joint_commands is the feed-forward, bit for bit.

Run: ``wpg node stabilizer [--ros-args -p stabilizer_params:=FILE]``.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock, ClockType

from wpg_core.config import ParamsError
from wpg_core.footsteps import FootstepError
from wpg_core.online import ScheduleError
from wpg_core.stabilizer import Stabilizer, StabilizerOutput, load_stabilizer_params
from wpg_core.stabilizer_stream import FSR as FSR_KEY
from wpg_core.stabilizer_stream import IMU as IMU_KEY
from wpg_core.stabilizer_stream import JOINTS, StabilizerStream
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import joint_positions, joint_state_cdr, point_stamped_cdr, time_to_ns
from wpg_msgs_py.pipeline import PipelineError, base_from_msg, plan_from_footsteps, sample_index
from wpg_msgs_py.qos import deep
from wpg_msgs_py.topics import (
    BASE_POSE,
    FOOTSTEPS,
    FRAME_WORLD,
    FSR,
    IMU,
    JOINT_COMMANDS,
    JOINT_COMMANDS_FEEDFORWARD,
    JOINT_STATES,
    STAB_ANKLE,
    STAB_BASE_ESTIMATE,
    STAB_DCM,
    STAB_DCM_REFERENCE,
    STAB_ZMP_COMMAND,
    STAB_ZMP_MEASURED,
    STABILIZER_TOPICS,
    ZMP_PREVIEW,
)
from wpg_ros.runtime.node_base import WpgNode
from wpg_ros.runtime.parameters import ParameterError

ANKLE_NAMES = ("RAnklePitch", "RAnkleRoll", "LAnklePitch", "LAnkleRoll")
LABELS = {JOINTS: JOINT_STATES.name, FSR_KEY: FSR.name, IMU_KEY: IMU.name}


class StabilizerNode(WpgNode):
    NAME = "stabilizer"

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, **kwargs)
        p = self.params
        try:
            sp = load_stabilizer_params(p["stabilizer_params"] or None)
        except ParamsError as exc:
            raise ParameterError(f"stabilizer_params: {exc}") from None
        self.stabilizer = Stabilizer(sp, self.nao, self.pattern.sample_time)
        self.stream = StabilizerStream(
            self.t_ns,
            self.pattern,
            timeout=p["sensor_timeout"],
            wait=p["sensor_wait"],
            sensors=sp.enabled,
            labels=LABELS,
            lead=p["command_lead"],
        )
        self.status: str | None = None
        self.counts = {
            "commands": 0,
            "fallback_ticks": 0,
            "clamped_ticks": 0,
            "late_reading_ticks": 0,
        }
        self.pub_cmd = self.publisher(JOINT_COMMANDS, deep_history=True)
        self.pubs = {t.name: self.publisher(t, deep_history=True) for t in STABILIZER_TOPICS}
        # the sensors first (CDR bytes but the IMU; each tick's readings come before its
        # feed-forward), then the plan; the per-sample streams with a deep history
        if sp.enabled:
            self.subscription(JOINT_STATES, self._on_joints, raw=True)
            self.subscription(FSR, self._on_fsr, raw=True)
            self.subscription(IMU, self._on_imu)
        self.subscription(FOOTSTEPS, self._on_footsteps, raw=True)
        for topic, cb in (
            (ZMP_PREVIEW, self._on_zmp),
            (BASE_POSE, self._on_base),
            (JOINT_COMMANDS_FEEDFORWARD, self._on_feedforward),
        ):
            self.subscription(topic, cb, raw=True, qos=deep(topic.qos))
        # a tick waiting for a late reading (wpg_core.stabilizer_stream): re-checked on this
        # timer, running only while one waits
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # (not /clock: lock-step waits on us)
        self.timer = self.create_timer(max(p["sensor_wait"], 1e-3), self._drain, clock=steady)
        self.timer.cancel()
        self.diagnostics.update(
            "OK", "waiting for the feed-forward" if sp.enabled else "off: the feed-forward"
        )

    # ------------------------------------------------------------------ inputs
    def _sample(self, data: bytes, what: str) -> int | None:
        try:
            return sample_index(cdr.header_of(data)[0], self.t_ns)
        except (ValueError, cdr.CdrError) as exc:
            self.diagnostics.update("ERROR", f"{what} refused: {exc}")
            return None

    def _on_feedforward(self, data: bytes) -> None:
        j = self._sample(data, JOINT_COMMANDS_FEEDFORWARD.name)
        if j is None:
            return
        try:
            self.stream.add_feedforward(j, joint_positions(data))
        except ValueError as exc:
            self.diagnostics.update("ERROR", f"{JOINT_COMMANDS_FEEDFORWARD.name} refused: {exc}")
            return
        self._drain()

    def _on_base(self, data: bytes) -> None:
        j = self._sample(data, BASE_POSE.name)
        if j is None:
            return
        try:
            self.stream.add_base(j, base_from_msg(data))
        except (ValueError, PipelineError) as exc:
            self.diagnostics.update("ERROR", f"{BASE_POSE.name} refused: {exc}")
            return
        self._drain()

    def _on_zmp(self, data: bytes) -> None:
        try:
            stamp, _frame, p = cdr.point_stamped_from(data)
        except cdr.CdrError as exc:
            self.diagnostics.update("WARN", f"{ZMP_PREVIEW.name} refused: {exc}")
            return
        if np.all(np.isfinite(p)):  # (else an earlier sample's, or the plan's ZMP_ref)
            self.stream.add_zmp(sample_index(stamp, self.t_ns), p)

    def _on_footsteps(self, data: bytes) -> None:
        try:
            start = sample_index(cdr.header_of(data)[0], self.t_ns)
            self.stream.set_plan(plan_from_footsteps(data), start)
        except (ValueError, FootstepError, ScheduleError) as exc:
            self.diagnostics.update("WARN", f"plan not followed (support and phase): {exc}")

    def _on_joints(self, data: bytes) -> None:
        try:
            self.stream.add_joints(cdr.header_of(data)[0], joint_positions(data))
        except ValueError as exc:  # (never counted as seen: it goes stale)
            self.diagnostics.update("WARN", f"{JOINT_STATES.name} refused: {exc}")
            return
        self._drain()

    def _on_fsr(self, data: bytes) -> None:
        try:
            stamp, _f, _n, _p, _v, forces = cdr.joint_state_from(data)
        except cdr.CdrError as exc:
            self.diagnostics.update("WARN", f"{FSR.name} refused: {exc}")
            return
        self.stream.add_fsr(stamp, forces)  # NaN or negative: the stabilizer falls back
        self._drain()

    def _on_imu(self, msg) -> None:
        o, w = msg.orientation, msg.angular_velocity
        self.stream.add_imu(time_to_ns(msg.header.stamp), [o.x, o.y, o.z, o.w], [w.x, w.y, w.z])
        self._drain()

    # ------------------------------------------------------------------ one tick
    def _drain(self) -> None:
        for tick in self.stream.ready():
            with self.tick_timer:
                if self.stabilizer.last_command is None:  # the robot stands at the first sample
                    self.stabilizer.last_command = tick.reference.command.copy()
                out = self.stabilizer.step(tick.measurement, tick.reference)
                self._publish(tick.j, out)
            if tick.late:
                self.counts["late_reading_ticks"] += 1
                self.diagnostics.values["last_late"] = f"{tick.j}: {', '.join(tick.late)}"
            self._report(tick.j, out, tick.missing, tick.starting)
        if self.stream.pending() is not None:
            if self.timer.is_canceled():
                self.timer.reset()
        elif not self.timer.is_canceled():
            self.timer.cancel()

    def _publish(self, j: int, out: StabilizerOutput) -> None:
        stamp = j * self.t_ns
        self.pub_cmd.publish(joint_state_cdr(out.command, stamp))
        if out.status != "ok":
            return
        for topic, p in (
            (STAB_ZMP_COMMAND, out.zmp_command),
            (STAB_ZMP_MEASURED, out.zmp_measured),
            (STAB_DCM, out.dcm),
            (STAB_DCM_REFERENCE, out.dcm_reference),
        ):
            if np.all(np.isfinite(p)):
                self.pubs[topic.name].publish(point_stamped_cdr([p[0], p[1], 0.0], stamp))
        b = out.base  # [x y z qx qy qz qw]
        if np.all(np.isfinite(b)):
            self.pubs[STAB_BASE_ESTIMATE.name].publish(
                cdr.pose_stamped(stamp, FRAME_WORLD, b[:3], b[3:7])
            )
        self.pubs[STAB_ANKLE.name].publish(joint_state_cdr(out.ankle, stamp, ANKLE_NAMES))

    def _report(self, j: int, out: StabilizerOutput, missing: str, starting: bool) -> None:
        c = self.counts
        c["commands"] += 1
        c["fallback_ticks"] += out.status == "fallback" and not starting
        c["clamped_ticks"] += out.clamped
        values = dict(c, sample=j, **self.tick_timer.values())
        if starting:  # the feed-forward until every sensor has been heard from
            self.diagnostics.update("OK", "starting: waiting for the sensors", **values)
        elif out.status == "fallback":
            why = missing or out.message
            self.diagnostics.update(
                DiagnosticStatus.ERROR, f"fallback to feed-forward: {why}", **values
            )
        elif out.status != self.status or j % 100 == 0:
            text = "stabilizing" if out.status == "ok" else "off: the feed-forward"
            if self.status == "fallback":
                text += " (the sensor data is back)"
            self.diagnostics.update("OK", text, **values)
        self.status = "starting" if starting else out.status


main = StabilizerNode.main

if __name__ == "__main__":
    raise SystemExit(main())
