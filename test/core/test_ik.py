"""Prioritized IK (wpg_core.ik): priorities, solver agreement, inequalities, accuracy, robustness.

Every accuracy check recomputes the task values with pinocchio's forward kinematics directly
(never with the IK's own task code).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from wpg_core.config import IKParams
from wpg_core.ik import IKTargets, PrioritizedIK, crouched_guess, initial_configuration
from wpg_core.ik.collision import SelfCollision
from wpg_core.ik.tasks import ROWS, support_polygon
from wpg_core.model import NaoModel

SOLVERS = ("qp", "nullspace")
FEET0 = {
    "right": pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.0])),
    "left": pin.SE3(np.eye(3), np.array([0.0, 0.1, 0.0])),
}
Z_C = 0.25  # a walking height with bent knees (0.27 is nearly straight-legged, see report)
FAR = IKParams(velocity_dt=0.0)  # targets far from q0: no per-call joint velocity bound


# ---------------------------------------------------------------------------- helpers ---------
def fk(nao: NaoModel, q: np.ndarray) -> dict:
    """Task values by plain pinocchio FK: CoM, sole poses, head yaw/pitch."""
    data = nao.model.createData()
    pin.framesForwardKinematics(nao.model, data, q)
    com = pin.centerOfMass(nao.model, data, q)
    R = data.oMf[nao.frame_id["head"]].rotation
    return {
        "com": com.copy(),
        "right": data.oMf[nao.frame_id["r_sole"]].copy(),
        "left": data.oMf[nao.frame_id["l_sole"]].copy(),
        "gaze": (np.arctan2(R[1, 0], R[0, 0]), -np.arcsin(np.clip(R[2, 0], -1, 1))),
        # base ZYX (roll, pitch): R = Rz(yaw) Ry(pitch) Rx(roll)
        "torso": tuple(pin.rpy.matrixToRpy(pin.XYZQUATToSE3(q[:7]).rotation)[:2]),
    }


def targets_of(nao, q, support="right") -> IKTargets:
    v = fk(nao, q)
    return IKTargets(
        com=v["com"],
        support_side=support,
        feet={"right": v["right"], "left": v["left"]},
        gaze=v["gaze"],
        torso=v["torso"],
    )


def accuracy(nao, q, t: IKTargets) -> dict:
    v = fk(nao, q)
    out = {"com_mm": 1e3 * np.linalg.norm(v["com"] - t.com)}
    for side in ("left", "right"):
        M, D = v[side], t.feet[side]
        out[f"{side}_mm"] = 1e3 * np.linalg.norm(M.translation - D.translation)
        c = (np.trace(D.rotation.T @ M.rotation) - 1.0) / 2.0
        out[f"{side}_deg"] = np.rad2deg(np.arccos(np.clip(c, -1.0, 1.0)))
    dyaw = (v["gaze"][0] - t.gaze[0] + np.pi) % (2 * np.pi) - np.pi
    out["gaze_deg"] = np.rad2deg(np.hypot(dyaw, v["gaze"][1] - t.gaze[1]))
    return out


def assert_within_limits(nao, q):
    j = q[7:]
    assert np.all(np.isfinite(q))
    assert np.all(j >= nao.lower) and np.all(j <= nao.upper), "joint limit violated"


def iterates(ik: PrioritizedIK, q, targets, n, gain=None):
    """Run n single iterations (each call: one step), yielding every iterate."""
    for _ in range(n):
        res = ik.solve(q, targets, gain=gain, try_max=1)
        q = res.q
        yield res


@pytest.fixture(scope="module")
def stance(nao) -> np.ndarray:
    return initial_configuration(nao, Z_C, FEET0)


def small_damping() -> IKParams:
    # lambda^2 of the null-space solver == lambda of the QP levels, both tiny
    return dataclasses.replace(FAR, damping=1.0, damping_scale=1e-5, regularization=1e-10)


# ---------------------------------------------------------------------------- stance ----------
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("z_c", [0.25, 0.27])
def test_initial_configuration_stands_on_both_soles(nao, solver, z_c):
    q = initial_configuration(nao, z_c, FEET0, solver=solver)
    v = fk(nao, q)
    assert_within_limits(nao, q)
    for side in ("left", "right"):
        assert np.linalg.norm(v[side].translation - FEET0[side].translation) < 1e-3
        assert np.allclose(v[side].rotation, np.eye(3), atol=1e-2)
    assert np.linalg.norm(v["com"] - [0.0, 0.05, z_c]) < 1e-3
    assert q[nao.q_index("LHipYawPitch")] == q[nao.q_index("RHipYawPitch")]


def test_crouched_stance_bends_the_knees(nao, stance):
    knees = stance[[nao.q_index("RKneePitch"), nao.q_index("LKneePitch")]]
    assert np.all(knees > 0.5)


# ---------------------------------------------------------------------------- accuracy --------
@pytest.mark.parametrize("solver", SOLVERS)
def test_random_reachable_targets_are_reached(nao, stance, solver, rng):
    ik = PrioritizedIK(nao, FAR, solver=solver, posture=stance)
    sc = SelfCollision(nao, 0.03, 0.04, 0.005)
    data = nao.model.createData()
    trial = 0
    while trial < 4:
        q_goal = stance.copy()
        q_goal[7:] = np.clip(
            q_goal[7:] + rng.uniform(-0.12, 0.12, nao.n_joints), nao.lower, nao.upper
        )
        q_goal[nao.q_index("LHipYawPitch")] = q_goal[nao.q_index("RHipYawPitch")]
        q_goal[:3] += rng.uniform(-0.02, 0.02, 3)
        pin.forwardKinematics(nao.model, data, q_goal)
        if sc.distances(data)[:4].min() < sc.d_i:  # legs too close: not reachable by the QP
            continue
        trial += 1
        t = targets_of(nao, q_goal, support=("right", "left")[trial % 2])
        res = ik.solve(stance, t)
        assert res.converged, res.errors
        acc = accuracy(nao, res.q, t)
        assert acc["com_mm"] <= 1.0
        assert acc["left_mm"] <= 1.0 and acc["right_mm"] <= 1.0
        assert acc["left_deg"] <= 0.5 and acc["right_deg"] <= 0.5
        assert acc["gaze_deg"] <= 1.0
        assert_within_limits(nao, res.q)


@pytest.mark.parametrize("solver", SOLVERS)
def test_warm_started_walk_like_sequence_takes_few_iterations(nao, stance, solver):
    """A weight shift onto the right foot, then a 3 cm step of the left foot lifted 2 cm, the
    gaze sweeping; targets move <= 2 mm per sample: 1-3 iterations each, accurate."""
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    lift = base.feet["left"]
    q = stance
    for k in range(60):
        shift = min(k, 20) / 20.0  # CoM: y 0.05 -> 0.01 (right sole)
        swing = np.clip((k - 20) / 40.0, 0.0, 1.0)
        left = pin.SE3(
            lift.rotation, lift.translation + [0.03 * swing, 0.0, 0.02 * np.sin(np.pi * swing)]
        )
        t = IKTargets(
            com=base.com + [0.0, -0.04 * shift, 0.0],
            support_side="right",
            feet={"right": base.feet["right"], "left": left},
            gaze=(0.2 * np.sin(2 * np.pi * k / 60), base.gaze[1] + 0.1 * shift),
            torso=base.torso,
        )
        res = ik.solve(q, t)
        q = res.q
        assert res.converged and res.iterations <= 3, (k, res)
        acc = accuracy(nao, q, t)
        assert max(acc["com_mm"], acc["left_mm"], acc["right_mm"]) <= 1.0
        assert max(acc["left_deg"], acc["right_deg"]) <= 0.5 and acc["gaze_deg"] <= 1.0
        assert_within_limits(nao, q)


def _walk_like_targets(base, k):
    """A CoM shift and a left-foot swing moving ~1 mm per sample, smooth in k."""
    lift = base.feet["left"]
    u = 0.5 - 0.5 * np.cos(np.pi * min(k, 40) / 40.0)
    left = pin.SE3(lift.rotation, lift.translation + [0.03 * u, 0.0, 0.02 * np.sin(np.pi * u)])
    return IKTargets(
        com=base.com + [0.0, -0.03 * u, 0.0],
        support_side="right",
        feet={"right": base.feet["right"], "left": left},
        gaze=(base.gaze[0] + 0.1 * np.sin(2 * np.pi * k / 60), base.gaze[1]),
        torso=base.torso,
    )


@pytest.mark.parametrize("solver", SOLVERS)
def test_fixed_steps_per_sample_leave_a_smooth_residual(nao, stance, solver):
    """``steps`` = params.sample_iterations (the walk's PikStream): exactly that many Newton
    steps per sample, no tolerance test, so the residual (after a step: O(|target motion|^2))
    is a smooth function of the sample. Its second difference, which the multibody ZMP sees
    as acceleration (eqs. 2.120-2.121, q_ddot ~ Delta^2 q / T^2), stays ~1e-7 m, where a loop
    that stops at the 0.1 mm tolerance lets it jump by up to that much."""
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    q, com_err = stance, []
    for k in range(41):
        t = _walk_like_targets(base, k)
        res = ik.solve(q, t, steps=1)
        q = res.q
        assert res.iterations == 1 and res.converged, (k, res)
        v = fk(nao, q)
        com_err.append(v["com"] - t.com)
        acc = accuracy(nao, q, t)
        assert max(acc["com_mm"], acc["left_mm"], acc["right_mm"]) <= 0.5
    second = np.diff(np.array(com_err), n=2, axis=0)
    assert np.abs(second).max() < 1e-6, np.abs(second).max()


def test_fixed_steps_fall_back_to_the_loop_far_from_the_target(nao, stance):
    """A target far from q (5 cm): one step is not enough, the seed's loop goes on until the
    scaled tolerance (params.sample_tolerance_scale x tol_*) is met."""
    ik = PrioritizedIK(nao, FAR, posture=stance)
    base = targets_of(nao, stance)
    t = IKTargets(base.com + [0.0, -0.05, 0.0], "right", base.feet, base.gaze)
    res = ik.solve(stance, t, steps=1)
    assert res.converged and res.iterations > 1
    assert accuracy(nao, res.q, t)["com_mm"] <= 5 * 1e3 * FAR.tol_position


@pytest.mark.parametrize("solver", SOLVERS)
def test_result_errors_are_the_task_errors_at_its_q(nao, stance, solver):
    """IKResult.errors (made on first use, after later solves) are the task errors of its own
    q against its own targets, recomputed here by plain FK: CoM, feet positions (support/
    floating per the target's support side), gaze yaw/pitch, posture |q_ref - joints|."""
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    q, kept = stance, []
    for k in range(6):
        t = _walk_like_targets(base, 5 * k)
        res = ik.solve(q, t, steps=1)
        kept.append((res, t))
        q = res.q
    for res, t in kept:
        v = fk(nao, res.q)
        e = res.errors
        assert abs(e["com"] - np.linalg.norm(v["com"] - t.com)) < 1e-12
        floating = "left" if t.support_side == "right" else "right"
        for name, side in (("support_position", t.support_side), ("floating_position", floating)):
            assert (
                abs(e[name] - np.linalg.norm(v[side].translation - t.feet[side].translation))
                < 1e-12
            )
        dyaw = (t.gaze[0] - v["gaze"][0] + np.pi) % (2 * np.pi) - np.pi
        assert abs(e["gaze"] - np.hypot(dyaw, t.gaze[1] - v["gaze"][1])) < 1e-9
        assert abs(e["posture"] - np.linalg.norm(stance[7:] - res.q[7:])) < 1e-12


def test_frame_translation_of_any_frame_equals_forward_kinematics(nao, stance):
    """The stack's kinematics place the 3 task frames only; frame_translation of any other
    frame, at the last q or at another one, is still its FK position."""
    ik = PrioritizedIK(nao, posture=stance)
    t = targets_of(nao, stance)
    res = ik.solve(stance, t, steps=1)
    other = stance.copy()
    other[7:] = np.clip(other[7:] + 0.05, nao.lower, nao.upper)
    data = nao.model.createData()
    for q in (res.q, other):
        pin.framesForwardKinematics(nao.model, data, q)
        for fid in range(nao.model.nframes):
            assert np.allclose(
                ik.stack.frame_translation(q, fid), data.oMf[fid].translation, atol=1e-12
            )


# ---------------------------------------------------------------------------- priorities ------
def _step(ik, q, t):
    ik.stack.set_targets(t)
    ik.stack.update(q, 1.0)
    return ik.solver.step(ik.stack)


@pytest.mark.parametrize("solver", SOLVERS)
def test_lower_levels_never_change_the_higher_levels_step(nao, stance, solver, rng):
    """Conflicting lower targets (feet far apart, gaze backwards) leave each higher level's
    linearised residual A_i x - e_i exactly as without them."""
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    com = base.com + [0.02, 0.01, -0.01]  # inside the support polygon throughout
    ref = IKTargets(com, "right", base.feet, base.gaze, base.torso)
    x_ref = _step(ik, stance, ref)
    r_ref = ik.stack.A @ x_ref - ik.stack.e
    far = {
        "right": base.feet["right"],
        "left": pin.SE3(
            pin.utils.rpyToMatrix(0.0, 0.0, 0.5), base.feet["left"].translation + [0.1, 0.03, 0.0]
        ),
    }
    cases = [
        (IKTargets(com, "right", far, base.gaze, base.torso), ROWS["floating"].start),
        (IKTargets(com, "right", base.feet, base.gaze, (0.3, -0.2)), ROWS["torso"].start),
        (IKTargets(com, "right", base.feet, (1.5, -0.5), base.torso), ROWS["gaze"].start),
    ]  # the floating foot's, the torso's, the gaze's level moved: the rows above it kept
    for t, kept in cases:
        x = _step(ik, stance, t)
        r = ik.stack.A @ x - ik.stack.e
        assert np.allclose(r[:kept], r_ref[:kept], atol=1e-9)
        assert not np.allclose(x, x_ref, atol=1e-6)  # the lower level did act
    # level 1 alone: every lower level removed (zero rows, zero posture error)
    ik.stack.set_targets(ref)
    ik.stack.update(stance, 1.0)
    ik.stack.A[3:] = 0.0
    ik.stack.e[3:] = 0.0
    ik.stack.e_post[:] = 0.0
    x_alone = ik.solver.step(ik.stack)
    assert np.allclose(ik.stack.A[:3] @ x_alone - ik.stack.e[:3], r_ref[:3], atol=1e-9)


@pytest.mark.parametrize("solver", SOLVERS)
def test_higher_levels_are_met_when_a_lower_one_cannot_be(nao, stance, solver):
    """The floating foot sent 25 cm sideways, beyond reach with the CoM and the support foot
    held: those two (levels 1-2) are met as if alone, the floating foot gives."""
    ik = PrioritizedIK(nao, FAR, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    far = pin.SE3(base.feet["left"].rotation, base.feet["left"].translation + [0, 0.25, 0.05])
    over_right = base.com + [0.0, -0.03, 0.0]  # inside the right sole (eq. 3.12)
    t = IKTargets(over_right, "right", {"right": base.feet["right"], "left": far}, base.gaze)
    res = ik.solve(stance, t, gain=0.5, try_max=300)  # cold start: the seed's cvG
    acc = accuracy(nao, res.q, t)
    assert acc["com_mm"] <= 1.0 and acc["right_mm"] <= 1.0 and acc["right_deg"] <= 0.5
    assert acc["left_mm"] > 20.0
    assert_within_limits(nao, res.q)


# ---------------------------------------------------------------------------- solvers agree ---
def test_qp_and_nullspace_agree_without_active_inequalities(nao, stance):
    p = small_damping()
    base = targets_of(nao, stance)
    t = IKTargets(
        base.com + [0.01, -0.01, -0.005],
        "left",
        {
            "right": pin.SE3(
                base.feet["right"].rotation, base.feet["right"].translation + [0.01, -0.01, 0.0]
            ),
            "left": base.feet["left"],
        },
        (0.1, 0.05),
    )
    iks = {s: PrioritizedIK(nao, p, solver=s, posture=stance) for s in SOLVERS}
    x = {s: _step(ik, stance, t) for s, ik in iks.items()}
    assert np.abs(x["qp"] - x["nullspace"]).max() < 1e-6
    q = {s: ik.solve(stance, t).q for s, ik in iks.items()}
    assert np.abs(q["qp"] - q["nullspace"]).max() < 1e-6


def test_qp_one_pass_path_equals_the_level_by_level_cascade(nao, stance, rng):
    ik = PrioritizedIK(nao, solver="qp", posture=stance)
    for _ in range(5):
        q = stance.copy()
        q[7:] = np.clip(q[7:] + rng.uniform(-0.05, 0.05, nao.n_joints), nao.lower, nao.upper)
        q[nao.q_index("LHipYawPitch")] = q[nao.q_index("RHipYawPitch")]
        t = targets_of(nao, stance)
        ik.stack.set_targets(t)
        ik.stack.update(q, 1.0)
        fast = ik.solver._fast_step(ik.stack, *ik.stack.inequalities())
        assert fast is not None
        assert np.allclose(fast, ik.solver.step(ik.stack, fast=False), atol=1e-10)


# ---------------------------------------------------------------------------- inequalities ----
@pytest.mark.parametrize("solver", SOLVERS)
def test_knee_stops_at_its_limit(nao, stance, solver):
    """A floating foot 6 cm below what the straight leg reaches: the knee stops at 0."""
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    left = pin.SE3(base.feet["left"].rotation, base.feet["left"].translation + [0, 0, -0.06])
    over_right = base.com + [0.0, -0.03, 0.0]  # inside the right sole (eq. 3.12)
    t = IKTargets(over_right, "right", {"right": base.feet["right"], "left": left}, base.gaze)
    knee = nao.q_index("LKneePitch")
    q = stance
    knees = []
    for res in iterates(ik, q, t, 60, gain=0.5):  # far target: the seed's cvG
        assert_within_limits(nao, res.q)  # never past the limit (0)
        q = res.q
        knees.append(q[knee])
    lowest = min(knees)
    # it comes to the limit (within 60 steps it reaches 0 exactly or, in some runs, stops 7 mrad
    # short: the binding QP is not bit-reproducible run to run, see README) and stays within one
    # velocity step of it: on the straight, singular knee the torso level (3, sacrificed for the
    # unreachable foot) pushes it back by at most v_max T, then the limit stops it again
    assert lowest < 1e-2
    v_step = nao.velocity_limit[nao.joint_index["LKneePitch"]] * ik.params.velocity_dt
    reached = int(np.argmax(np.asarray(knees) < 1e-2))
    assert max(knees[reached:]) <= v_step + 1e-9
    assert not ik.solve(q, t, gain=0.5).converged
    acc = accuracy(nao, q, t)  # levels 1-2 still met (strict priority)
    assert acc["com_mm"] <= 1.0 and acc["right_mm"] <= 1.0


def test_links_closing_in_keep_the_security_distance(nao, stance):
    """The floating foot sent into the support foot: the distance stays >= d_s."""
    p = IKParams()
    ik = PrioritizedIK(nao, p, solver="qp", posture=stance)
    base = targets_of(nao, stance)
    inside = pin.SE3(base.feet["left"].rotation, base.feet["right"].translation + [0, 0.02, 0])
    t = IKTargets(
        base.com + [0, -0.03, 0], "right", {"right": base.feet["right"], "left": inside}, base.gaze
    )
    sc = SelfCollision(nao, p.collision_security, p.collision_influence, p.collision_gain)
    data = nao.model.createData()
    q = stance
    for res in iterates(ik, q, t, 60):
        q = res.q
        pin.forwardKinematics(nao.model, data, q)
        assert sc.distances(data).min() >= p.collision_security - 1e-3
        assert_within_limits(nao, q)
    pin.forwardKinematics(nao.model, data, q)
    feet = sc.pair_names.index(("RFoot", "LFoot"))
    assert sc.distances(data)[feet] < p.collision_influence  # it did close in
    assert accuracy(nao, q, t)["right_mm"] <= 1.0  # support foot kept


def test_collision_rows_are_the_distance_derivative(nao, stance, rng):
    sc = SelfCollision(nao, 0.03, 0.2, 0.005)  # large d_i: every pair gives a row
    model, data = nao.model, nao.model.createData()
    pin.computeJointJacobians(model, data, stance)
    d0 = sc.distances(data)
    C, _ = sc.rows(data)
    near = np.flatnonzero(d0 < 0.2)
    v = rng.normal(size=model.nv) * 1e-6
    data2 = model.createData()
    pin.forwardKinematics(model, data2, pin.integrate(model, stance, v))
    dd = sc.distances(data2) - d0
    assert np.allclose(dd[near], -(C @ v), atol=1e-10)  # eq. 3.9: -n^T J x = -d_dot


def test_static_balance_pulls_an_outside_com_back(nao, stance):
    """Eq. 3.12 at level 1 (soft, eq. 2.79): a CoM target 3 cm beyond the polygon's back edge
    ends nearer the polygon than the target."""
    base = targets_of(nao, stance)
    feet = {s: pin.SE3(np.eye(3), FEET0[s].translation) for s in ("left", "right")}
    N, h = support_polygon(nao, feet, 1e-3, 0.0)
    back = -nao.sole.back
    t = IKTargets(np.array([back - 0.03, 0.05, base.com[2]]), "right", feet, base.gaze)
    res = PrioritizedIK(nao, solver="qp", posture=stance).solve(stance, t, try_max=100)
    com = fk(nao, res.q)["com"]
    outside = (N @ com[:2] - h).max()
    assert outside < 0.03 - 0.005
    free = PrioritizedIK(
        nao, dataclasses.replace(IKParams(), contact_height=-1.0), "qp", posture=stance
    ).solve(stance, t, try_max=100)
    assert np.linalg.norm(fk(nao, free.q)["com"] - t.com) < 1e-3  # without eq. 3.12: reached


def test_support_polygon_of_two_flat_soles(nao):
    N, h = support_polygon(nao, FEET0, 1e-3, 0.0)
    assert len(h) == 4  # two aligned rectangles: one rectangle
    inside = np.array([[0.0, 0.05], [0.1, 0.0], [-0.04, 0.12]])
    assert np.all(inside @ N.T <= h + 1e-12)
    assert np.any(np.array([0.0, 0.2]) @ N.T > h)
    lifted = {"right": FEET0["right"], "left": pin.SE3(np.eye(3), np.array([0, 0.1, 0.02]))}
    N1, h1 = support_polygon(nao, lifted, 1e-3, 0.005)
    assert np.any(np.array([0.0, 0.05]) @ N1.T > h1)  # single support: midpoint outside


@pytest.mark.parametrize("solver", SOLVERS)
def test_one_sample_moves_no_joint_faster_than_its_velocity_limit(nao, stance, solver):
    """A far target in one warm-started call: every joint moves <= v_max * velocity_dt."""
    p = IKParams()
    ik = PrioritizedIK(nao, p, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    t = IKTargets(base.com + [0.0, -0.03, -0.03], "right", base.feet, (0.8, 0.3))
    res = ik.solve(stance, t)
    moved = np.abs(res.q[7:] - stance[7:])
    assert np.all(moved <= nao.velocity_limit * p.velocity_dt + 1e-9)
    assert moved.max() > 0.5 * (nao.velocity_limit * p.velocity_dt).min()  # it did push
    assert not res.converged
    assert_within_limits(nao, res.q)


# ---------------------------------------------------------------------------- coupling --------
@pytest.mark.parametrize("solver", SOLVERS)
def test_hip_coupling_holds_exactly_at_every_iteration(nao, stance, solver, rng):
    assert nao.couple_hip_yaw_pitch
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    base = targets_of(nao, stance)
    yawed = pin.SE3(
        pin.utils.rpyToMatrix(0, 0, 0.3), base.feet["left"].translation + [0.02, 0.01, 0.01]
    )
    t = IKTargets(
        base.com + [0.01, 0.0, 0.0],
        "right",
        {"right": base.feet["right"], "left": yawed},
        (0.2, 0.0),
    )
    l, r = nao.q_index("LHipYawPitch"), nao.q_index("RHipYawPitch")
    q = stance
    for res in iterates(ik, q, t, 25):
        assert res.q[l] == res.q[r]
        q = res.q
    assert q[l] != stance[l]  # the hips did move
    assert accuracy(nao, q, t)["left_deg"] < 0.5


def test_without_coupling_the_hips_move_apart(nao, stance):
    free = NaoModel(dataclasses.replace(nao.params, couple_hip_yaw_pitch=False))
    base = targets_of(free, stance)
    yawed = pin.SE3(pin.utils.rpyToMatrix(0, 0, 0.3), base.feet["left"].translation)
    t = IKTargets(base.com, "right", {"right": base.feet["right"], "left": yawed}, base.gaze)
    res = PrioritizedIK(free, FAR, posture=stance).solve(stance, t)
    assert res.converged
    assert abs(res.q[free.q_index("LHipYawPitch")] - res.q[free.q_index("RHipYawPitch")]) > 1e-3


# ---------------------------------------------------------------------------- degenerate ------
@pytest.mark.parametrize("solver", SOLVERS)
def test_target_at_the_current_pose_is_a_no_op(nao, stance, solver):
    ik = PrioritizedIK(nao, solver=solver, posture=stance)
    res = ik.solve(stance, targets_of(nao, stance))
    assert res.converged and res.iterations == 0
    assert np.array_equal(res.q, stance)
    assert all(np.isfinite(v) for v in res.errors.values())


@pytest.mark.parametrize("solver", SOLVERS)
def test_straight_singular_knees_give_finite_steps(nao, solver):
    q = crouched_guess(nao, FEET0)
    for side in "RL":
        for joint, value in (("HipPitch", 0.0), ("KneePitch", 0.0), ("AnklePitch", 0.0)):
            q[nao.q_index(side + joint)] = value
    ik = PrioritizedIK(nao, FAR, solver=solver, posture=q)
    v = fk(nao, q)
    for dz in (0.0, -0.01, 0.03):  # stay, crouch, stretch beyond reach
        t = IKTargets(
            v["com"] + [0.0, 0.0, dz], "right", {"right": v["right"], "left": v["left"]}, v["gaze"]
        )
        res = ik.solve(q, t, try_max=50)
        assert_within_limits(nao, res.q)
        assert all(np.isfinite(x) for x in res.errors.values())
    crouch = ik.solve(
        q,
        IKTargets(
            v["com"] - [0, 0, 0.01], "right", {"right": v["right"], "left": v["left"]}, v["gaze"]
        ),
    )
    assert crouch.converged


def test_bad_support_side_is_refused(nao, stance):
    t = targets_of(nao, stance)
    t.support_side = "middle"
    with pytest.raises(ValueError):
        PrioritizedIK(nao).solve(stance, t)
    with pytest.raises(ValueError):
        PrioritizedIK(nao, solver="magic")


def test_torso_rows_are_the_base_roll_pitch_derivative(nao, rng):
    """The torso level's rows of A: d(roll, pitch)/dx of the base's ZYX angles, against central
    finite differences of pinocchio's own matrixToRpy along each tangent direction (base tilted
    and yawed, random joints), and its error = target - (roll, pitch)."""
    ik = PrioritizedIK(nao, solver="qp")
    rows = ROWS["torso"]
    for _ in range(3):
        q = pin.neutral(nao.model)
        q[7:] = rng.uniform(0.5 * nao.lower, 0.5 * nao.upper)
        rpy = rng.uniform([-0.3, -0.3, -np.pi], [0.3, 0.3, np.pi])
        q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
        target = (0.05, -0.02)
        t = targets_of(nao, q)
        ik.stack.set_targets(IKTargets(t.com, "right", t.feet, t.gaze, target))
        ik.stack.update(q, 1.0)
        h = 1e-6
        J = np.zeros((2, nao.model.nv))
        for i in range(nao.model.nv):
            dx = np.zeros(nao.model.nv)
            dx[i] = h
            plus = pin.rpy.matrixToRpy(
                pin.XYZQUATToSE3(pin.integrate(nao.model, q, dx)[:7]).rotation
            )
            minus = pin.rpy.matrixToRpy(
                pin.XYZQUATToSE3(pin.integrate(nao.model, q, -dx)[:7]).rotation
            )
            J[:, i] = (plus[:2] - minus[:2]) / (2 * h)
        assert np.allclose(ik.stack.A[rows], J, atol=1e-7)
        assert np.allclose(ik.stack.e[rows], np.subtract(target, rpy[:2]), atol=1e-12)
