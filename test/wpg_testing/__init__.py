"""Helpers shared by the test rooms (and bench/ros.py), imported as ``wpg_testing.*``.

``test/`` is on the import path through pytest's ``pythonpath`` setting (pyproject.toml
``[tool.pytest.ini_options]``): no test edits the path itself. Fixtures live in the
``conftest.py`` of the room that uses them; this package holds the plain classes and functions.

* :mod:`wpg_testing.ros` -- an isolated DDS graph with a probe node (multi-process ROS tests);
* :mod:`wpg_testing.inprocess` -- nodes of the suite built in the test process;
* :mod:`wpg_testing.suite` -- what the suite tests read from a run (bags, commands);
* :mod:`wpg_testing.walks` -- the short walk the equivalence tests share.
"""

from pathlib import Path

#: the checkout (test/wpg_testing/__init__.py -> parents[2])
ROOT = Path(__file__).resolve().parents[2]

#: the keys summary.json must have at least (the contract's list, written here from it, not from
#: the code: ``wpg generate`` and ``wpg demo`` are both checked against it)
SUMMARY_KEYS = {
    "samples",
    "sample_time",
    "compute_time_s",
    "zmp_error_stage1",
    "zmp_error_stage2",
    "support_margin_min",
    "joint_limit_violations",
    "gaze_error_max_deg",
    "foot_placement_error_max",
}
