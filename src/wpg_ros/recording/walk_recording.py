"""Write a :class:`wpg_core.pattern.WalkResult` as a ROS 2 MCAP bag (contract topics).

The same vocabulary as the node suite (wpg_msgs_py topics and conversions, the ``/wpg/footsteps``
layout of ``footstep_planner``), so an offline run and a ``wpg demo`` run read alike.
"""

from __future__ import annotations

from pathlib import Path

import pinocchio as pin

from wpg_core.model import NaoModel
from wpg_msgs_py import topics as T
from wpg_msgs_py.convert import joint_state, point_stamped, pose_stamped_from_se3, time_from_ns
from wpg_msgs_py.pipeline import footsteps_msg
from wpg_ros.recording.mcap_io import McapRosWriter


def write_walk_mcap(result, nao: NaoModel, path: Path) -> None:
    """Every sample of the walk on the contract's topics, stamped with the sample time."""
    t_ns = int(round(result.timeline.sample_time * 1e9))
    final, first = result.final, result.stages[0]
    p_z = 0.0
    with McapRosWriter(path) as bag:
        bag.write(T.FOOTSTEPS.name, footsteps_msg(result.timeline.plan, 0, t_ns), 0)
        bag.write(T.LANDMARK.name, point_stamped(result.landmark, time_from_ns(0)), 0)
        for k in range(len(result.times)):
            t = k * t_ns
            stamp = time_from_ns(t)
            bag.write(T.ZMP_REFERENCE.name, point_stamped((*result.zmp_ref[k], p_z), stamp), t)
            bag.write(T.ZMP_PREVIEW.name, point_stamped((*result.zmp_pc[k], p_z), stamp), t)
            bag.write(T.ZMP_REAL.name, point_stamped((*final.zmp_real[k], p_z), stamp), t)
            bag.write(T.ZMP_REAL_STAGE1.name, point_stamped((*first.zmp_real[k], p_z), stamp), t)
            bag.write(T.COM_REFERENCE.name, point_stamped(first.com[k], stamp), t)
            bag.write(T.COM_CORRECTED.name, point_stamped(final.com[k], stamp), t)
            bag.write(
                T.BASE_POSE.name, pose_stamped_from_se3(pin.XYZQUATToSE3(final.q[k, :7]), stamp), t
            )
            bag.write(T.JOINT_COMMANDS.name, joint_state(final.q[k, 7:], stamp), t)
