"""A lean single-threaded rclpy executor: every ready entity of one wait, called directly.

rclpy's ``SingleThreadedExecutor`` (Jazzy) runs one callback per ``spin_once``. For each it
gathers every entity of every node, builds a new ``WaitSet`` inside an ``ExitStack``, wraps the
callback in a ``Task`` coroutine, and the task triggers the executor's guard condition, so the
next wait returns at once and rebuilds the wait set again. With the ~30 entities of a wpg node
(its subscriptions, publishers' QoS event handlers, parameter services, timers) that is ~1 ms
of CPU per message, most of a node's budget at 100 Hz (bench/ros.py).

``LeanExecutor`` keeps rclpy's semantics for a single thread and drops the bookkeeping:

* the entity lists, their handles and the ``WaitSet`` are built once and rebuilt only when a
  node's entities change (rclpy calls :meth:`wake` on every create/destroy);
* one wait, then every ready entity once, in rclpy's order (per node: timers, subscriptions,
  guard conditions, clients, services, then waitables), each callback called directly: no
  ``Task``, no coroutine, no guard re-trigger;
* ``create_task`` tasks and coroutine callbacks still run (as rclpy ``Task``s), so futures,
  service clients and ``spin_until_future_complete`` keep working;
* ``cold_period`` (off by default; runtime.container's executor sets it): the services,
  clients and QoS-event handlers are in one wait per period only, the timers, subscriptions
  and guard conditions in every wait (a wait costs ~30 us plus ~1 us an entity).

Callback groups are not consulted: one thread runs everything, so nothing can overlap. The
executor is the same wait on the same rcl entities as rclpy's, so discovery, QoS and
``rclpy.shutdown`` behave as with rclpy's executor (unlike the experimental ``EventsExecutor``,
whose nodes late joiners did not discover here).

Stopping (:class:`StopSignals`): a node process does not let SIGINT/SIGTERM raise inside a
callback (a ``KeyboardInterrupt`` in the middle of an MCAP record damaged the recorder's file).
The handlers only record the signal and wake the executor; :meth:`LeanExecutor.spin` then
returns before it dispatches anything more, and the node finishes what it holds (the recorder
its file). A Python signal handler runs only when the main thread runs Python, not while it
sits in ``rcl_wait``, so the wake-up goes through ``signal.set_wakeup_fd``: the C-level handler
writes the signal number to a pipe, a watcher thread reads it and triggers the executor's guard
condition, and the wait returns at once (an idle node stops within milliseconds).
"""

from __future__ import annotations

import inspect
import os
import signal
import threading
import time
from collections.abc import Callable

from rclpy.event_handler import EventHandler
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

_MESSAGE_ONLY = Subscription.CallbackType.MessageOnly


class _Entities:
    """The entities of some nodes, their handles and the wait set sized for them."""

    def __init__(self, nodes, guards, context, waited=None):
        self.timers, self.subs, self.guards, self.clients, self.services = [], [], [], [], []
        self.waitables = []
        for node in nodes:
            self.timers += list(node.timers)
            subs = list(node.subscriptions)
            self.subs += [s for s in subs if waited is None or waited(s)]
            # a subscription left out: its QoS-event handlers too (a wait on the event of a
            # reader whose data is never taken returned ~40 times a tick: 10 -> 4 ms of CPU per
            # tick, bench/ros.py; so nao_hal's `matched` callback does not run in a container)
            skip = {
                id(h)
                for s in subs
                if waited is not None and not waited(s)
                for h in s.event_handlers
            }
            self.guards += list(node.guards)
            self.clients += list(node.clients)
            self.services += list(node.services)
            self.waitables += [w for w in node.waitables if id(w) not in skip]
        # the hot part (LeanExecutor.cold_period): timers, subscriptions, guard conditions and
        # any waitable but a QoS-event handler
        self.hot_waitables = [w for w in self.waitables if not isinstance(w, EventHandler)]
        self.wait_guards = self.guards + list(guards)
        self.wait_set = self._wait_set(self.waitables, context, cold=True)
        self.hot_wait_set = self._wait_set(self.hot_waitables, context, cold=False)
        self._sub_handles = [s.handle for s in self.subs]
        self._guard_handles = [g.handle for g in self.wait_guards]
        self._timer_handles = [t.handle for t in self.timers]
        self._client_handles = [c.handle for c in self.clients]
        self._service_handles = [s.handle for s in self.services]

    def _wait_set(self, waitables, context, cold: bool):
        """A wait set for these entities and ``waitables`` (``cold``: clients, services)."""
        n = [len(self.subs), len(self.wait_guards), len(self.timers), 0, 0, 0]
        if cold:
            n[3], n[4] = len(self.clients), len(self.services)
        for w in waitables:
            c = w.get_num_entities()
            n[0] += c.num_subscriptions
            n[1] += c.num_guard_conditions
            n[2] += c.num_timers
            n[3] += c.num_clients
            n[4] += c.num_services
            n[5] += c.num_events
        return _rclpy.WaitSet(*n, context.handle)

    def wait(self, timeout_ns: int, full: bool = True):
        """One wait on every entity (``full``) or on the hot ones only (no services, clients
        or QoS events)."""
        ws = self.wait_set if full else self.hot_wait_set
        ws.clear_entities()
        for h in self._sub_handles:
            ws.add_subscription(h)
        for h in self._guard_handles:
            ws.add_guard_condition(h)
        for h in self._timer_handles:
            ws.add_timer(h)
        if full:
            for h in self._client_handles:
                ws.add_client(h)
            for h in self._service_handles:
                ws.add_service(h)
        for w in self.waitables if full else self.hot_waitables:
            w.add_to_wait_set(ws)
        ws.wait(timeout_ns)
        return ws


class StopSignals:
    """SIGINT and SIGTERM as a stop request, never as an exception in the middle of work.

    >>> stop = StopSignals().install()   # in the main thread
    >>> ... build the node ...           # until arm(): a signal raises KeyboardInterrupt
    >>> stop.arm()                       # from now on a signal only sets stop.signum
    >>> spin(node, stop=stop)            # returns promptly once a signal came

    Before :meth:`arm` (start-up, nothing to protect) a signal raises ``KeyboardInterrupt`` as
    Python's default SIGINT handler does, so a node stops while it is still building. After it,
    the handler records the first signal (:attr:`signum`) and every registered waker is called
    (from a watcher thread fed by ``signal.set_wakeup_fd``, so a wait in C code returns too).
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signum: int | None = None
        self._armed = False
        self._wakers: list[Callable[[], None]] = []
        self._lock = threading.Lock()
        self._old: dict[int, object] = {}
        self._old_fd: int | None = None
        self._pipe: tuple[int, int] | None = None
        self._thread: threading.Thread | None = None

    @property
    def requested(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str:
        """'SIGINT' / 'SIGTERM' of the stop request ('' if none)."""
        return signal.Signals(self.signum).name if self.signum is not None else ""

    def install(self) -> StopSignals:
        """Install the handlers (main thread only); returns self."""
        r, w = os.pipe()
        os.set_blocking(w, False)
        self._pipe = (r, w)
        self._old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        for s in self.SIGNALS:
            self._old[s] = signal.signal(s, self._on_signal)
        self._thread = threading.Thread(target=self._watch, name="wpg-stop-signals", daemon=True)
        self._thread.start()
        return self

    def arm(self) -> None:
        """From now on a signal only sets the flag and wakes (no exception)."""
        self._armed = True

    def request(self, signum: int = signal.SIGINT) -> None:
        """A stop request from code (as if ``signum`` had come)."""
        self._note(signum)

    def add_waker(self, fn: Callable[[], None]) -> None:
        with self._lock:
            self._wakers.append(fn)
        if self.requested:
            self._wake()

    def remove_waker(self, fn: Callable[[], None]) -> None:
        with self._lock:
            if fn in self._wakers:
                self._wakers.remove(fn)

    def _note(self, signum: int) -> None:
        if self.signum is None:
            self.signum = int(signum)
        self._wake()

    def _wake(self) -> None:
        with self._lock:
            wakers = list(self._wakers)
        for fn in wakers:
            try:
                fn()
            except Exception:  # a guard condition already destroyed: nothing left to wake
                pass

    def _on_signal(self, signum, frame) -> None:
        self._note(signum)
        if not self._armed:
            raise KeyboardInterrupt

    def _watch(self) -> None:
        assert self._pipe is not None
        r = self._pipe[0]
        while True:
            try:
                data = os.read(r, 64)
            except OSError:
                return
            if not data:
                return
            hits = [b for b in data if b in self.SIGNALS]
            if hits and self._armed:
                self._note(hits[0])

    def uninstall(self) -> None:
        """Restore the previous handlers and wake-up fd (main thread only)."""
        if self._pipe is None:
            return
        for s, old in self._old.items():
            signal.signal(s, old)  # type: ignore[arg-type]
        self._old.clear()
        signal.set_wakeup_fd(self._old_fd if self._old_fd is not None else -1)
        r, w = self._pipe
        self._pipe = None
        os.close(w)  # the watcher reads EOF and ends
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        os.close(r)


class LeanExecutor(Executor):
    """Single-threaded executor calling every ready callback of a wait directly (see module).

    ``stop``: a :class:`StopSignals`; once it is requested the executor dispatches nothing more
    and :meth:`spin` returns (a signal wakes a wait at once)."""

    #: None: every wait is on every entity. A period (s): the services, clients and QoS
    #: events (the cold entities) are in one wait per period only, the others in every wait
    #: (runtime.container: ~120 cold entities cost ~150 us a wait, several waits a tick)
    cold_period: float | None = None

    def __init__(self, *, context=None, stop: StopSignals | None = None) -> None:
        super().__init__(context=context)
        self._entities: _Entities | None = None
        self._next_full = 0.0  # (cold_period) monotonic time of the next full wait
        self._stop = stop
        self._stop_waker = None
        if stop is not None:
            guard = self._guard
            self._stop_waker = guard.trigger
            stop.add_waker(self._stop_waker)

    def _stopped(self) -> bool:
        return self._stop is not None and self._stop.requested

    #: which subscriptions the wait includes (None: all; runtime.container leaves out those
    #: its in-process bus serves)
    _waited: Callable | None = None

    def spin(self) -> None:
        """Execute callbacks until shutdown or a stop request."""
        while self._context.ok() and not self._is_shutdown and not self._stopped():
            self._spin_once(None)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        if self._stop is not None and self._stop_waker is not None:
            self._stop.remove_waker(self._stop_waker)
            self._stop_waker = None
        return super().shutdown(timeout_sec)

    def wake(self) -> None:
        self._entities = None  # a node's entities changed: rebuild before the next wait
        super().wake()

    def add_node(self, node) -> bool:
        self._entities = None
        return super().add_node(node)

    def remove_node(self, node) -> None:
        self._entities = None
        super().remove_node(node)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._spin_once(timeout_sec)

    def spin_once_until_future_complete(self, future, timeout_sec: float | None = None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self._spin_once(timeout_sec)

    def spin_until_future_complete(self, future, timeout_sec: float | None = None) -> None:
        # rclpy's version counts time with a timer entity; ours is a plain deadline.
        future.add_done_callback(lambda _: self.wake())
        deadline = (
            None if timeout_sec is None or timeout_sec < 0 else (time.monotonic() + timeout_sec)
        )
        while (
            self._context.ok() and not self._is_shutdown and not future.done()
        ) and not self._stopped():
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                return
            self._spin_once(left)

    # -- one wait, every ready entity once -------------------------------------------------------
    def _run_tasks(self) -> bool:
        with self._tasks_lock:
            tasks = [t for t, _, _ in self._tasks if not t.done()]
        for task in tasks:
            if not task.executing():
                task()
                if task.done() and task.exception() is not None:
                    raise task.exception()
        with self._tasks_lock:
            self._tasks = [e for e in self._tasks if not e[0].done()]
        return bool(tasks)

    def _before_full_wait(self) -> None:
        """Called before each full wait when ``cold_period`` is set (a subclass may rebuild
        its entities: ``self._entities = None``)."""

    def _take(self, sub):
        """(message, info) of subscription ``sub``, or None (nothing to take)."""
        return sub.handle.take_message(sub.msg_type, sub.raw)

    def _call(self, callback, *args) -> None:
        result = callback(*args)
        if inspect.iscoroutine(result):  # an async callback: run it as rclpy would, as a Task
            self.create_task(result)

    def _spin_once(self, timeout_sec: float | None) -> None:
        if self._is_shutdown or not self._context.ok() or self._stopped():
            return
        if self._tasks and self._run_tasks():
            timeout_sec = 0.0  # tasks in progress: look for work without blocking
        full = True
        if self.cold_period is not None:  # the cold entities: one wait a period
            now = time.monotonic()
            full = now >= self._next_full
            if full:
                self._next_full = now + self.cold_period
                self._before_full_wait()
            else:  # a hot wait lasts until the next full one at most
                left = self._next_full - now
                if timeout_sec is None or timeout_sec < 0 or timeout_sec > left:
                    timeout_sec = left
        ents = self._entities
        if ents is None:
            with self._nodes_lock:
                nodes = list(self._nodes)
            ents = self._entities = _Entities(
                nodes, (self._guard, self._sigint_gc), self._context, self._waited
            )
        timeout_ns = -1 if timeout_sec is None or timeout_sec < 0 else int(timeout_sec * 1e9)
        with self._context.handle:
            ws = ents.wait(timeout_ns, full)
        if self._is_shutdown or self._stopped():
            return  # a stop request: take nothing more
        if not self._context.ok():
            raise ExternalShutdownException()
        try:
            self._dispatch(ents, ws, full)
        except Exception:
            if not self._context.ok():  # SIGINT/shutdown arrived mid-dispatch (takes and
                raise ExternalShutdownException() from None  # publishes then fail): a stop
            raise

    def _dispatch(self, ents: _Entities, ws, full: bool = True) -> None:
        timers = ws.get_ready_entities("timer")
        subs = ws.get_ready_entities("subscription")
        guards = ws.get_ready_entities("guard_condition")
        clients = ws.get_ready_entities("client") if full else ()
        services = ws.get_ready_entities("service") if full else ()
        ready_waitables = [
            w for w in (ents.waitables if full else ents.hot_waitables) if w.is_ready(ws)
        ]

        if timers:
            for tmr in ents.timers:
                if tmr.handle.pointer in timers and tmr.handle.is_timer_ready():
                    tmr.handle.call_timer()
                    self._call(tmr.callback)
        if subs:
            for sub in ents.subs:
                if sub.handle.pointer in subs:
                    taken = self._take(sub)
                    if taken is not None:
                        if sub._callback_type is _MESSAGE_ONLY:
                            self._call(sub.callback, taken[0])
                        else:
                            self._call(sub.callback, *taken)
        if guards:
            for gc in ents.guards:
                if gc.handle.pointer in guards and gc.callback is not None:
                    self._call(gc.callback)
        if clients:
            for client in ents.clients:
                if client.handle.pointer in clients:
                    header, response = client.handle.take_response(client.srv_type.Response)
                    if header is None:
                        continue
                    try:
                        future = client.get_pending_request(header.request_id.sequence_number)
                    except KeyError:  # the request was cancelled
                        continue
                    future._set_executor(self)
                    future.set_result(response)
        if services:
            for srv in ents.services:
                if srv.handle.pointer in services:
                    request, header = srv.handle.service_take_request(srv.srv_type.Request)
                    if header is not None:
                        srv.send_response(srv.callback(request, srv.srv_type.Response()), header)
        for w in ready_waitables:
            data = w.take_data()
            for future in getattr(w, "_futures", ()):
                future._set_executor(self)
            self.create_task(w.execute, data)  # runs at the start of the next spin_once


def spin(node, executor: LeanExecutor | None = None, stop: StopSignals | None = None) -> None:
    """``rclpy.spin(node)`` with a :class:`LeanExecutor`; ``stop``: return on its request."""
    own = executor is None
    executor = executor or LeanExecutor(context=node.context, stop=stop)
    executor.add_node(node)
    try:
        executor.spin()
    finally:
        executor.remove_node(node)
        if own:
            executor.shutdown(timeout_sec=0)
