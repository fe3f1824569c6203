"""The multibody and FSR ZMP of streams that arrive sample by sample (zmp_estimator's logic).

:class:`ZmpStream` pairs joints and base pose by sample and gives ZMP(j) (eqs. 2.120-2.121,
central differences, exactly ``wpg_core.pattern.walk_zmp``) once q(j + 1) is known; the first
sample of a stream uses q(-1) = q(0) (the robot stood still before). :class:`MeasuredZmp` pairs
FSR forces, measured joints and measured base of one stamp into the ZMP of eqs. 2.112-2.115.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .zmp_estimation import multibody_zmp_central, zmp_from_fsr


class ZmpStream:
    """Pairs joints and base by sample, emits ZMP(j) once q(j + 1) is known."""

    def __init__(self, nao, sample_time: float, p_z: float):
        self.nao, self.T, self.p_z = nao, sample_time, p_z
        self.data = nao.model.createData()
        self._joints: dict[int, np.ndarray] = {}
        self._base: dict[int, np.ndarray] = {}
        self.q: dict[int, np.ndarray] = {}
        self.first: int | None = None
        self.next: int | None = None  # next sample whose ZMP is due

    def add(self, j: int, joints=None, base=None) -> list[tuple[int, np.ndarray]]:
        if joints is not None:
            self._joints[j] = joints
        if base is not None:
            self._base[j] = base
        if j in self._joints and j in self._base:
            self.q[j] = np.concatenate([self._base.pop(j), self._joints.pop(j)])
            if self.first is None:
                self.first = self.next = j
        out: list[tuple[int, np.ndarray]] = []
        while self.next is not None and self.next + 1 in self.q:
            k = self.next
            prev = self.q[k - 1] if k - 1 in self.q else self.q[k]
            out.append(
                (
                    k,
                    multibody_zmp_central(
                        self.nao.model, self.data, prev, self.q[k], self.q[k + 1], self.T, self.p_z
                    ),
                )
            )
            self.q.pop(k - 1, None)
            self.next = k + 1
        return out


#: measured parts (FSR, joints, base) kept waiting for the rest of their stamp
PENDING_STAMPS = 20


class MeasuredZmp:
    """Pairs FSR readings, measured joints and measured base pose of one stamp -> FSR ZMP."""

    def __init__(self, nao, p_z: float):
        self.nao, self.p_z = nao, p_z
        self.data = nao.model.createData()
        self._parts: dict[int, dict[str, np.ndarray]] = {}

    def add(self, t_ns: int, **part) -> tuple[np.ndarray, float] | None:
        """The ZMP (2,) and load once all three parts of ``t_ns`` arrived (else None)."""
        parts = self._parts.setdefault(t_ns, {})
        parts.update(part)
        if len(parts) < 3:
            while len(self._parts) > PENDING_STAMPS:  # a part that never came
                del self._parts[min(self._parts)]
            return None
        del self._parts[t_ns]
        for old in [t for t in self._parts if t < t_ns]:  # stale halves
            del self._parts[old]
        q = np.concatenate([parts["base"], parts["joints"]])
        pin.framesForwardKinematics(self.nao.model, self.data, q)
        soles = {
            side: self.data.oMf[self.nao.frame_id[frame]]
            for side, frame in (("left", "l_sole"), ("right", "r_sole"))
        }
        fsr = parts["fsr"]  # LoLA order: L FL FR RL RR, R ...
        return zmp_from_fsr(self.nao, soles, {"left": fsr[:4], "right": fsr[4:8]}, self.p_z)
