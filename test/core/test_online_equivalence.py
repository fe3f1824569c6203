"""Item 8, the core half: the online pipeline without ROS (OnlinePattern + two PikStreams + the
estimator's ZmpStream, the exact code of the nodes) gives the joint angles of
PatternGenerator.generate (the ``offline`` fixture, test/conftest.py); the suite half is
test/suite/test_equivalence.py."""

import numpy as np

from wpg_core.config import load_pattern_params
from wpg_core.footsteps import initial_stance, plan_from_table
from wpg_core.ik import PrioritizedIK
from wpg_core.online import OnlinePattern
from wpg_core.pattern import PikStream, start_configuration
from wpg_core.zmp_streams import ZmpStream
from wpg_testing.walks import LANDMARK, SHORT, short_table


def test_online_core_equals_offline(nao, offline):
    params = load_pattern_params()
    start, extra = 230, 40  # the plan starts after 230 standing samples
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
            online.schedule.set_plan(plan_from_table(short_table(SHORT)), start, online.k1)
        while online.k1 <= k + online.lead:
            s = online.next_stage1()
            res = streams[0].solve(s.com, s.targets.support, s.targets.feet, LANDMARK)
            q1[s.targets.k] = res.q
            for j, z in zmp1.add(s.targets.k, joints=res.q[7:], base=res.q[:7]):
                online.add_zmp_real1(j, z)
        s2 = online.next_stage2()
        q2[s2.targets.k] = streams[1].solve(s2.com, s2.targets.support, s2.targets.feet, LANDMARK).q
    on1 = np.array([q1[start + i] for i in range(K)])
    on2 = np.array([q2[start + i] for i in range(K)])
    assert np.abs(on1 - offline.stages[0].q).max() < 1e-9
    assert np.abs(on2 - offline.final.q).max() < 1e-9
    # standing before the walk: the still stance itself, up to the stage-2 CoM correction that
    # already previews the walk's first corrections (~1.5e-7 m per sample, one IK step each)
    assert np.abs(q2[start - 1] - offline.final.q[0]).max() < 1e-5
