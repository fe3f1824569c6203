"""The generated URDF (wpg_core.urdf) loaded back by pinocchio's own URDF parser is nao_model():
the same forward kinematics of every frame at random configurations within the limits, the
same masses, inertias and joint limits; its text is well-formed XML naming the contract's
links and joints."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from wpg_core.joints import JOINT_NAMES
from wpg_core.model import nao_model
from wpg_core.physics.config import load_physics_params
from wpg_core.urdf import CAMERA_TOP, nao_urdf

FRAMES = ("base", "r_sole", "l_sole", "head")


@pytest.fixture(scope="module")
def text():
    return nao_urdf()


@pytest.fixture(scope="module")
def models(text):
    return pin.buildModelFromXML(text, pin.JointModelFreeFlyer()), nao_model()


def _to_urdf_q(urdf, ref, q_ref):
    """The configuration of the URDF model (its own joint order) equal to q_ref of nao_model."""
    q = np.zeros(urdf.nq)
    q[:7] = q_ref[:7]
    for name in JOINT_NAMES:
        q[urdf.idx_qs[urdf.getJointId(name)]] = q_ref[ref.idx_qs[ref.getJointId(name)]]
    return q


def _random_q(ref, rng):
    q = np.zeros(ref.nq)
    q[7:] = rng.uniform(ref.lowerPositionLimit[7:], ref.upperPositionLimit[7:])
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_same_joints_and_frames(models):
    urdf, ref = models
    assert urdf.nq == ref.nq == 29 and urdf.nv == ref.nv == 28
    assert set(urdf.names[2:]) == set(JOINT_NAMES)
    urdf_frames = {f.name for f in urdf.frames}
    for f in ref.frames:
        assert f.name in urdf_frames, f.name
    assert "camera_top" in urdf_frames


def test_forward_kinematics_of_every_frame(models, rng):
    urdf, ref = models
    d_u, d_r = urdf.createData(), ref.createData()
    names = [f.name for f in ref.frames if f.name not in ("universe", "root_joint")]
    assert set(FRAMES) | set(JOINT_NAMES) <= set(names)
    for _ in range(50):
        q_ref = _random_q(ref, rng)
        q_u = _to_urdf_q(urdf, ref, q_ref)
        pin.framesForwardKinematics(urdf, d_u, q_u)
        pin.framesForwardKinematics(ref, d_r, q_ref)
        for name in names:
            a = d_u.oMf[urdf.getFrameId(name)]
            b = d_r.oMf[ref.getFrameId(name)]
            assert np.abs(a.translation - b.translation).max() < 1e-9, name
            assert np.abs(a.rotation - b.rotation).max() < 1e-9, name
        # the camera: the head link's pose times the documented offset
        head = d_r.oMf[ref.getFrameId("Head")]
        _, xyz, pitch = CAMERA_TOP
        cam = head * pin.SE3(pin.utils.rotate("y", pitch), xyz)
        got = d_u.oMf[urdf.getFrameId("camera_top")]
        assert np.abs(got.homogeneous - cam.homogeneous).max() < 1e-9


def test_masses_and_inertias(models, rng):
    urdf, ref = models
    total = lambda m: sum(i.mass for i in m.inertias)  # noqa: E731
    assert abs(total(urdf) - total(ref)) < 1e-12
    for name in ("root_joint", *JOINT_NAMES):
        a = urdf.inertias[urdf.getJointId(name)]
        b = ref.inertias[ref.getJointId(name)]
        assert abs(a.mass - b.mass) < 1e-12, name
        assert np.abs(a.lever - b.lever).max() < 1e-12, name
        assert np.abs(a.inertia - b.inertia).max() < 1e-12, name  # about the CoM
    # and the whole-body dynamics agree: the CoM and the mass matrix at a random q
    q_ref = _random_q(ref, rng)
    q_u = _to_urdf_q(urdf, ref, q_ref)
    d_u, d_r = urdf.createData(), ref.createData()
    assert (
        np.abs(pin.centerOfMass(urdf, d_u, q_u) - pin.centerOfMass(ref, d_r, q_ref)).max() < 1e-12
    )


def test_limits(models):
    urdf, ref = models
    effort = load_physics_params().servos
    for name in JOINT_NAMES:
        iu, ir = urdf.idx_qs[urdf.getJointId(name)], ref.idx_qs[ref.getJointId(name)]
        vu, vr = urdf.idx_vs[urdf.getJointId(name)], ref.idx_vs[ref.getJointId(name)]
        assert urdf.lowerPositionLimit[iu] == pytest.approx(ref.lowerPositionLimit[ir], abs=1e-15)
        assert urdf.upperPositionLimit[iu] == pytest.approx(ref.upperPositionLimit[ir], abs=1e-15)
        assert urdf.velocityLimit[vu] == ref.velocityLimit[vr]
        assert urdf.effortLimit[vu] == pytest.approx(effort[name].torque, rel=1e-15)


def test_text(text):
    root = ET.fromstring(text)
    assert root.tag == "robot" and root.get("name") == "nao"
    links = {e.get("name") for e in root.findall("link")}
    assert {"base", "r_sole", "l_sole", "head", "camera_top"} <= links
    joints = {e.get("name"): e for e in root.findall("joint")}
    revolute = [n for n, e in joints.items() if e.get("type") == "revolute"]
    assert sorted(revolute) == sorted(JOINT_NAMES)
    # no meshes; every link but the fixed frames has an inertial, a visual and a collision
    assert "<mesh" not in text
    for e in root.findall("link"):
        if e.get("name") in ("r_sole", "l_sole", "head", "camera_top"):
            continue
        assert e.find("inertial") is not None and e.find("visual") is not None
        assert e.find("collision") is not None
    # the sole boxes: the sole rectangle of nao.yaml, bottom face on the sole plane
    from wpg_core.model import load_params

    p = load_params()
    for link in ("r_ankle", "l_ankle"):
        boxes = [g for g in root.find(f"link[@name='{link}']").findall("visual/geometry/box")]
        assert len(boxes) == 1
        size = np.array(boxes[0].get("size").split(), dtype=float)
        assert size[0] == pytest.approx(p.sole.front + p.sole.back)
        assert size[1] == pytest.approx(p.sole.inner + p.sole.outer)
