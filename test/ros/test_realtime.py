"""Real-time mode: SCHED_FIFO priorities, the spread stage-1 pre-roll, nao_hal's deadline count."""

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from wpg_core.online import PREROLL_SETTLE_TICKS, stage1_frontier
from wpg_msgs_py.convert import joint_state_cdr
from wpg_ros.runtime.env import ros_environment
from wpg_ros.runtime.launch import CLOSED_LOOP_NODES, SUITE, realtime_overrides

#: these tests start processes (nodes, wpg): the multi-process part of the suite
pytestmark = pytest.mark.suite


@pytest.mark.parametrize("lead, delay", [(162, 50), (164, 50), (162, 1), (10, 40)])
def test_preroll_is_spread_over_the_start_delay_and_ends_where_it_would(lead, delay):
    ks = range(-delay, 5)
    f = [stage1_frontier(k, lead, delay) for k in ks]
    assert f[delay:] == [k + lead for k in range(5)]  # after the delay: k + lead
    assert f[delay - 1] == lead - 1  # sample 0 is due with 0 ... lead - 1
    assert all(b >= a for a, b in zip(f, f[1:]))  # never backwards
    assert all(x <= k + lead for x, k in zip(f, ks))  # never beyond the normal frontier
    per_tick = np.diff([-1] + f[:delay])  # new stage-1 samples per tick
    spread = delay - min(delay - 1, PREROLL_SETTLE_TICKS)
    assert per_tick.max() <= math.ceil((lead + 1) / spread) + 1
    # the last ticks of the delay at the normal frontier (the chain's slack when stage 2 starts)
    settle = min(delay - 1, PREROLL_SETTLE_TICKS)
    assert [f[delay - i] for i in range(1, settle + 1)] == [lead - i for i in range(1, settle + 1)]
    assert stage1_frontier(-3, lead, 0) == lead - 3  # no delay: the plain frontier


def test_realtime_overrides_put_the_tick_chain_first():
    rt = realtime_overrides()
    assert set(rt) <= {*SUITE, *CLOSED_LOOP_NODES}
    prio = {n: int(rt.get(n, {}).get("sched_priority", 0)) for n in rt}
    # the HAL, then the chain of a tick (preview -> stage-2 PIK), then the stage-1 chain
    assert prio["nao_hal"] > prio["preview_controller"] == prio["pik_stage2"]
    assert all(
        0 < prio[n] < prio["pik_stage2"] for n in ("pik_stage1", "head_tracker", "zmp_estimator")
    )
    assert prio["footstep_planner"] == 0  # its A* worker must not hog a core
    assert prio["stabilizer"] == prio["pik_stage2"]  # closed loop: the chain's last link
    assert rt["preview_controller"]["start_delay_ticks"] > 0


def _child(code: str) -> str:
    # the venv's interpreter: wpg is installed there (no PYTHONPATH to src/)
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_priority_zero_leaves_the_scheduler_and_bad_priorities_are_refused():
    out = _child("""
        import os
        from wpg_ros.runtime.node_base import set_realtime_priority
        print(repr(set_realtime_priority(0)), os.sched_getscheduler(0) == os.SCHED_OTHER)
        print(set_realtime_priority(150))
    """)
    first, second = out.splitlines()
    assert first == "'' True"
    assert "1-99" in second


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to set SCHED_FIFO and drop to nobody")
def test_sched_fifo_for_every_thread_or_a_clear_note_without_the_right():
    out = _child("""
        import os, threading, time
        from wpg_ros.runtime.node_base import set_realtime_priority
        t = threading.Thread(target=time.sleep, args=(2,), daemon=True); t.start()
        note = set_realtime_priority(12)
        tids = [int(x) for x in os.listdir("/proc/self/task")]
        print(repr(note), len(tids) >= 2,
              all(os.sched_getscheduler(x) == os.SCHED_FIFO and
                  os.sched_getparam(x).sched_priority == 12 for x in tids))
    """)
    assert out == "'' True True"
    out = _child("""
        import os, resource
        from wpg_ros.runtime.node_base import set_realtime_priority
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
        os.setuid(65534)                       # nobody: no CAP_SYS_NICE, rtprio limit 0
        print(set_realtime_priority(12)); print(os.sched_getscheduler(0) == os.SCHED_OTHER)
    """)
    note, unchanged = out.splitlines()
    assert "SCHED_FIFO refused" in note and "normal scheduling" in note and unchanged == "True"


def test_nao_hal_counts_a_tick_whose_command_did_not_come():
    from wpg_ros.hal.nao_hal import NaoHal

    with ros_environment(force=True):
        ctx = Context()
        rclpy.init(context=ctx)
        try:
            hal = NaoHal(context=ctx, parameter_overrides=[Parameter("mode", value="realtime")])
            T = hal.period_ns
            q = np.zeros(22)

            def answer():  # the command for the state just published
                hal._on_command(joint_state_cdr(q, hal.tick * T))

            hal._on_realtime_timer()  # no command yet at all: not a miss (not started)
            assert hal.counters["missed_deadlines"] == 0
            for _ in range(5):
                answer()
                hal._on_realtime_timer()
            assert hal.counters["missed_deadlines"] == 0
            hal._on_realtime_timer()  # this tick's command never came
            assert hal.counters["missed_deadlines"] == 1
            hal._on_command(joint_state_cdr(q, (hal.tick - 1) * T))  # a late, older one
            hal._on_realtime_timer()
            assert hal.counters["missed_deadlines"] == 2
            assert hal.last_missed_tick == hal.tick - 1
            answer()
            hal._on_realtime_timer()
            assert hal.counters["missed_deadlines"] == 2
            # a command made ahead (preview_controller's command_lead) waits for its own tick
            # and arrives in time; the tick in between still applies its own command
            lo, hi = hal.filter.lower, hal.filter.upper  # (some limits are at 0)
            now, ahead = np.clip(np.full(22, 0.01), lo, hi), np.clip(np.full(22, 0.02), lo, hi)
            hal._on_command(joint_state_cdr(ahead, (hal.tick + 1) * T))
            hal._on_command(joint_state_cdr(now, hal.tick * T))
            hal._on_realtime_timer()
            np.testing.assert_allclose(hal.filter.last_sent, now)
            hal._on_realtime_timer()
            np.testing.assert_allclose(hal.filter.last_sent, ahead)
            assert hal.counters["missed_deadlines"] == 2
            hal.destroy_node()
        finally:
            rclpy.try_shutdown(context=ctx)
