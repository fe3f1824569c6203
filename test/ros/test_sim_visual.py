"""The viewer topics of `wpg simulate`'s sim.mcap (the commanded robot on /tf, the simulator's
base as base_measured, the plan's footsteps, the measured ZMP among the markers), and the
obstacles of /wpg/obstacles among a live recording's plan markers (LiveVisual)."""

from types import SimpleNamespace

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from wpg_ros.recording.mcap_io import McapRosWriter
from wpg_ros.recording.sim_recording import write_sim_mcap


def _read(path) -> dict[str, list]:
    out: dict[str, list] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    return out


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory, offline, nao):
    """A stand-in SimRun: the plan's motion with the base 1 cm to the side, and a hold."""
    q = np.vstack([offline.final.q, np.repeat(offline.final.q[-1:], 20, axis=0)])
    q[:, 1] += 0.01
    zmp = np.vstack([offline.final.zmp_real, np.repeat(offline.final.zmp_real[-1:], 20, axis=0)])
    run = SimpleNamespace(q=q, zmp_measured=zmp, fsr=np.zeros((len(q), 8)), extras={})
    path = tmp_path_factory.mktemp("sim") / "sim.mcap"
    write_sim_mcap(offline, run, path, nao=nao)
    return _read(path), run


def test_sim_mcap_has_the_robot_its_frames_and_the_measured_base(sim_bag, offline):
    bag, run = sim_bag
    assert len(bag["/robot_description"]) == 1 and len(bag["/tf_static"]) == 1
    measured = [
        (t, tr)
        for t, m in bag["/tf"]
        for tr in m.transforms
        if tr.child_frame_id == "base_measured"
    ]
    commanded = [
        (t, tr) for t, m in bag["/tf"] for tr in m.transforms if tr.child_frame_id == "base"
    ]
    assert len(measured) == len(commanded) == len(run.q)
    k = len(offline.times) // 2
    got = measured[k][1].transform.translation
    np.testing.assert_allclose([got.x, got.y, got.z], run.q[k, :3], atol=1e-12)
    got = commanded[k][1].transform.translation
    np.testing.assert_allclose([got.x, got.y, got.z], offline.final.q[k, :3], atol=1e-12)


def test_sim_mcap_markers_carry_the_footsteps_and_the_measured_zmp(sim_bag, offline):
    bag, _ = sim_bag
    [(_, plan)] = bag["/wpg/markers/plan"]
    steps = offline.timeline.plan
    assert sum(m.ns == "footsteps" for m in plan.markers) == 2 + len(steps.steps)
    namespaces = {m.ns for _, msg in bag["/wpg/markers"] for m in msg.markers}
    assert {"zmp/reference", "zmp/preview", "zmp/real", "zmp/measured", "gaze"} <= namespaces
    assert "support_polygon" in namespaces


def test_live_plan_markers_carry_the_obstacles(tmp_path, nao):
    from rclpy.serialization import serialize_message

    from wpg_msgs_py.convert import obstacle_markers
    from wpg_ros.recording.visual import LiveVisual

    obstacles = [{"circle": {"center": [0.3, -0.2], "radius": 0.05}}]
    msg = obstacle_markers(obstacles)
    path = tmp_path / "live.mcap"
    with McapRosWriter(path) as bag:
        live = LiveVisual(bag, nao, 10_000_000)
        live.feed("/wpg/obstacles", serialize_message(msg), 5)
    [(_, plan)] = _read(path)["/wpg/markers/plan"]
    [cyl] = [m for m in plan.markers if m.type == 3]  # CYLINDER
    assert (cyl.pose.position.x, cyl.pose.position.y) == pytest.approx((0.3, -0.2))
    assert cyl.scale.x == pytest.approx(0.1)


def test_a_recorded_run_gives_a_walk_view(nao):
    """`wpg demo --video`'s view of run.mcap: the commanded motion, plan, ZMPs, landmark."""
    from wpg_ros.recording.run_reader import read_run
    from wpg_ros.recording.video import run_view
    from wpg_testing.suite import BAGS

    run = read_run(BAGS / "goal_short.mcap")
    view = run_view(run, nao)
    assert view.q.shape == (len(view.times), 29) and len(view.times) > 100
    assert np.all(np.diff(view.times) > 0)
    assert len(view.footsteps) == 2 + len(run.plan.steps)
    assert {"reference", "preview"} <= set(view.zmp)
    assert view.landmark is not None
    k = len(view.times) // 2
    assert view.support is not None and view.support(k) is not None
