"""zmp_estimator: the multibody ZMP (eqs. 2.120-2.121) of the PIK motions, sample by sample.

Two streams, each a JointState + a base PoseStamped paired by stamp:

* stage 1: ``/wpg/stage1/joint_positions`` + ``/wpg/stage1/base_pose`` -> ``/wpg/zmp/real_stage1``
  (ZMP_real1, fed back to preview_controller's stage 2);
* final: ``/joint_commands`` + ``/wpg/base_pose`` -> ``/wpg/zmp/real``.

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

from wpg_msgs_py import cdr
from wpg_msgs_py.convert import point_stamped_cdr
from wpg_msgs_py.qos import deep
from wpg_msgs_py.topics import (BASE_POSE, BASE_POSE_MEASURED, JOINT_COMMANDS, JOINT_STATES,
                                STAGE1_BASE, STAGE1_JOINTS, ZMP_MEASURED, ZMP_REAL,
                                ZMP_REAL_STAGE1)

from wpg_ros.runtime.node_base import WpgNode, run_node
from wpg_msgs_py.pipeline import (NODES_PARAMS, PipelineError, TickTimer, base_from_msg, deep_publisher,
                       load_pattern, period_ns, sample_index)


class ZmpStream:
    """Pairs joints and base by sample, emits ZMP(j) once q(j + 1) is known."""

    def __init__(self, nao, sample_time: float, p_z: float):
        from wpg_core.zmp_estimation import multibody_zmp_central

        self._zmp = multibody_zmp_central
        self.nao, self.T, self.p_z = nao, sample_time, p_z
        self.data = nao.model.createData()
        self._joints: dict[int, np.ndarray] = {}
        self._base: dict[int, np.ndarray] = {}
        self.q: dict[int, np.ndarray] = {}
        self.first: int | None = None
        self.next = None                  # next sample whose ZMP is due

    def add(self, j: int, joints=None, base=None) -> list[tuple[int, np.ndarray]]:
        if joints is not None:
            self._joints[j] = joints
        if base is not None:
            self._base[j] = base
        if j in self._joints and j in self._base:
            self.q[j] = np.concatenate([self._base.pop(j), self._joints.pop(j)])
            if self.first is None:
                self.first = self.next = j
        out = []
        while self.next is not None and self.next + 1 in self.q:
            k = self.next
            prev = self.q[k - 1] if k - 1 in self.q else self.q[k]
            out.append((k, self._zmp(self.nao.model, self.data, prev, self.q[k], self.q[k + 1],
                                     self.T, self.p_z)))
            self.q.pop(k - 1, None)
            self.next = k + 1
        return out


#: measured parts (FSR, joints, base) kept waiting for the rest of their stamp
PENDING_STAMPS = 20


class MeasuredZmp:
    """Pairs FSR readings, measured joints and measured base pose of one stamp -> FSR ZMP."""

    def __init__(self, nao, p_z: float):
        import pinocchio as pin

        self._pin, self.nao, self.p_z = pin, nao, p_z
        self.data = nao.model.createData()
        self._parts: dict[int, dict[str, np.ndarray]] = {}

    def add(self, t_ns: int, **part) -> tuple[np.ndarray, float] | None:
        """The ZMP (2,) and load once all three parts of ``t_ns`` arrived (else None)."""
        from wpg_core.zmp_estimation import zmp_from_fsr

        parts = self._parts.setdefault(t_ns, {})
        parts.update(part)
        if len(parts) < 3:
            while len(self._parts) > PENDING_STAMPS:       # a part that never came
                del self._parts[min(self._parts)]
            return None
        del self._parts[t_ns]
        for old in [t for t in self._parts if t < t_ns]:      # stale halves
            del self._parts[old]
        q = np.concatenate([parts["base"], parts["joints"]])
        self._pin.framesForwardKinematics(self.nao.model, self.data, q)
        soles = {side: self.data.oMf[self.nao.frame_id[frame]]
                 for side, frame in (("left", "l_sole"), ("right", "r_sole"))}
        fsr = parts["fsr"]                                     # LoLA order: L FL FR RL RR, R ...
        return zmp_from_fsr(self.nao, soles, {"left": fsr[:4], "right": fsr[4:8]}, self.p_z)


class ZmpEstimatorNode(WpgNode):
    def __init__(self, params_file=NODES_PARAMS, **kwargs):
        super().__init__("zmp_estimator", params_file=params_file, section="zmp_estimator",
                         **kwargs)
        from wpg_core.model import NaoModel

        self.pattern = load_pattern(self.params["pattern_params"])
        self.t_ns = period_ns(self.pattern)
        nao = NaoModel(self.params["model_params"] or None)
        T, p_z = self.pattern.sample_time, self.pattern.zmp_height
        self.streams = {1: ZmpStream(nao, T, p_z), 2: ZmpStream(nao, T, p_z)}
        self.timer_tick = TickTimer()
        self.pubs = {1: self.publisher(ZMP_REAL_STAGE1), 2: deep_publisher(self, ZMP_REAL)}
        self.measured = MeasuredZmp(nao, p_z)
        self.pub_measured = self.publisher(ZMP_MEASURED)
        from wpg_ros.hal.sensors import FSR

        self.subscription(FSR, self._measured_cb("fsr"), qos=deep(FSR.qos), raw=True)
        self._measured_subs = None    # /joint_states, measured base: from the first FSR reading
        for stage, (jt, bt) in {1: (STAGE1_JOINTS, STAGE1_BASE),
                                2: (JOINT_COMMANDS, BASE_POSE)}.items():   # CDR bytes
            self.subscription(jt, self._part_cb(stage, "joints"), qos=deep(jt.qos), raw=True)
            self.subscription(bt, self._part_cb(stage, "base"), qos=deep(bt.qos), raw=True)
        self.diagnostics.update("OK", "ready")

    def _part_cb(self, stage: int, part: str):
        """Callback feeding one half (``joints`` or ``base``) of stage ``stage``'s samples."""
        from wpg_msgs_py.convert import joint_positions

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
            with self.timer_tick:
                self._emit(stage, self.streams[stage].add(j, **{part: value}))
        return cb

    def _measured_cb(self, part: str):
        """Callback feeding one part of the measured ZMP (all three as CDR bytes, raw=True)."""
        from wpg_msgs_py.convert import joint_positions

        def cb(msg: bytes):
            if part == "fsr" and self._measured_subs is None:
                # a robot with foot sensors: now follow its joints and base too (a kinematic
                # HAL has no FSRs, and /joint_states every tick would cost for nothing)
                self._measured_subs = (
                    self.subscription(JOINT_STATES, self._measured_cb("joints"),
                                      qos=deep(JOINT_STATES.qos), raw=True),
                    self.subscription(BASE_POSE_MEASURED, self._measured_cb("base"),
                                      qos=deep(BASE_POSE_MEASURED.qos), raw=True))
            try:
                if part == "fsr":
                    value = cdr.joint_state_from(msg)[5]               # the forces, in effort
                    if value.shape != (8,) or not np.all(np.isfinite(value)):
                        raise ValueError(f"/wpg/fsr needs 8 finite forces, got {list(value)}")
                elif part == "joints":
                    value = joint_positions(msg)
                else:
                    value = base_from_msg(msg)
                stamp = cdr.header_of(msg)[0]
                out = self.measured.add(stamp, **{part: value})
            except (ValueError, PipelineError) as exc:   # no foot loaded, bad message
                self.diagnostics.update("WARN", f"measured ZMP: {exc}")
                return
            if out is not None:
                zmp, _load = out
                self.pub_measured.publish(point_stamped_cdr(
                    [zmp[0], zmp[1], self.pattern.zmp_height], stamp))
        return cb

    def _emit(self, stage: int, zmps) -> None:
        for j, z in zmps:
            if not np.all(np.isfinite(z)):
                self.diagnostics.update("ERROR", f"stage {stage} ZMP of sample {j} is not finite")
                continue
            self.pubs[stage].publish(point_stamped_cdr([z[0], z[1], self.pattern.zmp_height],
                                                       j * self.t_ns))
            if stage == 1 and j % 100 == 0:
                self.diagnostics.update("OK", "estimating", sample=j,
                                        **self.timer_tick.values())


def main(args=None) -> int:
    return run_node(ZmpEstimatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
