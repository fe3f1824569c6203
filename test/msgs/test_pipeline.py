"""wpg_msgs_py.pipeline: the internal messages as objects and as CDR bytes are the same messages."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from wpg_msgs_py.pipeline import (
    PipelineError,
    base_from_msg,
    base_pose_cdr,
    base_pose_msg,
    tasks_cdr,
    tasks_from_msg,
    tasks_msg,
)

T_NS = 10_000_000


@pytest.mark.parametrize("support", ["left", "right"])
def test_task_stack_bytes_are_the_message(rng, support):
    com = rng.uniform(-1, 1, 3)
    feet = {s: np.r_[rng.uniform(-1, 1, 3), rng.uniform(-3, 3)] for s in ("left", "right")}
    msg = tasks_msg(37, T_NS, com, support, feet)
    data = tasks_cdr(37, T_NS, com, support, feet)
    assert deserialize_message(data, MultiDOFJointTrajectory) == msg
    for parsed in (
        tasks_from_msg(msg, T_NS),
        tasks_from_msg(data, T_NS),
        tasks_from_msg(serialize_message(msg), T_NS),
    ):
        j, c, sup, f = parsed
        assert (j, sup) == (37, support)
        np.testing.assert_array_equal(c, com)
        for s in feet:  # yaw through the quaternion: wrapped to (-pi, pi]
            np.testing.assert_allclose(f[s][:3], feet[s][:3], rtol=0, atol=0)
            d = f[s][3] - feet[s][3]
            assert abs(math.remainder(d, 2 * math.pi)) < 1e-12


def test_task_stack_with_a_nan_target_is_refused_in_both_forms():
    feet = {s: np.zeros(4) for s in ("left", "right")}
    for data in (
        tasks_msg(1, T_NS, [0.0, np.nan, 0.27], "left", feet),
        tasks_cdr(1, T_NS, [0.0, np.nan, 0.27], "left", feet),
    ):
        with pytest.raises(PipelineError, match="non-finite"):
            tasks_from_msg(data, T_NS)
    with pytest.raises(PipelineError, match="not a plain CDR"):
        tasks_from_msg(b"\x07junk", T_NS)


def test_base_pose_bytes_are_the_message(rng):
    q = np.r_[rng.uniform(-1, 1, 3), rng.normal(size=4), rng.uniform(-1, 1, 22)]
    q[3:7] /= np.linalg.norm(q[3:7])
    data = base_pose_cdr(q, 5, T_NS)
    assert deserialize_message(data, PoseStamped) == base_pose_msg(q, 5, T_NS)
    np.testing.assert_array_equal(base_from_msg(data), q[:7])
    np.testing.assert_array_equal(base_from_msg(base_pose_msg(q, 5, T_NS)), q[:7])
