"""Any plannable goal walks: a 100 m goal (a ~2 s search of ~2000 steps) is accepted by the
preview controller and walked, however long the planner took (the start waits for it)."""

from __future__ import annotations

import pytest

from wpg_ros.runtime.launch import run_suite


class WalkingError(Exception):
    """Raised once the walk is under way: the test needs no more of a 23-minute walk."""


def test_a_100_m_goal_is_planned_and_walked(tmp_path):
    def under_way(procs, sample):
        raise WalkingError(sample)

    # a refused plan would be a DemoError ("plan refused: plan starts at sample ..., before
    # the frontier ...") before the walk starts
    with pytest.raises(WalkingError):
        run_suite(
            tmp_path,
            goal=(100.0, 0.0, 0.0),
            quiet=True,
            timeout=240.0,
            on_walking=under_way,
            on_walking_sample=200,
        )
