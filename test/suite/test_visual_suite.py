"""A `wpg demo` recording is Foxglove- and RViz-ready too: its recorder writes /tf from the
recorded joint commands and base poses (equal to FK of them), the robot description, the
fixed frames and the markers."""

import numpy as np
import pinocchio as pin
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from wpg_core.joints import JOINT_NAMES
from wpg_core.model import nao_model


def test_the_demo_bag_has_the_robot_its_frames_and_markers(goal_run):
    out, proc = goal_run
    assert proc.returncode == 0, proc.stderr
    got: dict[str, dict] = {}
    with AnyReader([out / "run.mcap"], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for c, _, raw in r.messages():
            if c.topic in (
                "/tf",
                "/joint_commands",
                "/wpg/base_pose",
                "/tf_static",
                "/robot_description",
                "/wpg/markers/plan",
                "/wpg/markers",
            ):
                m = r.deserialize(raw, c.msgtype)
                stamp = m.header.stamp if hasattr(m, "header") else None
                key = (stamp.sec * 10**9 + stamp.nanosec) if stamp else len(got.get(c.topic, {}))
                if c.topic == "/tf":
                    key = (
                        m.transforms[0].header.stamp.sec * 10**9
                        + m.transforms[0].header.stamp.nanosec
                    )
                got.setdefault(c.topic, {})[key] = m
    assert len(got["/robot_description"]) == 1 and len(got["/tf_static"]) == 1
    assert got["/wpg/markers/plan"] and got["/wpg/markers"]
    model = nao_model()
    data = model.createData()
    stamps = sorted(set(got["/tf"]) & set(got["/joint_commands"]) & set(got["/wpg/base_pose"]))
    assert len(stamps) > 500
    for t in stamps[:: len(stamps) // 5]:
        cmd, base = got["/joint_commands"][t], got["/wpg/base_pose"][t].pose
        q = np.zeros(29)
        q[:7] = [
            base.position.x,
            base.position.y,
            base.position.z,
            base.orientation.x,
            base.orientation.y,
            base.orientation.z,
            base.orientation.w,
        ]
        q[7:] = [cmd.position[list(cmd.name).index(n)] for n in JOINT_NAMES]
        pin.framesForwardKinematics(model, data, q)
        tf = {x.child_frame_id: x for x in got["/tf"][t].transforms}
        b = tf["base"].transform
        np.testing.assert_allclose(
            [b.translation.x, b.translation.y, b.translation.z],
            data.oMf[model.getFrameId("base")].translation,
            atol=1e-12,
        )
        # one joint link: the right knee's rotation about its axis by the recorded angle
        r = tf["RTibia"].transform.rotation
        angle = 2.0 * np.arctan2(np.linalg.norm([r.x, r.y, r.z]), r.w)
        assert abs(angle - abs(q[7 + JOINT_NAMES.index("RKneePitch")])) < 1e-9
