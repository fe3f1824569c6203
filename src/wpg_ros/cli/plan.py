"""``wpg plan``: footsteps from the initial stance to a goal pose -> a footstep table + a top view.

``wpg plan --goal X Y THETA [--landmark X Y Z] [--obstacles FILE] [--params FILE]
[--planner FILE] --out FILE`` writes FILE (the contract's footstep table: relative steps
[sx, sy, sθ deg], the landmark included; ``wpg generate --footsteps FILE`` walks it) and FILE's
stem + ``.png``: the soles, obstacles and landmark seen from above, and the head yaw needed along
the walk against the HeadYaw range. ``--params`` is the pattern YAML (as for ``wpg generate``:
its ``com_height`` sets the legs' reach), ``--planner`` the planner YAML (params/planner.yaml).
Both files are written beside their targets and renamed into place only when complete.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np
import yaml

from wpg_core.config import ParamsError, load_pattern_params
from wpg_core.footsteps import FootstepError, FootstepPlan, initial_stance, sole_polygon
from wpg_core.planner import (
    PlannerError,
    head_yaw_along,
    load_obstacles,
    load_planner_config,
    plan_to_goal,
)


def relative_steps(plan: FootstepPlan) -> list[list[float]]:
    """Rows [sx (m), sy (m), sθ (deg)]: each footstep in the frame of the previous one."""
    rows = []
    soles = plan.soles()
    for prev, foot in zip(soles[:-1], soles[1:]):
        sx, sy = prev.to_local(foot.position)
        rows.append(
            [
                float(round(sx, 9)),
                float(round(sy, 9)),
                float(round(math.degrees(foot.theta - prev.theta), 9)),
            ]
        )
    return rows


def table_dict(plan: FootstepPlan, landmark) -> dict:
    out = {}
    if landmark is not None:
        out["landmark"] = [float(v) for v in landmark]
    out["steps"] = relative_steps(plan)
    return out


def _atomic_write(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def plot_plan(
    plan: FootstepPlan, nao, obstacles, landmark, goal, head_range: float, path: Path
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    fig, (ax, ay) = plt.subplots(1, 2, figsize=(12, 5.5), gridspec_kw={"width_ratios": [1.4, 1]})
    for o in obstacles:
        if o.kind == "circle":
            ax.add_patch(Circle(o.vertices[0], o.radius, color="0.5", alpha=0.6))
        else:
            ax.add_patch(Polygon(o.vertices, closed=True, color="0.5", alpha=0.6))
    for foot in plan.initial.values():
        ax.add_patch(Polygon(sole_polygon(foot, nao), closed=True, fill=False, ec="k", lw=1.5))
    colors = {"left": "tab:blue", "right": "tab:red"}
    for foot in plan.steps:
        ax.add_patch(
            Polygon(sole_polygon(foot, nao), closed=True, fill=False, ec=colors[foot.side], lw=0.8)
        )
    pts = np.array([[f.x, f.y] for f in plan.soles()])
    ax.plot(pts[:, 0], pts[:, 1], ":", color="0.3", lw=0.7)
    ax.plot(goal[0], goal[1], "g*", ms=12, label="goal")
    ax.arrow(
        goal[0], goal[1], 0.1 * math.cos(goal[2]), 0.1 * math.sin(goal[2]), color="g", width=0.004
    )
    if landmark is not None:
        ax.plot(landmark[0], landmark[1], "m^", ms=10, label="landmark")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{len(plan.steps)} steps (blue left, red right)")
    ax.legend(loc="best")
    if landmark is not None:
        yaw = np.degrees(head_yaw_along(plan, landmark))
        ay.plot(range(len(yaw)), yaw, "m.-", label="head yaw needed")
        for s in (-1, 1):
            ay.axhline(s * math.degrees(head_range), color="k", ls="--", lw=0.8)
        ay.set_ylabel("head yaw (deg)")
        ay.legend(loc="best")
    else:
        ay.text(0.5, 0.5, "no landmark", ha="center", va="center", transform=ay.transAxes)
    ay.set_xlabel("after step")
    ay.set_title("head yaw to the landmark vs HeadYaw range")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args) -> int:
    from wpg_core.model import NaoModel
    from wpg_ros.cli.errors import CliError
    from wpg_ros.cli.generate import FILE_ERRORS, file_error

    goal = np.asarray(args.goal, dtype=float)
    if not np.all(np.isfinite(goal)):
        raise CliError(f"--goal {goal.tolist()}: expected three finite numbers")
    landmark = None
    if args.landmark is not None:
        landmark = np.asarray(args.landmark, dtype=float)
        if not np.all(np.isfinite(landmark)):
            raise CliError(f"--landmark {landmark.tolist()}: expected three finite numbers")
    try:
        params = load_pattern_params(args.params)
    except ParamsError as exc:  # names the file
        raise CliError(str(exc)) from None
    for path, load in ((args.planner, load_planner_config), (args.obstacles, load_obstacles)):
        if path is None and load is load_obstacles:
            continue
        try:
            loaded = load(path)
        except PlannerError as exc:
            raise CliError(str(exc)) from None
        except FILE_ERRORS as exc:  # (a loader that does not read through read_yaml)
            raise CliError(file_error(path, exc)) from None
        if load is load_planner_config:
            cfg = loaded
        else:
            obstacles = loaded
    if not args.obstacles:
        obstacles = []
    out = Path(args.out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise CliError(f"--out {out}: expected a .yaml file")
    nao = NaoModel()
    try:
        plan = plan_to_goal(
            initial_stance(), goal, params, nao, obstacles=obstacles, landmark=landmark, config=cfg
        )
    except FootstepError as exc:
        raise CliError(str(exc)) from None
    if not plan.steps:
        raise CliError(f"--goal {goal.tolist()}: the robot already stands there; nothing to plan")
    _atomic_write(
        out,
        lambda p: p.write_text(
            yaml.safe_dump(
                {**cfg.pace.overrides(), **table_dict(plan, landmark)},  # the planner file's pace
                sort_keys=False,
                default_flow_style=None,
            ),
            encoding="utf-8",
        ),
    )
    png = out.with_suffix(".png")
    _atomic_write(
        png, lambda p: plot_plan(plan, nao, obstacles, landmark, goal, plan.head_yaw_range, p)
    )
    print(
        f"{len(plan.steps)} steps, cost {plan.cost:.2f}, {plan.expansions} expansions -> "
        f"{out}, {png}"
    )
    if landmark is not None and not plan.landmark_visible:
        worst = float(np.max(np.abs(plan.head_yaw)))
        print(
            f"warning: no plan keeps the landmark in view: the head would need "
            f"{math.degrees(worst):.0f} deg of yaw (HeadYaw range "
            f"±{math.degrees(plan.head_yaw_range):.0f} deg)"
        )
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan footsteps to a goal pose -> footstep table + top view")
    p.add_argument(
        "--goal",
        nargs=3,
        type=float,
        required=True,
        metavar=("X", "Y", "THETA"),
        help="goal of the mid-stance frame in world (m, m, rad)",
    )
    p.add_argument(
        "--landmark",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="world point to keep within the head's yaw range",
    )
    p.add_argument("--obstacles", help="obstacle file (YAML, see docs/interfaces.md)")
    p.add_argument("--params", help="pattern parameters YAML (default params/pattern.yaml)")
    p.add_argument("--planner", help="planner parameters YAML (default params/planner.yaml)")
    p.add_argument("--out", required=True, help="footstep table to write (.yaml)")
    p.set_defaults(func=run)
