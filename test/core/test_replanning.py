"""wpg_core.replanning: when a plan request becomes a plan, and from which sample (no ROS)."""

from __future__ import annotations

import threading

import pytest

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import Footstep
from wpg_core.model import NaoModel
from wpg_core.planner import PlannerLimits
from wpg_core.replanning import PlannerState, PlanRequest, Replanner

MARGIN, LEAD = 20, 40
PATTERN = load_pattern_params()
NAO = NaoModel()
#: two forward steps from the initial stance (right at y = 0, left at y = 0.1)
STEPS = [Footstep("left", 0.05, 0.1, 0.0), Footstep("right", 0.1, 0.0, 0.0)]


class Recorder:
    def __init__(self):
        self.reports, self.plans = [], []
        self.woken = threading.Event()

    def report(self, level, message, **values):
        self.reports.append((level, message))

    def publish(self, plan, start):
        self.plans.append((plan, start))


@pytest.fixture
def replanner():
    rec = Recorder()
    state = PlannerState(PATTERN, NAO, PlannerLimits(), MARGIN)
    r = Replanner(state, LEAD, 0.7, 4, report=rec.report, publish=rec.publish, wake=rec.woken.set)
    yield r, rec
    r.close()


def test_a_request_waits_for_the_pipeline_then_starts_margin_after_the_frontier(replanner):
    r, rec = replanner
    r.submit(PlanRequest("two steps", lambda stance, first: STEPS))
    assert rec.plans == [] and "waiting for the pipeline" in rec.reports[-1][1]
    r.tick(1000)
    [(plan, start)] = rec.plans
    assert start == 1000 + 1 + MARGIN  # the sample after the frontier, + margin
    assert plan.steps == STEPS
    # one boundary (end of single support) per step, in order, inside the walk
    b = r.state.boundaries
    assert len(b) == 2 and start < b[0] < b[1] < r.state.end


def test_a_slow_search_from_standing_starts_after_the_frontier_however_long_it_took(replanner):
    """Any plannable goal walks: the search ends 400 samples after its cut, and the plan starts
    at the frontier of that moment + margin, not at the cut it was searched for."""
    r, rec = replanner
    release = threading.Event()

    def slow(stance, first):
        release.wait(10.0)
        return STEPS

    r.tick(100)
    r.submit(PlanRequest("slow goal", slow, slow=True))
    assert rec.plans == [] and rec.reports[-1][1] == "slow goal: planning"
    for frontier in range(101, 501):  # the walk's ticks go on while it searches
        r.tick(frontier)
    release.set()
    assert rec.woken.wait(10.0)
    r.search_done()
    [(plan, start)] = rec.plans
    assert start == 500 + 1 + MARGIN > 100 + 1 + MARGIN + LEAD
    assert r.state.start == start and plan.steps == STEPS


def test_at_the_goal_nothing_is_published(replanner):
    r, rec = replanner
    r.tick(50)
    r.submit(PlanRequest("here", lambda stance, first: []))
    assert rec.plans == [] and rec.reports[-1] == ("OK", "here: standing still")


def test_a_failed_request_is_an_error_and_the_robot_keeps_standing(replanner):
    from wpg_core.footsteps import FootstepError

    def bad(stance, first):
        raise FootstepError("step 1 out of reach")

    r, rec = replanner
    r.tick(50)
    r.submit(PlanRequest("bad", bad))
    assert rec.plans == [] and rec.reports[-1] == ("ERROR", "bad refused: step 1 out of reach")
    assert r.state.plan is None
