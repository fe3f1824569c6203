"""Figures of a walk: the seed's ch. 4 plots (Table 4-1), a top view and a stick-figure strip."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from wpg_core.model import NaoModel  # noqa: E402

#: Table 4-1 of the seed: trajectory label and line style.
TRAJECTORY_STYLE = {
    "ZMP_ref": dict(color="k", lw=1.2, ls="--"),
    "ZMP_pc": dict(color="tab:blue", lw=1.0),
    "CoM_1": dict(color="tab:green", lw=1.2),
    "ZMP_real1": dict(color="tab:red", lw=0.9, alpha=0.8),
    "CoM_2": dict(color="tab:olive", lw=1.2, ls="-."),
    "ZMP_real2": dict(color="tab:purple", lw=1.0),
}


def _trajectories(result) -> dict[str, np.ndarray]:
    out = {
        "ZMP_ref": result.zmp_ref,
        "ZMP_pc": result.zmp_pc,
        "CoM_1": result.stages[0].com[:, :2],
        "ZMP_real1": result.stages[0].zmp_real,
    }
    if len(result.stages) > 1:
        out["CoM_2"] = result.stages[1].com[:, :2]
        out["ZMP_real2"] = result.stages[1].zmp_real
    return out


def plot_axis(result, axis: int, path: Path, title: str = "") -> None:
    """The seed's Fig. 4.2/4.3: trajectories of Table 4-1 along x (axis 0) or y (axis 1)."""
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for name, traj in _trajectories(result).items():
        ax.plot(result.times, traj[:, axis], label=name, **TRAJECTORY_STYLE[name])
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{'xy'[axis]} (m)")
    ax.set_title(f"{title} — {'xy'[axis]} direction".strip(" —"))
    ax.grid(alpha=0.3)
    ax.legend(ncol=6, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_zmp_error(result, path: Path, title: str = "") -> None:
    """|ZMP_realN − ZMP_pc| over time for each stage."""
    fig, ax = plt.subplots(figsize=(10, 3.2))
    for i, stage in enumerate(result.stages):
        err = np.linalg.norm(stage.zmp_real - result.zmp_pc, axis=1)
        ax.plot(
            result.times, 1e3 * err, label=f"stage {i + 1}", **TRAJECTORY_STYLE[f"ZMP_real{i + 1}"]
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|ZMP_real − ZMP_pc| (mm)")
    ax.set_title(f"{title} — multibody ZMP error".strip(" —"))
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _sole_outline(nao: NaoModel, side: str, x: float, y: float, yaw: float) -> np.ndarray:
    corners = nao.sole.corners(side)
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    pts = corners @ rot.T + np.array([x, y])
    return np.vstack([pts, pts[:1]])


def plot_top_view(result, nao: NaoModel, path: Path, title: str = "", obstacles=()) -> None:
    """Footsteps, ZMP reference, CoM paths, landmark, obstacles (the contract's file form) and
    a few gaze rays, seen from above."""
    fig, ax = plt.subplots(figsize=(7, 7))
    for n, item in enumerate(obstacles):
        label = "obstacle" if n == 0 else None
        if "circle" in item:
            c = item["circle"]
            ax.add_patch(plt.Circle(c["center"], c["radius"], color="0.4", alpha=0.4, label=label))
        else:
            ax.add_patch(
                plt.Polygon(np.asarray(item["polygon"]), color="0.4", alpha=0.4, label=label)
            )
    plan = result.timeline.plan
    for fs in [*plan.initial.values(), *plan.steps]:
        outline = _sole_outline(nao, fs.side, fs.x, fs.y, fs.theta)
        ax.fill(
            outline[:, 0],
            outline[:, 1],
            alpha=0.18,
            color="tab:red" if fs.side == "right" else "tab:blue",
        )
        ax.plot(
            outline[:, 0],
            outline[:, 1],
            lw=0.6,
            color="tab:red" if fs.side == "right" else "tab:blue",
        )
    traj = _trajectories(result)
    for name in ("ZMP_ref", "CoM_1", "CoM_2", "ZMP_real2"):
        if name in traj:
            ax.plot(traj[name][:, 0], traj[name][:, 1], label=name, **TRAJECTORY_STYLE[name])
    lm = result.landmark
    ax.plot(lm[0], lm[1], "o", color="purple", ms=12, label=f"landmark z={lm[2]:.2f}")
    model, data = nao.model, nao.model.createData()
    for k in np.linspace(0, len(result.times) - 1, 8).astype(int):
        pin.framesForwardKinematics(model, data, result.final.q[k])
        head = data.oMf[nao.frame_id["head"]]
        gaze = head.rotation[:, 0]
        ax.annotate(
            "",
            xy=head.translation[:2] + 0.25 * gaze[:2],
            xytext=head.translation[:2],
            arrowprops=dict(arrowstyle="->", color="purple", lw=0.8, alpha=0.6),
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{title} — top view".strip(" —"))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _skeleton(nao: NaoModel, data) -> list[np.ndarray]:
    """Polylines of the robot: joint origins linked along the tree, plus soles and head."""
    model = nao.model
    lines = []
    for j in range(2, model.njoints):
        parent = model.parents[j]
        lines.append(np.array([data.oMi[parent].translation, data.oMi[j].translation]))
    for frame, joint in (("r_sole", "RAnkleRoll"), ("l_sole", "LAnkleRoll"), ("head", "HeadPitch")):
        jid = model.getJointId(joint)
        lines.append(
            np.array([data.oMi[jid].translation, data.oMf[nao.frame_id[frame]].translation])
        )
    for side, frame in (("right", "r_sole"), ("left", "l_sole")):
        pose = data.oMf[nao.frame_id[frame]]
        corners = np.column_stack([nao.sole.corners(side), np.zeros(4)])
        pts = corners @ pose.rotation.T + pose.translation
        lines.append(np.vstack([pts, pts[:1]]))
    return lines


def plot_stick_strip(result, nao: NaoModel, path: Path, title: str = "", frames: int = 6) -> None:
    """A strip of stick figures of the final motion, like the seed's Fig. 4.4."""
    model, data = nao.model, nao.model.createData()
    ks = np.linspace(0, len(result.times) - 1, frames).astype(int)
    fig = plt.figure(figsize=(3.0 * frames, 3.6))
    lm = result.landmark
    for i, k in enumerate(ks):
        ax = fig.add_subplot(1, frames, i + 1, projection="3d")
        pin.forwardKinematics(model, data, result.final.q[k])
        pin.updateFramePlacements(model, data)
        for line in _skeleton(nao, data):
            ax.plot(line[:, 0], line[:, 1], line[:, 2], color="0.25", lw=1.4)
        ax.scatter([lm[0]], [lm[1]], [lm[2]], color="purple", s=40)
        head = data.oMf[nao.frame_id["head"]]
        ray = np.array([head.translation, lm])
        ax.plot(ray[:, 0], ray[:, 1], ray[:, 2], color="purple", lw=0.5, ls=":")
        base = data.oMf[nao.frame_id["base"]].translation
        ax.set_xlim(base[0] - 0.25, base[0] + 0.25)
        ax.set_ylim(base[1] - 0.25, base[1] + 0.25)
        ax.set_zlim(0.0, 0.5)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=12, azim=-60)
        ax.set_title(f"t = {result.times[k]:.2f} s", fontsize=9)
        ax.set_xticklabels([])
        ax.set_yticklabels([])
        ax.set_zticklabels([])
    fig.suptitle(f"{title} — robot strip".strip(" —"))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(result, nao: NaoModel, out_dir: Path, title: str = "", obstacles=()) -> list[Path]:
    """Every figure of a walk into ``out_dir``; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {name: out_dir / f"{name}.png" for name in ("x", "y", "zmp_error", "top", "strip")}
    plot_axis(result, 0, paths["x"], title)
    plot_axis(result, 1, paths["y"], title)
    plot_zmp_error(result, paths["zmp_error"], title)
    plot_top_view(result, nao, paths["top"], title, obstacles)
    plot_stick_strip(result, nao, paths["strip"], title)
    return list(paths.values())
