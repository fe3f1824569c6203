"""Physics simulation of the seed's NAO in MuJoCo (no ROS).

- :mod:`.mjcf`: the MJCF model generated from ``params/nao.yaml`` + ``params/physics.yaml``.
- :mod:`.sim`: :class:`NaoSim` (reset from a pinocchio configuration, 10 ms steps of position
  targets, FSR/IMU readout, measured ZMP) and :func:`replay` of an offline walk.
"""

from .config import PhysicsParams, PhysicsParamsError, load_physics_params
from .mjcf import build_mjcf, build_mujoco_model

__all__ = [
    "PhysicsParams",
    "PhysicsParamsError",
    "load_physics_params",
    "build_mjcf",
    "build_mujoco_model",
]
