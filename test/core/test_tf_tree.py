"""wpg_core.tf_tree: composing the transforms from ``world`` gives pinocchio's FK of
nao_model() for every link and frame; the tree is the URDF's (same links, same parents)."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from wpg_core.model import nao_model
from wpg_core.tf_tree import NaoTfTree, Transform, base_transform, compose
from wpg_core.urdf import nao_urdf


@pytest.fixture(scope="module")
def tree():
    return NaoTfTree()


def _random_q(model, rng):
    q = np.zeros(model.nq)
    q[7:] = rng.uniform(model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_composed_equals_pinocchio_fk(tree, rng):
    model = nao_model()
    data = model.createData()
    names = [f.name for f in model.frames if f.name not in ("universe", "root_joint")]
    links = set(tree.links)
    checked = [n for n in names if n in links]
    assert {"base", "r_sole", "l_sole", "head", "RTibia", "LForeArm", "Head"} <= set(checked)
    for _ in range(50):
        q = _random_q(model, rng)
        pin.framesForwardKinematics(model, data, q)
        poses = compose(tree.transforms(q))
        assert set(poses) == {"world", *tree.links}
        for name in checked:
            want = data.oMf[model.getFrameId(name)].homogeneous
            assert np.abs(poses[name] - want).max() < 1e-9, name


def test_transforms_are_well_formed(tree, rng):
    q = _random_q(nao_model(), rng)
    ts = tree.transforms(q)
    assert len(ts) == 1 + 22 + 4
    assert len({t.child for t in ts}) == len(ts)  # each frame has one parent
    for t in ts:
        assert isinstance(t, Transform)
        assert t.translation.shape == (3,) and t.rotation.shape == (4,)
        assert abs(np.linalg.norm(t.rotation) - 1.0) < 1e-12
    assert ts[0].parent == "world" and ts[0].child == "base"
    static = {t.child for t in tree.static()}
    assert static == {"r_sole", "l_sole", "head", "camera_top"}
    assert not static & {t.child for t in tree.dynamic(q)}
    # without the base: only the joints
    assert [t.child for t in tree.dynamic(q, base=False)] == [t.child for t in ts[1:23]]


def test_same_tree_as_the_urdf(tree):
    root = ET.fromstring(nao_urdf())
    urdf_links = {e.get("name") for e in root.findall("link")}
    assert set(tree.links) == urdf_links
    urdf_parent = {
        j.find("child").get("link"): j.find("parent").get("link") for j in root.findall("joint")
    }
    q = np.zeros(29)
    q[6] = 1.0
    for t in tree.transforms(q)[1:]:
        assert urdf_parent[t.child] == t.parent


def test_measured_base_frame():
    t = base_transform([1, 2, 3, 0, 0, 0, 2], child="base_measured")
    assert (t.parent, t.child) == ("world", "base_measured")
    np.testing.assert_allclose(t.rotation, [0, 0, 0, 1])
    with pytest.raises(ValueError):
        base_transform([0, 0, 0, 0, 0, 0, 0])
