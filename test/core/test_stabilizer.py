"""wpg_core.stabilizer: off = the feed-forward pattern to 1e-12 rad, a push recovered in
closed loop where the open loop falls (lock-step MuJoCo, deterministic), and bad sensor data
gives a flagged fallback to feed-forward within the joint position and velocity limits."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from wpg_core.physics.disturbance import (  # noqa: E402
    DisturbanceError,
    disturbance_from_dict,
    load_disturbance,
)
from wpg_core.physics.sim import NaoSim, replay  # noqa: E402
from wpg_core.stabilizer import (  # noqa: E402
    Measurement,
    Reference,
    Stabilizer,
    StabilizerParams,
    StabilizerParamsError,
    load_stabilizer_params,
    stabilizer_params_from_dict,
)


def _push(impulse, direction, at):
    return disturbance_from_dict(
        {"pushes": [{"impulse": impulse, "direction_deg": direction, "at": at, "duration": 0.1}]}
    )


def test_stabilizer_off_equals_the_feed_forward(nao, offline):
    params = stabilizer_params_from_dict({"enabled": False})
    run = replay(offline, NaoSim(nao), hold=0.2, stabilizer=Stabilizer(params, nao))
    cmd = run.extras["commands"]
    K = len(offline.times)
    assert not run.fell
    np.testing.assert_allclose(cmd[:K], offline.final.q[:, 7:], rtol=0, atol=1e-12)
    assert set(run.extras["stab_status"]) == {"off"}


def test_push_recovered_in_closed_loop_where_the_open_loop_falls(nao, offline):
    # the short walk (4.8 s), +x push at mid-walk (2.4 s, the end of the first single
    # support): the open loop falls from 2.0 N·s, the closed loop holds 2.0 (and 2.5)
    push = _push(2.0, 0.0, 2.4)
    open_run = replay(offline, NaoSim(nao, disturbance=push), hold=0.5)
    assert open_run.fell
    params = load_stabilizer_params()
    runs = [
        replay(offline, NaoSim(nao, disturbance=push), hold=0.5, stabilizer=Stabilizer(params, nao))
        for _ in range(2)
    ]
    for run in runs:
        assert not run.fell and run.n_plan == len(offline.times)
        assert set(run.extras["stab_status"]) == {"ok"}
    np.testing.assert_array_equal(runs[0].q, runs[1].q)  # deterministic
    cmd = runs[0].extras["commands"]
    assert np.all(cmd >= nao.lower) and np.all(cmd <= nao.upper)
    step = np.abs(np.diff(cmd, axis=0))
    assert np.all(step <= nao.velocity_limit * 0.01 + 1e-12)


def _tick(nao, stance_q):
    meas = Measurement(
        joints=stance_q[7:].copy(),
        fsr=np.full(8, nao.total_mass * nao.gravity / 8),
        imu_orientation=stance_q[3:7].copy(),
        gyro=np.zeros(3),
    )
    ref = Reference(
        q=stance_q, zmp=np.array([0.0, 0.05]), support="right", phase="double",
        command=stance_q[7:].copy(),
    )  # fmt: skip
    return meas, ref


@pytest.mark.parametrize(
    "spoil",
    [
        ("fsr", lambda m: setattr(m, "fsr", np.r_[np.nan, m.fsr[1:]])),
        ("fsr", lambda m: setattr(m, "fsr", np.full(8, np.inf))),
        ("IMU", lambda m: setattr(m, "imu_orientation", np.zeros(4))),  # a dead IMU
        ("gyro", lambda m: setattr(m, "gyro", np.array([np.nan, 0, 0]))),
        ("joints", lambda m: setattr(m, "joints", np.full(22, np.nan))),
        ("measurement", None),
    ],
)
def test_bad_sensor_data_falls_back_to_feed_forward_within_limits(nao, stance_q, spoil):
    what, f = spoil
    stab = Stabilizer(load_stabilizer_params(), nao)
    meas, ref = _tick(nao, stance_q)
    # a few good ticks with a large CoP error build up an ankle correction
    meas.fsr = np.r_[np.zeros(4), 40.0, 0.0, 6.0, 0.0]
    for _ in range(30):
        good = stab.step(meas, ref)
    assert good.status == "ok"
    prev = good.command
    if f is None:
        bad = None
    else:
        bad = Measurement(meas.joints.copy(), meas.fsr.copy(), meas.imu_orientation.copy(),
                          meas.gyro.copy())  # fmt: skip
        f(bad)
    out = stab.step(bad, ref)
    assert out.status == "fallback" and out.message
    assert what.lower() in out.message.lower()
    for _ in range(20):
        assert np.all(out.command >= nao.lower) and np.all(out.command <= nao.upper)
        assert np.all(np.abs(out.command - prev) <= nao.velocity_limit * 0.01 + 1e-12)
        prev = out.command
        out = stab.step(bad, ref)
    np.testing.assert_allclose(prev, ref.command, atol=1e-12)  # back on the feed-forward


def test_a_wild_reference_is_clamped_to_the_limits(nao, stance_q):
    stab = Stabilizer(load_stabilizer_params(), nao)
    meas, ref = _tick(nao, stance_q)
    stab.step(meas, ref)
    ref.command = ref.command + 3.0  # far outside the position and velocity limits
    out = stab.step(meas, ref)
    assert out.clamped and np.all(out.command <= nao.upper)
    assert np.all(np.abs(out.command - stance_q[7:]) <= nao.velocity_limit * 0.01 + 1e-12)


def test_parameter_and_disturbance_files_are_checked(tmp_path):
    assert load_stabilizer_params().dcm_gain > 1.0
    with pytest.raises(StabilizerParamsError, match="dcm_gain"):
        stabilizer_params_from_dict({"dcm_gain": 0.5})
    with pytest.raises(StabilizerParamsError, match="unknown key"):
        stabilizer_params_from_dict({"dcm_gian": 2.0})
    assert StabilizerParams().enabled
    bad = tmp_path / "d.yaml"
    bad.write_text("pushes: [{impulse: 1.0, duration: 0}]\n")
    with pytest.raises(DisturbanceError, match=r"pushes\[0\].duration") as exc:
        load_disturbance(bad)
    assert "\n" not in str(exc.value)
    bad.write_text("kp_scle: 0.5\n")
    with pytest.raises(DisturbanceError, match="unknown key"):
        load_disturbance(bad)
    assert load_disturbance(None).ideal


def test_disturbance_effects_on_the_model(nao):
    d = disturbance_from_dict(
        {"slope_deg": 5.0, "kp_scale": 0.25, "friction": 0.4, "latency_ticks": 2}
    )
    sim, ideal = NaoSim(nao, disturbance=d), NaoSim(nao)
    g = np.asarray(sim.model.opt.gravity)
    # rises towards +x: gravity leans back (−x), |g| unchanged
    assert g[0] == pytest.approx(-nao.gravity * np.sin(np.radians(5.0)))
    assert np.linalg.norm(g) == pytest.approx(nao.gravity)
    a = sim.act[0]
    assert sim.model.actuator_gainprm[a, 0] == pytest.approx(
        0.25 * ideal.model.actuator_gainprm[a, 0]
    )
    assert sim.model.actuator_biasprm[a, 2] == pytest.approx(
        0.5 * ideal.model.actuator_biasprm[a, 2]
    )
    assert sim.model.geom_friction[sim.floor_geom, 0] == pytest.approx(0.4)
    push = _push(1.0, 90.0, 0.0)
    np.testing.assert_allclose(push.push_force(0.05), [0, 10.0, 0], atol=1e-12)
    assert not push.push_force(0.1).any()


@pytest.fixture(scope="module")
def walking_q(nao):
    """The still stance at the walks' CoM height (knees bent ~1 rad; stance_q's 0.27 m is nearly
    straight-legged, where a first-order leg solve is off by ~25 % at 4 mm)."""
    from wpg_core.config import load_pattern_params
    from wpg_core.footsteps import initial_stance
    from wpg_core.ik import initial_configuration

    feet = {s: f.se3() for s, f in initial_stance().items()}
    return initial_configuration(nao, load_pattern_params().com_height, feet)


def _rolled(nao, stance_q, roll):
    """A single-support tick on the right foot, the IMU rolled by ``roll`` about x (world):
    (measurement, reference, the left sole's drop below the plan, computed here)."""
    import pinocchio as pin

    meas, ref = _tick(nao, stance_q)
    ref.phase = "single"
    R_ref = pin.Quaternion(stance_q[6], *stance_q[3:6]).toRotationMatrix()
    R_imu = pin.rpy.rpyToMatrix(roll, 0.0, 0.0) @ R_ref
    meas.imu_orientation = pin.Quaternion(R_imu).coeffs().copy()
    # the soles relative to the base (FK at the identity base), then placed as the robot's
    # estimate places them: the support (right) sole at its planned pose, the base at R_imu
    data = nao.model.createData()
    pin.framesForwardKinematics(
        nao.model, data, np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], stance_q[7:]])
    )
    d = data.oMf[nao.frame_id["l_sole"]].translation - data.oMf[nao.frame_id["r_sole"]].translation
    drop = float((R_ref @ d - R_imu @ d)[2])
    return meas, ref, drop, R_imu


@pytest.mark.parametrize("roll, raised", [(-0.005, True), (0.005, False)])
def test_the_swing_foot_is_raised_by_its_estimated_drop(nao, walking_q, roll, raised):
    """Step 7 on a hand-built case: the body rolled towards the left (swing) foot lowers it by
    drop = [(R_ref − R_imu) (p_left − p_right)]_z (worked out above from the estimate's own
    definition, eq. of step 1); the command raises that sole by K_h drop along the base's z
    axis (FK of the commanded joints), and a roll away from it raises nothing (h >= 0)."""
    import pinocchio as pin

    params = stabilizer_params_from_dict(
        {
            "cop_admittance": [0.0, 0.0],
            "gyro_gain": [0.0, 0.0],
            "swing_height_gain": 2.0,
            "swing_height_filter": 1e-12,  # a = 1: h = K_h drop at once
            "max_swing_raise": 0.05,
            "swing_height_gate": 1.0,
        }
    )
    meas, ref, drop, R_imu = _rolled(nao, walking_q, roll)
    assert (drop > 1e-5) == raised
    out = Stabilizer(params, nao).step(meas, ref)
    data = nao.model.createData()

    def left(joints):
        q = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], joints])
        pin.framesForwardKinematics(nao.model, data, q)
        return data.oMf[nao.frame_id["l_sole"]].translation.copy()

    moved = left(out.command) - left(ref.command)
    expected = R_imu.T @ np.array([0.0, 0.0, max(2.0 * drop, 0.0)])
    np.testing.assert_allclose(moved, expected, atol=0.05 * abs(expected[2]) + 1e-9)
    np.testing.assert_array_equal(out.command[:6], ref.command[:6])  # the right leg untouched


def test_a_large_dcm_error_lets_the_swing_foot_down(nao, walking_q):
    """Above swing_height_gate the raise target is 0 (a push towards the swing foot must let it
    land): the same rolled tick with the gate at 0 leaves the command the feed-forward's."""
    params = stabilizer_params_from_dict(
        {
            "cop_admittance": [0.0, 0.0],
            "gyro_gain": [0.0, 0.0],
            "swing_height_gain": 2.0,
            "swing_height_filter": 1e-12,
            "swing_height_gate": 0.0,
        }
    )
    meas, ref, drop, _ = _rolled(nao, walking_q, -0.02)
    assert drop > 1e-4
    out = Stabilizer(params, nao).step(meas, ref)
    np.testing.assert_array_equal(out.command, ref.command)


@pytest.mark.parametrize("yaw", [0.0, np.pi / 2])
def test_the_zmp_offset_is_clamped_along_and_across_the_support_sole(nao, walking_q, yaw):
    """Step 4: the IMU pitched 0.15 rad forward and rolled 0.25 rad to the left in the support
    sole's frame puts the estimated CoM ~(4, 6) cm ahead and to the left of the plan's (the
    estimate pivots on the planned support sole). On the first tick the CoM rate is 0, so
    Δξ = Δc, clamped by norm to 5 cm; k_dcm Δξ (10 cm, at ~56° from the sole's x axis) exceeds
    both axis limits, so p_cmd − p_ref is exactly (2, 4) cm in the sole frame: the same offset
    rotated by the sole's yaw in the world."""
    import pinocchio as pin

    params = stabilizer_params_from_dict(
        {"max_zmp_offset": [0.02, 0.04], "max_dcm_error": 0.05, "dcm_gain": 2.0}
    )
    turn = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.zeros(3))
    q = walking_q.copy()
    q[:7] = pin.SE3ToXYZQUAT(turn * pin.XYZQUATToSE3(walking_q[:7]))
    meas, ref = _tick(nao, q)
    ref.phase, ref.support = "single", "right"
    Rz = turn.rotation
    R_base = pin.XYZQUATToSE3(q[:7]).rotation
    tilt = Rz @ pin.rpy.rpyToMatrix(-0.25, 0.15, 0.0) @ Rz.T
    meas.imu_orientation = pin.Quaternion(tilt @ R_base).coeffs().copy()
    out = Stabilizer(params, nao).step(meas, ref)
    d_local = Rz[:2, :2].T @ (out.dcm - out.dcm_reference)
    assert d_local[0] > 0.02 and d_local[1] > 0.03  # ahead and to the left, as set up
    np.testing.assert_allclose(
        out.zmp_command - ref.zmp, Rz[:2, :2] @ np.array([0.02, 0.04]), atol=1e-12
    )


def test_a_non_finite_or_singular_leg_solve_never_leaves_the_stabilizer(nao, walking_q):
    """The swing-height term's leg solve failing (a singular, straight leg) skips the raise; a
    non-finite correction from anywhere gives the feed-forward (a flagged fallback), finite and
    within the limits."""
    params = stabilizer_params_from_dict(
        {"swing_height_gain": 2.0, "swing_height_filter": 1e-12, "swing_height_gate": 1.0}
    )
    meas, ref, drop, _ = _rolled(nao, walking_q, -0.005)
    assert drop > 1e-5

    def singular(joints, displacement):
        raise np.linalg.LinAlgError("Singular matrix")

    stab = Stabilizer(params, nao)
    stab._legs.offsets = singular
    out = stab.step(meas, ref)
    assert out.status == "ok" and np.all(np.isfinite(out.command))
    stab = Stabilizer(params, nao)
    stab._legs.offsets = lambda joints, displacement: np.full(nao.n_joints, np.nan)
    out = stab.step(meas, ref)
    assert out.status == "fallback" and "non-finite" in out.message
    np.testing.assert_array_equal(out.command, np.clip(ref.command, nao.lower, nao.upper))
