"""Typed parameters of the pattern generator, loaded from ``params/pattern.yaml``.

Each section of the YAML maps onto one frozen dataclass; unknown keys are refused so that a typo
in a parameter file is an error, not a silently ignored setting.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .paths import PARAMS_DIR

DEFAULT_PATTERN_PARAMS = PARAMS_DIR / "pattern.yaml"


class ParamsError(ValueError):
    """A parameter file with a missing, unknown or bad value."""


@dataclass(frozen=True)
class PreviewParams:
    """Weights and horizon of Kajita's preview controller (eq. 2.137).

    ``r_correction`` and ``correction_inertia`` (κ) are the second (stage-2) controller's: its
    own R and a cart-table height z_c (1 + κ), κ the CoM correction's share of centroidal
    angular momentum (params/pattern.yaml explains both; pinned in test_pattern.py).
    """

    q_e: float = 1.0
    q_x: float = 0.0
    r: float = 1.0e-6
    horizon: int = 160
    r_correction: float = 1.0e-6
    correction_inertia: float = 0.0


@dataclass(frozen=True)
class TimingParams:
    """Phase durations of the walk (s): Fig. 3.3 plus the start and end phases."""

    t_ss: float = 0.6
    t_ds: float = 0.1
    start_hold: float = 1.6
    start_shift: float = 0.3
    end_shift: float = 0.3
    end_hold: float = 0.6


@dataclass(frozen=True)
class SwingParams:
    """Floating-foot trajectory (sec. 3.4.1)."""

    profile: str = "cubic"
    elevation_ratio: float = 0.15


@dataclass(frozen=True)
class IKParams:
    """Prioritized IK settings (ch. 4 table below Table 4-2, plus our additions).

    See ``wpg_core.ik`` for why the per-task tolerances replace cvTol, why ``warm_gain`` is 1.0
    and how ``damping`` is scaled; ``params/pattern.yaml`` comments every value.
    """

    solver: str = "qp"
    cv_tol: float = 0.01
    cvd_tol: float = 1.0e-6
    cv_gain: float = 0.5
    try_max: int = 500
    damping: float = 0.5
    collision_security: float = 0.03
    collision_influence: float = 0.04
    collision_gain: float = 0.005
    balance_margin: float = 0.0
    static_balance_single_support: bool = False
    regularization: float = 2.5e-5
    posture_gain: float = 0.05
    warm_gain: float = 1.0
    tol_position: float = 1.0e-4
    tol_orientation: float = 1.0e-3
    tol_gaze: float = 1.0e-3
    damping_scale: float = 0.01
    contact_height: float = 1.0e-3
    adaptive_damping: bool = True
    step_tolerance: float = 1.0e-7
    velocity_dt: float = 0.01
    cvd_rel: float = 1.0e-3
    sample_iterations: int = 0
    sample_tolerance_scale: float = 5.0


@dataclass(frozen=True)
class PatternParams:
    """Everything ``params/pattern.yaml`` holds."""

    sample_time: float = 0.01
    com_height: float = 0.25
    zmp_height: float = 0.0
    preview: PreviewParams = field(default_factory=PreviewParams)
    timing: TimingParams = field(default_factory=TimingParams)
    swing: SwingParams = field(default_factory=SwingParams)
    ik: IKParams = field(default_factory=IKParams)
    landmark: tuple[float, float, float] = (1.0, 1.0, 0.5)

    def replace(self, **changes: Any) -> "PatternParams":
        """A copy with top-level fields or ``section.field`` keys changed."""
        return from_dict(PatternParams, _merge(dataclasses.asdict(self), changes))


def _merge(base: dict, changes: dict) -> dict:
    out = dict(base)
    for key, value in changes.items():
        if "." in key:
            section, sub = key.split(".", 1)
            out[section] = _merge(out.get(section, {}), {sub: value})
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _default_of(f: dataclasses.Field) -> Any:
    """The value of ``f``'s default factory (every params field has a default or a factory)."""
    if f.default_factory is dataclasses.MISSING:
        raise TypeError(f"params field {f.name!r} has neither a default nor a default factory")
    return f.default_factory()


def from_dict(cls, raw: dict, where: str = ""):
    """Build dataclass ``cls`` from ``raw``, converting nested sections and checking types."""
    if not isinstance(raw, dict):
        raise ParamsError(f"{where or cls.__name__}: expected a mapping, got {raw!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(raw) - set(fields)
    if unknown:
        raise ParamsError(f"{where or cls.__name__}: unknown key(s) {sorted(unknown)}")
    kwargs = {}
    for name, value in raw.items():
        f = fields[name]
        default = f.default if f.default is not dataclasses.MISSING else _default_of(f)
        label = f"{where}.{name}" if where else name
        if dataclasses.is_dataclass(default):
            kwargs[name] = from_dict(type(default), value, label)
        elif isinstance(default, bool):
            kwargs[name] = bool(value)
        elif isinstance(default, int):
            if isinstance(value, bool) or int(value) != value:
                raise ParamsError(f"{label}: expected an integer, got {value!r}")
            kwargs[name] = int(value)
        elif isinstance(default, float):
            try:
                kwargs[name] = float(value)
            except (TypeError, ValueError):
                raise ParamsError(f"{label}: expected a number, got {value!r}") from None
            if kwargs[name] != kwargs[name] or abs(kwargs[name]) == float("inf"):
                raise ParamsError(f"{label}: expected a finite number, got {value!r}")
        elif isinstance(default, tuple):
            kwargs[name] = tuple(float(v) for v in value)
            if len(kwargs[name]) != len(default):
                raise ParamsError(f"{label}: expected {len(default)} numbers, got {value!r}")
        else:
            kwargs[name] = value
    return cls(**kwargs)


def load_pattern_params(path: str | Path | None = None) -> PatternParams:
    """Read ``params/pattern.yaml`` (or ``path``) into :class:`PatternParams`."""
    path = Path(path) if path is not None else DEFAULT_PATTERN_PARAMS
    with open(path, encoding="utf-8") as f:
        raw = yaml.safe_load(f) or {}
    params = from_dict(PatternParams, raw, path.name)
    if params.swing.profile not in ("cubic", "linear"):
        raise ParamsError(f"{path.name}: swing.profile must be cubic or linear")
    if params.ik.solver not in ("qp", "nullspace"):
        raise ParamsError(f"{path.name}: ik.solver must be qp or nullspace")
    return params
