"""The seed's NAO as a MuJoCo MJCF model, generated from ``params/nao.yaml`` (no second copy of
the numbers) and ``params/physics.yaml`` (what a simulation adds).

Kinematics and inertia (Appendix E, as :mod:`wpg_core.model` reads it): one ``body`` per
Appendix E body, nested by mother id, at ``pos = b_j`` in its mother with the identity
orientation (the seed's local frames are parallel to ``world`` at q = 0), an ``inertial`` with
the body's mass, CoM and full (symmetrised) inertia tensor about the CoM (``fullinertia``), one
``hinge`` per joint with the seed's axis a_j (constant in the body frame, so the same vector as
in the mother frame) and limits; a ``freejoint`` on the base. Geoms never carry mass
(``inertiafromgeom="false"``): MuJoCo's mass, CoM and inertia are exactly Appendix E's.

Collision: each sole is a box of NAO's sole outline (``nao.yaml`` ``sole``: front/back/inner/
outer edges from the sole frame) whose bottom face is the sole plane, ``sole_thickness`` high.
Only feet-floor and foot-foot contacts exist (contype/conaffinity bits: floor 1/0, feet 2/3,
other links 0/0, or 0/1 with ``contact.body_floor``). The other links are capsules/spheres sized
from the link lengths, for the pictures only.

Actuators: one ``position`` servo per joint (kp, kv, ``forcerange`` = the NAO motor's stall
torque x reduction; ``physics.yaml`` says where each number comes from). The reflected rotor
inertia is the joint ``armature``; a small ``damping`` models joint friction. The two hip
yaw-pitch joints keep two servos: the pattern commands them equal (NAO's shared motor).

Sensors: sites at the sole frames (``r_sole``, ``l_sole``), at the 8 FSR positions
(``LFsrFL`` ... ``RFsrRR``, on the sole plane; the forces are read out from the contact forces,
see :mod:`.sim`), and an ``imu`` site in the torso with a gyro, an accelerometer and a frame
orientation sensor.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

from wpg_core.joints import SOLE_FRAME
from wpg_core.model import NaoParams, load_params

from .config import PhysicsParams, load_physics_params

FSR_LABELS = ("FL", "FR", "RL", "RR")
SIDE_PREFIX = {"left": "L", "right": "R"}
SOLE_GEOM = {"right": "r_sole_box", "left": "l_sole_box"}

# Picture-only link radii (m), by body name suffix; NAO's links are ~4-6 cm thick.
_RADIUS = {"Thigh": 0.028, "Tibia": 0.025, "Bicep": 0.022, "ForeArm": 0.018}
_JOINT_BALL = 0.018


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.atleast_1d(values))


def _attrs(**kw) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in kw.items() if v is not None)


def sole_box(nao: NaoParams, side: str, thickness: float) -> tuple[np.ndarray, np.ndarray]:
    """(center in the sole frame, half sizes) of the collision box of ``side``'s sole."""
    corners = nao.sole.corners(side)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    center = np.array([*(0.5 * (lo + hi)), 0.5 * thickness])
    half = np.array([*(0.5 * (hi - lo)), 0.5 * thickness])
    return center, half


def build_mjcf(
    nao: NaoParams | None = None, physics: PhysicsParams | None = None, landmark=None
) -> str:
    """MJCF XML of the robot on a floor. ``landmark``: optional (3,) world point drawn as a
    purple ball (the seed's Fig. 4.4)."""
    nao = nao if nao is not None else load_params()
    physics = physics if physics is not None else load_physics_params()
    bodies = {b.id: b for b in nao.bodies}
    children: dict[int, list[int]] = {b.id: [] for b in nao.bodies}
    for b in nao.bodies[1:]:
        children[b.mother].append(b.id)
    link_contype, link_conaff = (0, 1) if physics.body_floor else (0, 0)
    sole_frames = {nao.frames[SOLE_FRAME[s]][0]: s for s in ("left", "right")}
    head_body, head_point = nao.frames["head"]

    def geoms(b) -> list[str]:
        """Picture-only shapes of body b (no mass, no contact unless body_floor)."""
        out = []
        common = dict(contype=link_contype, conaffinity=link_conaff, group=1, mass=None)
        if b.joint is None:  # torso: hips to neck
            zs = [bodies[c].position[2] for c in children[b.id]]
            r = 0.045
            out.append(
                _attrs(
                    name="torso",
                    type="capsule",
                    size=_fmt(r),
                    fromto=_fmt([0, 0, min(zs) + r, 0, 0, max(zs) - r]),
                    rgba="0.92 0.92 0.92 1",
                    **common,
                )
            )
            shoulders = [bodies[c].position for c in children[b.id] if bodies[c].position[1]]
            ys = [p[1] for p in shoulders if abs(p[2]) < 0.12 and p[2] > 0]
            if ys:
                z = max(p[2] for p in shoulders if p[2] > 0)
                out.append(
                    _attrs(
                        name="shoulders",
                        type="capsule",
                        size=_fmt(0.03),
                        fromto=_fmt([0, min(ys) + 0.02, z, 0, max(ys) - 0.02, z]),
                        rgba="0.92 0.92 0.92 1",
                        **common,
                    )
                )
        elif np.linalg.norm(b.end_point) > 0 and b.id not in sole_frames:
            r = next((v for k, v in _RADIUS.items() if b.name.endswith(k)), 0.02)
            if b.id == head_body:  # head ball around the camera
                out.append(
                    _attrs(
                        name=f"{b.name}_geom",
                        type="sphere",
                        size=_fmt(0.055),
                        pos=_fmt(b.com),
                        rgba="0.95 0.95 0.95 1",
                        **common,
                    )
                )
            else:
                out.append(
                    _attrs(
                        name=f"{b.name}_geom",
                        type="capsule",
                        size=_fmt(r),
                        fromto=_fmt([0, 0, 0, *b.end_point]),
                        rgba="0.85 0.85 0.88 1",
                        **common,
                    )
                )
        elif b.id not in sole_frames:
            out.append(
                _attrs(
                    name=f"{b.name}_geom",
                    type="sphere",
                    size=_fmt(_JOINT_BALL),
                    rgba="0.35 0.35 0.4 1",
                    **common,
                )
            )
        if b.id in sole_frames:  # foot: the collision sole box
            side = sole_frames[b.id]
            placement = nao.frames[SOLE_FRAME[side]][1]
            center, half = sole_box(nao, side, physics.sole_thickness)
            out.append(
                _attrs(
                    name=f"{b.name}_ankle",
                    type="capsule",
                    size=_fmt(0.02),
                    fromto=_fmt([0, 0, 0, *(placement + [0, 0, 0.02])]),
                    rgba="0.35 0.35 0.4 1",
                    **common,
                )
            )
            out.append(
                _attrs(
                    name=SOLE_GEOM[side],
                    type="box",
                    size=_fmt(half),
                    pos=_fmt(placement + center),
                    contype=2,
                    conaffinity=3,
                    condim=3,
                    friction=_fmt([physics.friction, 0.005, 0.0001]),
                    rgba="0.4 0.4 0.45 1",
                    group=0,
                )
            )
        return out

    def sites(b) -> list[str]:
        out = []
        if b.id in sole_frames:
            side = sole_frames[b.id]
            placement = nao.frames[SOLE_FRAME[side]][1]
            out.append(
                _attrs(
                    name=SOLE_FRAME[side],
                    pos=_fmt(placement),
                    size=_fmt(0.004),
                    rgba="0 0.6 0 1",
                    group=3,
                )
            )
            for label, xy in zip(FSR_LABELS, nao.fsr[side]):
                out.append(
                    _attrs(
                        name=f"{SIDE_PREFIX[side]}Fsr{label}",
                        pos=_fmt([xy[0], xy[1], placement[2]]),
                        size=_fmt(0.005),
                        rgba="0.9 0.1 0.1 1",
                        group=3,
                    )
                )
        if b.id == head_body:
            out.append(_attrs(name="head", pos=_fmt(head_point), size=_fmt(0.004), group=3))
        if b.joint is None:
            out.append(
                _attrs(name="imu", pos=_fmt(physics.imu_position), size=_fmt(0.004), group=3)
            )
        return out

    def body_xml(bid: int, indent: str) -> list[str]:
        b = bodies[bid]
        name = "base" if b.joint is None else b.name
        lines = [f"{indent}<body {_attrs(name=name, pos=_fmt(b.position))}>"]
        inner = indent + "  "
        I = b.inertia
        lines.append(
            f"{inner}<inertial "
            + _attrs(
                pos=_fmt(b.com),
                mass=f"{b.mass:.9g}",
                fullinertia=_fmt([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]),
            )
            + "/>"
        )
        if b.joint is None:
            lines.append(f'{inner}<freejoint name="root"/>')
        else:
            servo = physics.servos[b.joint]
            lines.append(
                f"{inner}<joint "
                + _attrs(
                    name=b.joint,
                    type="hinge",
                    axis=_fmt(b.axis),
                    range=_fmt(b.limits),
                    limited="true",
                    armature=f"{servo.armature:.9g}",
                    damping=f"{physics.joint_damping:.9g}",
                )
                + "/>"
            )
        lines += [f"{inner}<geom {g}/>" for g in geoms(b)]
        lines += [f"{inner}<site {s}/>" for s in sites(b)]
        for c in children[bid]:
            lines += body_xml(c, inner)
        lines.append(f"{indent}</body>")
        return lines

    actuators = []
    for b in nao.bodies[1:]:
        assert b.joint is not None  # bodies[1:] are the jointed ones (bodies[0]: the torso)
        s = physics.servos[b.joint]
        actuators.append(
            "    <position "
            + _attrs(
                name=b.joint,
                joint=b.joint,
                kp=f"{s.kp:.9g}",
                kv=f"{s.kv:.9g}",
                ctrlrange=_fmt(b.limits),
                ctrllimited="true",
                forcerange=_fmt([-s.torque, s.torque]),
                forcelimited="true",
            )
            + "/>"
        )
    landmark_xml = ""
    if landmark is not None:
        landmark_xml = (
            "    <geom "
            + _attrs(
                name="landmark",
                type="sphere",
                size="0.03",
                pos=_fmt(landmark),
                rgba="0.55 0.1 0.75 1",
                contype=0,
                conaffinity=0,
            )
            + "/>\n"
        )
    opt = _attrs(
        timestep=f"{physics.timestep:.9g}",
        integrator=physics.integrator,
        cone=physics.cone,
        iterations=physics.solver_iterations,
        gravity=_fmt([0, 0, -nao.gravity]),
    )
    return f"""<mujoco model="nao_wpg">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option {opt}/>
  <default>
    <geom {
        _attrs(
            solref=_fmt(physics.solref), solimp=_fmt(physics.solimp), margin=f"{physics.margin:.9g}"
        )
    }/>
  </default>
  <visual>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5"/>
    <global offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.77"/>
    <material name="grid" texture="grid" texrepeat="10 10" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="1 -1 3" dir="-0.3 0.3 -1" directional="true"/>
    <geom {
        _attrs(
            name="floor",
            type="plane",
            size="5 5 0.05",
            material="grid",
            contype=1,
            conaffinity=0,
            condim=3,
            friction=_fmt([physics.friction, 0.005, 0.0001]),
        )
    }/>
{landmark_xml}{chr(10).join(body_xml(1, "    "))}
  </worldbody>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
"""


def build_mujoco_model(
    nao: NaoParams | None = None, physics: PhysicsParams | None = None, landmark=None
):
    """Compiled ``mujoco.MjModel`` of :func:`build_mjcf`."""
    import mujoco

    return mujoco.MjModel.from_xml_string(build_mjcf(nao, physics, landmark))
