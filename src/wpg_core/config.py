"""The typed loader of the parameter files, and the pattern generator's parameters
(``params/pattern.yaml``).

:func:`from_dict` fills a dataclass from a parsed YAML mapping by its type annotations; it reads
pattern.yaml (here), planner.yaml (``wpg_core.planner.config``), nao.yaml (``wpg_core.model``)
and physics.yaml (``wpg_core.physics.config``). Each section maps onto one frozen dataclass;
unknown keys are refused so that a typo in a parameter file is an error, not a silently ignored
setting. (The ROS parameter files, nodes.yaml and nao_hal.yaml, are rclpy's.)
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import reprlib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .paths import PARAMS_DIR

DEFAULT_PATTERN_PARAMS = PARAMS_DIR / "pattern.yaml"


class ParamsError(ValueError):
    """A parameter file with a missing, unknown or bad value."""


#: a parameter, footstep or obstacle file larger than this is refused unread (bytes): the
#: biggest legitimate one, a 2500-step footstep table, is ~0.1 MB
MAX_FILE_BYTES = 16 * 1024 * 1024


def read_yaml(
    path: str | Path,
    where: str | None = None,
    error: type[Exception] = ParamsError,
    mapping: bool = True,
    empty: dict | None = None,
):
    """The parsed YAML of file ``path``, or ``error`` with one line ``WHERE: reason``.

    The one reader of every parameter, footstep and obstacle file: a missing or unreadable file
    (OSError), one larger than :data:`MAX_FILE_BYTES`, bytes that are not UTF-8 (a binary file),
    a YAML syntax error (line and column), a document nested too deep, and (``mapping``) a
    top-level value that is not a mapping are each one line naming ``where`` (default: the
    path as given). ``empty``: what an empty file means (default: an error if ``mapping``).
    """
    path = Path(path)
    where = str(path) if where is None else where
    try:
        with open(path, "rb") as f:  # bounded: a FIFO or /dev/zero cannot hold it up
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise error(f"{where}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise error(f"{where}: larger than {MAX_FILE_BYTES // (1024 * 1024)} MB")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{where}: not a UTF-8 text file (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None
    try:
        raw = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        reason = exc.problem or exc.context or "syntax error"
        raise error(f"{where}: not valid YAML ({reason}{at})") from None
    except yaml.YAMLError as exc:
        first = (str(exc).strip().splitlines() or ["syntax error"])[0]
        raise error(f"{where}: not valid YAML ({first})") from None
    except RecursionError:
        raise error(f"{where}: not valid YAML (nested too deep)") from None
    if raw is None and empty is not None:
        return dict(empty)
    if mapping and not isinstance(raw, dict):
        raise error(f"{where}: expected a mapping, got {_show(raw)}")
    return raw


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
    end_shift: float = 0.1
    end_hold: float = 0.8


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
    tol_torso: float = 1.0e-3
    torso_roll: float = 0.0
    torso_pitch: float = 0.0
    torso_roll_lean: float = 0.0
    damping_scale: float = 0.01
    contact_height: float = 1.0e-3
    adaptive_damping: bool = True
    step_tolerance: float = 1.0e-7
    velocity_dt: float = 0.01
    cvd_rel: float = 1.0e-3
    sample_iterations: int = 0
    sample_tolerance_scale: float = 5.0


@dataclass(frozen=True)
class GazeParams:
    """The head's aim when the landmark is out of its reach (``wpg_core.gaze_tracking``).

    The same values as the ``head_tracker`` node's parameters of the same names
    (params/nodes.yaml), so that ``wpg generate`` and ``wpg demo`` aim alike.
    """

    head_height: float = 0.42
    angular_speed: float = 1.0
    range_margin: float = 0.05


@dataclass(frozen=True)
class LimitsParams:
    """What ``wpg generate``, ``simulate`` and ``demo`` accept (docs/interfaces.md, CLI)."""

    max_steps: int = 2500
    max_duration: float = 2000.0
    min_landmark_distance: float = 0.15
    landmark_pitch_margin: float = 0.15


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
    gaze: GazeParams = field(default_factory=GazeParams)
    limits: LimitsParams = field(default_factory=LimitsParams)

    def replace(self, **changes: Any) -> PatternParams:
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


class _BadValueError(Exception):
    """A bad value at a key path (``from_dict`` turns it into a one-line ``ParamsError``)."""


def from_dict(cls, raw, where: str = "", error: type[ParamsError] = ParamsError):
    """Build dataclass ``cls`` from ``raw`` (a parsed YAML mapping) by its type annotations.

    Every key must be a field, every field without a default must be given; the values are
    converted and checked by annotation: nested dataclasses, ``int`` (integral), ``float``
    (finite), ``bool``, ``str``, ``X | None``, ``tuple[X, ...]``, fixed ``tuple[X, Y, ...]``,
    ``list[X]`` and ``dict[str, X]`` of any of these. A bad value raises ``error`` with one line
    naming the file ``where`` and the key path, e.g. ``nao.yaml: bodies[3].mass: expected a
    number, got 'x'``.
    """
    try:
        return _dataclass(cls, raw, "")
    except _BadValueError as bad:
        path, message = bad.args
        head = ": ".join(p for p in (where, path) if p) or cls.__name__
        raise error(f"{head}: {message}") from None


@functools.cache
def _hints(cls) -> dict[str, Any]:
    return typing.get_type_hints(cls)


_show = reprlib.repr  # a value in a message: short, one line


def _dataclass(cls, raw, path: str):
    if not isinstance(raw, dict):
        raise _BadValueError(path, f"expected a mapping, got {_show(raw)}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = set(raw) - set(fields)
    if unknown:
        raise _BadValueError(path, f"unknown key(s) {sorted(unknown, key=str)}")
    missing = [
        name
        for name, f in fields.items()
        if name not in raw
        and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise _BadValueError(path, f"missing key(s) {missing}")
    hints = _hints(cls)
    kwargs = {}
    for name, value in raw.items():
        hint, default = hints[name], fields[name].default
        if hint is tuple and isinstance(default, tuple):  # bare: as many numbers as the default
            hint = types.GenericAlias(tuple, (float,) * len(default))
        kwargs[name] = _value(hint, value, f"{path}.{name}" if path else name)
    return cls(**kwargs)


def _value(hint, value, path: str):
    """``value`` converted to annotation ``hint`` (``_BadValueError`` if it cannot be)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return _dataclass(hint, value, path)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        if len(options) != 1:
            raise TypeError(f"from_dict cannot fill {hint!r} ({path})")
        return _value(options[0], value, path)
    if hint is tuple or origin in (tuple, list):
        return _sequence(origin or tuple, args, value, path)
    if origin is dict:
        return _mapping(args[1], value, path)
    if hint in _SCALARS:
        return _SCALARS[hint](value, path)
    if hint is Any:
        return value
    raise TypeError(f"from_dict cannot fill {hint!r} ({path})")


def _sequence(kind: type, args: tuple, value, path: str):
    if not isinstance(value, (list, tuple)):
        raise _BadValueError(path, f"expected a list, got {_show(value)}")
    if kind is list or not args or args[-1] is Ellipsis:  # list[X], tuple[X, ...], bare tuple
        args = (args[0] if args else float,) * len(value)
    elif len(value) != len(args):
        items = "numbers" if set(args) == {float} else "items"
        raise _BadValueError(path, f"expected {len(args)} {items}, got {_show(value)}")
    return kind(_value(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value)))


def _mapping(hint, value, path: str) -> dict:
    if not isinstance(value, dict):
        raise _BadValueError(path, f"expected a mapping, got {_show(value)}")
    for key in value:
        if not isinstance(key, str):
            raise _BadValueError(path, f"keys must be strings, got {key!r}")
    return {key: _value(hint, v, f"{path}.{key}") for key, v in value.items()}


def _bool(value, path: str) -> bool:
    if not isinstance(value, bool):
        raise _BadValueError(path, f"expected true or false, got {_show(value)}")
    return value


def _int(value, path: str) -> int:
    integral = isinstance(value, numbers.Real) and float(value).is_integer()
    if isinstance(value, bool) or not integral:
        raise _BadValueError(path, f"expected an integer, got {_show(value)}")
    return int(value)


def _float(value, path: str) -> float:
    try:
        number = float(value)  # YAML reads 1e-6 (no dot) as a string: float() takes it
    except (TypeError, ValueError):
        number = None
    if number is None or isinstance(value, bool):
        raise _BadValueError(path, f"expected a number, got {_show(value)}")
    if not math.isfinite(number):
        raise _BadValueError(path, f"expected a finite number, got {_show(value)}")
    return number


def _str(value, path: str) -> str:
    if not isinstance(value, str):
        raise _BadValueError(path, f"expected a string, got {_show(value)}")
    return value


_SCALARS = {bool: _bool, int: _int, float: _float, str: _str}


def load_pattern_params(path: str | Path | None = None) -> PatternParams:
    """Read ``params/pattern.yaml`` (or ``path``) into :class:`PatternParams`."""
    where = str(path) if path is not None else DEFAULT_PATTERN_PARAMS.name
    path = Path(path) if path is not None else DEFAULT_PATTERN_PARAMS
    raw = read_yaml(path, where, empty={})
    params = from_dict(PatternParams, raw, where)
    if params.swing.profile not in ("cubic", "linear"):
        raise ParamsError(f"{where}: swing.profile must be cubic or linear")
    if params.ik.solver not in ("qp", "nullspace"):
        raise ParamsError(f"{where}: ik.solver must be qp or nullspace")
    lim, gaze = params.limits, params.gaze
    for key, value in (
        ("limits.max_steps", lim.max_steps),
        ("limits.max_duration", lim.max_duration),
        ("limits.min_landmark_distance", lim.min_landmark_distance),
        ("limits.landmark_pitch_margin", lim.landmark_pitch_margin),
        ("gaze.head_height", gaze.head_height),
        ("gaze.angular_speed", gaze.angular_speed),
    ):
        if not value > 0:
            raise ParamsError(f"{where}: {key} must be positive, got {value}")
    if not 0.0 <= gaze.range_margin < 0.5:
        raise ParamsError(f"{where}: gaze.range_margin must be in [0, 0.5) rad")
    return params
