"""Footsteps: the relative footstep tables of the seed's ch. 4 and the absolute plan they give.

A table row n is (s_x, s_y, s_θ) of Fig. 4.1: the pose of footstep n expressed in the frame of
footstep n − 1 (sθ in degrees in the file, radians here). Footstep 1 is expressed in the frame of
the sole that does *not* move first, and s_y > 0 on step 1 means the left foot moves first
(docs/interfaces.md). With ᵂT_n the SE(2) pose of footstep n in ``world``,

    ᵂT_n = ᵂT_{n−1} · T(s_x, s_y, s_θ),   i.e.
    (x_n, y_n) = (x_{n−1}, y_{n−1}) + R(θ_{n−1}) (s_x, s_y),   θ_n = θ_{n−1} + s_θ,

with ᵂT_0 the initial sole of the foot that does not move first (right (0, 0, 0), left
(0, 0.1, 0) at t = 0). Steps alternate feet. Headings are accumulated, not wrapped, so that a long
turn keeps a continuous yaw.

:func:`validate_plan` refuses plans the robot cannot walk; see its docstring for the bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .config import read_yaml
from .paths import PARAMS_DIR

SIDES = ("left", "right")
SCENARIOS = ("forward", "backward", "curve", "turn")
FOOTSTEPS_DIR = PARAMS_DIR / "footsteps"

#: Contract's initial stance (seed ch. 4: foot_R0 = (0, 0), foot_L0 = (0, 0.1)).
INITIAL_RIGHT = (0.0, 0.0, 0.0)
INITIAL_LEFT = (0.0, 0.1, 0.0)

#: Keys a footstep file may override, mapped onto ``PatternParams.replace`` keys.
OVERRIDE_KEYS = {
    "t_ss": "timing.t_ss",
    "t_ds": "timing.t_ds",
    "start_hold": "timing.start_hold",
    "start_shift": "timing.start_shift",
    "end_shift": "timing.end_shift",
    "end_hold": "timing.end_hold",
    "z_c": "com_height",
    "com_height": "com_height",
    "elevation_ratio": "swing.elevation_ratio",  # z_elev / z_c (a fast walk lifts its feet less)
}

#: Largest relative yaw between the two feet standing together (default of validate_plan).
MAX_TURN = math.radians(30.0)


class FootstepError(ValueError):
    """A footstep table or plan the robot cannot walk; the message is one line."""


def other(side: str) -> str:
    """The other foot."""
    return "right" if side == "left" else "left"


def wrap_angle(a):
    """Angle(s) wrapped to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


@dataclass(frozen=True)
class Footstep:
    """Pose of a sole frame on the floor in ``world`` (z = 0, flat): side, x, y (m), theta (rad)."""

    side: str
    x: float
    y: float
    theta: float

    def __post_init__(self):
        if self.side not in SIDES:
            raise FootstepError(f"side must be 'left' or 'right', got {self.side!r}")

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def rotation2d(self) -> np.ndarray:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([[c, -s], [s, c]])

    def se3(self) -> pin.SE3:
        """Sole pose as an SE3 (z = 0, rotation about z by theta)."""
        return pin.SE3(pin.utils.rotate("z", self.theta), np.array([self.x, self.y, 0.0]))

    def to_local(self, points) -> np.ndarray:
        """World points (…, 2) expressed in this sole's frame."""
        return (np.asarray(points, dtype=float) - self.position) @ self.rotation2d

    def to_world(self, points) -> np.ndarray:
        """Points (…, 2) of this sole's frame expressed in ``world``."""
        return np.asarray(points, dtype=float) @ self.rotation2d.T + self.position

    def compose(self, side: str, sx: float, sy: float, stheta: float) -> Footstep:
        """The footstep (sx, sy, sθ) of Fig. 4.1, expressed in this footstep's frame."""
        x, y = self.to_world([sx, sy])
        return Footstep(side, float(x), float(y), self.theta + stheta)


@dataclass(frozen=True)
class FootstepTable:
    """A footstep file: steps (n, 3) [sx (m), sy (m), sθ (rad)], landmark (3,) or None,
    overrides {PatternParams.replace key: value} (e.g. ``{'timing.t_ss': 0.5,
    'com_height': 0.26}``), source (the file path or a label)."""

    steps: np.ndarray
    landmark: np.ndarray | None = None
    overrides: dict = field(default_factory=dict)
    source: str = ""


@dataclass
class FootstepPlan:
    """Absolute footsteps: ``initial`` soles by side, then ``steps`` (steps[0] moves first)."""

    initial: dict[str, Footstep]
    steps: list[Footstep]

    @property
    def first_support(self) -> str:
        """The side that does not move first (supports during the first single support)."""
        return other(self.steps[0].side) if self.steps else "right"

    def soles(self) -> list[Footstep]:
        """p_0, p_1, …, p_N: the initial sole of the first support foot, then the steps."""
        return [self.initial[self.first_support], *self.steps]


def initial_stance() -> dict[str, Footstep]:
    """Contract's stance at t = 0."""
    return {"right": Footstep("right", *INITIAL_RIGHT), "left": Footstep("left", *INITIAL_LEFT)}


def scenario_path(name: str) -> Path:
    """Path of one of the seed's ch. 4 tables: forward | backward | curve | turn."""
    if name not in SCENARIOS:
        raise FootstepError(f"scenario = {name!r} is not one of {', '.join(SCENARIOS)}")
    return FOOTSTEPS_DIR / f"{name}.yaml"


def _finite(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FootstepError(f"{what} = {value!r} is not a number")
    value = float(value)
    if not math.isfinite(value):
        raise FootstepError(f"{what} = {value} is not a finite number")
    return value


def table_from_dict(raw, source: str = "") -> FootstepTable:
    """Check and convert a parsed footstep file (the contract's YAML layout)."""
    where = f"{source}: " if source else ""
    if not isinstance(raw, dict):
        raise FootstepError(f"{where}expected a mapping with 'steps', got {type(raw).__name__}")
    unknown = sorted(set(raw) - {"steps", "landmark"} - set(OVERRIDE_KEYS))
    if unknown:
        raise FootstepError(
            f"{where}unknown key(s) {unknown}; allowed: steps, landmark, {', '.join(OVERRIDE_KEYS)}"
        )
    rows = raw.get("steps")
    if not isinstance(rows, list) or not rows:
        raise FootstepError(f"{where}steps must be a non-empty list of [sx, sy, stheta_deg]")
    steps = np.empty((len(rows), 3))
    for n, row in enumerate(rows, start=1):
        if not isinstance(row, (list, tuple)) or len(row) != 3:
            raise FootstepError(f"{where}step {n}: expected [sx, sy, stheta_deg], got {row!r}")
        for j, name in enumerate(("sx", "sy", "stheta")):
            steps[n - 1, j] = _finite(row[j], f"{where}step {n}: {name}")
    steps[:, 2] = np.deg2rad(steps[:, 2])
    landmark = None
    if raw.get("landmark") is not None:
        lm = raw["landmark"]
        if not isinstance(lm, (list, tuple)) or len(lm) != 3:
            raise FootstepError(f"{where}landmark must be [x, y, z], got {lm!r}")
        landmark = np.array([_finite(v, f"{where}landmark") for v in lm])
    overrides = {}
    for key, target in OVERRIDE_KEYS.items():
        if key in raw:
            value = _finite(raw[key], f"{where}{key}")
            if not value > 0.0 and key not in ("start_hold", "end_hold"):
                raise FootstepError(f"{where}{key} = {value} must be positive")
            if value < 0.0:
                raise FootstepError(f"{where}{key} = {value} must not be negative")
            if target in overrides:
                raise FootstepError(f"{where}give z_c or com_height, not both")
            overrides[target] = value
    return FootstepTable(steps=steps, landmark=landmark, overrides=overrides, source=source)


def load_footstep_table(path: str | Path) -> FootstepTable:
    """Read a footstep table file (YAML of the contract; sθ in degrees in the file)."""
    path = Path(path)
    raw = read_yaml(path, str(path), FootstepError, mapping=False)
    return table_from_dict(raw, str(path))


def apply_overrides(params, table: FootstepTable):
    """``params`` (a PatternParams) with the table's overrides applied."""
    return params.replace(**table.overrides) if table.overrides else params


def plan_from_table(
    table: FootstepTable, initial: dict[str, Footstep] | None = None
) -> FootstepPlan:
    """Absolute footsteps of a relative table (Fig. 4.1), from ``initial`` (the contract's stance
    by default). The foot of step 1 is the left one if its sy > 0, the right one if sy < 0; the
    sides then alternate."""
    initial = dict(initial) if initial is not None else initial_stance()
    if set(initial) != set(SIDES):
        raise FootstepError(f"initial must give both soles, got {sorted(initial)}")
    steps = np.asarray(table.steps, dtype=float)
    if steps.ndim != 2 or steps.shape[1] != 3 or len(steps) == 0:
        raise FootstepError(f"steps must be an (n, 3) array, got shape {steps.shape}")
    for n, row in enumerate(steps, start=1):
        for name, v in zip(("sx", "sy", "stheta"), row):
            if not math.isfinite(v):
                raise FootstepError(f"step {n}: {name} = {v} is not a finite number")
    sy1 = steps[0, 1]
    if sy1 == 0.0:
        raise FootstepError(
            "step 1: sy = 0 does not say which foot moves first (sy > 0: left, sy < 0: right)"
        )
    side = "left" if sy1 > 0.0 else "right"
    previous = initial[other(side)]
    plan = []
    for sx, sy, st in steps:
        foot = previous.compose(side, float(sx), float(sy), float(st))
        plan.append(foot)
        previous, side = foot, other(side)
    return FootstepPlan(initial=initial, steps=plan)


# -- validation -------------------------------------------------------------------------------


def leg_reach(nao, com_height: float) -> float:
    """Upper bound (m) of the horizontal distance from a hip joint to its sole origin.

    From nao.yaml: the hip joints sit h_p = 0.085 m below the base origin and ±0.05 m aside; the
    leg from the hip to the ankle is at most thigh + tibia = 0.1 + 0.10274 = 0.20274 m long (knee
    straight); the sole is 0.04511 m below the ankle. The whole-body CoM is never above the base
    origin with the arms down (in the zero pose it is 5.5 cm below it), so the hips are at least
    z_c − h_p above the floor: with h = z_c − h_p − 0.04511 the ankle can be at most
    r = √(L² − h²) away horizontally. A lower hip is the only way to reach further, so any
    step beyond this bound is out of reach whatever the posture (the bound errs on the side of
    accepting: steps close to it need a nearly straight knee)."""
    b = nao.params.bodies
    by_joint = {body.joint: body for body in b}
    hip = by_joint["RHipYawPitch"].position  # (0, −0.05, −0.085) in the base frame
    thigh = abs(by_joint["RHipPitch"].end_point[2])
    tibia = abs(by_joint["RKneePitch"].end_point[2])
    foot = abs(by_joint["RAnkleRoll"].end_point[2])
    leg = thigh + tibia
    h = com_height + hip[2] - foot
    if not 0.0 < h < leg:
        raise FootstepError(
            f"com_height = {com_height} m puts the hips {h + foot:.4f} m above the floor, "
            f"outside the legs' reach ({foot} to {leg + foot:.5f} m)"
        )
    return math.sqrt(leg * leg - h * h)


def hip_spacing(nao) -> float:
    """Lateral distance between the hip joints (m), 2 × 0.05 in nao.yaml."""
    by_joint = {body.joint: body for body in nao.params.bodies}
    return abs(by_joint["LHipYawPitch"].position[1] - by_joint["RHipYawPitch"].position[1])


def sole_polygon(foot: Footstep, nao) -> np.ndarray:
    """(4, 2) counter-clockwise corners of the sole rectangle in ``world``."""
    return foot.to_world(nao.sole.corners(foot.side))


def convex_polygons_intersect(a: np.ndarray, b: np.ndarray) -> bool:
    """Separating-axis test for two convex polygons (M, 2), (P, 2); touching counts as apart."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        pa, pb = a @ normals.T, b @ normals.T
        if np.any(
            (pa.max(axis=0) <= pb.min(axis=0) + 1e-12) | (pb.max(axis=0) <= pa.min(axis=0) + 1e-12)
        ):
            return False
    return True


def validate_plan(plan: FootstepPlan, nao, com_height: float, max_turn: float = MAX_TURN) -> None:
    """Raise :class:`FootstepError` (one line) if the plan cannot be walked.

    For every step n (1-based), with the landing foot f_n and the foot that supports while it
    swings (the previous footstep, or the other initial sole for step 1):

    - all values finite, sides 'left'/'right' alternating, starting with the foot that is not
      the first support;
    - reach: with the pelvis facing the mean heading ψ of the two feet (the contract's
      mid-stance frame), the vector support → landing minus the hip spacing (0, ±0.1) rotated by
      ψ must be at most 2 r long, r = :func:`leg_reach` at ``com_height`` (each leg spans at
      most r from its hip);
    - no crossing: the left sole origin lies on the left (y > 0) of the right sole frame;
    - no overlap: the two oriented sole rectangles (``nao.sole.corners``) do not intersect;
    - turn: the relative yaw of the two feet is at most ``max_turn`` (rad, default 30°).

    The initial stance is checked the same way (as "initial stance").
    """
    if set(plan.initial) != set(SIDES):
        raise FootstepError(f"initial must give both soles, got {sorted(plan.initial)}")
    if not plan.steps:
        raise FootstepError("the plan has no steps")
    for label, foot in [
        *((f"initial {s} sole", f) for s, f in plan.initial.items()),
        *((f"step {n}", f) for n, f in enumerate(plan.steps, start=1)),
    ]:
        for name in ("x", "y", "theta"):
            v = getattr(foot, name)
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)):
                raise FootstepError(f"{label}: {name} = {v} is not a finite number")
        if foot.side not in SIDES:
            raise FootstepError(f"{label}: side = {foot.side!r} is not 'left' or 'right'")
    if plan.initial["left"].side != "left" or plan.initial["right"].side != "right":
        raise FootstepError("initial: the soles are filed under the wrong sides")
    reach = 2.0 * leg_reach(nao, com_height)
    spacing = hip_spacing(nao)
    _check_pair("initial stance", plan.initial["left"], plan.initial["right"], nao, max_turn)
    feet = dict(plan.initial)
    expected = plan.steps[0].side
    for n, foot in enumerate(plan.steps, start=1):
        if foot.side != expected:
            raise FootstepError(
                f"step {n}: the {foot.side} foot moves twice in a row (steps must alternate feet)"
            )
        support = feet[other(foot.side)]
        _check_pair(f"step {n}", foot, support, nao, max_turn)
        psi = support.theta + 0.5 * float(wrap_angle(foot.theta - support.theta))
        lateral = spacing if foot.side == "left" else -spacing
        hips = np.array([-math.sin(psi), math.cos(psi)]) * lateral
        d = float(np.linalg.norm(foot.position - support.position - hips))
        if d > reach:
            raise FootstepError(
                f"step {n}: {d:.3f} m from the support foot (hip spacing {spacing:.2f} m "
                f"removed) exceeds the leg reach {reach:.3f} m at z_c = {com_height} m"
            )
        feet[foot.side] = foot
        expected = other(foot.side)


def _check_pair(label: str, foot: Footstep, support: Footstep, nao, max_turn: float) -> None:
    left, right = (foot, support) if foot.side == "left" else (support, foot)
    turn = float(wrap_angle(foot.theta - support.theta))
    if abs(turn) > max_turn:
        raise FootstepError(
            f"{label}: the feet would be turned {math.degrees(turn):.1f} deg "
            f"apart, more than {math.degrees(max_turn):.1f} deg"
        )
    y_left = right.to_local(left.position)[1]
    if not y_left > 0.0:
        raise FootstepError(
            f"{label}: the {foot.side} foot would cross the {support.side} foot "
            f"(left sole at y = {y_left:.4f} m in the right sole frame)"
        )
    if convex_polygons_intersect(sole_polygon(foot, nao), sole_polygon(support, nao)):
        raise FootstepError(f"{label}: the {foot.side} foot would overlap the {support.side} foot")
