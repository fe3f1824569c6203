"""Footstep planner: weighted A* over a footstep-action lattice, obstacle- and landmark-aware.

``plan_to_goal(stance, goal, params, nao, limits=None, first=None, obstacles=(), landmark=None)``
plans footsteps from ``stance`` to the goal pose (x, y, θ) of the mid-stance frame
(CONTRACT.md), ending with both feet side by side at the goal (``separation`` apart).

Search state: the last placed foot (side, x, y, θ) and the foot that stands beside it; closed
set on ``resolution`` cells, one int key each. An action is one step of the other foot, a landing
pose (s_x, s_y, s_θ) in the support sole frame from the lattice of params/planner.yaml. Every
action is checked once against :func:`~wpg_core.footsteps.validate_plan`'s pair bounds (reach,
crossing, sole overlap, 30°), so the search only checks obstacles: the landing sole (distance ≥
margin) and the swing sweep (the segment between the old and new sole centres, inflated by half
the sole width + margin). A floor grid's clearance bounds decide the clear cases: a sole is
covered by ``sole_disks`` disks, the sweep's clearance is ≥ (c0 + c1 − L)/2 from its ends'
(clearance is 1-Lipschitz), and an upper bound below half the width + margin at the new centre
fails it; the rest get the exact test (a circle in closed form, a polygon by separating axes
and vertex–edge distances).

Expansion: one product of the support foot's rotation with a per-side table of the actions'
points (landing soles, their centres and disks, the mid-stance points) places every successor,
one grid lookup gives their distances, clearances and ways. The successors are sorted by (f, h)
once and enter the open list one at a time (popping one pushes the next of its batch): pops come
in the order they would with all pushed, without a heap entry for the many never reached. A
key closes at its first pop; a popped entry is dropped if its key is closed or a cheaper entry
(lower g) of it has been generated, before or after it.

Cost per step (closing steps too): ``step`` + ``backward``·(backward |x|) + ``side``·(opening
wider than the stance) + ``turn``·|s_θ| + ``head_yaw``·(head yaw beyond the HeadYaw range).

Heuristic, h = max(L, κ·E) (κ = ``estimate_weight``), searched by weighted A* (ε =
``heuristic_weight``). The old max(d/d_max, |Δψ|/ψ_max) ignored heading: a goal behind cost a
search of every turn-in-place state (1–44 s). Why this one:

* L, a lower bound. (1) Turn and walk: over every pair of consecutive lattice steps, the most
  progress of the mid-stance frame per unit of cost along a direction φ from its heading, r(φ)
  (the mean cost of the pair pays: a splayed step's gain shows in the next one), and the most yaw
  per unit of cost, ω. Relaxation: φ moves at ω towards 0 and back to the goal's, progress r(φ);
  its least cost has a closed form (two tabulated integrals of r). (2) With obstacles, a sole
  centre never comes closer than half the sole width + margin to one (sweep check), so each foot
  centre's path is at least its 16-connected grid distance to its goal centre around the inflated
  obstacles (scipy Dijkstra, the grid's error taken off); an infinite one proves the goal walled in
  (the one-line error, at once). L is admissible up to ``heuristic_slack`` (the start stance and
  the closing step need not be lattice steps) and one step of the final turn.
* E, an estimate: the cheapest of turn-walk-turn forward, backward or sideways, or forward/back
  plus side steps without facing the goal, at the lattice's sustained gait rates (forward x_max per ``step``, back steps, open-close side steps, splay-toe-in
  turns); with obstacles along the grid's shortest way (its direction a few cells ahead, its
  arrival direction and the bend between them). E is not a bound (mixed gaits, e.g. diagonal,
  can be cheaper), so with κ > 0 the ε-bound (cost ≤ ε·best) does not hold strictly; κ = 0 gives
  it back. Measured (bench/planner.py): open-floor plans within 2–13 % of distance / longest step
  and behind / beside goals in ~5–15 ms (40–60 expansions) instead of 2–44 s.

From any state whose support foot can reach the goal pose of the other foot, a "close" successor
finishes with that foot at its goal and, if needed, the support foot beside it.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml

from .footsteps import (MAX_TURN, Footstep, FootstepError, FootstepPlan, _check_pair, leg_reach,
                        hip_spacing, other, validate_plan, wrap_angle)
from .model import PARAMS_DIR

PLANNER_PARAMS = PARAMS_DIR / "planner.yaml"


class PlannerError(FootstepError):
    """No plan: the goal is inside an obstacle, unreachable, or the input is bad (one line)."""


@dataclass(frozen=True)
class PlannerLimits:
    """Largest motion per step (the ROS node's parameters, params/nodes.yaml): clip the lattice."""

    max_forward: float = 0.05      # m per step
    max_backward: float = 0.03     # m per step
    max_lateral: float = 0.02      # m per step of the mid-stance frame (feet open by twice this)
    max_turn: float = 0.15         # rad per step
    separation: float = 0.1        # m between the sole origins standing side by side

    @classmethod
    def from_dict(cls, d: dict | None) -> "PlannerLimits":
        d = dict(d or {})
        vals = {k: float(d[k]) for k in cls.__dataclass_fields__ if k in d}
        lim = cls(**vals)
        for k, v in vars(lim).items():
            if not (math.isfinite(v) and v > 0.0):
                raise FootstepError(f"planner limit {k} = {v} must be a positive number")
        return lim


@dataclass(frozen=True)
class PlannerConfig:
    """params/planner.yaml, typed (the defaults are that file's values)."""

    step_x: tuple = (-0.03, 0.06, 4)
    step_y: tuple = (0.10, 0.14, 3)
    step_theta: tuple = (-0.15, 0.45, 5)
    separation: float = 0.1
    margin: float = 0.02
    costs: dict = field(default_factory=lambda: dict(step=1.0, backward=20.0, side=20.0,
                                                     turn=1.5, head_yaw=3.0))
    head_yaw_range: float | None = None
    heuristic_weight: float = 2.0
    heuristic_slack: float = 1.05
    estimate_weight: float = 1.0
    max_expansions: int = 30000
    resolution: tuple = (0.02, 0.02, 0.1)
    grid_resolution: float = 0.04
    grid_pad: float = 0.8
    sole_disks: int = 2

    def clipped(self, limits: PlannerLimits) -> "PlannerConfig":
        x0, x1, nx = self.step_x
        y0, y1, ny = self.step_y
        t0, t1, nt = self.step_theta
        sep = limits.separation
        return dataclasses.replace(
            self, step_x=(max(x0, -limits.max_backward), min(x1, limits.max_forward), nx),
            step_y=(sep, max(sep, min(y1, sep + 2.0 * limits.max_lateral)), ny),
            step_theta=(max(t0, -limits.max_turn), min(t1, limits.max_turn), nt),
            separation=sep)


def load_planner_config(path: str | Path | None = None) -> PlannerConfig:
    """Read params/planner.yaml (or ``path``); one-line PlannerError on a bad file.

    Parsed once per file version (path, mtime, size): the YAML parse costs ~10 ms, a tenth
    of a plan among obstacles."""
    path = Path(path) if path else PLANNER_PARAMS
    try:
        st = path.stat()
    except OSError as exc:
        raise PlannerError(f"{path}: cannot read ({exc.strerror})") from None
    return _load_planner_config(path.resolve(), st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=16)
def _load_planner_config(path: Path, mtime_ns: int, size: int) -> PlannerConfig:
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except OSError as exc:
        raise PlannerError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise PlannerError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise PlannerError(f"{path}: expected a mapping")
    d = PlannerConfig()
    kw = {}
    try:
        for key in ("step_x", "step_y", "step_theta"):
            if key in raw:
                r = raw[key]
                kw[key] = (float(r["min"]), float(r["max"]), int(r["n"]))
                if not (kw[key][0] <= kw[key][1] and kw[key][2] >= 1):
                    raise ValueError(f"{key} = {r} needs min <= max and n >= 1")
        for key in ("separation", "margin", "heuristic_weight", "heuristic_slack",
                    "estimate_weight"):
            if key in raw:
                kw[key] = float(raw[key])
        if "grid" in raw:
            kw["grid_resolution"] = float(raw["grid"]["resolution"])
            kw["grid_pad"] = float(raw["grid"]["pad"])
            kw["sole_disks"] = int(raw["grid"].get("sole_disks", d.sole_disks))
            if not (kw["grid_resolution"] > 0 and kw["grid_pad"] >= 0 and kw["sole_disks"] >= 1):
                raise ValueError(f"grid = {raw['grid']} needs resolution > 0, pad >= 0 and "
                                 f"sole_disks >= 1")
        if raw.get("head_yaw_range") is not None:
            kw["head_yaw_range"] = float(raw["head_yaw_range"])
        if "max_expansions" in raw:
            kw["max_expansions"] = int(raw["max_expansions"])
        if "resolution" in raw:
            kw["resolution"] = tuple(float(v) for v in raw["resolution"])
        if "costs" in raw:
            kw["costs"] = {**d.costs, **{k: float(v) for k, v in raw["costs"].items()}}
    except (KeyError, TypeError, ValueError) as exc:
        raise PlannerError(f"{path}: bad planner parameter ({exc})") from None
    if kw.get("heuristic_weight", 1.0) < 1.0:
        raise PlannerError(f"{path}: heuristic_weight must be >= 1")
    if kw.get("heuristic_slack", 1.0) < 1.0:
        raise PlannerError(f"{path}: heuristic_slack must be >= 1")
    return PlannerConfig(**{**vars(d), **kw})


# -- obstacles ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Obstacle:
    """A circle (center, radius) or a convex polygon (vertices, CCW) on the floor in ``world``."""

    kind: str
    vertices: np.ndarray            # polygon (n, 2) CCW, or the circle centre (1, 2)
    radius: float = 0.0

    @property
    def center(self) -> np.ndarray:
        return self.vertices.mean(axis=0)

    @property
    def bound(self) -> float:
        """Radius of a circle about ``center`` that holds the obstacle."""
        return self.radius + float(np.max(np.linalg.norm(self.vertices - self.center, axis=1)))

    def contains(self, p) -> bool:
        return bool(_poly_distance(np.asarray(p, float)[None, None, :], self)[0] <= 0.0)


def circle(center, radius) -> Obstacle:
    c = np.asarray(center, dtype=float).reshape(1, 2)
    if not (np.all(np.isfinite(c)) and math.isfinite(radius) and radius > 0):
        raise PlannerError(f"circle center {list(np.ravel(c))} radius {radius}: "
                           f"need finite numbers and radius > 0")
    return Obstacle("circle", c, float(radius))


def polygon(vertices) -> Obstacle:
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
        raise PlannerError(f"polygon {np.round(v, 4).tolist()}: need >= 3 finite [x, y] points")
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if abs(area2) < 1e-12:
        raise PlannerError(f"polygon {v.tolist()}: zero area")
    if area2 < 0:
        v = v[::-1].copy()
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if np.any(cross < -1e-12):
        raise PlannerError(f"polygon {v.tolist()}: not convex")
    return Obstacle("polygon", v)


def obstacles_from_dict(raw, source: str = "") -> list[Obstacle]:
    """The contract's obstacle file: ``obstacles: [{circle: {center, radius}}, {polygon: [...]}]``."""
    where = f"{source}: " if source else ""
    if not isinstance(raw, dict) or not isinstance(raw.get("obstacles"), list):
        raise PlannerError(f"{where}expected a mapping with a list 'obstacles'")
    out = []
    for n, item in enumerate(raw["obstacles"], start=1):
        try:
            if isinstance(item, dict) and set(item) == {"circle"}:
                c = item["circle"]
                out.append(circle(c["center"], float(c["radius"])))
            elif isinstance(item, dict) and set(item) == {"polygon"}:
                out.append(polygon(item["polygon"]))
            else:
                raise PlannerError(f"expected {{circle: ...}} or {{polygon: ...}}, got {item!r}")
        except PlannerError as exc:
            raise PlannerError(f"{where}obstacle {n}: {exc}") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise PlannerError(f"{where}obstacle {n}: bad value ({exc!r})") from None
    return out


def load_obstacles(path) -> list[Obstacle]:
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise PlannerError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise PlannerError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    return obstacles_from_dict(raw, str(path))


def _point_seg(p, a, b):
    """Distance from points p (..., 2) to segments a-b (..., 2) (broadcast)."""
    ab = b - a
    L2 = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _seg_seg(p0, p1, q0, q1):
    """Distance between segments p0-p1 and q0-q1 (..., 2), 0 where they cross."""
    d = np.minimum(np.minimum(_point_seg(p0, q0, q1), _point_seg(p1, q0, q1)),
                   np.minimum(_point_seg(q0, p0, p1), _point_seg(q1, p0, p1)))
    r, s = p1 - p0, q1 - q0
    o1, o2 = _cross(r, q0 - p0), _cross(r, q1 - p0)
    o3, o4 = _cross(s, p0 - q0), _cross(s, p1 - q0)
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    return np.where(crossing, 0.0, d)


def _poly_distance(shapes: np.ndarray, obs: Obstacle) -> np.ndarray:
    """Distance from each shape (K, m, 2) — a convex polygon (m ≥ 3, CCW), a segment (m = 2) or a
    point (m = 1) — to an obstacle; ≤ 0 when they touch or overlap."""
    K, m, _ = shapes.shape
    v = obs.vertices
    if m == 1:   # points (the floor grid's cells): |p - c| - r, or the distance to the outline
        px, py = shapes[:, 0, 0], shapes[:, 0, 1]
        if obs.kind == "circle":
            return np.hypot(px - v[0, 0], py - v[0, 1]) - obs.radius
        d2 = np.full(K, np.inf)
        inside = np.ones(K, dtype=bool)
        for (ax, ay), (bx, by) in zip(v.tolist(), np.roll(v, -1, axis=0).tolist()):
            ex, ey = bx - ax, by - ay     # one edge at a time over flat coordinates (fast)
            ux, uy = px - ax, py - ay
            t = np.clip((ux * ex + uy * ey) / (ex * ex + ey * ey), 0.0, 1.0)
            np.minimum(d2, (ux - t * ex) ** 2 + (uy - t * ey) ** 2, out=d2)
            inside &= ex * uy - ey * ux >= 0.0
        return np.where(inside, 0.0, np.sqrt(d2))
    a = shapes
    b = np.roll(shapes, -1, axis=1) if m > 2 else shapes[:, ::-1]
    if obs.kind == "circle":
        d = _point_seg(v[0][None, None, :], a, b).min(axis=1) - obs.radius
        if m > 2:   # centre inside the polygon
            inside = np.all(_cross(b - a, v[0] - a) >= 0.0, axis=1)
            d = np.where(inside, -obs.radius, d)
        return d
    w = np.roll(v, -1, axis=0)
    d = _seg_seg(a[:, :, None, :], b[:, :, None, :], v[None, None, :, :],
                 w[None, None, :, :]).min(axis=(1, 2))
    # a shape vertex inside the obstacle
    inside = np.all(_cross((w - v)[None, None], a[:, :, None, :] - v[None, None]) >= 0.0,
                    axis=2).any(axis=1)
    if m > 2:   # an obstacle vertex inside the shape
        inside |= np.all(_cross((b - a)[:, :, None, :], v[None, None] - a[:, :, None, :]) >= 0.0,
                         axis=1).any(axis=1)
    return np.where(inside, 0.0, d)


def _polygon_axes(obs: Obstacle):
    """A convex polygon's vertices, edges and extent along its outward edge normals (ey, −ex),
    for :func:`_clear_of_polygon`."""
    qx, qy = obs.vertices[:, 0], obs.vertices[:, 1]
    ex, ey = np.roll(qx, -1) - qx, np.roll(qy, -1) - qy
    pro = qx[:, None] * ey - qy[:, None] * ex                   # (vertex, axis)
    return qx, qy, ex, ey, ex * ex + ey * ey, pro.min(axis=0), pro.max(axis=0)


def _clear_of_polygon(shapes: np.ndarray, axes, need: float) -> np.ndarray:
    """Whether each convex shape (K, m, 2) — a polygon (m ≥ 3, CCW) or a segment (m = 2) — is at
    least ``need`` > 0 from a convex polygon (``axes``: its :func:`_polygon_axes`): disjoint (a
    separating axis among the edge normals of both) and every vertex at least ``need`` from
    the other's edges (for disjoint convex shapes the nearest pair has a vertex in it)."""
    qx, qy, ex, ey, e2, q_lo, q_hi = axes
    m = shapes.shape[1]
    px, py = shapes[..., 0], shapes[..., 1]                     # (K, m)
    nxt = (np.arange(m) + 1) % m
    fx, fy = px[:, nxt] - px, py[:, nxt] - py                   # shape edges (K, m)
    # separating axes: the obstacle's edge normals, then the shape's
    pro_p = px[:, :, None] * ey - py[:, :, None] * ex           # (K, m, n)
    sep = np.any((pro_p.min(axis=1) > q_hi) | (pro_p.max(axis=1) < q_lo), axis=1)
    gp = px[:, :, None] * fy[:, None, :] - py[:, :, None] * fx[:, None, :]   # (K, m, m)
    gq = qx[None, :, None] * fy[:, None, :] - qy[None, :, None] * fx[:, None, :]  # (K, n, m)
    sep |= np.any((gp.min(axis=1) > gq.max(axis=1)) | (gp.max(axis=1) < gq.min(axis=1)), axis=1)
    # shape vertices to obstacle edges
    ux, uy = px[:, :, None] - qx, py[:, :, None] - qy          # (K, m, n)
    t = np.clip((ux * ex + uy * ey) / e2, 0.0, 1.0)
    d2 = ((ux - t * ex) ** 2 + (uy - t * ey) ** 2).min(axis=(1, 2))
    # obstacle vertices to shape edges
    vx, vy = -ux, -uy
    fx, fy = fx[:, :, None], fy[:, :, None]
    t = np.clip((vx * fx + vy * fy) / np.maximum(fx * fx + fy * fy, 1e-300), 0.0, 1.0)
    d2 = np.minimum(d2, ((vx - t * fx) ** 2 + (vy - t * fy) ** 2).min(axis=(1, 2)))
    return sep & (d2 >= need * need)


# -- lattice -----------------------------------------------------------------------------------

def _foot_xy(side: str, mid, yaw: float, sep: float) -> Footstep:
    lat = 0.5 * sep if side == "left" else -0.5 * sep
    return Footstep(side, float(mid[0] - math.sin(yaw) * lat), float(mid[1] + math.cos(yaw) * lat),
                    float(yaw))


def mid_stance(stance: dict[str, Footstep]) -> tuple[np.ndarray, float]:
    """Mid-stance frame (x, y), yaw of two soles (CONTRACT.md)."""
    left, right = stance["left"], stance["right"]
    yaw = right.theta + 0.5 * float(wrap_angle(left.theta - right.theta))
    return 0.5 * (left.position + right.position), yaw


def _head_range(cfg: PlannerConfig, nao) -> float:
    if cfg.head_yaw_range is not None:
        return cfg.head_yaw_range
    for b in nao.params.bodies:
        if b.joint == "HeadYaw":
            return float(min(-b.limits[0], b.limits[1]))
    return math.radians(120.0)


def head_yaw_needed(mid_xy, yaw, landmark) -> np.ndarray:
    """Head yaw (rad) relative to the mid-stance heading that faces the landmark."""
    mid_xy = np.asarray(mid_xy, dtype=float)
    d = np.asarray(landmark, dtype=float)[:2] - mid_xy
    return wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - yaw)


def head_yaw_along(plan: FootstepPlan, landmark) -> np.ndarray:
    """Head yaw needed at the initial stance and after every step (mid-stance frame)."""
    feet = dict(plan.initial)
    out = []
    for foot in [None, *plan.steps]:
        if foot is not None:
            feet[foot.side] = foot
        mid, yaw = mid_stance(feet)
        out.append(float(head_yaw_needed(mid, yaw, landmark)))
    return np.array(out)


class _Lattice:
    """Actions for a left swing (mirror for the right), filtered by validate_plan's pair checks,
    their costs, and the per-step motion bounds the heuristic needs (cached per config)."""

    def __init__(self, cfg: PlannerConfig, nao, com_height: float):
        xs = np.linspace(*cfg.step_x[:2], cfg.step_x[2])
        ys = np.linspace(*cfg.step_y[:2], cfg.step_y[2])
        ts = np.linspace(*cfg.step_theta[:2], cfg.step_theta[2])
        reach = 2.0 * leg_reach(nao, com_height)
        spacing = hip_spacing(nao)
        support = Footstep("right", 0.0, 0.0, 0.0)
        acts = []
        for x in xs:
            for y in ys:
                for t in ts:
                    foot = Footstep("left", float(x), float(y), float(t))
                    try:
                        _check_pair("a", foot, support, nao, MAX_TURN)
                    except FootstepError:
                        continue
                    psi = 0.5 * t
                    hips = np.array([-math.sin(psi), math.cos(psi)]) * spacing
                    if np.linalg.norm(foot.position - hips) > reach:
                        continue
                    acts.append((x, y, t))
        if not acts:
            raise PlannerError("the step lattice of params/planner.yaml has no feasible step")
        self.cfg = cfg
        self.acts = np.array(acts)                         # (A, 3) for a left swing
        self.side_acts = {"left": self.acts, "right": self.acts * np.array([1.0, -1.0, -1.0])}
        # the mid-stance yaw's change a step: half the step's turn
        self.half_turn = {s: 0.5 * a[:, 2] for s, a in self.side_acts.items()}
        self.cost = self.cost_of(self.acts)
        self.box = (self.acts.min(axis=0).tolist(), self.acts.max(axis=0).tolist())
        # a closing step lands within the box: how far (m, rad) from the support foot at most
        self.d_reach = math.hypot(*np.max(np.abs(np.array(self.box)), axis=0)[:2]) + 1e-9
        self.t_reach = float(np.max(np.abs(np.array(self.box))[:, 2])) + 1e-9
        self._motion_bounds(nao, cfg.heuristic_slack)
        self._gait_rates()

    def cost_of(self, rel: np.ndarray) -> np.ndarray:
        """Step cost of landing poses (K, 3) in the support frame, left-swing convention."""
        c = self.cfg.costs
        return (c["step"] + c["backward"] * np.maximum(0.0, -rel[:, 0])
                + c["side"] * np.maximum(0.0, rel[:, 1] - self.cfg.separation)
                + c["turn"] * np.abs(rel[:, 2]))

    def _motion_bounds(self, nao, slack):
        """Motion per unit of cost over every pair (previous step, next step) of the lattice (the
        previous one may also be the side-by-side stance), paid by the mean of the two steps'
        costs (a splayed step's progress shows in the next one): the mid-stance frame's
        displacement (u, v) in its own frame and the sole centres' displacement. The mid-stance
        yaw moves (t_prev + t_next)/2 a step and a step turning |t| costs ≥ step + turn·|t|:
        ω = the most yaw per unit of cost. Over a walk of cost T from a stance whose last step
        cost c0, the pair means add up to ≤ T + c0/2. r(φ) = the most progress per unit of cost along a direction φ from the
        heading (a support function), made non-increasing in |φ| (so turning towards φ = 0 is the
        best a relaxation can do). ``slack`` covers the start stance and the closing step, which
        need not be lattice steps (they are within its box)."""
        prev_set = np.vstack([self.acts, [[0.0, self.cfg.separation, 0.0]]])
        cost = 0.5 * (self.cost_of(prev_set)[:, None] + self.cost[None, :])
        pts, cmax = [], 0.0
        cen = _sole_centre(nao.sole, "left")
        for sgn in (1.0, -1.0):   # F is a left foot (prev was a left swing) or a right one
            prev = prev_set * np.array([1.0, sgn, sgn])
            new = self.acts * np.array([1.0, -sgn, -sgn])
            c_, s_ = np.cos(prev[:, 2]), np.sin(prev[:, 2])
            inv = np.column_stack([-(c_ * prev[:, 0] + s_ * prev[:, 1]),
                                   s_ * prev[:, 0] - c_ * prev[:, 1], -prev[:, 2]])
            dd = 0.5 * (new[None, :, :2] - inv[:, None, :2])          # mid motion, F frame
            psi0 = 0.5 * inv[:, 2][:, None]
            u = (np.cos(psi0) * dd[..., 0] + np.sin(psi0) * dd[..., 1]) / cost
            v = (-np.sin(psi0) * dd[..., 0] + np.cos(psi0) * dd[..., 1]) / cost
            pts.append(np.column_stack([u.ravel(), v.ravel()]))
            cn = new[:, :2] + _rot(new[:, 2], _mirror(cen, -sgn))      # the swing sole's centre
            co = inv[:, :2] + _rot(inv[:, 2], _mirror(cen, -sgn))
            cmax = max(cmax, 0.5 * float(np.max(np.linalg.norm(cn[None] - co[:, None], axis=2)
                                                / cost)))
        pts = np.vstack(pts)
        self.omega = slack * float(np.max(np.abs(self.acts[:, 2]) / self.cost))   # rad / cost
        self.c_rate = slack * cmax                                   # m of centre-mid / cost
        rho = float(np.max(np.linalg.norm(pts, axis=1)))
        # r on [0, π] (symmetric: the lattice is mirrored), + the table's own error (ρ δ)
        self.phi = np.linspace(0.0, math.pi, _PHI_BINS)
        delta = self.phi[1]
        r = np.maximum(0.0, np.max(np.outer(np.cos(self.phi), pts[:, 0])
                                   + np.abs(np.outer(np.sin(self.phi), pts[:, 1])), axis=1))
        r = slack * r + rho * delta
        r = np.maximum.accumulate(r[::-1])[::-1]                       # non-increasing in |φ|
        self.r, self.r0 = r, float(r[0])
        # R(x) = ∫_0^x r: the left sum (r non-increasing) over-estimates: progress while turning
        self.R = np.concatenate([[0.0], np.cumsum(r[:-1] * delta)])

    def _gait_rates(self):
        """Sustained gaits, per unit of cost: walking forward, backward, sideways (open, close)
        and turning in place (splay out, toes in); the estimate of :meth:`cost_estimate`."""
        (x0, y0, t0), (x1, y1, t1) = self.box
        c = lambda x, y, t: float(self.cost_of(np.array([[x, y, t]]))[0])  # noqa: E731
        self.v_fwd = x1 / c(x1, y0, 0.0)
        self.v_back = max(-x0, 1e-6) / c(x0, y0, 0.0)
        self.v_side = max(y1 - y0, 1e-6) / (c(0.0, y1, 0.0) + c(0.0, y0, 0.0))
        self.w_turn = (t1 - t0) / (c(0.0, y0, t1) + c(0.0, y0, t0))

    def cost_estimate(self, d, a, b, dpsi):
        """Cost of the cheapest of: turn to face the goal (a), walk d forward, turn to the goal
        yaw (b); the same backwards; sideways; forward/back plus sideways without facing it; at
        the gait rates (not a bound: other mixes can be cheaper)."""
        w = self.w_turn
        fwd = (a + b) / w + d / self.v_fwd
        back = (2.0 * math.pi - a - b) / w + d / self.v_back
        a_s, b_s = np.abs(a - 0.5 * math.pi), np.abs(b - 0.5 * math.pi)
        side = (a_s + b_s) / w + d / self.v_side
        # no turn to face it: forward / back and side steps mixed (short goals), turning on the way
        along, across = d * np.abs(np.cos(a)), d * np.abs(np.sin(a))
        mixed = (np.where(a < 0.5 * math.pi, along / self.v_fwd, along / self.v_back)
                 + across / self.v_side + dpsi / w)
        best = np.minimum(np.minimum(np.minimum(fwd, back), side), mixed)
        return np.maximum(best, dpsi / w)

    def cost_lower_bound(self, d, a, b, dpsi):
        """Least cost to move the mid-stance frame d metres towards a point seen at |φ| = a from
        the heading now and at b from the goal yaw at the end, turning dpsi in all (relaxation:
        progress r(φ) per unit of cost, φ moving ω per unit of cost to 0 and back)."""
        w = self.omega
        Ra, Rb = np.interp(a, self.phi, self.R), np.interp(b, self.phi, self.R)
        p1 = (Ra + Rb) / w                          # progress while turning to 0 and back
        t1 = (a + b) / w + (d - p1) / self.r0       # ... then straight on
        m = np.interp(0.5 * (Ra + Rb - d * w), self.R, self.phi)
        t2 = (a + b - 2.0 * m) / w                  # the turns meet at |φ| = m short of 0
        return np.maximum(np.where(d >= p1, t1, t2), dpsi / w)


def _mirror(v, sgn):
    return np.array([v[0], sgn * v[1]])


_PHI_BINS = 361     # table of r(φ) on [0, π]: 0.5° bins


_LATTICES: dict = {}


def _lattice(cfg: PlannerConfig, nao, com_height: float) -> _Lattice:
    key = (cfg.step_x, cfg.step_y, cfg.step_theta, cfg.separation, cfg.heuristic_slack,
           tuple(sorted(cfg.costs.items())), id(nao), float(com_height))
    hit = _LATTICES.get(key)
    if hit is None or hit[0] is not nao:
        if len(_LATTICES) > 16:
            _LATTICES.clear()
        hit = _LATTICES[key] = (nao, _Lattice(cfg, nao, com_height))
    return hit[1]


@dataclass
class GoalPlan(FootstepPlan):
    """A planned FootstepPlan, with what the search found out."""

    cost: float = 0.0
    expansions: int = 0
    head_yaw: np.ndarray | None = None          # needed at the start and after every step
    head_yaw_range: float = math.pi
    landmark_visible: bool = True               # head yaw within range all along the walk
    seconds: dict = field(default_factory=dict)  # wall time: setup (floor grid), search


def _sole_centre(cfg_sole, side: str) -> np.ndarray:
    y = 0.5 * (cfg_sole.outer - cfg_sole.inner)
    return np.array([0.5 * (cfg_sole.front - cfg_sole.back), y if side == "left" else -y])


def _check_goal(goal) -> tuple[np.ndarray, float]:
    g = np.asarray(goal, dtype=float)
    if g.shape != (3,):
        raise PlannerError(f"goal must be (x, y, theta), got {list(np.ravel(g))}")
    for name, v in zip(("x", "y", "theta"), g):
        if not math.isfinite(v):
            raise PlannerError(f"goal {name} = {v} is not a finite number")
    return g[:2], float(g[2])


# a 16-connected grid path over-estimates a length by at most this (worst between two moves)
_K16 = 1.0 / math.cos(0.5 * math.atan2(1.0, 2.0))
_LOOKAHEAD = 6       # cells along the grid path that set its direction
_ARRIVAL = 0.3       # m before the goal where the grid path's arrival direction is taken


class _FloorGrid:
    """The floor around start, goal and obstacles on a square grid: exact clearance (distance to
    the nearest obstacle) at every cell, and per goal sole centre the shortest 16-connected
    distance to it (16-connected Dijkstra, scipy) over the cells a sole centre may cross.

    Soundness: a sole centre never comes closer than half the sole width + margin to an
    obstacle (the swing sweep check; a landed sole is ≥ margin away, so its centre is ≥ margin +
    half its width). A cell is blocked only if its clearance is below that minus half a cell
    diagonal, so every path a sole centre can take crosses free, 8-adjacent cells: an infinite
    grid distance proves the goal unreachable, and (D − res) / K16 bounds the path length below
    (K16 = 1/cos(atan(1/2)/2), the 16-connected grid's worst length ratio)."""

    def __init__(self, pts, obstacles, need, goal_centres, res, pad, arrival):
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        pts = [np.asarray(p, float) for p in pts]
        for o in obstacles:
            pts += [o.center - o.bound, o.center + o.bound]
        pts = np.array(pts)
        self.lo = pts.min(axis=0) - pad
        self.res, self.pad = res, pad
        n = (np.ceil((pts.max(axis=0) + pad - self.lo) / res).astype(int) + 1)
        self.n = n
        gx = self.lo[0] + res * np.arange(n[0])
        gy = self.lo[1] + res * np.arange(n[1])
        cells = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 1, 2)
        clear = np.full(len(cells), np.inf)
        for o in obstacles:
            clear = np.minimum(clear, _poly_distance(cells, o))
        self.clear = clear.reshape(n)
        free = clear >= need - res / math.sqrt(2.0)
        idx = np.arange(len(cells)).reshape(n)
        fr = free.reshape(n)
        rows, cols, w = [], [], []
        # 16-connected (king and knight moves; a knight move needs both cells it passes free)
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)):
            i0, i1 = max(0, -dx), n[0] - max(0, dx)
            j0, j1 = max(0, -dy), n[1] - max(0, dy)
            a = idx[i0:i1, j0:j1]
            keep = fr[i0:i1, j0:j1] & fr[i0 + dx:i1 + dx, j0 + dy:j1 + dy]
            if abs(dx) + abs(dy) == 3:
                sx, sy = (dx // 2, 0) if abs(dx) == 2 else (0, dy // 2)
                keep = keep & fr[i0 + sx:i1 + sx, j0 + sy:j1 + sy] \
                    & fr[i0 + dx - sx:i1 + dx - sx, j0 + dy - sy:j1 + dy - sy]
            b = idx[i0 + dx:i1 + dx, j0 + dy:j1 + dy]
            rows.append(a[keep])
            cols.append(b[keep])
            w.append(np.full(int(keep.sum()), res * math.hypot(dx, dy)))
        graph = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(len(cells), len(cells))).tocsr()
        # the goal centres' cells (within the grid: it holds them with pad to spare)
        src = [int(i) * n[1] + int(j) for i, j in
               np.rint((np.asarray(goal_centres) - self.lo) / res).astype(int)]
        D, pred = dijkstra(graph, directed=False, indices=src, return_predecessors=True)
        D[:, ~free] = np.inf
        for k, s in enumerate(src):
            D[k, s] = 0.0
        self.D = [np.maximum(0.0, (d.reshape(n) - res) / _K16) for d in D]
        # the way to the goal at each cell: towards the cell `lookahead` cells on along the
        # shortest path (the predecessors of the first goal centre's search)
        p = pred[0].copy()
        p[p < 0] = src[0]
        ahead = np.arange(len(cells))
        for _ in range(_LOOKAHEAD):
            ahead = p[ahead]
        cxy = cells[:, 0]
        v = cxy[ahead] - cxy
        v[ahead == np.arange(len(cells))] = (goal_centres[0] - cxy)[ahead == np.arange(len(cells))]
        way = np.arctan2(v[:, 1], v[:, 0])
        self.way_ = way.reshape(n)
        # the arrival direction: the way at the first cell within `arrival` m of the goal along
        # the path (binary lifting over the predecessor chain, along which D falls)
        Df = np.where(np.isfinite(D[0]), D[0], 0.0)
        jumps = [p]
        while len(jumps) < 12:
            jumps.append(jumps[-1][jumps[-1]])
        cur = np.arange(len(cells))
        for J in reversed(jumps):
            cand = J[cur]
            cur = np.where(Df[cand] > arrival, cand, cur)
        cur = np.where(Df[cur] > arrival, p[cur], cur)
        self.arrive_ = way[cur].reshape(n)
        # one lookup table, a row per cell: [D to goal centre 0, to 1, clearance lower bound,
        # way, arrival, clearance upper bound], framed by a border of off-grid rows
        # [0, 0, pad, nan, nan, inf]
        table = np.empty((n[0] + 2, n[1] + 2, 6))
        table[...] = (0.0, 0.0, pad, np.nan, np.nan, np.inf)
        e = res / math.sqrt(2.0)
        table[1:-1, 1:-1] = np.stack([self.D[0], self.D[1], self.clear - e, self.way_,
                                      self.arrive_, self.clear + e], axis=-1)
        self.table = table.reshape(-1, 6)
        self.stride = n[1] + 2
        self.inv_res = 1.0 / res

    def lookup(self, xy) -> np.ndarray:
        """Rows [D_0, D_1, clearance, way, arrival, clearance⁺] (K, 6) at points (K, 2), from the
        nearest cell (a point is within res/√2 of it: D's and the clearances' error terms cover
        that): D_k a lower bound (m) of the path length to goal centre k, the clearance one of the
        distance to every obstacle (clearance⁺ an upper bound), way the direction (rad) of the
        shortest way to the goal there, arrival the one it arrives in. Beyond half a cell off the
        grid: 0, 0, pad, nan, nan, inf (every obstacle is more than pad away)."""
        ij = np.rint((xy - self.lo) * self.inv_res).astype(np.intp)
        np.clip(ij, -1, self.n, out=ij)
        return self.table[ij[:, 0] * self.stride + ij[:, 1] + (self.stride + 1)]


_KEY_MULT = np.array([1 << 31, 1 << 10, 1 << 1], dtype=np.int64)
_KEY_OFFSET = (1 << 20 << 31) + (1 << 20 << 10) + (1 << 8 << 1)


def _abs_wrap(x):
    """|wrap_angle(x)| of an array: |x − 2π·round(x / 2π)|."""
    y = x * (0.5 / math.pi)
    np.rint(y, out=y)
    y *= -2.0 * math.pi
    y += x
    return np.abs(y, out=y)


def _rot(theta, v):
    """v (2,) rotated by angles theta (K,): (K, 2)."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty((len(c), 2))
    out[:, 0] = c * v[0] - s * v[1]
    out[:, 1] = s * v[0] + c * v[1]
    return out


class _Search:
    def __init__(self, stance, goal_xy, goal_yaw, params, nao, cfg, obstacles, landmark):
        self.nao, self.cfg = nao, cfg
        self.lat = _lattice(cfg, nao, params.com_height)
        self.obstacles = list(obstacles)
        self.landmark = None if landmark is None else np.asarray(landmark, dtype=float)
        self.head_range = _head_range(cfg, nao)
        # the head yaw the goal pose itself needs is unavoidable at the end: only what a plan
        # needs beyond both the HeadYaw range and that is charged (no cost plateau near the goal)
        self.head_allow = self.head_range if self.landmark is None else max(
            self.head_range, abs(float(head_yaw_needed(goal_xy, goal_yaw, self.landmark))))
        self.goal_xy, self.goal_yaw = goal_xy, goal_yaw
        self.goal_feet = {s: _foot_xy(s, goal_xy, goal_yaw, cfg.separation) for s in ("left",
                                                                                     "right")}
        self.corners = {s: nao.sole.corners(s) for s in ("left", "right")}
        self.centre = {s: _sole_centre(nao.sole, s) for s in ("left", "right")}
        self.half_width = 0.5 * (nao.sole.inner + nao.sole.outer)
        self.sole_radius = 0.5 * math.hypot(nao.sole.front + nao.sole.back,
                                            nao.sole.inner + nao.sole.outer)
        # the sole covered by `sole_disks` disks along its length (the grid's clearance test)
        n = cfg.sole_disks
        length = nao.sole.front + nao.sole.back
        self.disk_radius = math.hypot(0.5 * length / n, self.half_width)
        self.disks = {s: np.array([[-nao.sole.back + (i + 0.5) * length / n, self.centre[s][1]]
                                   for i in range(n)]) for s in ("left", "right")}
        self.stance = stance
        self.estimate = cfg.estimate_weight
        # the last step's own turn, where the pointwise relaxation is a step late (docstring)
        self.end_slack = float(np.max(np.abs(self.lat.acts[:, 2])))
        self.goal_centre = {s: self._centres(s, np.array([[g.x, g.y, g.theta]]))[0]
                            for s, g in self.goal_feet.items()}
        self._action_tables()
        self.grid = None
        if self.obstacles:
            pts = [stance[s].position for s in stance] + [self.goal_centre[s] for s in stance]
            self.grid = _FloorGrid(pts, self.obstacles, self.half_width + cfg.margin,
                                   [self.goal_centre["left"], self.goal_centre["right"]],
                                   cfg.grid_resolution, cfg.grid_pad, _ARRIVAL)
            self.ob_c = np.array([o.center for o in self.obstacles])
            self.ob_r = np.array([o.bound for o in self.obstacles])
            self.poly_axes = [_polygon_axes(o) if o.kind == "polygon" else None
                              for o in self.obstacles]
            # the goal soles' grid clearances (every closing step lands there)
            self.goal_clear = {}
            for side, g in self.goal_feet.items():
                pose = np.array([[g.x, g.y, g.theta]])
                n = len(self.disks[side])
                look = self.grid.lookup(np.vstack([self.goal_centre[side][None],
                                                   self._disk_centres(side, pose).reshape(-1, 2)]))
                self.goal_clear[side] = dict(cen=self.goal_centre[side][None], cl=look[:1, 2],
                                             cl_hi=look[:1, 5], cl_disks=look[1:, 2].min()[None])

    def _centres(self, side, poses):
        return poses[:, :2] + _rot(poses[:, 2], self.centre[side])

    def _disk_centres(self, side, poses):
        """The sole disks' centres (n, K, 2) of poses (K, 3) of ``side``."""
        return np.stack([poses[:, :2] + _rot(poses[:, 2], c) for c in self.disks[side]])

    def _action_tables(self):
        """Per swing side, the points an expansion needs in the support sole's frame, stacked so
        that one product with the support's rotation places them all: the swing soles' centres
        (K), the mid-stance points (K), the support sole's centre, a spare row (the old swing
        centre goes there), the swing soles' disk centres (n·K) and the landing sole origins (K)."""
        self.tab = {}
        for mover in ("left", "right"):
            acts = self.lat.side_acts[mover]
            cen = acts[:, :2] + _rot(acts[:, 2], self.centre[mover])
            disks = self._disk_centres(mover, acts).reshape(-1, 2)
            self.tab[mover] = np.vstack([cen, 0.5 * acts[:, :2], self.centre[other(mover)][None],
                                         np.zeros((1, 2)), disks, acts[:, :2]])

    # -- collision
    def free_goal(self, side, old) -> bool:
        """:meth:`free` of the goal sole of ``side``, reached from its pose ``old`` (3,)."""
        g = self.goal_feet[side]
        pose = np.array([[g.x, g.y, g.theta]])
        if self.grid is None:
            return True
        cen_old = self._centres(side, np.asarray(old, float)[None])
        return bool(self.free(side, pose, old, cl_old=self.grid.lookup(cen_old)[0, 2],
                              **self.goal_clear[side])[0])

    def free(self, side, poses, old, cen=None, cl=None, cl_old=None, cl_disks=None,
             cl_hi=None, cen_old=None) -> np.ndarray:
        """poses (K, 3) landing soles of ``side``, old (3,) its previous pose: free of obstacles
        (every landing sole ≥ margin, the centre's sweep ≥ half width + margin). The grid's
        clearance passes the clearly free ones and fails the clearly blocked ones; the rest get
        the exact distance. ``cen``: the poses' sole centres; ``cl``, ``cl_old``, ``cl_disks``,
        ``cl_hi``: the grid's clearance at them, at the old centre, the least over each sole's
        disks and the upper bound at them, ``cen_old`` the old centre, if known.

        The grid test: clearance c is 1-Lipschitz, so along a sweep of length L between centres
        of clearance c0, c1 it is ≥ max(c0 − t, c1 − (L − t)) ≥ (c0 + c1 − L) / 2; a sole lies
        within ``disk_radius`` of one of its disk centres. A sweep ends at the new centre: an
        upper bound there below half the width + margin fails it."""
        K = len(poses)
        ok = np.ones(K, dtype=bool)
        if self.grid is None:
            return ok
        m = self.cfg.margin
        if cen is None:
            cen = self._centres(side, poses)
        if cen_old is None:
            cen_old = self._centres(side, np.asarray(old, float)[None])[0]
        if cl is None:
            n = len(self.disks[side])
            look = self.grid.lookup(np.vstack([cen, cen_old[None],
                                               self._disk_centres(side, poses).reshape(-1, 2)]))
            cl, cl_old, cl_hi = look[:K, 2], look[K, 2], look[:K, 5]
            cl_disks = look[K + 1:, 2].reshape(n, K).min(axis=0)
        half_len = 0.5 * np.hypot(cen[:, 0] - cen_old[0], cen[:, 1] - cen_old[1])
        sure = ((cl_disks >= m + self.disk_radius)
                & (0.5 * (cl + cl_old) - half_len >= self.half_width + m))
        blocked = cl_hi < self.half_width + m
        ok[blocked] = False
        todo = np.flatnonzero(~(sure | blocked))
        if len(todo) == 0:
            return ok
        reach = float(np.max(half_len[todo])) * 2.0 + self.sole_radius + m
        near = np.flatnonzero(np.hypot(self.ob_c[:, 0] - cen_old[0], self.ob_c[:, 1] - cen_old[1])
                              < self.ob_r + reach)
        if len(near):
            ok[todo] = self.exact_free(side, poses[todo], cen_old, near.tolist(), cen[todo])
        return ok

    def exact_free(self, side, poses, cen_old, which, cen=None) -> np.ndarray:
        """The exact test of :meth:`free` against obstacles ``which`` (indices); ``cen``: the
        poses' sole centres if already known. A circle: its centre's distance to the sole
        rectangle (in the sole frame) and to the sweep segment, less the radius; a polygon:
        :func:`_clear_of_polygon`."""
        m = self.cfg.margin
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        if cen is None:
            cen = self._centres(side, poses)
        ab = cen - cen_old                                  # the sweeps
        ab2 = np.maximum(np.einsum("ki,ki->k", ab, ab), 1e-300)
        (x0, y0), (x1, y1) = self.corners[side].min(axis=0), self.corners[side].max(axis=0)
        ok = np.ones(len(poses), dtype=bool)
        poly = seg = None
        for n in which:
            o = self.obstacles[n]
            if o.kind == "circle":
                q = o.vertices[0]
                dx, dy = q[0] - poses[:, 0], q[1] - poses[:, 1]
                u, v = c * dx + s * dy, c * dy - s * dx       # the centre in the sole frame
                ex = np.maximum(np.maximum(x0 - u, u - x1), 0.0)
                ey = np.maximum(np.maximum(y0 - v, v - y1), 0.0)
                ok &= np.hypot(ex, ey) - o.radius >= m
                w = q - cen_old
                t = np.clip((ab @ w) / ab2, 0.0, 1.0)
                ok &= (np.hypot(w[0] - t * ab[:, 0], w[1] - t * ab[:, 1]) - o.radius
                       >= self.half_width + m)
                continue
            if poly is None:
                R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)   # (k, 2, 2)
                poly = np.einsum("kij,mj->kmi", R, self.corners[side]) + poses[:, None, :2]
                seg = np.stack([np.broadcast_to(cen_old, (len(poses), 2)), cen], axis=1)
            ok &= _clear_of_polygon(poly, self.poly_axes[n], m)
            ok &= _clear_of_polygon(seg, self.poly_axes[n], self.half_width + m)
        return ok

    def head_cost(self, mid, yaw):
        """Cost of the head yaw beyond the allowed range at mid-stance points (K, 2), yaws (K,)."""
        if self.landmark is None:
            return 0.0
        excess = np.maximum(0.0, np.abs(head_yaw_needed(mid, yaw, self.landmark))
                            - self.head_allow)
        return self.cfg.costs["head_yaw"] * excess

    def step_cost_head(self, f_xy, f_t, n_xy, n_t):
        return self.head_cost(0.5 * (f_xy + n_xy), f_t + 0.5 * wrap_angle(n_t - f_t))

    # -- heuristic
    def h_many(self, side, poses, f, c0, cs=None):
        """Lower bound of the cost to the goal from the states 'last placed poses (K, 3) of
        ``side``, the other foot at f (3,)', their last steps' costs c0 (K,): see :meth:`h`."""
        mid = 0.5 * (poses[:, :2] + f[:2])
        yaw = f[2] + 0.5 * wrap_angle(poses[:, 2] - f[2])
        if self.grid is None:
            return self.h(mid, yaw, c0)
        if cs is None:
            cs = self._centres(side, poses)
        cf = self._centres(other(side), f[None])
        k = 0 if side == "left" else 1
        look = self.grid.lookup(np.vstack([cs, mid, cf]))
        K = len(poses)
        return self.h(mid, yaw, c0, look[:K, k] + look[2 * K, 1 - k], look[K:2 * K])

    def h(self, mid, yaw, c0, path=None, look_mid=None):
        """The larger of the turn-and-walk bound and the grid bound (module docstring) from
        mid-stance points (K, 2) and yaws (K,) whose last steps cost c0 (K,); with obstacles
        ``path``, the grid distances of both sole centres, and ``look_mid``, the grid rows at
        the mid-stance points."""
        lat = self.lat
        dxy = self.goal_xy - mid
        d = np.hypot(dxy[:, 0], dxy[:, 1])
        bearing = np.arctan2(dxy[:, 1], dxy[:, 0])
        way_too = path is not None and self.estimate > 0.0
        ang = np.empty((6 if way_too else 3, len(d)))     # the angles, wrapped at once
        np.subtract(bearing, yaw, out=ang[0])
        np.subtract(bearing, self.goal_yaw, out=ang[1])
        np.subtract(self.goal_yaw, yaw, out=ang[2])
        if way_too:
            way, arr = look_mid[:, 3], look_mid[:, 4]
            np.subtract(way, yaw, out=ang[3])
            np.subtract(way, arr, out=ang[4])
            np.subtract(arr, self.goal_yaw, out=ang[5])
        ang = _abs_wrap(ang)
        a, b0, dpsi = ang[0], ang[1], ang[2]
        b = np.maximum(0.0, b0 - self.end_slack)
        h = lat.cost_lower_bound(d, a, b, dpsi)
        if path is None:
            if self.estimate > 0.0:
                h = np.maximum(h, self.estimate * lat.cost_estimate(d, a, b0, dpsi))
        else:
            h = np.maximum(h, 0.5 * path / lat.c_rate)
            if way_too:
                on = np.isfinite(way) & np.isfinite(path)
                a_w = np.where(on, ang[3], a)
                bend = np.where(on, ang[4], 0.0)
                b_w = np.where(on, ang[5], b0)
                est = lat.cost_estimate(np.where(on, 0.5 * path, d), a_w, b_w, dpsi) \
                    + bend / lat.w_turn
                h = np.maximum(h, self.estimate * est)
        return np.maximum(0.0, h - 0.5 * c0)

    def keys(self, side, poses) -> list:
        """Closed-set keys (one int each) of the cells of poses (K, 3) of ``side``."""
        q = np.array(poses, dtype=float)
        q[:, 2] = wrap_angle(q[:, 2])
        k = np.rint(q / self.cfg.resolution).astype(np.int64)
        # bits: x + 2^20 (21), y + 2^20 (21), theta + 2^8 (9), side (1)
        return (k @ _KEY_MULT + (_KEY_OFFSET + (side == "left"))).tolist()

    def expand(self, side_f, f, o, g):
        """The successors of (last placed f of side_f, other foot o) reached at cost g: their
        poses (K, 3) for every action, costs g + step (K,), heuristics (K,), closed-set keys and
        which of them are free of obstacles (K,) — one pass of a few numpy calls over the
        action table."""
        mover = other(side_f)
        K = len(self.lat.acts)
        cf, sf = math.cos(f[2]), math.sin(f[2])
        Q = self.tab[mover] @ np.array([[cf, sf], [-sf, cf]]) + f[:2]
        cen, mid = Q[:K], Q[K:2 * K]
        poses = np.empty((K, 3))
        poses[:, :2] = Q[-K:]
        np.add(f[2], self.lat.side_acts[mover][:, 2], out=poses[:, 2])
        yaw = f[2] + self.lat.half_turn[mover]
        c0 = self.lat.cost
        gn = g + c0 + self.head_cost(mid, yaw)
        if self.grid is None:
            ok = np.ones(K, dtype=bool)
            hn = self.h(mid, yaw, c0)
        else:
            co, so = math.cos(o[2]), math.sin(o[2])
            c = self.centre[mover]
            Q[2 * K + 1] = (o[0] + co * c[0] - so * c[1], o[1] + so * c[0] + co * c[1])
            n = len(self.disks[mover])
            look = self.grid.lookup(Q[:(2 + n) * K + 2])
            cl_disks = look[2 * K + 2:, 2].reshape(n, K).min(axis=0)
            ok = self.free(mover, poses, o, cen, look[:K, 2], look[2 * K + 1, 2], cl_disks,
                           look[:K, 5], Q[2 * K + 1])
            k = 0 if mover == "left" else 1
            hn = self.h(mid, yaw, c0, look[:K, k] + look[2 * K, 1 - k], look[K:2 * K])
        return poses, gn, hn, self.keys(mover, poses), ok

    # -- finishing
    def _within_box(self, support: Footstep, foot: Footstep):
        """foot's pose in support's frame (left-swing convention) if within the lattice's box."""
        dx, dy = foot.x - support.x, foot.y - support.y
        c, s = math.cos(support.theta), math.sin(support.theta)
        sgn = 1.0 if foot.side == "left" else -1.0
        r = (c * dx + s * dy, sgn * (c * dy - s * dx),
             sgn * math.remainder(foot.theta - support.theta, 2.0 * math.pi))
        lo, hi = self.lat.box
        if all(lo[i] - 1e-9 <= r[i] <= hi[i] + 1e-9 for i in range(3)):
            return np.array(r)
        return None

    def finish(self, side_f, f, o):
        """Steps that close the feet at the goal from (last placed f of side_f, other o), or None."""
        so = other(side_f)
        Go, Gf = self.goal_feet[so], self.goal_feet[side_f]
        # cheap test first: the other foot's goal within one step of f
        turn = lambda a, b: abs(math.remainder(a - b, 2.0 * math.pi))  # noqa: E731
        if (math.hypot(Go.x - f[0], Go.y - f[1]) > self.lat.d_reach
                or turn(Go.theta, f[2]) > self.lat.t_reach):
            return None
        F = Footstep(side_f, *map(float, f))
        moved = abs(o[0] - Go.x) + abs(o[1] - Go.y) + turn(o[2], Go.theta)
        done_f = abs(F.x - Gf.x) + abs(F.y - Gf.y) + turn(F.theta, Gf.theta) < 1e-9
        if moved < 1e-9 and done_f:
            return [], 0.0
        rel = self._within_box(F, Go)
        if rel is None:
            return None
        try:
            _check_pair("close", Go, F, self.nao, MAX_TURN)
        except FootstepError:
            return None
        go = np.array([Go.x, Go.y, Go.theta])
        if not self.free_goal(so, o):
            return None
        steps = [Go]
        cost = float(self.lat.cost_of(rel[None])[0]
                     + self.step_cost_head(f[:2], f[2], go[:2], go[2]))
        if not done_f:
            gf = np.array([Gf.x, Gf.y, Gf.theta])
            if not self.free_goal(side_f, f):
                return None
            steps.append(Gf)
            cost += float(self.lat.cost_of(np.array([[0.0, self.cfg.separation, 0.0]]))[0]
                          + self.step_cost_head(go[:2], go[2], gf[:2], gf[2]))
        return steps, cost

    def run(self, first):
        """Weighted A* (f = g + ε·h). An expansion's successors are sorted by (f, h) once and
        enter the open list one at a time: popping one pushes the next of its batch, so the pops
        come in the order of pushing them all, without a heap entry (or a Python loop pass) for
        the many that are never reached. A state's key closes at its first pop; an entry is
        dropped when popped if its key is closed or a cheaper entry (g) of it has been found."""
        eps = self.cfg.heuristic_weight
        nodes = []          # expanded: (side of f, f (3,), o (3,), parent index, g, closing steps)
        batches = []        # successors of an expansion, by (f, h): side, poses, o, parent,
        openl = []          # g, f, h, keys; open entries (f, h, tie, batch, position)
        best = {}           # key -> least g of any entry
        tie = 0
        sides = [first] if first else ["left", "right"]
        for mover in sides:
            sup = other(mover)
            f = np.array([self.stance[sup].x, self.stance[sup].y, self.stance[sup].theta])
            o = np.array([self.stance[mover].x, self.stance[mover].y, self.stance[mover].theta])
            h0 = float(self.h_many(mover, o[None], f, self.cfg.costs["step"])[0])
            batches.append((sup, f[None], o, -1, [0.0], [eps * h0], [h0], self.keys(sup, f[None])))
            heapq.heappush(openl, (eps * h0, h0, tie, len(batches) - 1, 0))
            tie += 1
        closed = set()
        expansions = 0
        while openl:
            _, _, _, b, pos = heapq.heappop(openl)
            if b < 0:                     # a goal node
                return self._unwind(nodes, pos), nodes[pos][4], expansions
            side_f, poses, o, parent, gs, fs, hs, keys = batches[b]
            if pos + 1 < len(fs):
                heapq.heappush(openl, (fs[pos + 1], hs[pos + 1], tie, b, pos + 1))
                tie += 1
            k, g = keys[pos], gs[pos]
            if k in closed or best.get(k, g) < g:
                continue
            closed.add(k)
            expansions += 1
            if expansions > self.cfg.max_expansions:
                break
            f = poses[pos]
            nodes.append((side_f, f, o, parent, g, None))
            idx = len(nodes) - 1
            done = self.finish(side_f, f, o)
            if done is not None:
                steps, c = done
                nodes.append((side_f, f, o, idx, g + c, steps))
                heapq.heappush(openl, (g + c, -1.0, tie, -1, len(nodes) - 1))
                tie += 1
            poses, gn, hn, keys, ok = self.expand(side_f, f, o, g)
            fn = gn + eps * hn
            n_ok = int(np.count_nonzero(ok))
            if n_ok == 0:
                continue
            sel = np.lexsort((hn, fn, ~ok))[:n_ok]      # the free ones, by (f, h)
            keys = [keys[j] for j in sel.tolist()]
            gl = gn[sel].tolist()
            for kn, gj in zip(keys, gl):
                if best.get(kn, math.inf) > gj:
                    best[kn] = gj
            batches.append((other(side_f), poses[sel], f, idx, gl, fn[sel].tolist(),
                            hn[sel].tolist(), keys))
            heapq.heappush(openl, (float(fn[sel[0]]), float(hn[sel[0]]), tie,
                                   len(batches) - 1, 0))
            tie += 1
        raise PlannerError(f"no plan found within {expansions} expansions: the goal "
                           f"({self.goal_xy[0]:.3f}, {self.goal_xy[1]:.3f}) may be unreachable")

    def _unwind(self, nodes, idx):
        fin, idx = nodes[idx][5], nodes[idx][3]
        chain = []
        while idx >= 0:
            side, f, o, parent, g, _ = nodes[idx]
            if parent >= 0:
                chain.append(Footstep(side, float(f[0]), float(f[1]), float(f[2])))
            idx = parent
        return chain[::-1] + list(fin)


def _check_obstacles_at(stance, goal_xy, search: _Search):
    for n, o in enumerate(search.obstacles, start=1):
        if o.contains(goal_xy):
            raise PlannerError(f"goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) is inside obstacle {n}")
    if not search.obstacles:
        return
    reach = search.sole_radius + search.cfg.margin      # nearer than this: the exact test
    for where, feet in (("goal", search.goal_feet), ("start", stance)):
        for side, foot in feet.items():
            pose = np.array([[foot.x, foot.y, foot.theta]])
            cen = search._centres(side, pose)[0]
            near = np.hypot(*(search.ob_c - cen).T) < search.ob_r + reach
            for n in np.flatnonzero(near).tolist():
                if search.exact_free(side, pose, cen, [n])[0]:
                    continue
                if where == "goal":
                    raise PlannerError(
                        f"goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}): the {side} sole would be "
                        f"closer than {search.cfg.margin} m to obstacle {n + 1}")
                raise PlannerError(f"the {side} sole of the start stance is closer than "
                                   f"{search.cfg.margin} m to obstacle {n + 1}")


def plan_to_goal(stance: dict[str, Footstep], goal_xytheta, params, nao,
                 limits: PlannerLimits | None = None, first: str | None = None,
                 obstacles=(), landmark=None, config: PlannerConfig | None = None) -> GoalPlan:
    """Footsteps from ``stance`` (side -> Footstep) to the goal pose (x, y, θ) of the mid-stance
    frame. ``limits``: clip the lattice of params/planner.yaml to these (the ROS node's
    parameters); ``first``: the foot that must move first (None: the search chooses);
    ``obstacles``: :class:`Obstacle` s; ``landmark``: (x, y[, z]) to keep in the head's yaw range.
    A goal at the stance gives a plan without steps. Raises :class:`PlannerError` (one line)."""
    cfg = config or load_planner_config()
    if limits is not None:
        cfg = cfg.clipped(limits)
    goal_xy, goal_yaw = _check_goal(goal_xytheta)
    if first not in (None, "left", "right"):
        raise PlannerError(f"first = {first!r} is not 'left' or 'right'")
    stance = {s: stance[s] for s in ("right", "left")}
    t0 = time.perf_counter()
    search = _Search(stance, goal_xy, goal_yaw, params, nao, cfg, obstacles, landmark)
    t1 = time.perf_counter()
    _check_obstacles_at(stance, goal_xy, search)
    if search.grid is not None and not all(
            np.isfinite(search.grid.lookup(search._centres(s, np.array(
                [[stance[s].x, stance[s].y, stance[s].theta]])))[0, k])
            for k, s in enumerate(("left", "right"))):
        raise PlannerError(f"goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) is unreachable: "
                           f"obstacles close every way from the start to it")
    t2 = time.perf_counter()
    steps, cost, expansions = search.run(first)
    plan = GoalPlan(initial=stance, steps=steps, cost=cost, expansions=expansions,
                    head_yaw_range=search.head_range,
                    seconds={"setup": t1 - t0, "search": time.perf_counter() - t2})
    if steps:
        try:
            validate_plan(plan, nao, params.com_height)
        except FootstepError as exc:      # a bug: the lattice is checked against these bounds
            raise PlannerError(f"internal: the plan fails validate_plan ({exc})") from None
    if landmark is not None:
        plan.head_yaw = head_yaw_along(plan, landmark)
        plan.landmark_visible = bool(np.all(np.abs(plan.head_yaw) <= search.head_range + 1e-9))
    return plan
