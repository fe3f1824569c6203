"""Every recording is Foxglove- and RViz-ready: /robot_description, /tf_static, /tf and the
markers of a `wpg generate` bag decode with rosbags (an independent reader), the TF tree at
sampled times equals nao_model()'s forward kinematics of the recorded joints, and the footstep
markers are the plan's soles."""

import numpy as np
import pinocchio as pin
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from wpg_core.model import nao_model
from wpg_ros.recording.walk_recording import write_walk_mcap


@pytest.fixture(scope="module")
def bag(tmp_path_factory, offline, nao):
    path = tmp_path_factory.mktemp("visual") / "run.mcap"
    write_walk_mcap(offline, nao, path)
    out: dict[str, list] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    return out


def _matrix(tr):
    t, q = tr.translation, tr.rotation
    return pin.XYZQUATToSE3(np.array([t.x, t.y, t.z, q.x, q.y, q.z, q.w])).homogeneous


def test_the_robot_and_its_fixed_frames_are_latched_once(bag):
    [(_, urdf)] = bag["/robot_description"]
    assert urdf.data.startswith("<?xml") and 'name="r_sole"' in urdf.data
    [(_, static)] = bag["/tf_static"]
    assert {t.child_frame_id for t in static.transforms} >= {"r_sole", "l_sole", "head"}


def test_tf_of_every_frame_equals_fk_of_the_recorded_joints(bag, offline):
    model = nao_model()
    data = model.createData()
    static = {t.child_frame_id: t for t in bag["/tf_static"][0][1].transforms}
    tfs = bag["/tf"]
    assert len(tfs) == len(offline.times)
    for k in (0, len(tfs) // 3, 2 * len(tfs) // 3, len(tfs) - 1):
        _, msg = tfs[k]
        edges = {t.child_frame_id: t for t in msg.transforms} | static
        pose = {"world": np.eye(4)}

        def world(frame):
            if frame not in pose:
                tr = edges[frame]
                pose[frame] = world(tr.header.frame_id) @ _matrix(tr.transform)
            return pose[frame]

        q = offline.final.q[k]
        pin.framesForwardKinematics(model, data, q)
        for frame in ("base", "r_sole", "l_sole", "head"):
            expected = data.oMf[model.getFrameId(frame)].homogeneous
            np.testing.assert_allclose(world(frame), expected, atol=1e-9)


def test_footstep_markers_are_the_plans_soles(bag, offline, nao):
    [(_, markers)] = bag["/wpg/markers/plan"]
    cubes = [m for m in markers.markers if m.ns == "footsteps"]
    plan = offline.timeline.plan
    soles = [*plan.initial.values(), *plan.steps]
    assert len(cubes) == len(soles)
    got = sorted((round(m.pose.position.x, 9), round(m.pose.position.y, 9)) for m in cubes)
    centres = [f.to_world(nao.sole.corners(f.side)).mean(axis=0) for f in soles]
    want = sorted((round(float(x), 9), round(float(y), 9)) for x, y in centres)
    assert got == want
    assert any(m.ns == "landmark" for m in markers.markers)


def test_sample_markers_at_10_hz_with_the_zmp_points(bag):
    samples = bag["/wpg/markers"]
    stamps = np.array([t for t, _ in samples])
    assert np.all(np.diff(stamps) == 100_000_000)
    namespaces = {m.ns for _, msg in samples for m in msg.markers}
    assert {"zmp/reference", "zmp/preview", "zmp/real", "com/corrected", "gaze"} <= namespaces


def test_wpg_urdf_prints_the_model_pinocchio_reads(nao):
    import subprocess

    from wpg_testing import ROOT

    out = subprocess.run(
        [str(ROOT / ".venv/bin/wpg"), "urdf"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    model = pin.buildModelFromXML(out.stdout, pin.JointModelFreeFlyer())
    assert model.nq == nao.model.nq
    assert sum(i.mass for i in model.inertias) == pytest.approx(nao.total_mass, abs=1e-12)
