"""The stabilizer's inputs sample by sample, for the node suite (the ``stabilizer`` node): which
feed-forward sample is ready to be corrected, with which reference and which measurement, and
a freshness watchdog of the sensors. Pure (no ROS); stamps are integer ns, sample j at j T.

Time alignment, as :func:`wpg_core.physics.sim.replay_joints` (its loop index k is the command
sent, the measurement the state after command k − 1, the reference the plan of sample k − 1):
the command stamped j (nao_hal applies it during [jT, (j+1)T]) is the feed-forward q_ff(j)
corrected from the measurement stamped jT, i.e. the robot after command j − 1, so its
reference is the plan of sample j − 1: q_ref = [base(j−1), q_ff(j−1)], ZMP_pc(j−1), support and
phase of sample j − 1 (the first sample: its own). With ``lead`` L (real time: the command of
tick j + 1 made at tick j, as preview_controller's ``command_lead``, so that nao_hal has it a
period early) the command stamped j is made from the measurement stamped (j − L)T against the
plan of sample j − 1 − L: one period more of feedback latency for a period of slack.

When is sample j ready (``ready``)? Its feed-forward joints and base are in, and every sensor
is either at stamp ≥ (j − L)T, or stale (no reading for more than ``timeout``: it is
missing), or the wait is over: ``wait`` s (wall clock) after the first sensor of stamp
≥ (j − L)T arrived and the sample came in (the tick happened, a late reading is not waited for
longer), or
``timeout`` s after the sample came in when no sensor reached (j − L)T at all (every sensor
dead). Lock-step and real time alike: nao_hal
publishes the state and the sensors of tick j together, before the feed-forward of tick j is
made (lock-step) or just after it (real time, ``command_lead`` 1), so in a normal run no wall
clock decides anything.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from wpg_core.footsteps import FootstepPlan, initial_stance
from wpg_core.online import WalkSchedule
from wpg_core.stabilizer import Measurement, Reference

#: the sensors a measurement needs, by the names the watchdog reports
JOINTS, FSR, IMU = "joints", "fsr", "imu"


class SensorWatchdog:
    """Freshness of named sensor streams by their stamps: a stream is missing at time ``now``
    when its newest reading is older than ``timeout_ns`` (or it never came)."""

    def __init__(self, timeout_ns: int, names: Sequence[str]):
        if timeout_ns <= 0:
            raise ValueError(f"sensor timeout must be > 0 ns, got {timeout_ns}")
        self.timeout_ns = int(timeout_ns)
        self.last: dict[str, int | None] = {n: None for n in names}

    def seen(self, name: str, stamp_ns: int) -> None:
        prev = self.last[name]
        self.last[name] = int(stamp_ns) if prev is None else max(prev, int(stamp_ns))

    def missing(self, now_ns: int) -> dict[str, int | None]:
        """name -> age (ns; None: never received) of each stream missing at ``now_ns``."""
        out: dict[str, int | None] = {}
        for name, last in self.last.items():
            if last is None:
                out[name] = None
            elif now_ns - last > self.timeout_ns:
                out[name] = now_ns - last
        return out

    def describe(self, missing: dict[str, int | None], labels: dict[str, str] | None = None) -> str:
        """One line naming what is missing, e.g. ``/imu: no message for more than 50 ms``
        ('' if nothing); the same line while it stays missing (the ages change)."""
        labels = labels or {}
        limit = f"{self.timeout_ns * 1e-6:g} ms"
        return "; ".join(
            f"{labels.get(name, name)}: "
            + ("never received" if age is None else f"no message for more than {limit}")
            for name, age in missing.items()
        )


@dataclass
class StabilizerTick:
    """One command to make: sample ``j``, its reference, the measurement (None: missing, then
    ``missing`` says why); ``late``: the sensors whose newest reading is older than the
    measurement's time (waited for, not missing yet: their previous reading is used);
    ``starting``: the first samples, before every sensor was heard from (no measurement, no
    fault)."""

    j: int
    reference: Reference
    measurement: Measurement | None
    missing: str = ""
    late: tuple[str, ...] = ()
    starting: bool = False  # no reading of some sensor yet, within the timeout of the start


class StabilizerStream:
    """Pairs the feed-forward, the plan and the sensors by sample (see the module docstring).

    ``sensors=False`` (the stabilizer is off): a sample is ready as soon as its feed-forward is
    in; the sensors are not waited for."""

    def __init__(
        self,
        t_ns: int,
        pattern,
        timeout: float = 0.05,
        wait: float = 0.05,
        sensors: bool = True,
        clock: Callable[[], float] = time.monotonic,
        labels: dict[str, str] | None = None,
        lead: int = 0,
    ):
        if lead < 0:
            raise ValueError(f"lead must be >= 0 samples, got {lead}")
        self.t_ns, self.lead = int(t_ns), int(lead)
        self.watchdog = SensorWatchdog(int(round(timeout * 1e9)), (JOINTS, FSR, IMU))
        self.timeout, self.wait = float(timeout), float(wait)
        self.sensors = sensors
        self.clock = clock
        self.labels = labels or {JOINTS: "joints", FSR: "FSR", IMU: "IMU"}
        self.schedule = WalkSchedule(pattern, initial_stance())
        self.ff: dict[int, np.ndarray] = {}
        self.base: dict[int, np.ndarray] = {}
        self.zmp: dict[int, np.ndarray] = {}
        self._complete_wall: dict[int, float] = {}
        self.next_j: int | None = None  # the next sample to command
        self.first_j: int | None = None
        self.joints: np.ndarray | None = None
        self.fsr: np.ndarray | None = None
        self.imu: tuple[np.ndarray, np.ndarray] | None = None
        self._newest_ns = -1  # newest sensor stamp, and the wall time it came
        self._newest_wall = 0.0

    # -- the plan -----------------------------------------------------------------------------
    def add_feedforward(self, j: int, joints: np.ndarray) -> None:
        self.ff[j] = np.asarray(joints, dtype=float)
        self._completed(j)

    def add_base(self, j: int, base: np.ndarray) -> None:
        self.base[j] = np.asarray(base, dtype=float)
        self._completed(j)

    def add_zmp(self, j: int, zmp) -> None:
        self.zmp[j] = np.asarray(zmp, dtype=float)[:2]

    def set_plan(self, plan: FootstepPlan, start: int) -> None:
        """The plan being executed from sample ``start`` (/wpg/footsteps): support and phase.
        preview_controller has checked it; here a replan (same start) or a new walk (from the
        stance it starts at, where the robot stands)."""
        walk = self.schedule.walk
        if walk is None or walk.end <= start:
            self.schedule = WalkSchedule(self.schedule.params, dict(plan.initial))
        self.schedule.set_plan(plan, start, start)

    def _completed(self, j: int) -> None:
        if j in self.ff and j in self.base:
            self._complete_wall.setdefault(j, self.clock())
            if self.next_j is None:
                self.next_j = self.first_j = j

    # -- the sensors --------------------------------------------------------------------------
    def _sensor(self, name: str, stamp_ns: int) -> None:
        self.watchdog.seen(name, stamp_ns)
        if stamp_ns > self._newest_ns:
            self._newest_ns, self._newest_wall = int(stamp_ns), self.clock()

    def add_joints(self, stamp_ns: int, joints) -> None:
        self.joints = np.asarray(joints, dtype=float)
        self._sensor(JOINTS, stamp_ns)

    def add_fsr(self, stamp_ns: int, forces) -> None:
        self.fsr = np.asarray(forces, dtype=float)
        self._sensor(FSR, stamp_ns)

    def add_imu(self, stamp_ns: int, orientation_xyzw, gyro) -> None:
        self.imu = (np.asarray(orientation_xyzw, dtype=float), np.asarray(gyro, dtype=float))
        self._sensor(IMU, stamp_ns)

    # -- readiness ----------------------------------------------------------------------------
    def deadline(self, j: int) -> float | None:
        """Wall time at which sample j is ready whatever the sensors (None: ready now, or not
        complete)."""
        if j not in self._complete_wall or not self.sensors:
            return None
        now_ns = (j - self.lead) * self.t_ns
        last = self.watchdog.last
        missing = self.watchdog.missing(now_ns)
        waiting = [n for n, s in last.items() if n not in missing and s is not None and s < now_ns]
        if not waiting:
            return None
        if self._newest_ns >= now_ns:  # the tick happened: a late reading is waited for briefly
            return max(self._newest_wall, self._complete_wall[j]) + self.wait
        return self._complete_wall[j] + self.timeout  # no sensor reached the tick

    def pending(self) -> float | None:
        """The wall time of the next deadline of a complete sample waiting for sensors."""
        later = [k for k in self._complete_wall if self.next_j is not None and k >= self.next_j]
        return self.deadline(min(later)) if later else None

    def ready(self) -> list[StabilizerTick]:
        """The samples ready now, in order (each removed from the stream)."""
        out = []
        while self.next_j is not None:
            later = [k for k in self._complete_wall if k >= self.next_j]
            if not later:
                break
            j = self.next_j = min(later)  # (a lost sample is skipped, not waited for)
            d = self.deadline(j)
            if d is not None and self.clock() < d:
                break
            out.append(self._tick(j))
            self.next_j = j + 1
            for old in [k for k in self.ff if k < j - 2 - self.lead]:
                self.ff.pop(old, None)
                self.base.pop(old, None)
                self._complete_wall.pop(old, None)
            for old in [k for k in self.zmp if k < j - 2 - self.lead]:
                del self.zmp[old]
        return out

    def _tick(self, j: int) -> StabilizerTick:
        i = j - 1 - self.lead  # the plan at the measurement's time (the first samples: j)
        if i not in self.ff or i not in self.base:
            i = j
        targets = self.schedule.sample(i)
        zmp = self.zmp.get(i)
        if zmp is None:  # not in (yet): the newest earlier one, else the plan's ZMP_ref
            earlier = [k for k in self.zmp if k <= i]
            zmp = self.zmp[max(earlier)] if earlier else np.asarray(targets.zmp_ref, float)
        reference = Reference(
            q=np.concatenate([self.base[i], self.ff[i]]),
            zmp=zmp,
            support=targets.support,
            phase=targets.phase,
            command=self.ff[j],
        )
        if not self.sensors:
            return StabilizerTick(j, reference, None)
        missing = self.watchdog.missing((j - self.lead) * self.t_ns)
        assert self.first_j is not None
        if (j - self.first_j) * self.t_ns <= self.watchdog.timeout_ns:
            # starting: a sensor not heard from yet is no fault for the timeout's length (the
            # suite may start walking before this node's subscriptions have their first reading)
            never = [n for n, age in missing.items() if age is None]
            if never:
                return StabilizerTick(j, reference, None, starting=True)
        if missing:
            why = self.watchdog.describe(missing, self.labels)
            return StabilizerTick(j, reference, None, why)
        assert self.joints is not None and self.fsr is not None and self.imu is not None
        measurement = Measurement(self.joints, self.fsr, self.imu[0], self.imu[1])
        now_ns = (j - self.lead) * self.t_ns
        late = tuple(n for n, t in self.watchdog.last.items() if t is not None and t < now_ns)
        return StabilizerTick(j, reference, measurement, late=late)
