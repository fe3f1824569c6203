"""End-to-end: the two-stage pattern generator on a short walk meets the issue's targets.

Every figure is recomputed here from the joint motion with pinocchio directly (FK, RNEA), not
read back from the generator's own bookkeeping.
"""

import numpy as np
import pinocchio as pin
import pytest

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import FootstepTable
from wpg_core.pattern import PatternGenerator
from wpg_core.zmp_reference import signed_distance_to_polygon, support_polygon

SHORT_FORWARD = np.array(
    [[0.0, 0.1125, 0.0], [0.05, -0.1125, 0.0], [0.05, 0.1125, 0.0], [0.05, -0.1125, 0.0]]
)
LANDMARK = np.array([1.0, 1.0, 0.5])


def _table(steps):
    return FootstepTable(
        steps=np.asarray(steps, dtype=float), landmark=LANDMARK, overrides={}, source="test"
    )


@pytest.fixture(scope="module")
def walk(nao):
    params = load_pattern_params()
    generator = PatternGenerator(nao, params, solver="qp")
    return generator.generate(_table(SHORT_FORWARD), stages=2)


def _rnea_zmp(model, data, q, v, a):
    """ZMP from the total contact wrench = the base wrench of inverse dynamics (independent)."""
    tau = pin.rnea(model, data, q, v, a)
    base = pin.XYZQUATToSE3(q[:7])  # the free-flyer's pose is q[:7]
    f_local, n_local = tau[:3], tau[3:6]
    f = base.rotation @ f_local
    n_origin = base.rotation @ n_local + np.cross(base.translation, f)  # moment about origin
    return np.array([-n_origin[1] / f[2], n_origin[0] / f[2]])


def test_stage2_cuts_the_multibody_zmp_error(walk):
    """The issue's target: stage 2 cuts the max multibody-ZMP error against ZMP_pc >= 5x (the
    rms ~10x), up to the last sample (stage 2 runs one sample past the end, so the central
    difference there sees the standing robot, not a padded copy). With the torso upright this
    needs the walk's end shift as fast as a double support (``timing.end_shift`` 0.1 s): at
    0.3 s the CoM stayed over the support foot as the last swing landed, the swing knee nearly
    straightened against its velocity bound, and the cut fell to 2.9x."""
    e1 = np.linalg.norm(walk.stages[0].zmp_real - walk.zmp_pc, axis=1)
    e2 = np.linalg.norm(walk.stages[1].zmp_real - walk.zmp_pc, axis=1)
    assert np.sqrt(np.mean(e2**2)) * 8.0 <= np.sqrt(np.mean(e1**2)), (e1, e2)
    assert e2.max() * 5.0 <= e1.max(), (e1.max(), e2.max())
    assert e2[-20:].max() < 1e-3


def test_correction_inertia_is_the_piks_own_angular_momentum_ratio(nao):
    """params preview.correction_inertia = kappa, derived here from the model: one PIK step
    that moves the CoM of the still stance by dc (feet, gaze held) gives a velocity v whose
    centroidal momentum (pinocchio's A_g, independent of the IK) is P = M dc and L_G; the
    multibody ZMP of that motion moves by c - (z_c / g) c_ddot - L_G_dot / (M g) (eq. 2.120
    with L = c x P + L_G), i.e. z_c (1 + kappa) c_ddot / g with kappa = L_G,y / (M z_c dc_x)
    along x and -L_G,x / (M z_c dc_y) along y."""
    from wpg_core.ik import IKTargets
    from wpg_core.pattern import sole_pose, start_configuration

    params = load_pattern_params()
    generator = PatternGenerator(nao, params)
    feet = {"right": np.array([0.0, -0.05, 0.0, 0.0]), "left": np.array([0.0, 0.05, 0.0, 0.0])}
    q = start_configuration(nao, generator.ik, params, feet, LANDMARK)
    model, data = nao.model, nao.model.createData()
    pin.framesForwardKinematics(model, data, q)
    c = pin.centerOfMass(model, data, q)
    R = data.oMf[nao.frame_id["head"]].rotation
    gaze = (np.arctan2(R[1, 0], R[0, 0]), -np.arcsin(np.clip(R[2, 0], -1.0, 1.0)))
    mass, z_c = data.mass[0], params.com_height - params.zmp_height
    kappa = []
    for axis in (0, 1):
        dc = np.zeros(3)
        dc[axis] = 1e-4
        t = IKTargets(c + dc, "right", {s: sole_pose(feet[s]) for s in feet}, gaze)
        res = generator.ik.solve(q, t, steps=1, try_max=1, velocity_dt=0.0)
        h = pin.computeCentroidalMomentum(model, data, q, pin.difference(model, q, res.q))
        np.testing.assert_allclose(h.linear / mass, dc, atol=2e-6)  # the step moved the CoM
        kappa.append(
            h.angular[1] / (mass * z_c * dc[0])
            if axis == 0
            else -h.angular[0] / (mass * z_c * dc[1])
        )
    assert np.mean(kappa) == pytest.approx(params.preview.correction_inertia, abs=0.03), kappa


def test_final_zmp_recomputed_by_rnea_matches_and_stays_in_support(walk, nao):
    model, data = nao.model, nao.model.createData()
    q = walk.final.q
    T = walk.timeline.sample_time
    for k in range(1, len(q) - 1, 7):
        ahead, behind = pin.difference(model, q[k], q[k + 1]), pin.difference(model, q[k - 1], q[k])
        v, a = (ahead + behind) / (2 * T), (ahead - behind) / T**2  # central, at q[k]
        zmp = _rnea_zmp(model, data, q[k], v, a)
        np.testing.assert_allclose(zmp, walk.final.zmp_real[k], atol=1e-6)
        assert signed_distance_to_polygon(zmp, support_polygon(walk.timeline, k, nao)) > 0.0


def test_ik_tracks_feet_com_and_gaze(walk, nao):
    model, data = nao.model, nao.model.createData()
    final = walk.final
    worst_foot, worst_angle, worst_com, worst_gaze = 0.0, 0.0, 0.0, 0.0
    for k in range(len(final.q)):
        pin.framesForwardKinematics(model, data, final.q[k])
        for side, frame in (("right", "r_sole"), ("left", "l_sole")):
            x, y, z, yaw = walk.feet[side][k]
            pose = data.oMf[nao.frame_id[frame]]
            worst_foot = max(worst_foot, np.linalg.norm(pose.translation - [x, y, z]))
            target = pin.utils.rpyToMatrix(0, 0, yaw)
            worst_angle = max(worst_angle, np.linalg.norm(pin.log3(target.T @ pose.rotation)))
        com = pin.centerOfMass(model, data, final.q[k])
        worst_com = max(worst_com, np.linalg.norm(com - final.com[k]))
        head = data.oMf[nao.frame_id["head"]]
        to_landmark = LANDMARK - head.translation
        cos = head.rotation[:, 0] @ to_landmark / np.linalg.norm(to_landmark)
        worst_gaze = max(worst_gaze, np.arccos(np.clip(cos, -1, 1)))
    assert worst_foot <= 1e-3
    assert np.rad2deg(worst_angle) <= 0.5
    assert worst_com <= 1e-3
    assert np.rad2deg(worst_gaze) <= 1.0


def test_no_joint_beyond_its_position_or_velocity_limit(walk, nao):
    for stage in walk.stages:
        joints = stage.q[:, 7:]
        assert np.all(np.isfinite(joints))
        assert np.all(joints >= nao.lower - 1e-9) and np.all(joints <= nao.upper + 1e-9)
        rate = np.abs(np.diff(joints, axis=0)) / walk.timeline.sample_time
        assert np.all(rate <= nao.velocity_limit)


def test_hip_yaw_pitch_coupled(walk, nao):
    q = walk.final.q
    np.testing.assert_allclose(
        q[:, nao.q_index("LHipYawPitch")], q[:, nao.q_index("RHipYawPitch")], atol=1e-9
    )


def test_walk_ends_still_between_the_last_feet(walk):
    com = walk.final.com[:, :2]
    last = walk.timeline.plan.steps[-2:]
    middle = (last[0].position + last[1].position) / 2
    np.testing.assert_allclose(com[-1], middle, atol=2e-3)
    velocity = np.linalg.norm(np.diff(com[-3:], axis=0), axis=1) / walk.timeline.sample_time
    assert velocity.max() < 5e-3


@pytest.mark.parametrize("scenario", ["forward", "backward", "curve", "turn"])
def test_every_walk_keeps_the_torso_within_3_degrees_of_upright(nao, scenario):
    """The issue's target for the torso level: the planned base's roll and pitch (ZYX angles of
    the free-flyer's rotation, by pinocchio's matrixToRpy) within +-3 degrees on the four walks
    of ch. 4, in both stages."""
    from wpg_core.footsteps import load_footstep_table, scenario_path

    gen = PatternGenerator(nao, load_pattern_params(), solver="qp")
    walk = gen.generate(load_footstep_table(scenario_path(scenario)), stages=2)
    for stage in walk.stages:
        tilt = np.array(
            [pin.rpy.matrixToRpy(pin.XYZQUATToSE3(q[:7]).rotation)[:2] for q in stage.q]
        )
        assert np.degrees(np.abs(tilt)).max() <= 3.0, np.degrees(np.abs(tilt).max(axis=0))
