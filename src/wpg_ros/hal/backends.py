"""Robot backends behind nao_hal: what executes the (already safe) joint commands.

``nao_hal`` validates, clamps and rate-limits commands, then hands them to a :class:`HalBackend`:

* ``kinematic`` (:class:`KinematicBackend`, the default): perfect tracking, the measured joints
  are the commanded ones; no base measurement.
* ``mujoco`` (:class:`MujocoBackend`): the seed's NAO in MuJoCo (``wpg_core.physics``): each
  command is the servo target for one period of 1 ms physics steps; it measures the joints, the
  8 FSRs, the torso IMU and the true base pose (:meth:`HalBackend.sensors`).
* ``lola`` (:class:`wpg_ros.hal.lola.LolaBackend`): a real NAO V6 (or ``wpg lola-sim``) over
  LoLA's unix socket (parameter ``lola_socket``). Its 12 ms clock drives nao_hal
  (``drives_clock``): it answers every LoLA cycle itself and hands the cycles to the node.

A backend works in the contract's joint order (``wpg_core.model.JOINT_NAMES``), radians.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np


class BackendError(RuntimeError):
    """A backend that cannot be built or that failed."""


@dataclass
class BackendSensors:
    """What a backend measures beyond the joints (None fields: not measured).

    ``fsr``: (8,) foot force sensors (N), LoLA order LFsrFL LFsrFR LFsrRL LFsrRR RFsrFL ... RFsrRR;
    ``foot_wrench``: side -> (force (3,), torque (3,)) in that sole frame about its origin, from
    the FSRs; ``imu_orientation`` [x y z w] in world, ``gyro`` rad/s and ``accelerometer`` m/s^2
    (specific force) in the torso frame."""

    fsr: np.ndarray | None = None
    foot_wrench: dict | None = None
    imu_orientation: np.ndarray | None = None
    gyro: np.ndarray | None = None
    accelerometer: np.ndarray | None = None


class HalBackend(abc.ABC):
    """Interface of a nao_hal backend."""

    name = "abstract"

    @abc.abstractmethod
    def reset(self, q: np.ndarray) -> np.ndarray:
        """Put the robot at joint posture ``q`` (22,); return the measured joints."""

    @abc.abstractmethod
    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        """Send ``command`` (22,) for one period ``dt`` (s); return the measured joints after it."""

    def base_pose(self):
        """Measured pose of ``base`` in ``world`` as a ``pinocchio.SE3``, or None if unknown."""
        return None

    def sensors(self) -> BackendSensors | None:
        """Foot force sensors and IMU after the last reset/apply, or None if not measured."""
        return None

    def close(self) -> None:  # noqa: B027 (optional hook: most backends hold nothing)
        """Release resources (sockets, simulators)."""


class KinematicBackend(HalBackend):
    """Perfect tracking: the measured posture is the last command."""

    name = "kinematic"

    def __init__(self, n_joints: int = 22):
        self._q = np.zeros(n_joints)

    def reset(self, q: np.ndarray) -> np.ndarray:
        self._q = np.array(q, dtype=float)
        return self._q.copy()

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        self._q = np.array(command, dtype=float)
        return self._q.copy()


class MujocoBackend(HalBackend):
    """The seed's NAO in MuJoCo (:class:`wpg_core.physics.sim.NaoSim`).

    ``reset(q)`` stands the robot with joint posture q with its right sole frame on the
    contract's initial right sole (world origin, axes of ``world``); ``apply(command, dt)`` holds
    the servo targets for dt (dt / 1 ms physics steps) and returns the measured joints.
    ``base_pose`` is the simulator's truth; ``sensors`` the FSRs and IMU of that period.
    ``model_params`` / ``physics_params``: nao.yaml / physics.yaml paths (default params/).
    """

    name = "mujoco"

    def __init__(self, model_params=None, physics_params=None, disturbance=None):
        try:
            import mujoco  # noqa: F401
        except ImportError as exc:  # pragma: no cover - the wheel is a dependency
            raise BackendError(f"backend 'mujoco' needs the mujoco package: {exc}") from None
        from wpg_core.model import NaoModel
        from wpg_core.physics.sim import NaoSim

        self.nao = NaoModel(model_params or None)
        # disturbance: pushes, latency, soft servos, slope, noise (wpg_core.physics.disturbance);
        # push times count from reset
        self.sim = NaoSim(self.nao, physics_params or None, disturbance=disturbance or None)
        self._state = None

    def standing_configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of joint posture q with the right sole at the origin."""
        import pinocchio as pin

        model = self.nao.model
        data = model.createData()
        q_full = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], np.asarray(q, dtype=float)])
        pin.framesForwardKinematics(model, data, q_full)
        base_in_sole = data.oMf[self.nao.frame_id["r_sole"]].inverse()
        return np.concatenate([pin.SE3ToXYZQUAT(base_in_sole), q_full[7:]])

    def reset(self, q: np.ndarray) -> np.ndarray:
        self._state = self.sim.reset(self.standing_configuration(q))
        return self._state.joints.copy()

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        self._state = self.sim.step(command, dt)
        return self._state.joints.copy()

    def base_pose(self):
        return None if self._state is None else self._state.base

    def sensors(self) -> BackendSensors | None:
        st = self._state
        if st is None:
            return None
        wrench = {}
        for side in ("left", "right"):
            f = st.fsr_of(side)
            xy = self.nao.fsr[side]
            # Normal forces along the sole z axis at the FSR points (sole plane): F = (0, 0, Σf),
            # τ = Σ p_i × f_i = (Σ y_i f_i, -Σ x_i f_i, 0) about the sole origin.
            wrench[side] = (
                np.array([0.0, 0.0, f.sum()]),
                np.array([xy[:, 1] @ f, -(xy[:, 0] @ f), 0.0]),
            )
        return BackendSensors(
            fsr=st.fsr.copy(),
            foot_wrench=wrench,
            imu_orientation=st.imu_orientation.copy(),
            gyro=st.gyro.copy(),
            accelerometer=st.accelerometer.copy(),
        )


#: name -> factory. ``lola`` is registered by :mod:`wpg_ros.hal.lola` when it is imported
#: (nao_hal imports it; it imports this module, so this one cannot import it back).
BACKENDS: dict[str, Callable[..., HalBackend]] = {
    "kinematic": KinematicBackend,
    "mujoco": MujocoBackend,
}


def backend_kwargs(name: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """The arguments nao_hal's parameters give backend ``name`` (``lola``: ``lola_socket``,
    ``period``; ``mujoco``: ``disturbance``, a params/disturbances file or '')."""
    if name == "mujoco":
        return {"disturbance": str(params.get("disturbance") or "") or None}
    if name == "lola":
        return {
            "socket_path": str(params.get("lola_socket") or "/tmp/robocup"),
            "period": float(params.get("period", 0.01)),
        }
    return {}


def make_backend(name: str, **kwargs) -> HalBackend:
    """Build the backend called ``name`` (``kinematic`` | ``mujoco`` | ``lola``)."""
    try:
        cls = BACKENDS[name]
    except KeyError:
        raise BackendError(
            f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}"
        ) from None
    return cls(**kwargs)
