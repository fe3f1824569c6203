"""Prioritized IK along the seed's ch. 4 walks: our QP cascade, our null-space solver, and pink.

    .venv/bin/python bench/ik.py [forward|backward|curve|turn ...] [--no-pink] [--profile]
                                 [--knees] [--com-height Z] [--no-coupling]

The targets of every sample are the pattern generator's first stage (footsteps -> ZMP reference
-> preview control -> CoM; swing feet; gaze at the landmark from the previous sample's head), so
they move ~1-2 mm per sample. Each solver runs the whole walk warm-started sample after sample;
only ``solve`` (ours) or ``solve_ik`` + integrate (pink) is timed. pink solves the same targets
as one weighted QP (FrameTask x2, ComTask, head orientation FrameTask, PostureTask; daqp), i.e.
without strict priority, one step per sample (dt = 1, gain 1: its Newton step).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import load_footstep_table, plan_from_table, scenario_path
from wpg_core.gaze import gaze_angles, rotation_zyx
from wpg_core.ik import IKTargets, PrioritizedIK, initial_configuration
from wpg_core.model import NaoModel
from wpg_core.preview import preview_batch, preview_gains
from wpg_core.swing import feet_trajectories
from wpg_core.zmp_reference import build_timeline, support_sides, zmp_reference

SIDES = ("right", "left")


def walk_targets(nao, params, name: str):
    """(com (K, 3), feet {side: (K, 4) [x, y, z, yaw]}, support (K,), landmark) of stage 1."""
    p = params
    table = load_footstep_table(scenario_path(name))
    plan = plan_from_table(table)
    timeline = build_timeline(plan, p.timing, p.sample_time)
    zmp = zmp_reference(timeline)
    gains = preview_gains(
        p.sample_time,
        p.com_height,
        nao.gravity,
        p.preview.q_e,
        p.preview.q_x,
        p.preview.r,
        p.preview.horizon,
    )
    state0 = np.zeros((3, 2))
    state0[0] = zmp[0]
    com_xy = preview_batch(gains, zmp, state0).com
    com = np.column_stack([com_xy, np.full(len(com_xy), p.com_height)])
    feet = feet_trajectories(timeline, p.swing.elevation_ratio * p.com_height, p.swing.profile)
    landmark = np.asarray(table.landmark if table.landmark is not None else p.landmark, float)
    return com, feet, support_sides(timeline), landmark


def soles(feet, k):
    return {
        s: pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, feet[s][k, 3]), feet[s][k, :3].copy())
        for s in SIDES
    }


def run_ours(nao, params, solver, walk, q0, profile=False, trace=None):
    com, feet, support, landmark = walk
    ik = PrioritizedIK(nao, params, solver=solver, posture=q0)
    data = nao.model.createData()
    head = nao.frame_id["head"]
    q = q0.copy()
    n = len(com)
    times = np.empty(n)
    iters = np.empty(n, dtype=int)
    conv = np.empty(n, dtype=bool)
    err = {"feet_mm": 0.0, "feet_deg": 0.0, "com_mm": 0.0, "gaze_deg": 0.0}
    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
    for k in range(n):
        pin.framesForwardKinematics(nao.model, data, q)
        gaze = tuple(float(a) for a in gaze_angles(data.oMf[head].translation, landmark))
        targets = IKTargets(
            com=com[k], support_side=str(support[k]), feet=soles(feet, k), gaze=gaze
        )
        if prof:
            prof.enable()
        t0 = time.perf_counter()
        res = ik.solve(q, targets, steps=params.sample_iterations)  # as PikStream
        times[k] = time.perf_counter() - t0
        if prof:
            prof.disable()
        q = res.q
        if trace is not None:
            trace.append(q)
        iters[k], conv[k] = res.iterations, res.converged
        e = res.errors
        err["feet_mm"] = max(
            err["feet_mm"], 1e3 * e["support_position"], 1e3 * e["floating_position"]
        )
        err["feet_deg"] = max(
            err["feet_deg"],
            np.rad2deg(e["support_orientation"]),
            np.rad2deg(e["floating_orientation"]),
        )
        err["com_mm"] = max(err["com_mm"], 1e3 * e["com"])
        err["gaze_deg"] = max(err["gaze_deg"], np.rad2deg(e["gaze"]))
    if prof:
        import pstats

        pstats.Stats(prof).sort_stats("tottime").print_stats(18)
    qp_solves = getattr(ik.solver, "qp_solves", 0)
    return times, iters, conv, err, qp_solves


def run_pink(nao, walk, q0, posture_cost=1e-3):
    """Same targets, pink's single weighted QP (daqp), one step per sample."""
    import pink
    from pink.tasks import ComTask, FrameTask, PostureTask

    com, feet, support, landmark = walk
    model = nao.model
    data = model.createData()
    config = pink.Configuration(model, data, q0.copy())
    tasks = {
        s: FrameTask(f, position_cost=1.0, orientation_cost=1.0)
        for s, f in (("right", "r_sole"), ("left", "l_sole"))
    }
    com_task = ComTask(cost=1.0)
    head_task = FrameTask("head", position_cost=0.0, orientation_cost=1e-1)
    posture = PostureTask(cost=posture_cost)
    posture.set_target(q0)
    all_tasks = [tasks["right"], tasks["left"], com_task, head_task, posture]
    head = nao.frame_id["head"]
    n = len(com)
    times = np.empty(n)
    ferr = cerr = 0.0
    q = q0.copy()
    for k in range(n):
        pin.framesForwardKinematics(model, data, q)
        yaw, pitch = gaze_angles(data.oMf[head].translation, landmark)
        for s, pose in soles(feet, k).items():
            tasks[s].set_target(pose)
        com_task.set_target(com[k])
        head_task.set_target(pin.SE3(rotation_zyx(yaw, pitch), np.zeros(3)))
        t0 = time.perf_counter()
        config = pink.Configuration(model, data, q)
        v = pink.solve_ik(config, all_tasks, 1.0, solver="daqp")
        q = pin.integrate(model, q, v)
        times[k] = time.perf_counter() - t0
        pin.framesForwardKinematics(model, data, q)
        for s, f in (("right", "r_sole"), ("left", "l_sole")):
            ferr = max(ferr, np.linalg.norm(data.oMf[nao.frame_id[f]].translation - feet[s][k, :3]))
        cerr = max(cerr, np.linalg.norm(pin.centerOfMass(model, data, q) - com[k]))
    return times, {"feet_mm": 1e3 * ferr, "com_mm": 1e3 * cerr}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("walks", nargs="*", default=["forward"])
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--no-pink", action="store_true")
    ap.add_argument(
        "--no-coupling",
        action="store_true",
        help="free LHipYawPitch/RHipYawPitch (model without the coupling)",
    )
    ap.add_argument("--knees", action="store_true", help="report the knee angle range")
    ap.add_argument("--com-height", type=float, default=None, help="z_c (m) instead of params")
    args = ap.parse_args(argv)
    nao = NaoModel()
    if args.no_coupling:
        import dataclasses

        nao = NaoModel(dataclasses.replace(nao.params, couple_hip_yaw_pitch=False))
    params = load_pattern_params()
    if args.com_height is not None:
        params = params.replace(com_height=args.com_height)
    for name in args.walks:
        walk = walk_targets(nao, params, name)
        com, feet, support, landmark = walk
        t0 = time.perf_counter()
        q0 = initial_configuration(nao, params.com_height, soles(feet, 0), params=params.ik)
        data = nao.model.createData()  # stand looking at the landmark already
        pin.framesForwardKinematics(nao.model, data, q0)
        gaze = tuple(
            float(a) for a in gaze_angles(data.oMf[nao.frame_id["head"]].translation, landmark)
        )
        q0 = initial_configuration(
            nao, params.com_height, soles(feet, 0), gaze=gaze, params=params.ik
        )
        t_init = time.perf_counter() - t0
        n = len(com)
        print(
            f"== {name}: {n} samples, z_c = {params.com_height} m, hip coupling "
            f"{nao.couple_hip_yaw_pitch}; initial_configuration {1e3 * t_init:.0f} ms"
        )
        rows = {}
        for solver in ("qp", "nullspace"):
            trace = [] if solver == "qp" else None
            times, iters, conv, err, qp_solves = run_ours(
                nao,
                params.ik,
                solver,
                walk,
                q0,
                profile=args.profile and solver == "qp",
                trace=trace,
            )
            if trace is not None:
                kn = np.array(trace)[:, [nao.q_index("RKneePitch"), nao.q_index("LKneePitch")]]
                knees = (kn.min(), kn.max())
            rows[solver] = times
            print(
                f"  {solver:9s}: {1e3 * np.median(times):6.3f} ms/sample median, "
                f"{1e3 * times.mean():6.3f} mean, {1e3 * times.max():6.2f} max; "
                f"walk {times.sum():.3f} s; iterations mean {iters.mean():.2f} max {iters.max()};"
                f" converged {conv.mean() * 100:.1f} %"
                + (f"; QP solves {qp_solves}" if solver == "qp" else "")
            )
            print(
                f"             max errors: feet {err['feet_mm']:.3f} mm {err['feet_deg']:.3f} deg,"
                f" CoM {err['com_mm']:.3f} mm, gaze {err['gaze_deg']:.3f} deg"
            )
        if not args.no_pink:
            times, err = run_pink(nao, walk, q0)
            rows["pink"] = times
            print(
                f"  pink/daqp: {1e3 * np.median(times):6.3f} ms/sample median, "
                f"{1e3 * times.mean():6.3f} mean (one weighted QP step per sample); "
                f"max errors feet {err['feet_mm']:.3f} mm, CoM {err['com_mm']:.3f} mm"
            )
            med = {k: np.median(v) for k, v in rows.items()}
            print(
                f"  ratio to pink's weighted step (medians): qp cascade "
                f"{med['qp'] / med['pink']:.2f}, nullspace {med['nullspace'] / med['pink']:.2f}"
                f"  (means: {rows['qp'].mean() / times.mean():.2f}, "
                f"{rows['nullspace'].mean() / times.mean():.2f}; goal <= 1.0)"
            )
        med = np.median(rows["qp"])
        print(
            f"  target <= 0.5 ms/sample, a 750-sample walk <= 0.4 s: qp median "
            f"{1e3 * med:.3f} ms -> 750 samples {750 * med:.3f} s "
            f"({'OK' if med <= 0.5e-3 else 'MISSED'}); this walk took {rows['qp'].sum():.3f} s"
        )
        if args.knees:
            print(f"  knee angle range along the walk: {knees[0]:.3f} .. {knees[1]:.3f} rad")


if __name__ == "__main__":
    main()
