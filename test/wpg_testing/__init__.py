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
