"""``wpg plan --planner params/planner_fast.yaml`` (issue #13 item 7): the planned table carries
the planner file's pace, so ``wpg generate``/``simulate --footsteps`` walk it at that pace; the
default planner file writes none (the pattern's own pace)."""

import yaml

from wpg_core.paths import PARAMS_DIR
from wpg_ros.cli.main import main


def _plan(tmp_path, *extra) -> dict:
    out = tmp_path / "plan.yaml"
    assert main(["plan", "--goal", "0.6", "0", "0", *extra, "--out", str(out)]) == 0
    return yaml.safe_load(out.read_text(encoding="utf-8"))


def test_fast_planner_writes_its_pace_and_longer_steps(tmp_path):
    fast_file = yaml.safe_load((PARAMS_DIR / "planner_fast.yaml").read_text(encoding="utf-8"))
    fast = _plan(tmp_path, "--planner", str(PARAMS_DIR / "planner_fast.yaml"))
    assert {k: fast[k] for k in fast_file["pace"]} == fast_file["pace"]
    xs = [row[0] for row in fast["steps"]]
    assert max(xs) == fast_file["step_x"]["max"]
    slow = _plan(tmp_path)
    assert set(slow) == {"steps"}
    # the same 0.6 m in fewer, longer steps
    assert len(fast["steps"]) < len(slow["steps"])
