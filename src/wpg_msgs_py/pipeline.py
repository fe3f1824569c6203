"""The pipeline's own messages: sample stamps, task stacks, configurations and footstep plans.

Sample times: sample j of the walk is at t = j T (simulated time of nao_hal's /clock, integer
nanoseconds ``j * T_ns``); every node converts stamps to integer sample indices with
:func:`sample_index`, never through float seconds.

Task stacks (``/wpg/stage1/tasks``, ``/wpg/stage2/tasks``, trajectory_msgs/MultiDOFJointTrajectory):
``joint_names`` = the tasks in priority order (Table 4-2): ``com``, the support sole frame
(``r_sole``/``l_sole``), the floating sole frame; one point whose ``transforms`` are the targets
in ``world`` (CoM: translation; soles: translation + yaw quaternion); header.stamp = the sample
time.

Full configurations (joint angles + base pose) travel as a JointState plus a PoseStamped whose
orientation is pinocchio's base quaternion (x, y, z, w) copied as is, so q round-trips exactly.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, Quaternion, Transform, Vector3
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from wpg_core.footsteps import Footstep, FootstepError, FootstepPlan, other
from wpg_core.joints import JOINT_NAMES, SOLE_FRAME
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import (
    RAW,
    joint_positions,
    pose_array_from_soles,
    soles_from_pose_array,
    time_from_ns,
    time_to_ns,
    yaw_quaternion,
)
from wpg_msgs_py.topics import FRAME_WORLD

FRAME_SIDE = {v: k for k, v in SOLE_FRAME.items()}


class PipelineError(ValueError):
    """A malformed internal message (one line)."""


def period_ns(params) -> int:
    """The sample period T of ``params`` (PatternParams) in integer ns."""
    return int(round(params.sample_time * 1e9))


def sample_index(stamp, t_ns: int) -> int:
    """Integer sample index of a header stamp or of a time in integer ns (a multiple of T)."""
    ns = stamp if isinstance(stamp, int) else time_to_ns(stamp)
    j, r = divmod(ns, t_ns)
    if r > t_ns // 2:
        j += 1
    return int(j)


def stamp_of(j: int, t_ns: int):
    """The header stamp of sample j."""
    return time_from_ns(int(j) * t_ns)


# --------------------------------------------------------------------------- task stacks


def tasks_msg(j: int, t_ns: int, com, support: str, feet: dict) -> MultiDOFJointTrajectory:
    """The task stack of sample j: CoM (3,), support side, feet side -> [x, y, z, yaw]."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = stamp_of(j, t_ns)
    msg.header.frame_id = FRAME_WORLD
    floating = "left" if support == "right" else "right"
    msg.joint_names = ["com", SOLE_FRAME[support], SOLE_FRAME[floating]]
    point = MultiDOFJointTrajectoryPoint()
    c = [float(v) for v in com]
    tr = [
        Transform(
            translation=Vector3(x=c[0], y=c[1], z=c[2]),
            rotation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        )
    ]
    for side in (support, floating):
        x, y, z, yaw = (float(v) for v in feet[side])
        tr.append(Transform(translation=Vector3(x=x, y=y, z=z), rotation=yaw_quaternion(yaw)))
    point.transforms = tr
    msg.points = [point]
    return msg


def tasks_cdr(j: int, t_ns: int, com, support: str, feet: dict) -> bytes:
    """:func:`tasks_msg` serialized (CDR bytes for ``Publisher.publish``, wpg_msgs_py.cdr)."""
    floating = "left" if support == "right" else "right"
    rows = np.zeros((3, 7))
    rows[0, :3] = com
    rows[0, 6] = 1.0
    for row, side in zip(rows[1:], (support, floating)):
        x, y, z, yaw = (float(v) for v in feet[side])
        row[:3] = x, y, z
        row[5], row[6] = math.sin(0.5 * yaw), math.cos(0.5 * yaw)  # as yaw_quaternion
    return cdr.multi_dof_trajectory(
        int(j) * t_ns, FRAME_WORLD, ("com", SOLE_FRAME[support], SOLE_FRAME[floating]), rows
    )


def tasks_from_msg(msg: MultiDOFJointTrajectory | bytes, t_ns: int):
    """(j, com (3,), support side, feet side -> [x, y, z, yaw]) of a task-stack message or of
    its CDR bytes (``raw=True`` subscriptions)."""
    if isinstance(msg, RAW):
        try:
            stamp, _frame, names, points = cdr.multi_dof_trajectory_from(msg)
        except cdr.CdrError as exc:
            raise PipelineError(str(exc)) from None
    else:
        stamp, names = time_to_ns(msg.header.stamp), list(msg.joint_names)
        points = [
            np.array(
                [
                    [
                        t.translation.x,
                        t.translation.y,
                        t.translation.z,
                        t.rotation.x,
                        t.rotation.y,
                        t.rotation.z,
                        t.rotation.w,
                    ]
                    for t in p.transforms
                ]
            ).reshape(-1, 7)
            for p in msg.points
        ]
    if len(names) != 3 or names[0] != "com" or set(names[1:]) != set(FRAME_SIDE):
        raise PipelineError(
            f"task stack joint_names must be [com, support sole, floating sole], got {names}"
        )
    if len(points) != 1 or len(points[0]) != 3:
        raise PipelineError("task stack must have one point with 3 transforms")
    vals = points[0]
    if not np.all(np.isfinite(vals)):
        raise PipelineError(f"task stack of sample stamp {stamp} ns has a non-finite target")
    com = vals[0, :3].copy()
    feet = {}
    for name, v in zip(names[1:], vals[1:]):
        qx, qy, qz, qw = v[3:]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        feet[FRAME_SIDE[name]] = np.array([v[0], v[1], v[2], yaw])
    return sample_index(stamp, t_ns), com, FRAME_SIDE[names[1]], feet


# --------------------------------------------------------------------------- configurations


def base_pose_msg(q: np.ndarray, j: int, t_ns: int) -> PoseStamped:
    """PoseStamped of q's free-flyer (x, y, z, qx, qy, qz, qw), copied exactly."""
    msg = PoseStamped()
    msg.header.stamp = stamp_of(j, t_ns)
    msg.header.frame_id = FRAME_WORLD
    b = [float(v) for v in q[:7]]
    msg.pose = Pose()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = b[:3]
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = b[3:]
    return msg


def base_pose_cdr(q: np.ndarray, j: int, t_ns: int) -> bytes:
    """:func:`base_pose_msg` serialized (CDR bytes for ``Publisher.publish``)."""
    return cdr.pose_stamped(int(j) * t_ns, FRAME_WORLD, q[:3], q[3:7])


def base_from_msg(msg: PoseStamped | bytes) -> np.ndarray:
    """(x, y, z, qx, qy, qz, qw) of a base PoseStamped or of its CDR bytes."""
    if isinstance(msg, RAW):
        b = cdr.pose_stamped_from(msg)[2]
    else:
        p, o = msg.pose.position, msg.pose.orientation
        b = np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w])
    if not np.all(np.isfinite(b)):
        raise PipelineError("base pose is not finite")
    return b


def configuration(joints_msg, base_msg) -> np.ndarray:
    """Full pinocchio q (29,) from a JointState and a base PoseStamped."""
    return np.concatenate([base_from_msg(base_msg), joint_positions(joints_msg, JOINT_NAMES)])


# --------------------------------------------------------------------------- footstep plans


def _footstep_rows(plan: FootstepPlan) -> list[Footstep]:
    first = plan.first_support
    return [plan.initial[first], plan.initial[other(first)], *plan.steps]


def footsteps_msg(plan: FootstepPlan, start: int, t_ns: int) -> PoseArray:
    """/wpg/footsteps of ``plan`` starting at sample ``start``: [stance sole that does not move
    first, stance sole that moves first, step 1, step 2, ...]."""
    rows = [(f.x, f.y, f.theta) for f in _footstep_rows(plan)]
    return pose_array_from_soles(rows, stamp_of(start, t_ns))


def footsteps_cdr(plan: FootstepPlan, start: int, t_ns: int) -> bytes:
    """:func:`footsteps_msg` serialized (CDR bytes: a long plan in ~1 ms, not ~70)."""
    rows = [
        (f.x, f.y, 0.0, 0.0, 0.0, math.sin(0.5 * f.theta), math.cos(0.5 * f.theta))
        for f in _footstep_rows(plan)
    ]  # as yaw_quaternion
    return cdr.pose_array(int(start) * t_ns, FRAME_WORLD, np.array(rows).reshape(-1, 7))


def _soles_from_cdr(data) -> np.ndarray:
    """(n, 3) rows (x, y, theta) of a PoseArray's CDR bytes (as soles_from_pose_array)."""
    try:
        poses = cdr.pose_array_from(data)[2]
    except cdr.CdrError as exc:
        raise PipelineError(str(exc)) from None
    out = np.zeros((len(poses), 3))
    for i, (x, y, _z, qx, qy, qz, qw) in enumerate(poses.tolist()):
        if not all(math.isfinite(v) for v in (x, y, qx, qy, qz, qw)):
            raise PipelineError(f"PoseArray.poses[{i}]: not finite")
        if qx * qx + qy * qy + qz * qz + qw * qw < 1e-18:
            raise PipelineError(f"PoseArray.poses[{i}]: orientation is a zero quaternion")
        out[i] = x, y, math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return out


def plan_from_footsteps(msg: PoseArray | bytes) -> FootstepPlan:
    """FootstepPlan of a /wpg/footsteps PoseArray [support sole, moving sole, step 1, ...] or of
    its CDR bytes (``raw=True`` subscriptions)."""
    soles = _soles_from_cdr(msg) if isinstance(msg, RAW) else soles_from_pose_array(msg)
    if len(soles) < 3:
        raise FootstepError(
            f"/wpg/footsteps needs the two stance soles and at least one step, "
            f"got {len(soles)} poses"
        )
    a, b = soles[0], soles[1]
    c, s = np.cos(a[2]), np.sin(a[2])
    y_b = -s * (b[0] - a[0]) + c * (b[1] - a[1])  # b in a's frame: left of it -> b is left
    moving = "left" if y_b > 0 else "right"
    initial = {
        other(moving): Footstep(other(moving), *map(float, a)),
        moving: Footstep(moving, *map(float, b)),
    }
    steps, side = [], moving
    for row in soles[2:]:
        steps.append(Footstep(side, *map(float, row)))
        side = other(side)
    return FootstepPlan(initial=initial, steps=steps)
