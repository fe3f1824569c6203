"""nao_hal: the NAO hardware-abstraction node.

Subscribes ``/joint_commands`` (sensor_msgs/JointState, the contract's 22 joint names, any
order), publishes ``/joint_states`` (NAO's names, contract order, positions and velocities),
``/clock`` (simulated time, T per tick) and ``/diagnostics``.

Every command goes through :class:`SafetyFilter` before the backend sees it:

1. refused if a position is NaN/inf or a name is unknown/missing: the last safe command is
   kept (the posture is held) and ``/diagnostics`` reports ERROR;
2. clamped into ``[lower, upper]`` of ``wpg_core.model.NaoModel``;
3. rate-limited: each joint moves at most ``velocity_limit * T`` per tick.

Watchdog: no command for ``watchdog_periods`` (3) periods -> hold the last safe posture and
report WARN.

Modes (parameter ``mode``):

* ``lockstep`` (default): tick k publishes the state at t_k = k T; tick k+1 happens when a
  command for tick k arrives, or when the watchdog fires (then the posture is held). The
  controller can take as long as it needs per sample (up to the watchdog) and simulated time
  stays in step with it.
* ``realtime``: a wall-clock timer ticks every T with the command for that tick: a command
  stamped for a later tick (a controller computing ahead, preview_controller's
  ``command_lead``) waits for its tick, any other (stamped now, late, or unstamped) is the
  newest and applies at the next tick. A tick at which the command answering the previous state
  has not arrived counts as a missed deadline (``missed_deadlines`` in ``/diagnostics``;
  bench/ros.py).

* ``backend:=lola`` (a NAO V6, or ``wpg lola-sim``, over LoLA's socket ``lola_socket``):
  LoLA's 12 ms clock drives the node whatever ``mode`` says. The backend answers every LoLA
  cycle in its own thread with the 10 ms command stream resampled at the cycle's time
  (:mod:`wpg_ros.hal.lola`); the node publishes a tick at every 10 ms boundary the LoLA clock
  crosses, and feeds each valid command, through the filter above, to the backend as the sample
  of its stamp. A cycle whose samples have not arrived repeats the last safe set-point and
  counts as a missed deadline. Battery, joint temperatures and the backend's safety state (V6
  limits, stiffness, fall detector) are ``/diagnostics`` values.

Run: ``python -m wpg_ros.hal.nao_hal --ros-args --params-file params/nao_hal.yaml
-p mode:=realtime``
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks

from wpg_core.joints import JOINT_NAMES
from wpg_msgs_py import cdr
from wpg_msgs_py.convert import (
    joint_positions,
    joint_state_cdr,
    pose_stamped_from_se3,
    time_from_ns,
)
from wpg_msgs_py.topics import (
    BASE_POSE_MEASURED,
    CLOCK_TOPIC,
    FRAME_WORLD,
    JOINT_COMMANDS,
    JOINT_STATES,
)
from wpg_ros.hal.backends import backend_kwargs, make_backend
from wpg_ros.hal.lola import CYCLE, LOLA_JOINTS, from_lola  # (and registers backend 'lola')
from wpg_ros.hal.safety import FilterResult, SafetyFilter
from wpg_ros.hal.sensors import SensorPublisher
from wpg_ros.runtime.node_base import WpgNode
from wpg_ros.runtime.parameters import HAL_PARAMS, ParameterError

#: what the ROS graph names a matched endpoint before discovery gave its node's name
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


class NaoHal(WpgNode):
    """The HAL node (see the module docstring)."""

    NAME = "nao_hal"
    PARAMS = HAL_PARAMS

    def __init__(self, params_file=None, **kwargs):
        super().__init__(params_file=params_file, hardware_id="nao", **kwargs)
        p = self.params
        self.period = p["period"]
        self.period_ns = round(self.period * 1e9)
        self.watchdog_periods = p["watchdog_periods"]
        self.mode = p["mode"]
        self.publish_clock = p["publish_clock"]
        model = self.nao
        if tuple(model.joint_names) != JOINT_NAMES:
            raise ParameterError(
                f"model_params {p['model_params']!r}: its joint order differs from the interface's"
            )
        q0 = np.asarray(p["initial_posture"], dtype=float)
        if q0.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(q0)):
            raise ParameterError(f"initial_posture must be {len(JOINT_NAMES)} finite angles (rad)")
        self.filter = SafetyFilter(model.lower, model.upper, model.velocity_limit, q0)
        name = str(p["backend"])
        self.backend = make_backend(name, **backend_kwargs(name, p))
        # a backend with a clock of its own (LoLA) ticks the node; the others are ticked
        self.clocked = bool(getattr(self.backend, "drives_clock", False))
        self.measured = self.backend.reset(self.filter.last_sent)
        self.velocity = np.zeros_like(self.measured)

        self.tick = 0
        self.counters = {
            "rejected_commands": 0,
            "watchdog_events": 0,
            "clamped_commands": 0,
            "rate_limited_ticks": 0,
            "commands": 0,
            "missed_deadlines": 0,
        }
        self._last_command_tick = -1  # newest command's sample (its stamp / T)
        self.last_missed_tick = -1
        self._ahead: dict[int, np.ndarray] = {}  # realtime: commands for later ticks
        self._wall = time.monotonic
        self._last_command_wall: float | None = None
        self._last_tick_wall = self._wall()
        self._target: np.ndarray | None = None  # newest valid command (realtime)
        self._error: str | None = None  # reason of the last refused command
        self._in_watchdog = False

        self.pub_states = self.publisher(JOINT_STATES)
        self.pub_clock = self.publisher(CLOCK_TOPIC) if self.publish_clock else None
        self.pub_base = self.publisher(BASE_POSE_MEASURED)
        self.pub_sensors = SensorPublisher(self)  # FSRs, foot wrenches, IMU (if measured)
        # the per-tick streams as CDR bytes (raw=True, wpg_msgs_py.cdr)
        # one commander: a second publisher on /joint_commands (or one not named `commander`)
        # is a fault: its commands would be executed and each would advance the lock-step clock
        self.commander = p["commander"]
        self._foreign: str | None = None
        self._command_publishers = 0
        self._names_pending = False
        self.sub_commands = self.create_subscription(
            JOINT_COMMANDS.type,
            JOINT_COMMANDS.name,
            self._on_command,
            JOINT_COMMANDS.qos,
            raw=True,
            event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched),
        )
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.diagnostics.values.update(mode=self.mode, backend=self.backend.name)
        if self.clocked:
            self._streamed = -1  # newest command sample given to the backend
            self._next_tick = 0  # the next 10 ms boundary to publish
            self._last_cycle: tuple[int, np.ndarray] | None = None  # (t us, joints)
            self._cycle_reports = 0
            self.timer = self.create_timer(0.5, self._on_clocked_timer, clock=steady)
            self._wake = self.create_guard_condition(self._on_backend_cycles)
            self.diagnostics.update("OK", f"waiting for LoLA at {p.get('lola_socket', '')}")
            self.backend.start(self._wake.trigger)
            return
        cb = self._on_realtime_timer if self.mode == "realtime" else self._on_watchdog_timer
        self.timer = self.create_timer(self.period, cb, clock=steady)
        self.diagnostics.update("OK", "started, waiting for /joint_commands")
        self._publish_state()
        self._last_tick_wall = self._wall()  # the watchdog counts from the first state

    # ------------------------------------------------------------------ time
    @property
    def sim_time_ns(self) -> int:
        return self.tick * self.period_ns

    def _watchdog_expired(self) -> bool:
        limit = self.watchdog_periods * self.period
        ref = self._last_command_wall
        if self.mode == "lockstep":  # waiting for the command of the current tick
            ref = self._last_tick_wall
        elif ref is None:
            ref = self._last_tick_wall if self.tick == 0 else -1e18
        return self._wall() - ref >= limit

    # ------------------------------------------------------------------ callbacks
    def _on_matched(self, info) -> None:
        self._command_publishers = info.current_count
        self._check_commander()

    def _check_commander(self) -> None:
        """More than one publisher on /joint_commands, or one that is not the commander, and
        every command is refused from now on (the last safe posture is held). The graph may
        learn a publisher's name after it matched: checked again every tick until it does."""
        names = [i.node_name for i in self.get_publishers_info_by_topic(JOINT_COMMANDS.name)]
        self._names_pending = UNKNOWN_NODE in names
        foreign = [n for n in names if self.commander and n not in (self.commander, UNKNOWN_NODE)]
        if self._foreign is None and (self._command_publishers > 1 or foreign):
            self._names_pending = False
            self._foreign = (
                f"{self._command_publishers} publishers on /joint_commands "
                f"({', '.join(sorted(names))}; commander: {self.commander or 'any one'})"
            )
            self._error = f"{self._foreign}; holding the last safe posture"
            self._report(self.filter.step(None, self.period), watchdog=False)

    def _on_command(self, msg) -> None:
        self._last_command_wall = self._wall()
        self.counters["commands"] += 1
        if self._foreign is not None:  # not one commander: hold, and no lock-step tick
            self.counters["rejected_commands"] += 1
            return
        try:
            target = joint_positions(msg)
            k = round(cdr.header_of(msg)[0] / self.period_ns)  # the tick it is for
            self._last_command_tick = max(self._last_command_tick, k)
            self._error = None
        except ValueError as exc:  # (a later valid command clears the error)
            self.counters["rejected_commands"] += 1
            self._error = f"refused /joint_commands: {exc}; holding the last safe command"
            target, k = None, None
        if self.clocked:
            self._stream(target, k)
        elif self.mode == "lockstep":
            self._target = target
            self._step(target, watchdog=False)
        elif target is not None and self.publish_clock and k > self.tick:
            self._ahead[k] = target  # computed ahead (command_lead): kept for its own tick
        else:
            self._target = target  # for this tick (or unstamped): the next tick applies it;
            # None after a refused command: hold

    # ------------------------------------------------------------------ a clocked backend (LoLA)
    def _stream(self, target: np.ndarray | None, k: int | None) -> None:
        """A command for the backend's stream: sample k through the filter (one period)."""
        if target is None or k is None or k <= self._streamed:
            return  # refused (held by the stream), or a stale / repeated sample
        result = self.filter.step(target, self.period)
        if result.clamped:
            self.counters["clamped_commands"] += 1
        if result.rate_limited:
            self.counters["rate_limited_ticks"] += 1
        self._last_filter = result
        self.backend.command(k, result.sent)
        self._streamed = k

    def _on_backend_cycles(self) -> None:
        """Answered LoLA cycles: a tick at every 10 ms boundary their clock crossed."""
        cycle_us, period_us = round(CYCLE * 1e6), self.period_ns // 1000
        published = False
        for c in self.backend.cycles():
            t_us = c.n * cycle_us
            q = self._from_backend(c)
            prev = self._last_cycle
            if prev is not None and t_us <= prev[0]:
                prev = None
            if prev is not None:
                self.velocity = (q - prev[1]) / ((t_us - prev[0]) * 1e-6)
            sensors = self.backend.sensors_of(c.frame)
            while self._next_tick * period_us <= t_us:  # every 10 ms boundary crossed
                tick_us = self._next_tick * period_us
                if prev is not None and tick_us > prev[0]:
                    self.measured = prev[1] + (tick_us - prev[0]) / (t_us - prev[0]) * (q - prev[1])
                else:
                    self.measured = q
                self.tick = self._next_tick
                self._publish_tick(sensors)
                published = True
                self._next_tick += 1
            self._last_cycle = (t_us, q)
        if published or not self.backend.connected:
            self._report_clocked()

    def _from_backend(self, c) -> np.ndarray:
        return from_lola(c.frame.position)

    def _publish_tick(self, sensors) -> None:
        t_ns = self.sim_time_ns
        if self.pub_clock is not None:
            self.pub_clock.publish(cdr.clock(t_ns))
        self.pub_states.publish(joint_state_cdr(self.measured, t_ns, velocities=self.velocity))
        self.pub_sensors.publish(sensors, time_from_ns(t_ns))

    def _on_clocked_timer(self) -> None:
        if self._names_pending:
            self._check_commander()
        if not self.backend.connected:
            self._report_clocked()

    def _report_clocked(self) -> None:
        b = self.backend
        self.counters["missed_deadlines"] = b.counters["late_cycles"]
        self._cycle_reports += 1
        values = dict(
            self.counters,
            **b.counters,
            **b.safety.values(),
            tick=self.tick,
            sim_time=f"{self.sim_time_ns * 1e-9:.3f}",
            last_missed_tick=b.last_late_cycle,
            lola_socket=b.socket_path,
            lola_connected=b.connected,
        )
        if b.reply_ms:
            r = np.asarray(b.reply_ms)
            values.update(reply_ms_p50=f"{np.percentile(r, 50):.3f}", reply_ms_max=f"{r.max():.3f}")
        latest = b._latest
        if latest is not None and self._cycle_reports % 10 == 1:
            f = latest.frame
            values.update(
                battery_charge=f"{f.battery[0]:.3f}",
                battery_status=f"{f.battery[1]:g}",
                battery_current=f"{f.battery[2]:.3f}",
                battery_temperature=f"{f.battery[3]:.1f}",
            )
            values.update(
                {f"temperature.{n}": f"{t:.1f}" for n, t in zip(LOLA_JOINTS, f.temperature)}
            )
        level, message = b.safety.level_and_message()
        if self._error is not None:
            level, message = "ERROR", self._error
        elif not b.connected and b.counters["connections"] > 0:
            level, message = "ERROR", b.last_error or "LoLA connection lost"
        elif not b.connected:
            level, message = "OK", b.last_error or f"waiting for LoLA at {b.socket_path}"
        elif level != "OK":
            pass
        elif b.late_streak >= self.watchdog_periods and self._streamed >= 0:
            level, message = (
                "WARN",
                f"watchdog: no /joint_commands for {b.late_streak} LoLA cycles, "
                "holding the last safe set-point",
            )
        elif self._streamed >= 0 and getattr(self, "_last_filter", None) is not None:
            r = self._last_filter
            if r.clamped:
                level, message = "WARN", "command clamped to joint limits: " + ", ".join(r.clamped)
            elif r.rate_limited:
                level, message = (
                    "WARN",
                    "command rate-limited by velocity limits: " + ", ".join(r.rate_limited),
                )
            else:
                message = "tracking /joint_commands (LoLA)"
        else:
            message = "LoLA connected, holding the initial posture, waiting for /joint_commands"
        self.diagnostics.update(level, message, **values)

    def _on_watchdog_timer(self) -> None:
        if self._names_pending:
            self._check_commander()
        if self._watchdog_expired():
            self._step(None, watchdog=True)

    def _on_realtime_timer(self) -> None:
        if self._names_pending:
            self._check_commander()
        if self._ahead:
            if self.tick in self._ahead:
                self._target = self._ahead.pop(self.tick)
            for old in [j for j in self._ahead if j < self.tick]:
                del self._ahead[old]
        # deadline: the command answering the state of this tick came within the period
        if (
            self.publish_clock
            and self._last_command_tick >= 0
            and (self._last_command_tick < self.tick)
        ):
            self.counters["missed_deadlines"] += 1
            self.last_missed_tick = self.tick
        watchdog = self._watchdog_expired()
        self._step(None if watchdog else self._target, watchdog=watchdog)

    # ------------------------------------------------------------------ one tick
    def _step(self, target: np.ndarray | None, *, watchdog: bool) -> None:
        result = self.filter.step(target, self.period)
        previous = self.measured
        self.measured = self.backend.apply(result.sent, self.period)
        self.velocity = (self.measured - previous) / self.period
        self.tick += 1
        self._last_tick_wall = self._wall()
        if watchdog and not self._in_watchdog:
            self.counters["watchdog_events"] += 1
        self._in_watchdog = watchdog
        if result.clamped:
            self.counters["clamped_commands"] += 1
        if result.rate_limited:
            self.counters["rate_limited_ticks"] += 1
        self._publish_state()
        self._report(result, watchdog)

    def _publish_state(self) -> None:
        t_ns = self.sim_time_ns if self.publish_clock else self.get_clock().now().nanoseconds
        if self.pub_clock is not None:
            self.pub_clock.publish(cdr.clock(t_ns))
        self.pub_states.publish(joint_state_cdr(self.measured, t_ns, velocities=self.velocity))
        stamp = time_from_ns(t_ns)
        base = self.backend.base_pose()
        if base is not None:
            self.pub_base.publish(pose_stamped_from_se3(base, stamp, FRAME_WORLD))
        self.pub_sensors.publish(self.backend.sensors(), stamp)

    def _report(self, result: FilterResult, watchdog: bool) -> None:
        if self.clocked:
            self._report_clocked()
            return
        values = dict(
            self.counters,
            tick=self.tick,
            sim_time=f"{self.sim_time_ns * 1e-9:.3f}",
            last_missed_tick=self.last_missed_tick,
        )
        if self._error is not None:
            self.diagnostics.update("ERROR", self._error, **values)
        elif watchdog and self.counters["commands"] == 0:
            # nothing is due before the first command: holding the start posture is no fault
            self.diagnostics.update(
                "OK", "holding the initial posture, waiting for /joint_commands", **values
            )
        elif watchdog:
            self.diagnostics.update(
                "WARN",
                f"watchdog: no /joint_commands for {self.watchdog_periods} periods, "
                "holding the last safe posture",
                **values,
            )
        elif result.clamped:
            self.diagnostics.update(
                "WARN", "command clamped to joint limits: " + ", ".join(result.clamped), **values
            )
        elif result.rate_limited:
            self.diagnostics.update(
                "WARN",
                "command rate-limited by velocity limits: " + ", ".join(result.rate_limited),
                **values,
            )
        else:
            self.diagnostics.update("OK", "tracking /joint_commands", **values)

    def close(self) -> None:
        self.backend.close()


main = NaoHal.main


if __name__ == "__main__":
    raise SystemExit(main())
