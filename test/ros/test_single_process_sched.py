"""The footstep planner's search thread stays under the normal scheduler when its process runs
SCHED_FIFO (the single-process suite: nao_hal's priority 30 is the whole process's), also when
a node built after it raises the process's threads again (runtime.node_base.normal_scheduler).

Needs SCHED_FIFO to be permitted (root, CAP_SYS_NICE or an rtprio limit); skipped otherwise.
Every thread of the test process is put back under SCHED_OTHER at the end."""

from __future__ import annotations

import os
import threading

import pytest

from wpg_msgs_py.convert import pose_stamped_from_xytheta
from wpg_msgs_py.topics import FOOTSTEPS, GOAL_POSE
from wpg_ros.runtime.node_base import set_realtime_priority
from wpg_testing.inprocess import graph, start_planner_pipeline

PRIORITY = 10


def _fifo_permitted() -> bool:
    ok = []

    def probe():  # in a throwaway thread: the test process's threads are left alone
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            ok.append(True)
        except (PermissionError, OSError):
            pass

    t = threading.Thread(target=probe)
    t.start()
    t.join()
    return bool(ok)


def _all_threads_normal() -> None:
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setscheduler(int(tid), os.SCHED_OTHER, os.sched_param(0))
        except OSError:  # ended meanwhile
            pass


@pytest.mark.skipif(
    not hasattr(os, "sched_setscheduler") or not _fifo_permitted(),
    reason="SCHED_FIFO not permitted here",
)
def test_the_planners_search_thread_runs_under_the_normal_scheduler(monkeypatch):
    import wpg_ros.nodes.footstep_planner as planner_mod  # the name the node calls

    real = planner_mod.plan_to_goal
    searches: list[tuple[int, int]] = []  # (thread id, its policy) of each search

    def recording(*args, **kwargs):
        searches.append((threading.get_native_id(), os.sched_getscheduler(0)))
        return real(*args, **kwargs)

    monkeypatch.setattr(planner_mod, "plan_to_goal", recording)
    try:
        with graph() as g:
            planner = g.add("footstep_planner", sched_priority=PRIORITY)
            assert not planner.sched_note  # FIFO granted: every thread of the process has it
            assert os.sched_getscheduler(0) == os.SCHED_FIFO
            plans = g.listen(FOOTSTEPS)
            start_planner_pipeline(g)
            g.publish(GOAL_POSE, pose_stamped_from_xytheta(0.3, 0.0, 0.0))
            g.spin_until(lambda: plans, "a plan", timeout=60)
            assert searches
            tid, policy = searches[0]
            assert tid != threading.get_native_id()  # the worker thread, made by a FIFO thread
            assert policy == os.SCHED_OTHER
            # a node built later raises the process's threads again: not the search thread
            assert set_realtime_priority(PRIORITY) == ""
            assert os.sched_getscheduler(tid) == os.SCHED_OTHER
            assert os.sched_getscheduler(0) == os.SCHED_FIFO
    finally:
        _all_threads_normal()
