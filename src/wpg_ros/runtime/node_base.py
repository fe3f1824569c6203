"""The base class of every suite node, and the process around it.

:class:`WpgNode` does a node's shared start-up: parameters declared from ``params/*.yaml`` with
their descriptors (:mod:`.parameters`), ``/diagnostics`` (:mod:`.diagnostics`), the real-time
priority (``sched_priority``), and for a pipeline node the pattern parameters (T, z_c, N_L ...
of ``pattern_params``) with the sample period in ns, the NAO model (``model_params``) and the
timing of its work per sample. :func:`run_node` runs one node as a process: init, spin,
clean shutdown on Ctrl-C / SIGTERM; ``XNode.main`` is that for class ``XNode``.

``use_sim_time``: rclpy declares it on every node; pass ``-p use_sim_time:=true`` and the node
clock follows ``/clock`` (stamps from :meth:`WpgNode.now_msg`).
"""

from __future__ import annotations

import gc
import os
import sys
import threading
import time
import traceback
from collections.abc import Callable
from functools import cached_property
from pathlib import Path
from typing import Any

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from wpg_core.config import PatternParams, load_pattern_params
from wpg_msgs_py.pipeline import period_ns
from wpg_msgs_py.qos import deep
from wpg_msgs_py.topics import Topic
from wpg_ros.runtime.diagnostics import Diagnostics, TickTimer
from wpg_ros.runtime.executor import StopSignals, spin
from wpg_ros.runtime.parameters import (
    NODES_PARAMS,
    ParameterError,
    declare_parameters,
    descriptor,
    load_descriptors,
)

#: every wpg node's scheduling parameter: 0 = the normal scheduler, N > 0 = SCHED_FIFO at N
SCHED_PARAM = "sched_priority"


#: native ids of the threads that stay under the normal scheduler (:func:`normal_scheduler`)
_NORMAL_THREADS: set[int] = set()


def normal_scheduler() -> None:
    """Put the calling thread under the normal scheduler (SCHED_OTHER) and keep it there when a
    node of this process raises the others (:func:`set_realtime_priority`). A Linux thread
    inherits its creator's policy: the footstep planner's search thread, made by a SCHED_FIFO
    executor thread, would otherwise search at nao_hal's priority. Idempotent, cheap."""
    tid = threading.get_native_id()
    if tid in _NORMAL_THREADS:
        return
    _NORMAL_THREADS.add(tid)
    if hasattr(os, "sched_setscheduler") and os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))  # lowering: always allowed


def set_realtime_priority(priority: int) -> str:
    """Run every thread of this process (rclpy's, Fast DDS's; not those that called
    :func:`normal_scheduler`) under SCHED_FIFO at ``priority``
    (1–99; 0: leave the normal scheduler). A 100 Hz controller on a loaded machine needs it:
    under the normal scheduler a tick's chain of nodes waits behind whatever else runs
    (bench/ros.py). Returns '' or, when the system refuses (no CAP_SYS_NICE / rtprio limit),
    a one-line note; the node then runs with normal scheduling."""
    if priority <= 0:
        return ""
    if not hasattr(os, "sched_setscheduler") or priority > 99:
        return f"{SCHED_PARAM} {priority}: SCHED_FIFO 1-99 only on Linux; normal scheduling"
    try:
        for tid in os.listdir("/proc/self/task"):
            if int(tid) not in _NORMAL_THREADS:
                os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as exc:
        return (
            f"{SCHED_PARAM} {priority}: SCHED_FIFO refused ({exc.strerror or exc}; needs "
            "CAP_SYS_NICE or an rtprio limit); normal scheduling"
        )
    return ""


class WpgNode(Node):
    """A suite node (see the module docstring). Subclasses set ``NAME`` (the node name and its
    section of the parameter file) and ``PARAMS`` (the file, default params/nodes.yaml)."""

    NAME = "wpg_node"
    PARAMS: Path = NODES_PARAMS

    def __init__(
        self,
        node_name: str | None = None,
        *,
        params_file: str | Path | None = None,
        section: str | None = None,
        hardware_id: str = "",
        **kwargs,
    ):
        node_name = node_name or self.NAME
        super().__init__(node_name, **kwargs)
        self.params: dict[str, Any] = declare_parameters(
            self, params_file or self.PARAMS, section or node_name, self.PARAMS
        )
        self.diagnostics = Diagnostics(self, hardware_id=hardware_id)
        self.tick_timer = TickTimer()
        if SCHED_PARAM not in self.params:  # every node has it, with its file's descriptor
            spec = load_descriptors(self.PARAMS)[SCHED_PARAM]
            self.params[SCHED_PARAM] = self.declare_parameter(
                SCHED_PARAM, 0, descriptor(SCHED_PARAM, spec, 0)
            ).value
        self.sched_note = set_realtime_priority(int(self.params[SCHED_PARAM]))
        if self.sched_note:
            self.diagnostics.update("WARN", self.sched_note)
        if "pattern_params" in self.params:
            self.pattern: PatternParams = load_pattern_params(self.params["pattern_params"] or None)
            self.t_ns = period_ns(self.pattern)

    @cached_property
    def nao(self):
        """The NAO model of ``model_params`` ('' = params/nao.yaml)."""
        from wpg_core.model import NaoModel  # pinocchio: only when a node needs it

        return NaoModel(self.params.get("model_params") or None)

    @classmethod
    def main(cls, args: list[str] | None = None) -> int:
        """Run this node as a process (:func:`run_node`)."""
        return run_node(cls, args)

    def now_msg(self):
        """builtin_interfaces/Time of the node clock (simulated if use_sim_time)."""
        return self.get_clock().now().to_msg()

    def publisher(self, topic: Topic, *, deep_history: bool = False):
        """A publisher of ``topic`` with its QoS; ``deep_history``: a deep history
        (wpg_msgs_py.qos.deep), for per-sample streams that must reach the recorder and the
        estimator even when one lags for a moment."""
        return self.create_publisher(
            topic.type, topic.name, deep(topic.qos) if deep_history else topic.qos
        )

    def subscription(self, topic: Topic, callback: Callable, *, raw: bool = False, qos=None):
        return self.create_subscription(
            topic.type, topic.name, callback, topic.qos if qos is None else qos, raw=raw
        )


#: Set to a directory to profile each node's spin with cProfile (``<dir>/<node>.prof``).
PROFILE_ENV = "WPG_PROFILE_DIR"


def _profiler():
    if not os.environ.get(PROFILE_ENV):
        return None
    import cProfile

    Path(os.environ[PROFILE_ENV]).mkdir(parents=True, exist_ok=True)
    return cProfile.Profile(time.process_time)  # CPU time: the suite shares 2 cores


#: refused parameters (rclpy's parameter machinery, or a file the node cannot use)
PARAMETER_ERRORS = (InvalidParameterValueException, InvalidParameterTypeException, ParameterError)


def report_crash(nodes, exc: BaseException) -> None:
    """An unexpected exception of a node process: one line on stderr (captured by
    processes.py), an ERROR on each node's /diagnostics if it can still send one, the
    traceback."""
    print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
    for node in nodes:
        try:
            node.diagnostics.update("ERROR", f"{type(exc).__name__}: {exc}")
        except Exception:
            pass
    traceback.print_exc()


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """``rclpy.init``, build the node, spin until Ctrl-C / SIGTERM / shutdown, clean up.

    SIGINT and SIGTERM never raise inside a callback: rclpy's own handlers are off
    (``SignalHandlerOptions.NO``) and :class:`~wpg_ros.runtime.executor.StopSignals` only
    records the signal and wakes the executor, which returns before it takes anything more;
    then the node's ``close()`` runs (the recorder finishes its file) with the signals still
    caught, so a second signal cannot cut it short either. While the node is being built a
    signal still raises (nothing to protect yet).

    Returns the process exit status (0 on a requested stop, 2 on a refused parameter, 1 on
    any other exception, ``close()``'s included).
    """
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(
        args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO
    )
    stop = StopSignals().install()
    node = None
    status = 0
    profile = _profiler()
    try:
        node = factory()
        stop.arm()  # from here on a signal is a request, never an exception
        # everything built so far (models, modules, solvers) lives as long as the process: out
        # of the cyclic GC's reach, a full collection takes ~0 ms instead of 13-23 ms (pik node)
        gc.freeze()
        if profile is not None:
            profile.enable()
        # wpg_ros.runtime.executor.LeanExecutor: rclpy's executor costs ~1 ms per message
        spin(node, stop=stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except PARAMETER_ERRORS as exc:  # a bad parameter: one line, no traceback
        print(f"parameter refused: {exc}", file=sys.stderr)
        status = 2
    except Exception as exc:  # report, then exit 1
        report_crash([node] if node is not None else [], exc)
        status = 1
    finally:
        stop.arm()  # cleaning up: a signal now must not interrupt close()
        if profile is not None and node is not None:
            profile.disable()
            profile.dump_stats(Path(os.environ[PROFILE_ENV]) / f"{node.get_name()}.prof")
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                try:
                    close()
                except Exception as exc:  # e.g. a recording that failed its check: exit 1
                    print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
                    status = 1
            node.destroy_node()
        rclpy.try_shutdown()
        stop.uninstall()
    return status
