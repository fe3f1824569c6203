"""The stabilizer node (closed loop, wpg_ros.nodes.stabilizer) in this process, fed tick by tick
as in lock-step: the state of tick j (/joint_states, /wpg/fsr, /imu), then the plan and the
feed-forward of sample j; it answers /joint_commands of sample j.

- ``enabled: false``: /joint_commands is the feed-forward, bit for bit;
- bad or missing sensor data (NaN FSR, a silent IMU): an ERROR on /diagnostics naming it, every
  command within the position limits and the velocity limits against the one before (never a
  jump), converging to the feed-forward; OK again and correcting when the data is back.
"""

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import Imu

from wpg_core.paths import PARAMS_DIR
from wpg_msgs_py.convert import joint_positions, joint_state, point_stamped, time_from_ns
from wpg_msgs_py.pipeline import base_pose_msg
from wpg_msgs_py.topics import (
    BASE_POSE,
    FSR,
    IMU,
    JOINT_COMMANDS,
    JOINT_COMMANDS_FEEDFORWARD,
    JOINT_STATES,
    ZMP_PREVIEW,
)
from wpg_ros.hal.sensors import fsr_message
from wpg_testing.inprocess import graph

T_NS = 10_000_000


def _params(tmp_path, **changes):
    raw = yaml.safe_load((PARAMS_DIR / "stabilizer.yaml").read_text())
    raw.update(changes)
    path = tmp_path / "stabilizer.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def _imu(quat_xyzw, stamp_ns):
    msg = Imu()
    msg.header.stamp = time_from_ns(stamp_ns)
    o = msg.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in quat_xyzw)
    return msg


@pytest.fixture(scope="module")
def standing(nao):
    """The still stance the suite starts from (base + joints) and its sole midpoint."""
    from wpg_core.config import load_pattern_params
    from wpg_core.ik import PrioritizedIK
    from wpg_core.pattern import standing_configuration

    pattern = load_pattern_params(None)
    return standing_configuration(nao, PrioritizedIK(nao, pattern.ik), pattern)


def test_off_is_the_feed_forward_bit_for_bit(tmp_path, nao, rng):
    with graph() as g:
        g.add("stabilizer", stabilizer_params=_params(tmp_path, enabled=False))
        cmds = g.listen(JOINT_COMMANDS)
        sent = []
        for j in range(5):  # any joint angles within the limits, no sensor at all
            q = nao.lower + rng.uniform(0.05, 0.95, 22) * (nao.upper - nao.lower)
            sent.append(q)
            g.publish(BASE_POSE, base_pose_msg(np.r_[0, 0, 0.3, 0, 0, 0, 1.0], j, T_NS))
            g.publish(JOINT_COMMANDS_FEEDFORWARD, joint_state(q, time_from_ns(j * T_NS)))
        g.spin_until(lambda: len(cmds) >= 5, "5 commands")
        for j, (msg, q) in enumerate(zip(cmds, sent)):
            assert msg.header.stamp == time_from_ns(j * T_NS)
            assert np.array_equal(joint_positions(msg), q)  # bit for bit
        assert not g.status("stabilizer", DiagnosticStatus.ERROR)


def test_bad_and_missing_sensors_fall_back_to_feed_forward_within_limits(tmp_path, nao, standing):
    # CoP damping in double support too: standing, the stabilizer corrects from the start
    g_params = _params(tmp_path, double_support_damping=True)
    q0 = standing
    ff, quat = q0[7:], q0[3:7]
    mid = [q0[0], 0.05, 0.0]  # (the ZMP_pc of a still stance: between the soles)
    front = np.array([20.0, 20.0, 2.0, 2.0] * 2)  # load on the toes: the CoP is ahead of it
    bad = front.copy()
    bad[2] = np.nan
    # tick ranges: good, NaN FSR, good, IMU silent, good
    phases = [
        (0, 30, "good"),
        (30, 45, "nan"),
        (45, 60, "good"),
        (60, 90, "no_imu"),
        (90, 105, "good"),
    ]
    with graph() as g:
        g.add("stabilizer", stabilizer_params=g_params, sensor_timeout=0.05)
        cmds = g.listen(JOINT_COMMANDS)
        out = []
        for a, b, kind in phases:
            for j in range(a, b):
                t = j * T_NS
                g.publish(JOINT_STATES, joint_state(ff, time_from_ns(t)))
                g.publish(FSR, fsr_message(bad if kind == "nan" else front, time_from_ns(t)))
                if kind != "no_imu":
                    g.publish(IMU, _imu(quat, t))
                g.publish(ZMP_PREVIEW, point_stamped(mid, time_from_ns(t)))
                g.publish(BASE_POSE, base_pose_msg(q0, j, T_NS))
                g.publish(JOINT_COMMANDS_FEEDFORWARD, joint_state(ff, time_from_ns(t)))
                g.spin_until(lambda j=j: len(cmds) > j, f"the command of sample {j}")
                out.append(joint_positions(cmds[j]))
        q = np.array(out)
        off = np.abs(q - ff).max(axis=1)
        print("max |command - feed-forward| per tick (rad):", off.round(4).tolist())
        # every command within the limits, every step within the velocity limits
        assert np.all(q >= nao.lower - 1e-12) and np.all(q <= nao.upper + 1e-12)
        step = np.abs(np.diff(q, axis=0))
        assert np.all(step <= nao.velocity_limit * 0.01 + 1e-12), step.max()
        # the stabilizer corrects while the data is good ...
        assert off[29] > 0.01 and off[59] > 0.01 and off[104] > 0.01
        # ... and falls back to the feed-forward itself within a few ticks of a fault
        assert np.all(off[33:45] <= 1e-12), off[30:45]
        # the IMU is missing 50 ms after its last reading (tick 59): from tick 65 on
        assert np.all(off[68:90] <= 1e-12), off[60:90]
        errors = [s.message for s in g.status("stabilizer", DiagnosticStatus.ERROR)]
        assert any("FSR: non-finite" in e for e in errors), errors
        assert any("/imu: no message for more than 50 ms" in e for e in errors), errors
        # OK again once the data is back
        g.spin_for(0.1)
        last = [s for d in g.got["/diagnostics"] for s in d.status if s.name == "stabilizer"][-1]
        assert last.level == DiagnosticStatus.OK and last.message.startswith("stabilizing")
