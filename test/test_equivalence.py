"""Item 8: the online walk (node suite) gives the joint commands of ``wpg generate``.

The core test runs the online pipeline without ROS (OnlinePattern + two PikStreams + the
estimator's ZmpStream, the exact code of the nodes) against PatternGenerator.generate; the ROS
test compares the /joint_commands of a suite run on explicit footsteps with the offline run of
the same table, from the plan's start sample on (within 1e-6 rad; we get ~1e-13).
"""

import numpy as np
import pytest

from suite_runs import commands_from_plan_start, footsteps_run  # noqa: F401
from wpg_core.config import load_pattern_params
from wpg_core.footsteps import FootstepTable, initial_stance, plan_from_table
from wpg_core.ik import PrioritizedIK
from wpg_core.online import OnlinePattern
from wpg_core.pattern import PatternGenerator, PikStream, start_configuration
from wpg_core.zmp_streams import ZmpStream

LANDMARK = np.array([1.0, 1.0, 0.5])
#: the seed's forward table, first three steps (bags/footsteps_short.mcap walks these)
SHORT = np.array([[0.0, 0.1125, 0.0], [0.05, -0.1125, 0.0], [0.05, 0.1125, 0.0]])


def _table(steps):
    return FootstepTable(steps=np.asarray(steps, float), landmark=LANDMARK, overrides={},
                         source="test")


@pytest.fixture(scope="module")
def offline(nao):
    gen = PatternGenerator(nao, load_pattern_params())
    return gen.generate(_table(SHORT))


def test_online_core_equals_offline(nao, offline):
    params = load_pattern_params()
    start, extra = 230, 40                       # the plan starts after 230 standing samples
    online = OnlinePattern(params, nao.gravity, initial_stance())
    stance = initial_stance()
    feet = {s: np.array([stance[s].x, stance[s].y, 0.0, stance[s].theta]) for s in stance}
    streams = []
    for _ in range(2):
        ik = PrioritizedIK(nao, params.ik)
        streams.append(PikStream(nao, ik, start_configuration(nao, ik, params, feet, LANDMARK)))
    zmp1 = ZmpStream(nao, params.sample_time, params.zmp_height)
    K = len(offline.times)
    q1, q2 = {}, {}
    for k in range(start + K + extra):
        if k == 3:
            online.schedule.set_plan(plan_from_table(_table(SHORT)), start, online.k1)
        while online.k1 <= k + online.lead:
            s = online.next_stage1()
            res = streams[0].solve(s.com, s.targets.support, s.targets.feet, LANDMARK)
            q1[s.targets.k] = res.q
            for j, z in zmp1.add(s.targets.k, joints=res.q[7:], base=res.q[:7]):
                online.add_zmp_real1(j, z)
        s2 = online.next_stage2()
        q2[s2.targets.k] = streams[1].solve(s2.com, s2.targets.support, s2.targets.feet,
                                            LANDMARK).q
    on1 = np.array([q1[start + i] for i in range(K)])
    on2 = np.array([q2[start + i] for i in range(K)])
    assert np.abs(on1 - offline.stages[0].q).max() < 1e-9
    assert np.abs(on2 - offline.final.q).max() < 1e-9
    # standing before the walk: the still stance itself, up to the stage-2 CoM correction that
    # already previews the walk's first corrections (~1.5e-7 m per sample, one IK step each)
    assert np.abs(q2[start - 1] - offline.final.q[0]).max() < 1e-5


def test_suite_joint_commands_equal_wpg_generate(footsteps_run, offline):  # noqa: F811
    out, summary = footsteps_run
    online = commands_from_plan_start(out / "run.mcap")
    assert online.shape == offline.final.q[:, 7:].shape
    err = np.abs(online - offline.final.q[:, 7:]).max()
    assert err < 1e-6, f"max |online - offline| = {err:.3g} rad"


def test_realtime_suite_gives_the_same_joint_commands(offline, tmp_path):
    """``wpg demo --realtime`` (wall-clock ticks, SCHED_FIFO, the command of tick k + 1 made at
    tick k, the pre-roll spread over a start delay) computes the same walk: the pattern is
    feed-forward, so how late or early a command is made cannot change it."""
    from suite_runs import BAGS, assert_commands_safe, bag_inputs
    from wpg_core.model import NaoModel
    from wpg_ros.recording.run_reader import read_run
    from wpg_ros.runtime.launch import run_suite

    footsteps, _, landmark = bag_inputs(BAGS / "footsteps_short.mcap")
    run_suite(tmp_path, footsteps=footsteps, landmark=landmark, quiet=True, realtime=True)
    online = commands_from_plan_start(tmp_path / "run.mcap")
    assert online.shape == offline.final.q[:, 7:].shape
    err = np.abs(online - offline.final.q[:, 7:]).max()
    assert err < 1e-6, f"max |realtime - offline| = {err:.3g} rad"
    assert_commands_safe(read_run(tmp_path / "run.mcap").series["/joint_commands"], NaoModel())
