"""Write a :class:`wpg_core.pattern.WalkResult` as a ROS 2 MCAP bag (contract topics, and the
robot, its frames and markers for Foxglove and RViz: :mod:`wpg_ros.recording.visual`).

The same vocabulary as the node suite (wpg_msgs_py topics and conversions, the ``/wpg/footsteps``
layout of ``footstep_planner``), so an offline run and a ``wpg demo`` run read alike.
"""

from __future__ import annotations

from pathlib import Path

import pinocchio as pin

from wpg_core.model import NaoModel
from wpg_core.zmp_reference import support_polygon
from wpg_msgs_py import topics as T
from wpg_msgs_py.convert import joint_state, point_stamped, pose_stamped_from_se3, time_from_ns
from wpg_msgs_py.pipeline import footsteps_msg
from wpg_ros.recording.mcap_io import McapRosWriter
from wpg_ros.recording.visual import VisualRecording


def write_walk_mcap(result, nao: NaoModel, path: Path) -> None:
    """Every sample of the walk on the contract's topics, stamped with the sample time."""
    t_ns = int(round(result.timeline.sample_time * 1e9))
    final, first = result.final, result.stages[0]
    p_z = 0.0
    plan = result.timeline.plan
    with McapRosWriter(path) as bag:
        visual = VisualRecording(bag, nao)
        visual.start(0)
        bag.write(T.FOOTSTEPS.name, footsteps_msg(plan, 0, t_ns), 0)
        bag.write(T.LANDMARK.name, point_stamped(result.landmark, time_from_ns(0)), 0)
        visual.plan([*plan.initial.values(), *plan.steps], 0, result.landmark)
        for k in range(len(result.times)):
            t = k * t_ns
            stamp = time_from_ns(t)
            points = {
                "zmp/reference": result.zmp_ref[k],
                "zmp/preview": result.zmp_pc[k],
                "zmp/real": final.zmp_real[k],
                "com/reference": first.com[k],
                "com/corrected": final.com[k],
            }
            support = support_polygon(result.timeline, k, nao)
            visual.sample(t, final.q[k], points, support, result.landmark)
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
