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
  service clients and ``spin_until_future_complete`` keep working.

Callback groups are not consulted: one thread runs everything, so nothing can overlap. The
executor is the same wait on the same rcl entities as rclpy's, so discovery, QoS and shutdown
(SIGINT, ``rclpy.shutdown``) behave as with rclpy's executor (unlike the experimental
``EventsExecutor``, whose nodes late joiners did not discover here).
"""

from __future__ import annotations

import inspect
import time

from rclpy.executors import Executor, ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

_MESSAGE_ONLY = Subscription.CallbackType.MessageOnly


class _Entities:
    """The entities of some nodes, their handles and the wait set sized for them."""

    def __init__(self, nodes, guards, context):
        self.timers, self.subs, self.guards, self.clients, self.services = [], [], [], [], []
        self.waitables = []
        for node in nodes:
            self.timers += list(node.timers)
            self.subs += list(node.subscriptions)
            self.guards += list(node.guards)
            self.clients += list(node.clients)
            self.services += list(node.services)
            self.waitables += list(node.waitables)
        n_events = n_subs = n_guards = n_timers = n_clients = n_services = 0
        for w in self.waitables:
            c = w.get_num_entities()
            n_subs += c.num_subscriptions
            n_guards += c.num_guard_conditions
            n_timers += c.num_timers
            n_clients += c.num_clients
            n_services += c.num_services
            n_events += c.num_events
        self.wait_guards = self.guards + list(guards)
        self.wait_set = _rclpy.WaitSet(
            len(self.subs) + n_subs,
            len(self.wait_guards) + n_guards,
            len(self.timers) + n_timers,
            len(self.clients) + n_clients,
            len(self.services) + n_services,
            n_events,
            context.handle,
        )
        self._sub_handles = [s.handle for s in self.subs]
        self._guard_handles = [g.handle for g in self.wait_guards]
        self._timer_handles = [t.handle for t in self.timers]
        self._client_handles = [c.handle for c in self.clients]
        self._service_handles = [s.handle for s in self.services]

    def wait(self, timeout_ns: int):
        ws = self.wait_set
        ws.clear_entities()
        for h in self._sub_handles:
            ws.add_subscription(h)
        for h in self._guard_handles:
            ws.add_guard_condition(h)
        for h in self._timer_handles:
            ws.add_timer(h)
        for h in self._client_handles:
            ws.add_client(h)
        for h in self._service_handles:
            ws.add_service(h)
        for w in self.waitables:
            w.add_to_wait_set(ws)
        ws.wait(timeout_ns)
        return ws


class LeanExecutor(Executor):
    """Single-threaded executor calling every ready callback of a wait directly (see module)."""

    def __init__(self, *, context=None) -> None:
        super().__init__(context=context)
        self._entities: _Entities | None = None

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
        while self._context.ok() and not self._is_shutdown and not future.done():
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

    def _call(self, callback, *args) -> None:
        result = callback(*args)
        if inspect.iscoroutine(result):  # an async callback: run it as rclpy would, as a Task
            self.create_task(result)

    def _spin_once(self, timeout_sec: float | None) -> None:
        if self._is_shutdown or not self._context.ok():
            return
        if self._tasks and self._run_tasks():
            timeout_sec = 0.0  # tasks in progress: look for work without blocking
        ents = self._entities
        if ents is None:
            with self._nodes_lock:
                nodes = list(self._nodes)
            ents = self._entities = _Entities(nodes, (self._guard, self._sigint_gc), self._context)
        timeout_ns = -1 if timeout_sec is None or timeout_sec < 0 else int(timeout_sec * 1e9)
        with self._context.handle:
            ws = ents.wait(timeout_ns)
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        try:
            self._dispatch(ents, ws)
        except Exception:
            if not self._context.ok():  # SIGINT/shutdown arrived mid-dispatch (takes and
                raise ExternalShutdownException() from None  # publishes then fail): a stop
            raise

    def _dispatch(self, ents: _Entities, ws) -> None:
        timers = ws.get_ready_entities("timer")
        subs = ws.get_ready_entities("subscription")
        guards = ws.get_ready_entities("guard_condition")
        clients = ws.get_ready_entities("client")
        services = ws.get_ready_entities("service")
        ready_waitables = [w for w in ents.waitables if w.is_ready(ws)]

        if timers:
            for tmr in ents.timers:
                if tmr.handle.pointer in timers and tmr.handle.is_timer_ready():
                    tmr.handle.call_timer()
                    self._call(tmr.callback)
        if subs:
            for sub in ents.subs:
                if sub.handle.pointer in subs:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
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


def spin(node, executor: LeanExecutor | None = None) -> None:
    """``rclpy.spin(node)`` with a :class:`LeanExecutor`."""
    executor = executor or LeanExecutor(context=node.context)
    executor.add_node(node)
    try:
        executor.spin()
    finally:
        executor.remove_node(node)
