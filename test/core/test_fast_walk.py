"""The fast walk (params/walks/fast_forward.yaml, issue #13 item 7): 8 cm steps every 0.4 s.

Its plan is checked against computations of its own: the joint rates are the recorded q
differences over T against the velocity limits read from params/nao.yaml (not the model), the
multibody ZMP is recomputed body by body from forward kinematics (eqs. 2.120-2.121 summed over
the bodies; the generator uses pinocchio's centroidal momentum rate) and tested against the
sole rectangles of nao.yaml at the planned footsteps; and one closed-loop MuJoCo run of it.
"""

import math

import numpy as np
import pinocchio as pin
import pytest
import yaml
from scipy.spatial import ConvexHull

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import apply_overrides, load_footstep_table
from wpg_core.paths import PARAMS_DIR
from wpg_core.pattern import PatternGenerator
from wpg_core.planner import load_planner_config

FAST = PARAMS_DIR / "walks" / "fast_forward.yaml"
NAO_YAML = yaml.safe_load((PARAMS_DIR / "nao.yaml").read_text(encoding="utf-8"))
#: the plan keeps this fraction of every joint's velocity limit: a plan at the PIK's velocity
#: bound (velocity_dt) no longer tracks its tasks (the seed's pace at 0.4 s, see the walk file)
RATE_SHARE = 0.95
ZMP_MARGIN = 0.005  # m: the final multibody ZMP stays this far inside the support polygon


@pytest.fixture(scope="module")
def fast(nao):
    table = load_footstep_table(FAST)
    params = apply_overrides(load_pattern_params(None), table)
    return params, PatternGenerator(nao, params).generate(table)


def test_fast_walk_file_is_20_cm_per_s_and_its_com_walks_it(fast):
    raw = yaml.safe_load(FAST.read_text(encoding="utf-8"))
    period = raw["t_ss"] + raw["t_ds"]
    stride = max(row[0] for row in raw["steps"])
    assert stride / period >= 0.2 - 1e-12
    # the CoM covers 4 strides in 4 step periods about the middle of the walk (steady gait)
    params, result = fast
    com, t = result.final.com[:, 0], result.times
    mid = int(np.argmin(np.abs(t - 0.5 * (t[0] + t[-1]))))
    half = int(round(2 * period / params.sample_time))
    assert com[mid + half] - com[mid - half] == pytest.approx(4 * stride, abs=0.01)


def test_fast_walk_joint_rates_within_velocity_limits(nao, fast):
    params, result = fast
    bodies = [b for b in NAO_YAML["bodies"] if b["velocity_limit"] > 0.0]
    assert len(bodies) == 22
    for stage in result.stages:
        for b in bodies:
            j = nao.model.joints[nao.model.getJointId(b["joint"])].idx_q
            q = stage.q[:, j]
            rate = np.abs(np.diff(q)) / params.sample_time
            assert rate.max() <= RATE_SHARE * b["velocity_limit"], b["joint"]
            lo, hi = np.radians(b["limits_deg"])
            assert lo <= q.min() and q.max() <= hi, b["joint"]


def _body_sum_zmp(nao, qs: np.ndarray, T: float) -> np.ndarray:
    """ZMP on the floor (eq. 2.120-2.121 written body by body, from forward kinematics alone):

        p_x = Σ m_i ((z̈_i + g) x_i − ẍ_i z_i) − Σ L̇_iy) / Σ m_i (z̈_i + g),
        p_y = Σ m_i ((z̈_i + g) y_i − ÿ_i z_i) + Σ L̇_ix) / Σ m_i (z̈_i + g),

    x_i the world CoM of body i (second differences in time), L_i = R_i I_i R_iᵀ ω_i its spin
    with ω_i = log(R_i(k)ᵀ R_i(k+1)) / T at the half samples (differenced again). Samples
    1 .. n − 2."""
    model, data = nao.model, nao.model.createData()
    g = NAO_YAML["gravity"]
    bodies = [j for j in range(1, model.njoints) if model.inertias[j].mass > 0.0]
    m = np.array([model.inertias[j].mass for j in bodies])
    n = len(qs)
    x = np.empty((n, len(bodies), 3))
    R = np.empty((n, len(bodies), 3, 3))
    for k in range(n):
        pin.forwardKinematics(model, data, qs[k])
        for b, j in enumerate(bodies):
            M = data.oMi[j]
            x[k, b] = M.act(model.inertias[j].lever)
            R[k, b] = M.rotation
    spin = np.zeros((n - 1, len(bodies), 3))  # at the half samples k + 1/2
    for k in range(n - 1):
        for b, j in enumerate(bodies):
            Rm = R[k, b] @ pin.exp3(0.5 * pin.log3(R[k, b].T @ R[k + 1, b]))
            w = R[k, b] @ pin.log3(R[k, b].T @ R[k + 1, b]) / T  # world frame
            spin[k, b] = Rm @ model.inertias[j].inertia @ Rm.T @ w
    acc = (x[2:] - 2 * x[1:-1] + x[:-2]) / T**2
    dL = ((spin[1:] - spin[:-1]) / T).sum(axis=1)
    xc, w = x[1:-1], m * (acc[..., 2] + g)
    den = w.sum(axis=1)
    mx = (m * acc[..., 0] * xc[..., 2]).sum(axis=1)
    my = (m * acc[..., 1] * xc[..., 2]).sum(axis=1)
    px = ((w * xc[..., 0]).sum(axis=1) - mx - dL[:, 1]) / den
    py = ((w * xc[..., 1]).sum(axis=1) - my + dL[:, 0]) / den
    return np.column_stack([px, py])


def _sole_corners(row, side: str) -> np.ndarray:
    s = NAO_YAML["sole"]
    sign = 1.0 if side == "left" else -1.0  # inner edge towards the other foot
    y_in, y_out = -sign * s["inner"], sign * s["outer"]
    local = np.array(
        [[s["front"], y_in], [s["front"], y_out], [-s["back"], y_out], [-s["back"], y_in]]
    )
    c, sn = math.cos(row[3]), math.sin(row[3])
    return local @ np.array([[c, sn], [-sn, c]]) + row[:2]


def _margin(points: np.ndarray, p: np.ndarray) -> float:
    """Signed distance (m, > 0 inside) of p to the convex hull of ``points``."""
    hull = ConvexHull(points)
    # hull.equations rows [n, d]: n . x + d <= 0 inside, |n| = 1
    return float(-np.max(hull.equations[:, :2] @ p + hull.equations[:, 2]))


def test_fast_walk_multibody_zmp_inside_support_polygon(nao, fast):
    params, result = fast
    zmp = _body_sum_zmp(nao, result.final.q, params.sample_time)
    ks = np.arange(1, len(result.times) - 1)
    # the generator's multibody ZMP (pinocchio's centroidal momentum rate) agrees with it
    err = np.linalg.norm(zmp - result.final.zmp_real[ks], axis=1)
    assert err.max() < 2e-4
    worst = np.inf
    for k, p in zip(ks, zmp):
        # single support: the support sole; otherwise both (the swing sole lands flat)
        down = [result.support[k]] if result.phase[k] == "single" else ["left", "right"]
        assert all(result.feet[s][k][2] == 0.0 for s in down), k
        corners = np.vstack([_sole_corners(result.feet[s][k], s) for s in down])
        worst = min(worst, _margin(corners, p))
    assert worst >= ZMP_MARGIN


def test_planner_fast_pace_is_the_fast_walk_files():
    raw = yaml.safe_load(FAST.read_text(encoding="utf-8"))
    cfg = load_planner_config(PARAMS_DIR / "planner_fast.yaml")
    pace = cfg.pace.overrides()
    assert {k: raw[k] for k in pace} == pace
    assert cfg.step_x.max == max(row[0] for row in raw["steps"])
    assert cfg.cmd_vel_limits().max_forward == cfg.step_x.max
    # the defaults keep the seed's pace
    assert load_planner_config().pace.overrides() == {}


def test_fast_walk_closed_loop_reaches_its_goal(nao, fast):
    pytest.importorskip("mujoco")
    from wpg_core.physics.metrics import sim_summary
    from wpg_core.physics.sim import NaoSim, replay
    from wpg_core.stabilizer import Stabilizer, load_stabilizer_params

    params, result = fast
    stabilizer = Stabilizer(load_stabilizer_params(), nao)
    run = replay(result, NaoSim(nao), hold=0.5, stabilizer=stabilizer)
    s = sim_summary(result, run, nao)
    assert not s["fell"]
    assert s["final_error_m"] <= 0.03 and s["final_error_deg"] <= 3.0
    cmd = run.extras["commands"]
    rate = np.abs(np.diff(cmd, axis=0)) / params.sample_time
    limits = [b["velocity_limit"] for b in NAO_YAML["bodies"] if b["velocity_limit"] > 0.0]
    names = [b["joint"] for b in NAO_YAML["bodies"] if b["velocity_limit"] > 0.0]
    order = [nao.joint_names.index(n) for n in names]
    assert np.all(rate[:, order] <= np.array(limits) + 1e-9)


def test_fast_cmd_vel_walk_table_replays_its_footsteps():
    from wpg_core.footsteps import initial_stance, plan_from_table, table_from_dict
    from wpg_core.velocity import Twist, clip_report, twist_steps, twist_table

    cfg = load_planner_config(PARAMS_DIR / "planner_fast.yaml")
    period = cfg.pace.t_ss + cfg.pace.t_ds
    limits = cfg.cmd_vel_limits()
    # 20 cm/s and 0.3 rad/s pass the fast limits unclipped; 25 cm/s does not
    assert clip_report(Twist(0.2, 0.0, 0.3), limits, period) is None
    assert clip_report(Twist(0.25), limits, period) is not None
    for twist in (Twist(0.2), Twist(0.1, 0.05, 0.0), Twist(0.0, 0.0, -0.3)):
        raw = twist_table(initial_stance(), twist, period, limits, 6, cfg.pace.overrides())
        assert {k: raw[k] for k in cfg.pace.overrides()} == cfg.pace.overrides()
        steps = plan_from_table(table_from_dict(raw)).steps
        want = twist_steps(initial_stance(), twist, period, limits, 6)
        assert [f.side for f in steps] == [f.side for f in want]
        got = np.array([[f.x, f.y, f.theta] for f in steps])
        assert np.allclose(got, [[f.x, f.y, f.theta] for f in want], atol=1e-12)


def test_fast_cmd_vel_corner_twist_plan_within_velocity_limits(nao):
    """The twist at every /cmd_vel limit of planner_fast.yaml at once (20 cm/s forward, 5 cm/s
    left, 0.375 rad/s): its plan keeps RATE_SHARE of the velocity limits and its feet on their
    targets."""
    from wpg_core.footsteps import initial_stance, table_from_dict
    from wpg_core.metrics import summarize
    from wpg_core.velocity import Twist, twist_table

    cfg = load_planner_config(PARAMS_DIR / "planner_fast.yaml")
    lim, period = cfg.cmd_vel_limits(), cfg.pace.t_ss + cfg.pace.t_ds
    twist = Twist(lim.max_forward / period, lim.max_lateral / period, lim.max_turn / period)
    raw = twist_table(initial_stance(), twist, period, lim, 6, cfg.pace.overrides(), [1, 1, 0.5])
    table = table_from_dict(raw)
    params = apply_overrides(load_pattern_params(None), table)
    result = PatternGenerator(nao, params).generate(table)
    limits = {b["joint"]: b["velocity_limit"] for b in NAO_YAML["bodies"]}
    rate = np.abs(np.diff(result.final.q[:, 7:], axis=0)) / params.sample_time
    assert np.all(rate <= RATE_SHARE * np.array([limits[n] for n in nao.joint_names]))
    assert summarize(result, nao)["foot_placement_error_max"] < 1e-3
