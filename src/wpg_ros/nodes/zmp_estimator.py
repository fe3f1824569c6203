"""zmp_estimator: the multibody ZMP (eqs. 2.120-2.121) of the PIK motions, sample by sample.

Two streams, each a JointState + a base PoseStamped paired by stamp:

* stage 1: ``/wpg/stage1/joint_positions`` + ``/wpg/stage1/base_pose`` -> ``/wpg/zmp/real_stage1``
  (ZMP_real1, fed back to preview_controller's stage 2);
* final: ``/joint_commands`` (``joints_topic``; closed loop: the feed-forward
  ``/wpg/joint_commands/feedforward``, the pattern's stage-2 motion) + ``/wpg/base_pose`` ->
  ``/wpg/zmp/real``.

ZMP of sample j from q(j − 1), q(j), q(j + 1) with central differences, exactly the formula of
the offline ``wpg_core.pattern.walk_zmp``; the first sample of a stream uses q(−1) = q(0) (the
robot stood still before). So ZMP(j) is published when q(j + 1) arrives.

Measured: when the robot (or the MuJoCo backend) has foot sensors, ``/wpg/fsr`` (the 8 FSR
forces) + ``/joint_states`` + ``/wpg/base_pose/measured`` of one stamp give the sole poses (FK)
and the ZMP of eqs. 2.112-2.115 (``wpg_core.zmp_estimation.zmp_from_fsr``) on
``/wpg/zmp/measured``.
"""

from __future__ import annotations

import numpy as np

from wpg_core.zmp_streams import MeasuredZmp, ZmpStream
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import joint_positions, point_stamped_cdr
from wpg_msgs_py.pipeline import PipelineError, base_from_msg, sample_index
from wpg_msgs_py.qos import deep
from wpg_msgs_py.topics import (
    BASE_POSE,
    BASE_POSE_MEASURED,
    FSR,
    JOINT_COMMANDS,
    JOINT_COMMANDS_FEEDFORWARD,
    JOINT_STATES,
    STAGE1_BASE,
    STAGE1_JOINTS,
    ZMP_MEASURED,
    ZMP_REAL,
    ZMP_REAL_STAGE1,
)
from wpg_ros.runtime.node_base import WpgNode


class ZmpEstimatorNode(WpgNode):
    NAME = "zmp_estimator"

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, **kwargs)
        T, p_z = self.pattern.sample_time, self.pattern.zmp_height
        self.streams = {1: ZmpStream(self.nao, T, p_z), 2: ZmpStream(self.nao, T, p_z)}
        self.pubs = {
            1: self.publisher(ZMP_REAL_STAGE1),
            2: self.publisher(ZMP_REAL, deep_history=True),
        }
        self.measured = MeasuredZmp(self.nao, p_z)
        self.pub_measured = self.publisher(ZMP_MEASURED)
        self._deep_subscription(FSR, self._measured_cb("fsr"))
        self._measured_subs = None  # /joint_states, measured base: from the first FSR reading
        final = {t.name: t for t in (JOINT_COMMANDS, JOINT_COMMANDS_FEEDFORWARD)}
        for stage, (jt, bt) in {
            1: (STAGE1_JOINTS, STAGE1_BASE),
            2: (final[self.params["joints_topic"]], BASE_POSE),
        }.items():  # CDR bytes
            self._deep_subscription(jt, self._part_cb(stage, "joints"))
            self._deep_subscription(bt, self._part_cb(stage, "base"))
        self.diagnostics.update("OK", "ready")

    def _deep_subscription(self, topic, callback):
        """CDR bytes (raw) with a deep history: every sample of a stream must arrive."""
        return self.subscription(topic, callback, qos=deep(topic.qos), raw=True)

    def _part_cb(self, stage: int, part: str):
        """Callback feeding one half (``joints`` or ``base``) of stage ``stage``'s samples."""
        parse = joint_positions if part == "joints" else base_from_msg

        def cb(data: bytes):
            try:
                j = sample_index(cdr.header_of(data)[0], self.t_ns)
            except ValueError as exc:
                self.diagnostics.update("ERROR", f"stage {stage} {part}: {exc}")
                return
            try:
                value = parse(data)
            except (ValueError, PipelineError) as exc:
                self.diagnostics.update("ERROR", f"stage {stage} {part} of sample {j}: {exc}")
                return
            with self.tick_timer:
                self._emit(stage, self.streams[stage].add(j, **{part: value}))

        return cb

    def _measured_cb(self, part: str):
        """Callback feeding one part of the measured ZMP (all three as CDR bytes, raw=True)."""

        def cb(msg: bytes):
            if part == "fsr" and self._measured_subs is None:
                # a robot with foot sensors: now follow its joints and base too (a kinematic
                # HAL has no FSRs, and /joint_states every tick would cost for nothing)
                self._measured_subs = (
                    self._deep_subscription(JOINT_STATES, self._measured_cb("joints")),
                    self._deep_subscription(BASE_POSE_MEASURED, self._measured_cb("base")),
                )
            try:
                if part == "fsr":
                    value = cdr.joint_state_from(msg)[5]  # the forces, in effort
                    if value.shape != (8,) or not np.all(np.isfinite(value)):
                        forces = np.asarray(value, float).tolist()
                        raise ValueError(f"/wpg/fsr needs 8 finite forces, got {forces}")
                elif part == "joints":
                    value = joint_positions(msg)
                else:
                    value = base_from_msg(msg)
                stamp = cdr.header_of(msg)[0]
                out = self.measured.add(stamp, **{part: value})
            except (ValueError, PipelineError) as exc:  # no foot loaded, bad message
                self.diagnostics.update("WARN", f"measured ZMP: {exc}")
                return
            if out is not None:
                zmp, _load = out
                self.pub_measured.publish(
                    point_stamped_cdr([zmp[0], zmp[1], self.pattern.zmp_height], stamp)
                )

        return cb

    def _emit(self, stage: int, zmps) -> None:
        for j, z in zmps:
            if not np.all(np.isfinite(z)):
                self.diagnostics.update("ERROR", f"stage {stage} ZMP of sample {j} is not finite")
                continue
            self.pubs[stage].publish(
                point_stamped_cdr([z[0], z[1], self.pattern.zmp_height], j * self.t_ns)
            )
            if stage == 1 and j % 100 == 0:
                self.diagnostics.update("OK", "estimating", sample=j, **self.tick_timer.values())


main = ZmpEstimatorNode.main

if __name__ == "__main__":
    raise SystemExit(main())
