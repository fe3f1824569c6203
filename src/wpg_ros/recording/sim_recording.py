"""``sim.mcap`` of ``wpg simulate``: a walk played in MuJoCo as a ROS 2 MCAP bag.

Topics (stamp and log time = k T, the plan's sample time; the hold after the walk continues):

- ``/wpg/base_pose``: the plan's base (commanded); ``/wpg/base_pose/measured``: the simulator's
  true base; ``/joint_commands``: what the servos were sent (closed loop: the stabilizer's);
  ``/joint_states``: the measured joints;
- ``/wpg/zmp/reference``, ``/wpg/zmp/preview`` (the plan), ``/wpg/zmp/measured`` (FSR ZMP,
  eqs. 2.112-2.115, at the true sole poses), ``/wpg/fsr`` (the 8 FSRs, effort, LoLA order),
  ``/imu`` (attitude against gravity, gyro, accelerometer, as measured with the noise);
- closed loop: ``/wpg/stabilizer/zmp_command`` (p_cmd), ``/wpg/stabilizer/zmp_measured``
  (its FSR ZMP at the estimated soles), ``/wpg/stabilizer/dcm`` and
  ``/wpg/stabilizer/dcm_reference`` (z = 0), ``/wpg/stabilizer/base_estimate`` (the base
  from the IMU and the support foot),
  ``/wpg/stabilizer/ankle`` (JointState: the ankle corrections, rad) and ``/diagnostics`` (the
  stabilizer's status whenever it changes: OK, ERROR on a fallback to feed-forward);
- the viewer topics (:class:`wpg_ros.recording.visual.VisualRecording`): ``/robot_description``,
  ``/tf_static``, ``/tf`` of the commanded configuration (the plan's base, the joints sent to
  the servos) with the simulator's base as frame ``base_measured``, ``/wpg/markers/plan`` (the
  footsteps, the landmark) and ``/wpg/markers`` (ZMP reference / preview / real / measured,
  CoM, the support polygon, the gaze ray).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Imu, JointState

from wpg_core.joints import FSR_NAMES
from wpg_msgs_py import topics as T
from wpg_msgs_py.convert import joint_state, point_stamped, pose_stamped_from_se3, time_from_ns
from wpg_ros.recording.mcap_io import McapRosWriter
from wpg_ros.recording.visual import VisualRecording

ANKLE_NAMES = ("RAnklePitch", "RAnkleRoll", "LAnklePitch", "LAnkleRoll")
STABILIZER_TOPICS = tuple(t.name for t in T.STABILIZER_TOPICS)


def _finite(p) -> bool:
    return bool(np.all(np.isfinite(np.asarray(p, dtype=float))))


def _imu(row: np.ndarray, stamp) -> Imu:
    msg = Imu()
    msg.header.stamp = stamp
    msg.header.frame_id = "imu"
    o = msg.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in row[:4])
    g = msg.angular_velocity
    g.x, g.y, g.z = (float(v) for v in row[4:7])
    a = msg.linear_acceleration
    a.x, a.y, a.z = (float(v) for v in row[7:10])
    return msg


def _named(names, values, stamp, effort: bool = False) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    vals = [float(v) for v in values]
    if effort:
        msg.effort = vals
    else:
        msg.position = vals
    return msg


def _diagnostic(status: str, message: str, stamp) -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    st = DiagnosticStatus()
    st.name = "stabilizer"
    st.hardware_id = "wpg_simulate"
    st.level = DiagnosticStatus.ERROR if status == "fallback" else DiagnosticStatus.OK
    st.message = message or status
    st.values = [KeyValue(key="status", value=status)]
    arr.status = [st]
    return arr


def _sample_points(result, run, k: int, K: int) -> dict:
    """The marker points of sample ``k``: the plan's (while it lasts) and the measured ZMP."""
    points = {}
    if k < K:
        points["zmp/reference"] = result.zmp_ref[k]
        points["zmp/preview"] = result.zmp_pc[k]
        final = result.final
        if getattr(final, "zmp_real", None) is not None:
            points["zmp/real"] = final.zmp_real[k]
        if getattr(final, "com", None) is not None:
            points["com/corrected"] = final.com[k]
    points["zmp/measured"] = run.zmp_measured[k]
    return {ns: p for ns, p in points.items() if _finite(p)}


def _support(result, nao, k: int):
    """The support polygon of plan sample ``k`` (a planned walk's timeline), else None."""
    from wpg_core.zmp_reference import support_polygon

    timeline = result.timeline
    if getattr(timeline, "plan", None) is None or not 0 <= k < timeline.n_samples:
        return None
    return support_polygon(timeline, k, nao)


def write_sim_mcap(result, run, path: Path, sample_time: float | None = None, nao=None) -> None:
    """Every simulated sample of ``run`` (a :class:`wpg_core.physics.sim.SimRun` of the walk
    ``result``) on the topics of the module docstring (``nao``: the model, default
    ``NaoModel()``)."""
    if nao is None:
        from wpg_core.model import NaoModel

        nao = NaoModel()
    T_s = float(sample_time if sample_time is not None else result.timeline.sample_time)
    t_ns = int(round(T_s * 1e9))
    plan_q = np.asarray(result.final.q)
    K = len(plan_q)
    ex = run.extras
    closed = "stab_status" in ex
    last_status = None
    landmark = getattr(result, "landmark", None)
    with McapRosWriter(path) as bag:
        visual = VisualRecording(bag, nao)
        visual.start(0)
        plan = getattr(result.timeline, "plan", None)
        steps = [*plan.initial.values(), *plan.steps] if plan is not None else []
        visual.plan(steps, 0, landmark)
        for k in range(len(run.q)):
            t = k * t_ns
            stamp = time_from_ns(t)
            j = min(k, K - 1)
            joints = ex["commands"][k] if "commands" in ex else plan_q[j, 7:]
            q_cmd = np.concatenate([plan_q[j, :7], np.asarray(joints, dtype=float)])
            visual.sample(
                t, q_cmd, _sample_points(result, run, k, K), _support(result, nao, k), landmark
            )
            visual.measured_base(t, run.q[k, :7])
            bag.write(
                T.BASE_POSE.name, pose_stamped_from_se3(pin.XYZQUATToSE3(plan_q[j, :7]), stamp), t
            )
            bag.write(
                T.BASE_POSE_MEASURED.name,
                pose_stamped_from_se3(pin.XYZQUATToSE3(run.q[k, :7]), stamp),
                t,
            )
            if "commands" in ex:
                bag.write(T.JOINT_COMMANDS.name, joint_state(ex["commands"][k], stamp), t)
            bag.write(T.JOINT_STATES.name, joint_state(run.q[k, 7:], stamp), t)
            if k < K:
                zr, zp = result.zmp_ref[k], result.zmp_pc[k]
                if _finite(zr):
                    bag.write(T.ZMP_REFERENCE.name, point_stamped((*zr, 0.0), stamp), t)
                if _finite(zp):
                    bag.write(T.ZMP_PREVIEW.name, point_stamped((*zp, 0.0), stamp), t)
            if _finite(run.zmp_measured[k]):
                bag.write(T.ZMP_MEASURED.name, point_stamped((*run.zmp_measured[k], 0.0), stamp), t)
            bag.write(T.FSR.name, _named(FSR_NAMES, run.fsr[k], stamp, effort=True), t)
            if "imu" in ex:
                bag.write(T.IMU.name, _imu(ex["imu"][k], stamp), t)
            if not closed:
                continue
            for topic, key in (
                ("/wpg/stabilizer/zmp_command", "stab_zmp_cmd"),
                ("/wpg/stabilizer/zmp_measured", "stab_zmp_meas"),
                ("/wpg/stabilizer/dcm", "stab_dcm"),
                ("/wpg/stabilizer/dcm_reference", "stab_dcm_ref"),
            ):
                p = ex[key][k]
                if _finite(p):
                    bag.write(topic, point_stamped((*p, 0.0), stamp), t)
            base = ex["stab_base"][k]
            if _finite(base):
                bag.write(
                    "/wpg/stabilizer/base_estimate",
                    pose_stamped_from_se3(pin.XYZQUATToSE3(base), stamp),
                    t,
                )
            bag.write("/wpg/stabilizer/ankle", _named(ANKLE_NAMES, ex["stab_ankle"][k], stamp), t)
            status = str(ex["stab_status"][k])
            if status != last_status:
                message = str(ex["stab_message"][k]) if "stab_message" in ex else status
                bag.write(T.DIAGNOSTICS.name, _diagnostic(status, message, stamp), t)
                last_status = status
