"""One typed loader (wpg_core.config.from_dict) reads nao.yaml, physics.yaml, planner.yaml and
pattern.yaml: a bad file is refused with one line naming the file and the key path; a good copy
loads equal to the original."""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pytest
import yaml

from wpg_core.config import ParamsError, from_dict, load_pattern_params
from wpg_core.model import ModelError, load_params
from wpg_core.paths import PARAMS_DIR
from wpg_core.physics.config import PhysicsParamsError, load_physics_params
from wpg_core.planner import PlannerError, load_planner_config

NAN = float("nan")

#: file -> (loader, the error it raises)
LOADERS = {
    "nao.yaml": (load_params, ModelError),
    "physics.yaml": (load_physics_params, PhysicsParamsError),
    "planner.yaml": (load_planner_config, PlannerError),
    "pattern.yaml": (load_pattern_params, ParamsError),
}


def _raw(name: str) -> dict:
    return yaml.safe_load((PARAMS_DIR / name).read_text(encoding="utf-8"))


def _write(tmp_path, name: str, raw: dict):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


DELETE = object()


def _set(raw: dict, keys: tuple, value) -> None:
    """``raw[k0][k1]...[kn] = value``; the value ``DELETE`` removes the key instead."""
    for k in keys[:-1]:
        raw = raw[k]
    if value is DELETE:
        del raw[keys[-1]]
    else:
        raw[keys[-1]] = value


BAD = [
    # nao.yaml
    ("nao.yaml", ("gravty",), 9.81, r"nao\.yaml: unknown key\(s\) \['gravty'\]$"),
    (
        "nao.yaml",
        ("bodies", 3, "mass"),
        "x",
        r"nao\.yaml: bodies\[3\]\.mass: expected a number, "
        r"got 'x'$",
    ),
    (
        "nao.yaml",
        ("bodies", 4, "com", 1),
        NAN,
        r"nao\.yaml: bodies\[4\]\.com\[1\]: expected a "
        r"finite number, got nan$",
    ),
    ("nao.yaml", ("sole",), DELETE, r"nao\.yaml: missing key\(s\) \['sole'\]$"),
    (
        "nao.yaml",
        ("bodies", 2, "velocity_limit"),
        DELETE,
        r"nao\.yaml: bodies\[2\]: missing key\(s\) \['velocity_limit'\]$",
    ),
    (
        "nao.yaml",
        ("bodies", 2, "masss"),
        1.0,
        r"nao\.yaml: bodies\[2\]: unknown key\(s\) "
        r"\['masss'\]$",
    ),
    (
        "nao.yaml",
        ("frames", "head", "placement"),
        [0, 0],
        r"nao\.yaml: frames\.head\.placement: "
        r"expected 3 numbers, got \[0, 0\]$",
    ),
    (
        "nao.yaml",
        ("bodies", 6, "inertia", 2),
        [1, 2],
        r"nao\.yaml: bodies\[6\]\.inertia\[2\]: "
        r"expected 3 numbers",
    ),
    ("nao.yaml", ("bodies", 1, "id"), 2.5, r"bodies\[1\]\.id: expected an integer, got 2\.5$"),
    ("nao.yaml", ("bodies", 1, "joint"), 7, r"bodies\[1\]\.joint: expected a string, got 7$"),
    (
        "nao.yaml",
        ("couple_hip_yaw_pitch",),
        "yes",
        r"couple_hip_yaw_pitch: expected true or "
        r"false, got 'yes'$",
    ),
    ("nao.yaml", ("fsr", "left", 0), [0.07, "a"], r"fsr\.left\[0\]\[1\]: expected a number"),
    ("nao.yaml", ("bodies",), {"id": 1}, r"nao\.yaml: bodies: expected a list, got \{'id': 1\}$"),
    # the checks after the typed reading
    ("nao.yaml", ("bodies", 5, "mass"), -1.0, r"nao\.yaml: body 6: mass must be positive$"),
    ("nao.yaml", ("bodies", 5, "id"), 7, r"body ids must be 1\.\.N in order"),
    ("nao.yaml", ("frames", "head", "body"), 99, r"frame head is on body 99"),
    ("nao.yaml", ("frames", "head"), DELETE, r"frames \['head'\] are missing$"),
    # physics.yaml
    ("physics.yaml", ("timestepp",), 0.001, r"physics\.yaml: unknown key\(s\) \['timestepp'\]$"),
    (
        "physics.yaml",
        ("servo_groups", "leg_roll", "kp"),
        "x",
        r"physics\.yaml: servo_groups\.leg_roll\.kp: expected a number, got 'x'$",
    ),
    (
        "physics.yaml",
        ("contact", "solref", 0),
        NAN,
        r"physics\.yaml: contact\.solref\[0\]: expected a finite number, got nan$",
    ),
    (
        "physics.yaml",
        ("fall", "tilt_deg"),
        DELETE,
        r"physics\.yaml: fall: missing key\(s\) \['tilt_deg'\]$",
    ),
    (
        "physics.yaml",
        ("motors", "re_max_24", "torque"),
        1.0,
        r"physics\.yaml: motors\.re_max_24: unknown key\(s\) \['torque'\]$",
    ),
    (
        "physics.yaml",
        ("servo_groups", "arm_a", "joints"),
        "HeadYaw",
        r"physics\.yaml: servo_groups\.arm_a\.joints: expected a list, got 'HeadYaw'$",
    ),
    ("physics.yaml", ("solver_iterations",), 1.5, r"solver_iterations: expected an integer"),
    (
        "physics.yaml",
        ("contact", "body_floor"),
        "no",
        r"contact\.body_floor: expected true or "
        r"false, got 'no'$",
    ),
    ("physics.yaml", ("imu_position",), [0.0, 0.0], r"imu_position: expected 3 numbers"),
    (
        "physics.yaml",
        ("servo_groups", "arm_b", "motor"),
        "re_max_99",
        r"servo group arm_b: unknown motor 're_max_99'$",
    ),
    (
        "physics.yaml",
        ("servo_groups", "arm_b", "kp"),
        0.0,
        r"servo group arm_b: kp must be a positive number, got 0\.0$",
    ),
    # planner.yaml (PlannerError: the file's path, then the key)
    (
        "planner.yaml",
        ("marginn",),
        0.02,
        r"planner\.yaml: PlannerConfig: unknown key\(s\) \['marginn'\]$",
    ),
    (
        "planner.yaml",
        ("costs", "turn"),
        "x",
        r"planner\.yaml: costs\.turn: expected a number, "
        r"got 'x'$",
    ),
    (
        "planner.yaml",
        ("heuristic_weight",),
        NAN,
        r"planner\.yaml: heuristic_weight: expected a "
        r"finite number, got nan$",
    ),
    ("planner.yaml", ("step_x", "n"), DELETE, r"planner\.yaml: step_x: needs min, max and n"),
    (
        "planner.yaml",
        ("grid", "sole_disks"),
        1.5,
        r"grid\.sole_disks: expected an integer, "
        r"got 1\.5$",
    ),
    ("planner.yaml", ("grid", "size"), 3, r"grid: unknown key\(s\) \['size'\]$"),
    ("planner.yaml", ("resolution",), [0.02, 0.02], r"resolution: expected 3 numbers"),
    (
        "planner.yaml",
        ("head_yaw_range",),
        "wide",
        r"head_yaw_range: expected a number, "
        r"got 'wide'$",
    ),
    # pattern.yaml
    (
        "pattern.yaml",
        ("ik", "solverr"),
        "qp",
        r"pattern\.yaml: ik: unknown key\(s\) "
        r"\['solverr'\]$",
    ),
    (
        "pattern.yaml",
        ("preview", "horizon"),
        "x",
        r"pattern\.yaml: preview\.horizon: expected an "
        r"integer, got 'x'$",
    ),
    (
        "pattern.yaml",
        ("timing", "t_ss"),
        NAN,
        r"pattern\.yaml: timing\.t_ss: expected a finite "
        r"number, got nan$",
    ),
    ("pattern.yaml", ("swing",), [1], r"pattern\.yaml: swing: expected a mapping, got \[1\]$"),
    ("pattern.yaml", ("landmark",), [1.0, 2.0], r"pattern\.yaml: landmark: expected 3 numbers"),
    (
        "pattern.yaml",
        ("ik", "adaptive_damping"),
        1,
        r"ik\.adaptive_damping: expected true or "
        r"false, got 1$",
    ),
]


@pytest.mark.parametrize(
    "name, keys, value, message", BAD, ids=[f"{b[0]}:{'.'.join(map(str, b[1]))}" for b in BAD]
)
def test_a_bad_file_is_refused_in_one_line_naming_the_key(tmp_path, name, keys, value, message):
    load, error = LOADERS[name]
    raw = _raw(name)
    _set(raw, keys, value)
    with pytest.raises(error, match=message) as info:
        load(_write(tmp_path, name, raw))
    assert "\n" not in str(info.value)


def test_the_module_errors_are_params_errors():
    assert issubclass(ModelError, ParamsError) and issubclass(PhysicsParamsError, ParamsError)


def _plain(params) -> dict:
    out = dataclasses.asdict(params)
    out.pop("source", None)
    return out


@pytest.mark.parametrize("name", sorted(LOADERS))
def test_a_good_copy_loads_equal_to_the_original(tmp_path, name):
    load, _ = LOADERS[name]
    copied = load(_write(tmp_path, name, copy.deepcopy(_raw(name))))
    np.testing.assert_equal(_plain(copied), _plain(load(PARAMS_DIR / name)))


def test_an_empty_file_is_refused(tmp_path):
    (tmp_path / "nao.yaml").write_text("", encoding="utf-8")
    with pytest.raises(ModelError, match=r"^nao\.yaml: expected a mapping, got None$"):
        load_params(tmp_path / "nao.yaml")


# -- from_dict's kinds beyond what the four files use --------------------------------------------
@dataclass(frozen=True)
class Point:
    x: float
    label: str | None = None


@dataclass(frozen=True)
class Everything:
    points: list[Point]
    weights: dict[str, float] = field(default_factory=dict)
    rows: dict[str, list[float]] = field(default_factory=dict)
    pair: tuple[int, str] = (0, "")
    flag: bool = False


def test_from_dict_fills_lists_dicts_optionals_and_fixed_tuples():
    got = from_dict(
        Everything,
        {
            "points": [{"x": 1}, {"x": "2.5", "label": "b"}],
            "weights": {"a": 1, "b": 1e-3},
            "rows": {"r": [1, 2]},
            "pair": [3, "three"],
            "flag": True,
        },
    )
    assert got == Everything(
        [Point(1.0), Point(2.5, "b")], {"a": 1.0, "b": 0.001}, {"r": [1.0, 2.0]}, (3, "three"), True
    )
    assert type(got.points[0].x) is float and type(got.pair[0]) is int


@pytest.mark.parametrize(
    "raw, message",
    [
        ({}, r"^Everything: missing key\(s\) \['points'\]$"),
        ({"points": [{"x": 1}, {"y": 2}]}, r"^f\.yaml: points\[1\]: unknown key\(s\) \['y'\]$"),
        ({"points": [{"x": 1, "label": 3}]}, r"^f\.yaml: points\[0\]\.label: expected a string"),
        ({"points": [], "weights": {"a": math.inf}}, r"^f\.yaml: weights\.a: expected a finite"),
        ({"points": [], "weights": {1: 2.0}}, r"^f\.yaml: weights: keys must be strings, got 1$"),
        ({"points": [], "rows": {"r": [1, None]}}, r"^f\.yaml: rows\.r\[1\]: expected a number"),
        ({"points": [], "pair": [1, 2]}, r"^f\.yaml: pair\[1\]: expected a string, got 2$"),
        ({"points": [], "pair": [1]}, r"^f\.yaml: pair: expected 2 items, got \[1\]$"),
        ({"points": [], "flag": "true"}, r"^f\.yaml: flag: expected true or false, got 'true'$"),
    ],
)
def test_from_dict_names_the_key_path(raw, message):
    where = "" if not raw else "f.yaml"
    with pytest.raises(ParamsError, match=message):
        from_dict(Everything, raw, where)
