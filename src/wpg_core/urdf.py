"""NAO as a URDF, generated from ``params/nao.yaml`` (and ``params/physics.yaml`` for the
effort limits and the sole thickness): no second copy of any number of the model.

    nao_urdf() -> str          # the robot description (``/robot_description``, ``wpg urdf``)

What it holds, body by body of Appendix E (:func:`wpg_core.model.load_params`):

* one ``link`` per body, named as the pinocchio frames of :func:`wpg_core.model.nao_model`
  (``base`` for body 1, the body's name otherwise: ``RPelvis`` ... ``LForeArm``), with its
  ``inertial``: mass, CoM (``origin xyz``, no rotation: the seed's body frames are parallel to
  ``world`` at q = 0) and the (symmetrised) inertia tensor about the CoM in the link axes;
* one ``revolute`` joint per jointed body, named as the contract's joints, ``origin xyz`` = the
  offset b_j in the mother link, ``axis`` = the seed's a_j, ``limit`` lower/upper (rad) from
  ``limits_deg``, ``velocity`` from ``velocity_limit`` and ``effort`` = the servo's torque
  limit of physics.yaml (stall torque x reduction);
* fixed links at the model's frames (:data:`FIXED_FRAMES`): ``r_sole``, ``l_sole``, ``head``
  (``nao.yaml`` ``frames``) and ``camera_top`` (:data:`CAMERA_TOP`: not in the seed);
* visual and collision shapes, for pictures only (NAO's meshes are not free to redistribute,
  so there are none): the sole boxes of ``nao.yaml`` ``sole`` (bottom face on the sole plane,
  physics.yaml's ``sole_thickness`` high, as in the MuJoCo model), a cylinder from each link's
  origin to its end point, a ball at the head and at the joints of zero-length links, a box
  torso from the hips to the neck and between the shoulders.

Loaded back by pinocchio (``pin.buildModelFromXML(text, pin.JointModelFreeFlyer())``) it is
``nao_model()`` (``test/core/test_urdf.py``: the same FK of every frame, masses, inertias and
limits), except for the order of the joints in q: pinocchio's URDF parser visits the children
of a link in the order of their joint names, so map configurations by joint name.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from .model import BASE_FRAME, FRAME_NAMES, NaoParams, load_params
from .physics.config import PhysicsParams, load_physics_params
from .physics.mjcf import SOLE_FRAME, sole_box

ROBOT_NAME = "nao"


@dataclass(frozen=True)
class FixedFrame:
    """A frame fixed on a link: ``name`` (its URDF link), ``parent`` link, translation in the
    parent and the rotation about the parent's y axis (pitch, rad)."""

    name: str
    parent: str
    xyz: np.ndarray
    pitch: float = 0.0

    def quaternion(self) -> np.ndarray:
        """(x, y, z, w) of the rotation."""
        return np.array([0.0, np.sin(0.5 * self.pitch), 0.0, np.cos(0.5 * self.pitch)])


#: NAO's top camera in the ``Head`` link (the HeadPitch joint frame): Aldebaran's NAO V6
#: documentation, "Video camera" page (CameraTop: x 58.71 mm, z 63.64 mm, tilted 1.2 deg down).
#: The seed has no camera; the head frame (x = gaze) stays the one the gaze task aims. X
#: forward, z up (the ROS body convention, not the optical one).
CAMERA_TOP = ("camera_top", np.array([0.05871, 0.0, 0.06364]), np.deg2rad(1.2))

# Picture-only sizes (m): link radii by body name suffix, joint balls, head ball, torso depth.
_RADIUS = {"Thigh": 0.028, "Tibia": 0.025, "Bicep": 0.022, "ForeArm": 0.018}
_LINK_RADIUS = 0.02
_JOINT_BALL = 0.018
_HEAD_BALL = 0.055
_TORSO_DEPTH = 0.08

_COLORS = {
    "body": (0.92, 0.92, 0.92, 1.0),
    "joint": (0.35, 0.35, 0.40, 1.0),
    "right": (0.85, 0.35, 0.30, 1.0),
    "left": (0.30, 0.50, 0.85, 1.0),
    "camera": (0.10, 0.10, 0.10, 1.0),
}


def link_name(params: NaoParams, body_id: int) -> str:
    """The URDF link (and TF frame) of Appendix E body ``body_id``."""
    b = params.bodies[body_id - 1]
    return BASE_FRAME if b.joint is None else b.name


def fixed_frames(params: NaoParams) -> tuple[FixedFrame, ...]:
    """The fixed links: ``nao.yaml``'s frames (``r_sole``, ``l_sole``, ``head``, …), then
    ``camera_top`` on the head frame's link."""
    out = [
        FixedFrame(name, link_name(params, body), np.asarray(placement, dtype=float))
        for name, (body, placement) in params.frames.items()
    ]
    head_body = params.frames["head"][0]
    name, xyz, pitch = CAMERA_TOP
    out.append(FixedFrame(name, link_name(params, head_body), xyz.copy(), float(pitch)))
    return tuple(out)


def _f(x: float) -> str:
    """Shortest text that reads back as the same float."""
    return repr(float(x))


def _v(values) -> str:
    return " ".join(_f(v) for v in np.ravel(values))


def _a(**kw) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in kw.items())


def _rpy_z_to(d: np.ndarray) -> tuple[float, float, float]:
    """Roll-pitch-yaw of a rotation taking +z to the unit vector ``d`` (URDF cylinders lie
    along z)."""
    d = d / np.linalg.norm(d)
    pitch = float(np.arctan2(np.hypot(d[0], d[1]), d[2]))
    yaw = float(np.arctan2(d[1], d[0]))
    return 0.0, pitch, yaw


def _shape(kind: str, geometry: str, xyz, rpy=(0.0, 0.0, 0.0), material: str | None = None):
    origin = f"<origin {_a(xyz=_v(xyz), rpy=_v(rpy))}/>"
    mat = f'<material name="{material}"/>' if material else ""
    return f"    <{kind}>{origin}<geometry>{geometry}</geometry>{mat}</{kind}>"


def _shapes(params: NaoParams, physics: PhysicsParams, body_id: int) -> list[str]:
    """Visual and collision elements of one body (see the module docstring)."""
    b = params.bodies[body_id - 1]
    children = [c for c in params.bodies if c.mother == body_id]
    sole_of = {params.frames[f][0]: side for side, f in SOLE_FRAME.items()}
    head_body = params.frames["head"][0]
    side = "right" if b.name.startswith(("R", "r_")) else "left"
    color = side if b.name[0] in "RLrl" and b.joint is not None else "body"
    shapes: list[tuple[str, np.ndarray, tuple[float, float, float], str]] = []
    if b.joint is None:  # torso box: hips to neck, between the shoulders
        zs = [c.position[2] for c in children]
        ys = [abs(c.position[1]) for c in children]
        lo, hi = min(zs), max(zs)
        size = np.array([_TORSO_DEPTH, 2.0 * max(ys) - 2.0 * _LINK_RADIUS, hi - lo])
        shapes.append(
            (
                f"<box size={quoteattr(_v(size))}/>",
                np.array([0.0, 0.0, 0.5 * (lo + hi)]),
                (0.0, 0.0, 0.0),
                "body",
            )
        )
    elif body_id == head_body:
        shapes.append((f"<sphere radius={quoteattr(_f(_HEAD_BALL))}/>", b.com, (0, 0, 0), "body"))
    elif body_id in sole_of:
        sole_side = sole_of[body_id]
        placement = params.frames[SOLE_FRAME[sole_side]][1]
        center, half = sole_box(params, sole_side, physics.sole_thickness)
        length = float(np.linalg.norm(placement))
        shapes.append(
            (
                f"<cylinder {_a(radius=_f(_LINK_RADIUS), length=_f(length))}/>",
                0.5 * placement,
                _rpy_z_to(placement),
                "joint",
            )
        )
        shapes.append(
            (f"<box size={quoteattr(_v(2.0 * half))}/>", placement + center, (0, 0, 0), sole_side)
        )
    elif np.linalg.norm(b.end_point) > 0.0:
        r = next((v for k, v in _RADIUS.items() if b.name.endswith(k)), _LINK_RADIUS)
        length = float(np.linalg.norm(b.end_point))
        shapes.append(
            (
                f"<cylinder {_a(radius=_f(r), length=_f(length))}/>",
                0.5 * b.end_point,
                _rpy_z_to(b.end_point),
                color,
            )
        )
    else:
        shapes.append(
            (f"<sphere radius={quoteattr(_f(_JOINT_BALL))}/>", np.zeros(3), (0, 0, 0), "joint")
        )
    out = []
    for geometry, xyz, rpy, material in shapes:
        out.append(_shape("visual", geometry, xyz, rpy, material))
        out.append(_shape("collision", geometry, xyz, rpy))
    return out


def nao_urdf(
    params: NaoParams | str | None = None, physics: PhysicsParams | str | None = None
) -> str:
    """The URDF text of the NAO of ``params`` (a :class:`NaoParams` or a model YAML path,
    default ``params/nao.yaml``); ``physics`` (default ``params/physics.yaml``) gives the
    effort limits and the sole thickness."""
    p = params if isinstance(params, NaoParams) else load_params(params)
    ph = physics if isinstance(physics, PhysicsParams) else load_physics_params(physics)
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- generated by wpg_core.urdf from {p.source.name} (Appendix E of the seed thesis):"
        " do not edit. Simple shapes, no meshes. -->",
        f"<robot name={quoteattr(ROBOT_NAME)}>",
    ]
    for name, rgba in _COLORS.items():
        lines.append(f'  <material name="{name}"><color rgba="{_v(rgba)}"/></material>')
    for b in p.bodies:
        link = link_name(p, b.id)
        I = b.inertia
        lines.append(f"  <link name={quoteattr(link)}>")
        lines.append(
            "    <inertial>"
            f"<origin {_a(xyz=_v(b.com), rpy='0 0 0')}/>"
            f"<mass value={quoteattr(_f(b.mass))}/>"
            "<inertia "
            + _a(
                ixx=_f(I[0, 0]),
                ixy=_f(I[0, 1]),
                ixz=_f(I[0, 2]),
                iyy=_f(I[1, 1]),
                iyz=_f(I[1, 2]),
                izz=_f(I[2, 2]),
            )
            + "/></inertial>"
        )
        lines += _shapes(p, ph, b.id)
        lines.append("  </link>")
        if b.joint is None:
            continue
        lo, hi = b.limits
        lines += [
            f"  <joint {_a(name=b.joint, type='revolute')}>",
            f"    <parent link={quoteattr(link_name(p, b.mother))}/>",
            f"    <child link={quoteattr(link)}/>",
            f"    <origin {_a(xyz=_v(b.position), rpy='0 0 0')}/>",
            f"    <axis xyz={quoteattr(_v(b.axis))}/>",
            "    <limit "
            + _a(
                lower=_f(lo),
                upper=_f(hi),
                velocity=_f(b.velocity_limit),
                effort=_f(ph.servos[b.joint].torque),
            )
            + "/>",
            "  </joint>",
        ]
    for frame in fixed_frames(p):
        camera = frame.name.startswith("camera")
        lines.append(f"  <link name={quoteattr(frame.name)}>")
        if camera:  # a small box where the lens is
            lines.append(
                _shape("visual", '<box size="0.01 0.02 0.02"/>', np.zeros(3), material="camera")
            )
        lines += [
            "  </link>",
            f"  <joint {_a(name=frame.name + '_joint', type='fixed')}>",
            f"    <parent link={quoteattr(frame.parent)}/>",
            f"    <child link={quoteattr(frame.name)}/>",
            f"    <origin {_a(xyz=_v(frame.xyz), rpy=_v([0.0, frame.pitch, 0.0]))}/>",
            "  </joint>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


__all__ = ["CAMERA_TOP", "FRAME_NAMES", "FixedFrame", "fixed_frames", "link_name", "nao_urdf"]
