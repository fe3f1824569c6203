"""The multi-process room: every test here starts the node suite as processes (``run_suite``,
``wpg demo``) and is marked ``suite`` (``pytest -m "not suite"`` runs the rest, in well under a
minute); and the session's runs of the suite shared by test_equivalence, test_bags and test_demo
(each run starts every node as its own process and walks once, ~15-20 s on 2 cores)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from wpg_testing import ROOT
from wpg_testing.suite import BAGS, bag_inputs

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items):
    # (a conftest's hook sees every collected item, not only this folder's)
    for item in items:
        if HERE in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.suite)


@pytest.fixture(scope="session")
def footsteps_run(tmp_path_factory):
    """The inputs of bags/footsteps_short.mcap walked by the suite (run_suite): (out, summary)."""
    from wpg_ros.runtime.launch import run_suite

    footsteps, _, landmark = bag_inputs(BAGS / "footsteps_short.mcap")
    out = tmp_path_factory.mktemp("footsteps_run")
    summary = run_suite(out, footsteps=footsteps, landmark=landmark, quiet=True)
    return out, summary


@pytest.fixture(scope="session")
def goal_run(tmp_path_factory):
    """``wpg demo`` on the goal and landmark of bags/goal_short.mcap (the console script):
    (out, the finished process)."""
    _, goal, landmark = bag_inputs(BAGS / "goal_short.mcap")
    out = tmp_path_factory.mktemp("goal_run")
    proc = subprocess.run(
        [
            str(ROOT / ".venv/bin/wpg"),
            "demo",
            "--goal",
            *map(str, goal),
            "--landmark",
            *map(str, landmark),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=400,
    )
    return out, proc
