"""``wpg demo --planner FILE``: the suite walks at a planner file's pace. What the nodes get is
params/pattern.yaml with the file's ``pace`` keys (checked here key by key against the two YAML
files read directly), written to OUT/pattern.yaml, and footstep_planner the file's /cmd_vel
limits; no node process is started here."""

import yaml

from wpg_core.config import load_pattern_params
from wpg_core.paths import PARAMS_DIR
from wpg_ros.cli.demo import _pace_params, load_pace

FAST = PARAMS_DIR / "planner_fast.yaml"


def test_the_pace_file_becomes_every_nodes_pattern(tmp_path):
    raw = yaml.safe_load(FAST.read_text())
    base = yaml.safe_load((PARAMS_DIR / "pattern.yaml").read_text())
    pattern, limits = load_pace(FAST)
    params = _pace_params(tmp_path, pattern, limits)
    written = load_pattern_params(tmp_path / "pattern.yaml")
    assert written == pattern
    pace = raw["pace"]
    assert written.timing.t_ss == pace["t_ss"] and written.timing.t_ds == pace["t_ds"]
    assert written.com_height == pace["z_c"]
    assert written.swing.elevation_ratio == pace["elevation_ratio"]
    # everything else as params/pattern.yaml
    assert written.sample_time == base["sample_time"]
    assert written.preview.horizon == base["preview"]["horizon"]
    assert written.timing.start_hold == base["timing"]["start_hold"]
    for name in ("preview_controller", "pik_stage1", "pik_stage2", "footstep_planner"):
        assert params[name]["pattern_params"] == str((tmp_path / "pattern.yaml").resolve())
    for key, value in raw["cmd_vel"].items():
        assert params["footstep_planner"][key] == value


def test_without_a_file_the_defaults_stand():
    pattern, limits = load_pace(None)
    assert pattern == load_pattern_params(None)
    node = yaml.safe_load((PARAMS_DIR / "nodes.yaml").read_text())["footstep_planner"]
    assert limits.max_lateral == node["ros__parameters"]["max_lateral"]
