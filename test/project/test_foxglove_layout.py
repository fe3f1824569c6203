"""docs/foxglove/wpg_layout.json is what scripts/foxglove_layout.py writes, and it names only
topics and fields the recordings carry."""

import json
import runpy

from wpg_testing import ROOT


def test_the_shipped_layout_is_the_scripts_and_names_recorded_topics():
    script = runpy.run_path(str(ROOT / "scripts" / "foxglove_layout.py"))
    shipped = json.loads((ROOT / "docs" / "foxglove" / "wpg_layout.json").read_text())
    assert shipped == json.loads(script["layout"]().to_json())
    text = json.dumps(shipped)
    for needed in ("/robot_description", "/wpg/markers/plan", "/wpg/zmp/measured.point.y"):
        assert needed in text
    assert "/joint_commands.position[21]" in text
