"""The pinocchio NAO against an independent numpy forward kinematics of the seed's Alg. 2.1.

The reference here reads params/nao.yaml with yaml only (not through wpg_core.model) and
implements Rodrigues (eq. 2.11), eq. 2.13-2.15 and the CoM (eq. 2.82) from scratch.
"""

import copy

import numpy as np
import pinocchio as pin
import pytest
import yaml

from wpg_core.model import ModelError, NaoModel, nao_model
from wpg_testing import ROOT

PARAMS = ROOT / "params" / "nao.yaml"

# The contract's joint order, written out (bodies 2...23 of Appendix E).
CONTRACT_JOINTS = (
    "RHipYawPitch RHipRoll RHipPitch RKneePitch RAnklePitch RAnkleRoll "
    "LHipYawPitch LHipRoll LHipPitch LKneePitch LAnklePitch LAnkleRoll "
    "HeadYaw HeadPitch RShoulderPitch RShoulderRoll RElbowYaw RElbowRoll "
    "LShoulderPitch LShoulderRoll LElbowYaw LElbowRoll"
).split()


@pytest.fixture(scope="module")
def raw():
    with open(PARAMS, encoding="utf-8") as f:
        return yaml.load(f, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def hat(a):
    """eq. 2.12"""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rodrigues(a, q):
    """eq. 2.11: exp(â q) = I + â sin q + â² (1 - cos q)."""
    A = hat(a)
    return np.eye(3) + A * np.sin(q) + A @ A * (1.0 - np.cos(q))


def quat_to_matrix(x, y, z, w):
    """Unit quaternion (x, y, z, w) to a rotation matrix (textbook formula)."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def reference_fk(raw, p1, R1, joints):
    """Alg. 2.1: {body id: (p_j, R_j)} given the base pose and the 22 joint angles (in order)."""
    poses = {1: (np.asarray(p1, float), np.asarray(R1, float))}
    for b in raw["bodies"][1:]:
        p_i, R_i = poses[b["mother"]]
        a = np.asarray(b["axis"], float)
        q_j = joints[b["id"] - 2]
        poses[b["id"]] = (
            p_i + R_i @ np.asarray(b["position"], float),  # eq. 2.13
            R_i @ rodrigues(a / np.linalg.norm(a), q_j),
        )  # eq. 2.14
    return poses


def random_state(rng):
    """Random base pose (position, unit quaternion xyzw) and joint angles."""
    p = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    joints = rng.uniform(-np.pi, np.pi, 22)
    return p, quat, joints


def test_joint_names_and_order(nao):
    assert tuple(nao.model.names[2:]) == tuple(CONTRACT_JOINTS)
    assert tuple(nao.joint_names) == tuple(CONTRACT_JOINTS)
    assert nao.model.names[1] == "root_joint"
    assert nao.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert (nao.model.nq, nao.model.nv) == (29, 28)
    for i, name in enumerate(CONTRACT_JOINTS):
        assert nao.model.joints[nao.model.getJointId(name)].idx_q == 7 + i
        assert nao.q_index(name) == 7 + i and nao.v_index(name) == 6 + i


def test_forward_kinematics_matches_alg_2_1(nao, raw, rng):
    model, data = nao.model, nao.data
    body_frames = {b["id"]: ("base" if b["joint"] is None else b["name"]) for b in raw["bodies"]}
    extra = {
        name: (f["body"], np.asarray(f["placement"], float)) for name, f in raw["frames"].items()
    }
    assert set(extra) == {"r_sole", "l_sole", "head"}
    for _ in range(20):
        p, quat, joints = random_state(rng)
        R1 = quat_to_matrix(*quat)
        ref = reference_fk(raw, p, R1, joints)
        pin.framesForwardKinematics(model, data, np.concatenate([p, quat, joints]))
        for body, name in body_frames.items():
            oMf = data.oMf[model.getFrameId(name)]
            np.testing.assert_allclose(oMf.translation, ref[body][0], atol=1e-12, rtol=0)
            np.testing.assert_allclose(oMf.rotation, ref[body][1], atol=1e-12, rtol=0)
        for name, (body, placement) in extra.items():
            p_j, R_j = ref[body]
            oMf = data.oMf[model.getFrameId(name)]
            np.testing.assert_allclose(
                oMf.translation,
                p_j + R_j @ placement,  # eq. 2.15
                atol=1e-12,
                rtol=0,
            )
            np.testing.assert_allclose(oMf.rotation, R_j, atol=1e-12, rtol=0)


def test_whole_body_com_matches_eq_2_82(nao, raw, rng):
    masses = np.array([b["mass"] for b in raw["bodies"]])
    for _ in range(10):
        p, quat, joints = random_state(rng)
        ref = reference_fk(raw, p, quat_to_matrix(*quat), joints)
        c = (
            sum(
                b["mass"] * (ref[b["id"]][0] + ref[b["id"]][1] @ np.asarray(b["com"], float))
                for b in raw["bodies"]
            )
            / masses.sum()
        )
        got = pin.centerOfMass(nao.model, nao.data, np.concatenate([p, quat, joints]))
        np.testing.assert_allclose(got, c, atol=1e-12, rtol=0)


def test_total_mass_is_the_sum_of_the_table(nao):
    # Appendix E by hand: base 1.02628 + 2 x leg (0.07244 + 0.1353 + 0.39798 + 0.29706
    # + 0.13892 + 0.16304 = 1.20474) + head 0.05959 + 0.47671 + 2 x arm (0.06984 + 0.12166
    # + 0.05959 + 0.112 = 0.36309) = 4.69824 kg
    assert pin.computeTotalMass(nao.model) == pytest.approx(4.69824, abs=1e-12)
    assert nao.total_mass == pytest.approx(4.69824, abs=1e-12)


def test_sole_height_in_zero_configuration(nao):
    q = pin.neutral(nao.model)  # base at the origin, all joints zero
    pin.framesForwardKinematics(nao.model, nao.data, q)
    # hip 0.085 + thigh 0.1 + tibia 0.10274 + foot 0.04511 = 0.33285 m under the base
    for name, y in (("r_sole", -0.05), ("l_sole", 0.05)):
        np.testing.assert_allclose(
            nao.data.oMf[nao.model.getFrameId(name)].translation, [0.0, y, -0.33285], atol=1e-15
        )
    np.testing.assert_allclose(
        nao.data.oMf[nao.model.getFrameId("head")].translation,
        [0.0, 0.0, 0.1265 + 0.04],
        atol=1e-15,
    )


def test_inertias_symmetric_positive_definite(nao):
    for inertia in nao.model.inertias[1:]:
        I = inertia.inertia
        np.testing.assert_array_equal(I, I.T)
        assert np.all(np.linalg.eigvalsh(I) > 0.0)
        assert inertia.mass > 0.0


def test_limits_are_intervals(nao):
    lo, hi = nao.model.lowerPositionLimit, nao.model.upperPositionLimit
    seed = {
        "RKneePitch": (0, 130),
        "LKneePitch": (0, 130),
        "RHipRoll": (-45, 25),
        "RHipPitch": (-100, 25),
        "RAnklePitch": (-75, 45),
        "RAnkleRoll": (-45, 25),  # the seed prints (-25, 45), the left's: mirrored (below)
        "LHipRoll": (-25, 45),  # the seed prints (-45, 25), the right's: mirrored
        "HeadPitch": (-45, 45),
        "RShoulderRoll": (-95, 0),
        "LShoulderRoll": (0, 95),
        "RElbowRoll": (0, 90),
        "LElbowRoll": (-90, 0),
        "HeadYaw": (-120, 120),
    }
    for name, (a, b) in seed.items():
        i = nao.q_index(name)
        assert (lo[i], hi[i]) == pytest.approx(np.deg2rad([a, b]), abs=1e-15)
    assert np.all(lo[7:] < hi[7:])
    np.testing.assert_array_equal(nao.lower, lo[7:])
    np.testing.assert_array_equal(nao.upper, hi[7:])


def _bad_yaml(tmp_path, raw, body_id, key, value):
    bad = copy.deepcopy(raw)
    bad["bodies"][body_id - 1][key] = value
    path = tmp_path / "bad.yaml"
    path.write_text(
        yaml.dump(bad, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper)), encoding="utf-8"
    )
    return path


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("axis", [0.0, 1.0, 1.0], "unit vector"),
        ("mass", float("nan"), "mass"),
        ("mass", -1.0, "mass"),
        ("limits_deg", [130, 0], "lower < upper"),  # swapped
        ("com", [0.0, float("nan"), 0.0], "com"),
        ("inertia", [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "positive definite"),
    ],
)
def test_bad_yaml_raises_model_error(tmp_path, raw, key, value, message):
    path = _bad_yaml(tmp_path, raw, 5, key, value)
    with pytest.raises(ModelError, match=message):
        nao_model(path)


def test_bad_yaml_raises_model_error_in_nao_model_too(tmp_path, raw):
    with pytest.raises(ModelError, match="unit vector"):
        NaoModel(_bad_yaml(tmp_path, raw, 5, "axis", [0.0, 1.0, 1.0]))


def test_good_yaml_roundtrip_loads(tmp_path, raw):
    path = _bad_yaml(tmp_path, raw, 5, "mass", raw["bodies"][4]["mass"])  # unchanged copy
    assert nao_model(path).nq == 29


def test_left_and_right_limits_mirror_each_other(nao):
    """The legs and arms mirror about the x-z plane: a roll (x axis) or yaw (z axis) range of
    the left joint is the right one's negated and reversed, a pitch (y axis) range the same.
    Appendix E prints both hip rolls with the right range and both ankle rolls with the left
    (params/nao.yaml explains the departure)."""
    import numpy as np

    bodies = {b.joint: b for b in nao.params.bodies if b.joint}
    checked = 0
    for name, right in bodies.items():
        if not name.startswith("R") or name == "RHipYawPitch":
            continue
        left = bodies["L" + name[1:]]
        lo_r, hi_r = right.limits
        lo_l, hi_l = left.limits
        if abs(right.axis[1]) > 0.99:  # pitch: the same range on both sides
            assert (lo_l, hi_l) == pytest.approx((lo_r, hi_r)), name
        else:  # roll / yaw: mirrored
            assert (lo_l, hi_l) == pytest.approx((-hi_r, -lo_r)), name
        checked += 1
    assert checked == 9  # 5 leg joints and 4 arm joints per side
    assert np.degrees(bodies["LHipRoll"].limits[1]) == pytest.approx(45.0)
