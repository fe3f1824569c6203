"""The planner's parameters: :class:`PlannerLimits` (the ROS node's step limits) and
:class:`PlannerConfig` (params/planner.yaml, read by :func:`wpg_core.config.from_dict`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from ..config import ParamsError, from_dict, read_yaml
from ..footsteps import FootstepError
from ..model import PARAMS_DIR
from .errors import PlannerError

PLANNER_PARAMS = PARAMS_DIR / "planner.yaml"


@dataclass(frozen=True)
class PlannerLimits:
    """Largest motion per step (the ROS node's parameters, params/nodes.yaml): clip the lattice."""

    max_forward: float = 0.05  # m per step
    max_backward: float = 0.03  # m per step
    max_lateral: float = 0.01  # m per step of the mid-stance frame (feet open by twice this)
    max_turn: float = 0.15  # rad per step
    separation: float = 0.1  # m between the sole origins standing side by side

    @classmethod
    def from_dict(cls, d: dict | None) -> PlannerLimits:
        d = dict(d or {})
        vals = {k: float(d[k]) for k in cls.__dataclass_fields__ if k in d}
        lim = cls(**vals)
        for k, v in vars(lim).items():
            if not (math.isfinite(v) and v > 0.0):
                raise FootstepError(f"planner limit {k} = {v} must be a positive number")
        return lim


@dataclass(frozen=True)
class StepRange:
    """One coordinate of the step lattice: ``n`` values from ``min`` to ``max`` (all three
    required in the file)."""

    min: float = 0.0
    max: float = 0.0
    n: int = 1


@dataclass(frozen=True)
class StepCosts:
    """Cost of a step, in steps (params/planner.yaml ``costs``)."""

    step: float = 1.0  # a plain forward step
    backward: float = 20.0  # per m of backward x
    side: float = 20.0  # per m that y opens wider than ``separation``
    turn: float = 1.5  # per rad of |θ|
    head_yaw: float = 3.0  # per rad of head yaw beyond the HeadYaw range


@dataclass(frozen=True)
class FloorGridParams:
    """The floor grid of obstacle clearance and path distance (params/planner.yaml ``grid``)."""

    resolution: float = 0.04  # m per cell
    pad: float = 0.8  # m around the start, the goal and the obstacles
    sole_disks: int = 2  # disks along the sole that cover it for the clearance test


@dataclass(frozen=True)
class WalkPace:
    """The pace of the walks a planner file plans (params/planner*.yaml ``pace``): footstep-table
    overrides (:data:`wpg_core.footsteps.OVERRIDE_KEYS`) that a planned or a /cmd_vel walk
    carries into its table; a key left null keeps params/pattern.yaml's value."""

    t_ss: float | None = None  # s, single support
    t_ds: float | None = None  # s, double support
    z_c: float | None = None  # m, CoM height
    elevation_ratio: float | None = None  # z_elev / z_c of the swing foot

    def overrides(self) -> dict[str, float]:
        """The footstep-table keys this pace sets (none: the pattern's own pace)."""
        return {k: float(v) for k, v in dataclasses.asdict(self).items() if v is not None}

    def step_period(self, timing) -> float:
        """T_step = t_ss + t_ds (s), each from this pace or else ``timing`` (PatternParams')."""
        t_ss = timing.t_ss if self.t_ss is None else self.t_ss
        return t_ss + (timing.t_ds if self.t_ds is None else self.t_ds)


@dataclass(frozen=True)
class PlannerConfig:
    """params/planner.yaml, typed (the defaults are that file's values)."""

    step_x: StepRange = field(default_factory=lambda: StepRange(-0.03, 0.06, 4))
    step_y: StepRange = field(default_factory=lambda: StepRange(0.10, 0.12, 3))
    step_theta: StepRange = field(default_factory=lambda: StepRange(-0.15, 0.45, 5))
    separation: float = 0.1
    margin: float = 0.02
    costs: StepCosts = field(default_factory=StepCosts)
    head_yaw_range: float | None = None
    heuristic_weight: float = 2.0
    heuristic_slack: float = 1.05
    estimate_weight: float = 1.0
    max_expansions: int = 30000
    resolution: tuple = (0.02, 0.02, 0.1)
    grid: FloorGridParams = field(default_factory=FloorGridParams)
    pace: WalkPace = field(default_factory=WalkPace)
    # /cmd_vel step limits that go with this file's lattice and pace (wpg_core.velocity; the
    # footstep_planner node takes its own from params/nodes.yaml); None: PlannerLimits' defaults
    cmd_vel: dict[str, float] | None = None

    def cmd_vel_limits(self) -> PlannerLimits:
        """The /cmd_vel step limits of this file (:attr:`cmd_vel`), checked."""
        return PlannerLimits.from_dict(self.cmd_vel)

    def clipped(self, limits: PlannerLimits) -> PlannerConfig:
        """The lattice clipped to ``limits`` (and its separation)."""
        x, y, t = self.step_x, self.step_y, self.step_theta
        sep = limits.separation
        return dataclasses.replace(
            self,
            step_x=StepRange(max(x.min, -limits.max_backward), min(x.max, limits.max_forward), x.n),
            step_y=StepRange(sep, max(sep, min(y.max, sep + 2.0 * limits.max_lateral)), y.n),
            step_theta=StepRange(max(t.min, -limits.max_turn), min(t.max, limits.max_turn), t.n),
            separation=sep,
        )


_STEP_RANGES = ("step_x", "step_y", "step_theta")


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
    raw = read_yaml(path, str(path), PlannerError, empty={})
    try:
        return _checked(raw)
    except ParamsError as exc:
        raise PlannerError(f"{path}: {exc}") from None
    except (TypeError, ValueError) as exc:  # from_dict's int and tuple fields let these out
        raise PlannerError(f"{path}: bad planner parameter ({exc})") from None


def _checked(raw) -> PlannerConfig:
    """``raw`` as a PlannerConfig, with the bounds the typed loader does not know."""
    if isinstance(raw, dict):
        for key in _STEP_RANGES:
            if isinstance(raw.get(key), dict) and {"min", "max", "n"} - set(raw[key]):
                raise ParamsError(f"{key}: needs min, max and n, got {raw[key]!r}")
    cfg = from_dict(PlannerConfig, raw)
    for key in _STEP_RANGES:
        r = getattr(cfg, key)
        if not (r.min <= r.max and r.n >= 1):
            raise ParamsError(f"{key} = {raw[key]!r} needs min <= max and n >= 1")
    g = cfg.grid
    if not (g.resolution > 0 and g.pad >= 0 and g.sole_disks >= 1):
        raise ParamsError(
            f"grid = {raw['grid']!r} needs resolution > 0, pad >= 0 and sole_disks >= 1"
        )
    if cfg.head_yaw_range is not None:
        value = cfg.head_yaw_range
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise ParamsError(f"head_yaw_range: expected a finite number or null, got {value!r}")
        cfg = dataclasses.replace(cfg, head_yaw_range=float(value))
    for key in ("heuristic_weight", "heuristic_slack"):
        if getattr(cfg, key) < 1.0:
            raise ParamsError(f"{key} must be >= 1")
    for key, value in cfg.pace.overrides().items():
        if not value > 0.0:
            raise ParamsError(f"pace.{key} = {value} must be positive")
    if cfg.cmd_vel is not None:
        unknown = sorted(set(cfg.cmd_vel) - set(PlannerLimits.__dataclass_fields__))
        if unknown:
            raise ParamsError(f"cmd_vel: unknown key(s) {unknown}")
        try:
            cfg.cmd_vel_limits()
        except FootstepError as exc:
            raise ParamsError(f"cmd_vel: {exc}") from None
    return cfg
