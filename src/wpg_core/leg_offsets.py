"""Joint offsets that move a sole relative to the base: NAO's 5 leg joints below the shared hip
yaw-pitch (hip roll and pitch, knee, ankle pitch and roll), solved on the sole Jacobian. Pure
numerics (no ROS); used by :mod:`wpg_core.step_adjustment` to move a swing foot's landing and
a support foot's hold in joint space, under the pattern.

With the base at the identity, the sole frame's Jacobian J (pinocchio, LOCAL_WORLD_ALIGNED) is
in the base frame; its rows (v_x, v_y, v_z, ω_x, ω_y) on the 5 leg joints make a square system

    J₅ δq = (δp, 0, 0)

for a sole displacement δp (base frame) with its roll and pitch kept (first order; the yaw,
which only the hip yaw-pitch turns, moves by the second order).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wpg_core.joints import SOLE_FRAME
from wpg_core.model import NaoModel

SIDES = ("right", "left")
LEG_JOINTS = ("HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")


class LegOffsets:
    """δq of the 5 leg joints that move each sole by a given displacement in the base frame."""

    def __init__(self, nao: NaoModel):
        self.nao = nao
        self._data = nao.model.createData()
        self._fid = {s: nao.frame_id[f] for s, f in SOLE_FRAME.items()}
        model = nao.model
        self._cols = {
            s: [model.joints[model.getJointId(f"{s[0].upper()}{j}")].idx_v for j in LEG_JOINTS]
            for s in SIDES
        }
        self._idx = {s: [nao.joint_index[f"{s[0].upper()}{j}"] for j in LEG_JOINTS] for s in SIDES}

    def offsets(self, joints: np.ndarray, displacement: dict[str, np.ndarray]) -> np.ndarray:
        """(22,) joint offsets moving each side's sole by ``displacement[side]`` (3,) m, base
        frame, at the joint angles ``joints`` (22,)."""
        model, data = self.nao.model, self._data
        q = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], np.asarray(joints, dtype=float)])
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        out = np.zeros(self.nao.n_joints)
        for side, dp in displacement.items():
            J = pin.getFrameJacobian(model, data, self._fid[side], pin.LOCAL_WORLD_ALIGNED)
            out[self._idx[side]] = np.linalg.solve(
                J[:5][:, self._cols[side]], np.concatenate([np.asarray(dp, dtype=float), [0, 0]])
            )
        return out
