"""MuJoCo physics of the seed's NAO (wpg_core.physics; the nao_hal backend on it:
test/ros/test_physics_hal.py).

The model checks read MuJoCo's compiled fields (mujoco.MjModel) and compare them with the
pinocchio model of wpg_core.model: two independent builds from params/nao.yaml.
"""

import numpy as np
import pinocchio as pin
import pytest

mujoco = pytest.importorskip("mujoco")

from wpg_core.physics.mjcf import build_mujoco_model  # noqa: E402
from wpg_core.physics.sim import NaoSim, _nonneg_split, replay  # noqa: E402

T = 0.01


@pytest.fixture(scope="module")
def mj_model(nao):
    return build_mujoco_model(nao.params)


def _mj_name(m, obj, i):
    return mujoco.mj_id2name(m, obj, i)


def test_model_mass_com_inertia_equal_pinocchio(nao, mj_model):
    m = mj_model
    assert m.nq == nao.model.nq and m.nv == nao.model.nv and m.nu == 22
    assert float(m.body_mass.sum()) == pytest.approx(nao.total_mass, rel=1e-12)
    # every body: mass, CoM and the full inertia tensor about the CoM, in the body frame
    for b in range(1, m.nbody):
        jnt = m.body_jntadr[b]
        name = _mj_name(m, mujoco.mjtObj.mjOBJ_JOINT, jnt)
        pj = nao.model.getJointId("root_joint" if name == "root" else name)
        inertia = nao.model.inertias[pj]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.body_iquat[b])
        R = R.reshape(3, 3)
        I_mj = R @ np.diag(m.body_inertia[b]) @ R.T
        assert m.body_mass[b] == pytest.approx(inertia.mass, rel=1e-12), name
        np.testing.assert_allclose(m.body_ipos[b], inertia.lever, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(
            I_mj, inertia.inertia, atol=1e-9 * np.abs(inertia.inertia).max(), err_msg=name
        )
        # joint axis and limits
        if name != "root":
            b_par = nao.params.bodies[pj - 1]
            np.testing.assert_allclose(m.jnt_axis[jnt], b_par.axis, atol=1e-12)
            np.testing.assert_allclose(m.jnt_range[jnt], b_par.limits, atol=1e-12)
            np.testing.assert_allclose(m.body_pos[b], b_par.position, atol=1e-12)
    # whole-body CoM at the zero configuration
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    q0 = pin.neutral(nao.model)
    data = nao.model.createData()
    np.testing.assert_allclose(d.subtree_com[1], pin.centerOfMass(nao.model, data, q0), atol=1e-12)


def test_fsr_split_recovers_the_centre_of_pressure(nao):
    A = np.vstack([np.ones(4), nao.fsr["left"].T])
    cop = np.array([0.02, 0.0])
    f = _nonneg_split(A, np.array([40.0, 40 * cop[0], 40 * cop[1]]), np.array([1, 20, 20.0]))
    assert np.all(f >= 0) and f.sum() == pytest.approx(40.0)
    np.testing.assert_allclose(f @ nao.fsr["left"] / f.sum(), cop, atol=1e-12)
    # beyond the front sensors: no negative reading, the ZMP stops at the sensors' edge
    f = _nonneg_split(A, np.array([40.0, 40 * 0.1, 0.0]), np.array([1, 20, 20.0]))
    assert np.all(f >= 0) and f[2:].sum() == pytest.approx(0.0, abs=1e-9)


def test_standing_fsr_zmp_is_the_com_projection(nao, stance_q):
    sim = NaoSim(nao)
    sim.reset(stance_q)
    for _ in range(100):
        st = sim.step(stance_q[7:], T)
    zmp, load = sim.measured_zmp(st.fsr)
    assert load == pytest.approx(nao.total_mass * nao.gravity, rel=1e-3)
    assert st.contacts == {"right": True, "left": True}
    assert np.linalg.norm(zmp - sim.com()[:2]) < 2e-3
    np.testing.assert_allclose(sim.contact_zmp(), zmp, atol=1e-6)
    # the pinocchio configuration maps back (quaternion order, joint order)
    q = sim.pin_from_qpos(sim.data.qpos)
    data = nao.model.createData()
    # (MuJoCo's positions are those at the start of the last 1 ms step: ~1e-8 m apart)
    np.testing.assert_allclose(pin.centerOfMass(nao.model, data, q), sim.com(), atol=1e-6)
    assert np.degrees(sim.tilt()) < 2.0
    np.testing.assert_allclose(st.accelerometer, [0, 0, nao.gravity], atol=0.1)
    assert np.max(np.abs(st.joints - stance_q[7:])) < np.radians(1.0)


@pytest.fixture(scope="module")
def forward_run(nao):
    from wpg_core.config import load_pattern_params
    from wpg_core.footsteps import apply_overrides, load_footstep_table, scenario_path
    from wpg_core.pattern import PatternGenerator

    table = load_footstep_table(scenario_path("forward"))
    params = apply_overrides(load_pattern_params(None), table)
    result = PatternGenerator(nao, params).generate(table)
    return result, replay(result, NaoSim(nao, landmark=result.landmark))


def test_forward_walk_does_not_fall(nao, forward_run):
    from wpg_core.physics.metrics import sim_summary

    result, run = forward_run
    assert not run.fell and run.n_plan == len(result.times)
    s = sim_summary(result, run, nao)
    assert s["base_height_min"] > 0.25
    assert s["single_support_inside_pct"] > 90.0


def test_forward_walk_ends_at_its_plan(nao, forward_run):
    from wpg_core.physics.metrics import pose_error

    result, run = forward_run
    err = pose_error(nao, run.q[-1], result.final.q[-1])
    assert err["mid_stance_position"] < 0.03 and err["mid_stance_yaw_deg"] < 3.0
