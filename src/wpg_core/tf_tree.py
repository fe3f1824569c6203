"""The TF tree of the NAO: every link of :func:`wpg_core.urdf.nao_urdf` from a configuration.

    tree = NaoTfTree()                   # from params/nao.yaml (or a NaoParams / a YAML path)
    tree.static()                        # fixed frames: r_sole, l_sole, head, camera_top
    tree.dynamic(q)                      # world -> base, then each joint's link from its mother
    tree.transforms(q)                   # both

Each :class:`Transform` is ``(parent, child, translation (3,), rotation (x, y, z, w))``: the
pose of ``child`` in ``parent``, i.e. what a ``geometry_msgs/TransformStamped`` holds
(``header.frame_id`` = parent, ``child_frame_id`` = child). ``q`` is pinocchio's configuration
of :func:`wpg_core.model.nao_model` (29: the base pose [x, y, z, qx, qy, qz, qw] in ``world``,
then the 22 joints in the contract order). A revolute joint's link sits at the offset b_j in
its mother, rotated by exp(â_j q_j) (seed eq. 2.10); composing the transforms from ``world``
gives pinocchio's forward kinematics of every frame (``test/core/test_tf_tree.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from .model import NaoParams, load_params
from .urdf import fixed_frames, link_name

WORLD_FRAME = "world"


class Transform(NamedTuple):
    """Pose of ``child`` in ``parent``: translation (3,) and unit quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: np.ndarray
    rotation: np.ndarray


def _unit(quat_xyzw) -> np.ndarray:
    q = np.asarray(quat_xyzw, dtype=float).reshape(4)
    n = float(np.linalg.norm(q))
    if not n > 0.0:
        raise ValueError(f"not a quaternion: {q}")
    return q / n


def base_transform(q_base, parent: str = WORLD_FRAME, child: str = "base") -> Transform:
    """``parent`` -> ``child`` from a pose [x, y, z, qx, qy, qz, qw] (e.g. ``q[:7]``; a measured
    base pose as its own frame: ``child='base_measured'``)."""
    pose = np.asarray(q_base, dtype=float).reshape(7)
    return Transform(parent, child, pose[:3].copy(), _unit(pose[3:]))


class NaoTfTree:
    """The link tree of the URDF: joint links (moving) and fixed frames (static)."""

    def __init__(self, params: NaoParams | str | Path | None = None):
        p = params if isinstance(params, NaoParams) else load_params(params)
        self.params = p
        self.base_frame = link_name(p, 1)
        jointed = p.bodies[1:]
        self.parents = tuple(link_name(p, b.mother) for b in jointed)
        self.children = tuple(link_name(p, b.id) for b in jointed)
        self.joint_names = tuple(str(b.joint) for b in jointed)
        self._offsets = np.array([b.position for b in jointed])
        self._axes = np.array([b.axis for b in jointed])
        self._static = tuple(
            Transform(f.parent, f.name, f.xyz.copy(), f.quaternion()) for f in fixed_frames(p)
        )

    @property
    def links(self) -> tuple[str, ...]:
        """Every frame of the tree but ``world``: base, the joint links, the fixed frames."""
        return (self.base_frame, *self.children, *(t.child for t in self._static))

    def static(self) -> list[Transform]:
        """The fixed frames (``/tf_static``), each in its link."""
        return [
            Transform(t.parent, t.child, t.translation.copy(), t.rotation.copy())
            for t in self._static
        ]

    def joint_rotations(self, joints) -> np.ndarray:
        """(22, 4) quaternions (x, y, z, w) of exp(â_j q_j)."""
        joints = np.asarray(joints, dtype=float).reshape(len(self.joint_names))
        half = 0.5 * joints
        return np.column_stack([self._axes * np.sin(half)[:, None], np.cos(half)])

    def dynamic(self, q, base: bool = True) -> list[Transform]:
        """``world`` -> ``base`` (unless ``base=False``) and each joint's link in its mother."""
        q = np.asarray(q, dtype=float)
        if q.shape != (7 + len(self.joint_names),):
            raise ValueError(
                f"expected a configuration of {7 + len(self.joint_names)}, got {q.shape}"
            )
        rot = self.joint_rotations(q[7:])
        out = [base_transform(q[:7], WORLD_FRAME, self.base_frame)] if base else []
        out += [
            Transform(parent, child, offset.copy(), r)
            for parent, child, offset, r in zip(self.parents, self.children, self._offsets, rot)
        ]
        return out

    def transforms(self, q) -> list[Transform]:
        """Every transform of the tree at ``q``: :meth:`dynamic` then :meth:`static`."""
        return self.dynamic(q) + self.static()


def quaternion_to_matrix(quat_xyzw) -> np.ndarray:
    """3x3 rotation of a unit quaternion (x, y, z, w)."""
    x, y, z, w = _unit(quat_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def compose(transforms: list[Transform], root: str = WORLD_FRAME) -> dict[str, np.ndarray]:
    """{frame: 4x4 pose in ``root``} of every frame reachable from ``root`` (a tree listed in
    any order)."""
    by_parent: dict[str, list[Transform]] = {}
    for t in transforms:
        by_parent.setdefault(t.parent, []).append(t)
    poses = {root: np.eye(4)}
    stack = [root]
    while stack:
        parent = stack.pop()
        for t in by_parent.get(parent, ()):
            local = np.eye(4)
            local[:3, :3] = quaternion_to_matrix(t.rotation)
            local[:3, 3] = t.translation
            poses[t.child] = poses[parent] @ local
            stack.append(t.child)
    return poses
