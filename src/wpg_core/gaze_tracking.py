"""The head's aim point, sample by sample: it turns towards a new landmark at a bounded angular
speed seen from the head and stays within the head's reach (HeadYaw / HeadPitch).

One rule for both generators: :func:`reachable_target` (the landmark, or the nearest direction
the head can face from a stance, at the landmark's distance). The ``head_tracker`` node runs a
:class:`GazeSmoother` online; the offline generator runs the same smoother over the whole walk
(:func:`aim_points`), so that ``wpg generate`` and ``wpg demo`` aim alike. A landmark the head
can face from every stance is aimed at itself (bit for bit: the aim *is* the landmark).
"""

from __future__ import annotations

import math

import numpy as np

from .footsteps import wrap_angle


def head_ranges(nao, margin: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(yaw_range, pitch_range) (rad): the HeadYaw / HeadPitch limits less ``margin``."""
    iy, ip = nao.joint_index["HeadYaw"], nao.joint_index["HeadPitch"]
    return (
        (float(nao.lower[iy]) + margin, float(nao.upper[iy]) - margin),
        (float(nao.lower[ip]) + margin, float(nao.upper[ip]) - margin),
    )


def stance_heading(yaw_right, yaw_left):
    """The mid-stance heading (rad) of the two soles' yaws (scalars or arrays)."""
    return yaw_right + 0.5 * wrap_angle(yaw_left - yaw_right)


def reachable_target(
    landmark: np.ndarray, head: np.ndarray, heading: float, yaw_range, pitch_range
) -> tuple[np.ndarray, str | None]:
    """(target, warning): ``landmark`` itself (the same array) and None if the head at ``head``
    facing ``heading`` can face it with yaw in ``yaw_range`` and pitch in ``pitch_range``
    (relative to the heading; ZYX, looking up is pitch < 0); else the point at the landmark's
    distance in the nearest direction it can face (yaw and pitch clamped to their ranges) and
    a one-line warning."""
    d = landmark - head
    dist = float(np.linalg.norm(d))
    yaw = float(wrap_angle(math.atan2(d[1], d[0]) - heading))
    pitch = -math.atan2(d[2], math.hypot(d[0], d[1]))  # ZYX: looking up is < 0
    cy = min(max(yaw, yaw_range[0]), yaw_range[1])
    cp = min(max(pitch, pitch_range[0]), pitch_range[1])
    if cy == yaw and cp == pitch:
        return landmark, None
    warning = (
        f"landmark {np.round(landmark, 3).tolist()} is outside the head's range "
        f"(yaw {math.degrees(yaw):.0f} deg, pitch {math.degrees(pitch):.0f} deg "
        f"from the stance; limits yaw {math.degrees(yaw_range[0]):.0f}.."
        f"{math.degrees(yaw_range[1]):.0f}, pitch "
        f"{math.degrees(pitch_range[0]):.0f}.."
        f"{math.degrees(pitch_range[1]):.0f} deg): aiming at the nearest "
        f"reachable direction"
    )
    a = heading + cy
    u = np.array([math.cos(a) * math.cos(cp), math.sin(a) * math.cos(cp), -math.sin(cp)])
    return head + dist * u, warning


class GazeSmoother:
    """The aim point, sample by sample (numpy only)."""

    def __init__(
        self,
        start,
        sample_time: float,
        angular_speed: float,
        head_height: float,
        yaw_range,
        pitch_range,
        margin: float,
    ):
        self.aim = np.array(start, dtype=float)
        self.landmark = self.aim.copy()
        self.step = float(angular_speed) * float(sample_time)
        self.h = float(head_height)
        self.yaw_range = (yaw_range[0] + margin, yaw_range[1] - margin)
        self.pitch_range = (pitch_range[0] + margin, pitch_range[1] - margin)
        self.warning: str | None = None

    def reachable_target(self, head: np.ndarray, heading: float) -> np.ndarray:
        """The landmark, or the nearest point the head can face (and set ``warning``)."""
        target, self.warning = reachable_target(
            self.landmark, head, heading, self.yaw_range, self.pitch_range
        )
        return target

    def _angles(self, d: np.ndarray, heading: float) -> tuple[float, float]:
        yaw = float(wrap_angle(math.atan2(d[1], d[0]) - heading))
        return yaw, -math.atan2(d[2], math.hypot(d[0], d[1]))

    def _within(self, d: np.ndarray, heading: float) -> bool:
        yaw, pitch = self._angles(d, heading)
        tol = 1e-9
        return (
            self.yaw_range[0] - tol <= yaw <= self.yaw_range[1] + tol
            and self.pitch_range[0] - tol <= pitch <= self.pitch_range[1] + tol
        )

    def next(self, com: np.ndarray, heading: float) -> np.ndarray:
        head = np.array([com[0], com[1], self.h])
        target = self.reachable_target(head, heading)
        if np.array_equal(target, self.aim):
            return self.aim
        u, v = self.aim - head, target - head
        nu, nv = np.linalg.norm(u), np.linalg.norm(v)
        if nu < 1e-9 or nv < 1e-9:
            self.aim = target.copy()
            return self.aim
        cos = float(np.clip(u @ v / (nu * nv), -1.0, 1.0))
        angle = math.acos(cos)
        if angle <= self.step:
            self.aim = target.copy()
            return self.aim
        # slerp of the direction by `step`, distance interpolated alike
        s = self.step / angle
        uu, vv = u / nu, v / nv
        w = vv - cos * uu
        nw = np.linalg.norm(w)
        if nw < 1e-12:  # opposite directions: turn about z
            w = np.array([-uu[1], uu[0], 0.0])
            nw = np.linalg.norm(w) or 1.0
        direction = math.cos(self.step) * uu + math.sin(self.step) * (w / nw)
        if self.warning is not None or not self._within(direction, heading):
            # towards a clamped target, or the shortest arc leaves the head's reach (from one
            # yaw limit to the other, behind the head; or over the top): turn through the
            # reachable directions instead, by `step` in yaw and pitch, from the current aim's
            # direction (clamped into the reach: the head moved since it was made)
            ya, pa = self._angles(u, heading)
            ya = min(max(ya, self.yaw_range[0]), self.yaw_range[1])
            pa = min(max(pa, self.pitch_range[0]), self.pitch_range[1])
            yt, pt = self._angles(v, heading)
            dy, dp = yt - ya, pt - pa
            s = min(1.0, self.step / max(math.hypot(dy, dp), 1e-12))
            a, p = heading + ya + s * dy, pa + s * dp
            direction = np.array(
                [math.cos(a) * math.cos(p), math.sin(a) * math.cos(p), -math.sin(p)]
            )
        self.aim = head + direction * (nu + s * (nv - nu))
        return self.aim


def aim_points(
    landmark, com_xy: np.ndarray, headings: np.ndarray, sample_time: float, gaze, ranges
) -> tuple[np.ndarray | None, str | None]:
    """The aim of every sample of an offline walk, as the ``head_tracker`` node aims online:
    (aims (K, 3), the first warning) or (None, None) when the head can face ``landmark`` from
    every stance (then the aim is the landmark itself).

    ``com_xy`` (K, 2) the stage-1 CoM targets, ``headings`` (K,) the mid-stance headings,
    ``gaze`` a :class:`wpg_core.config.GazeParams`, ``ranges`` :func:`head_ranges` with no
    margin (the smoother takes ``gaze.range_margin`` off). Sample 0 aims at the reachable target
    of stance 0 (the robot stands facing it), sample k > 0 at the smoother's step from stance
    k − 1 (online: the aim of sample j + 1 is made from the tasks of sample j).
    """
    landmark = np.asarray(landmark, dtype=float)
    yaw_range, pitch_range = ranges
    smoother = GazeSmoother(
        landmark,
        sample_time,
        gaze.angular_speed,
        gaze.head_height,
        yaw_range,
        pitch_range,
        gaze.range_margin,
    )
    head0 = np.array([com_xy[0, 0], com_xy[0, 1], smoother.h])
    start = smoother.reachable_target(head0, float(headings[0]))
    warning = smoother.warning
    smoother.aim = np.array(start, dtype=float)
    aims = np.empty((len(com_xy), 3))
    aims[0] = smoother.aim
    clipped = warning is not None
    for k in range(1, len(com_xy)):
        aims[k] = smoother.next(com_xy[k - 1], float(headings[k - 1]))
        if smoother.warning is not None:
            clipped = True
            warning = warning or smoother.warning
    if not clipped and np.all(aims == landmark):
        return None, None
    return aims, warning


class LandmarkError(ValueError):
    """A landmark the head cannot aim at along a walk (one line)."""


def _stances(plan) -> list[tuple[float, float, float]]:
    """(x, y, heading) of the mid-stance frame of every stance of ``plan``: the initial one,
    then after each step (the landing foot and the other one)."""
    feet = dict(plan.initial)
    out = []
    for foot in [None, *plan.steps]:
        if foot is not None:
            feet[foot.side] = foot
        r, l = feet["right"], feet["left"]
        out.append((0.5 * (r.x + l.x), 0.5 * (r.y + l.y), float(stance_heading(r.theta, l.theta))))
    return out


def check_landmark(
    landmark, plan, gaze, ranges, min_distance: float, pitch_margin: float = 0.0
) -> str | None:
    """Refuse (:class:`LandmarkError`, one line) a landmark the head cannot aim at from some
    stance of ``plan`` (a :class:`wpg_core.footsteps.FootstepPlan`; ``plan.steps`` may be
    empty: the initial stance only), before any IK; return a warning when it is only out of
    the head's yaw range from some stance (the head then aims at the nearest direction it can
    face: :func:`aim_points`), else None. The head is ``gaze.head_height`` above each
    mid-stance point, facing the stance's heading (as the ``head_tracker`` node assumes):

    - closer than ``min_distance`` to the head's path (the segments between the stances'
      heads): refused (the gaze direction turns too fast to follow there);
    - beyond the pitch range (HeadPitch limits less the larger of ``gaze.range_margin`` and
      ``pitch_margin``: far below or above the head) from some stance: refused. The head
      frame's pitch is HeadPitch plus the torso's pitch (held at 0 by the torso level, within its
      1 mrad tolerance), so a clamped pitch cannot be promised exactly;
    - beyond the yaw range (behind the robot): the warning.
    """
    landmark = np.asarray(landmark, dtype=float)
    (y0, y1), (p0, p1) = ranges
    m = gaze.range_margin
    mp = max(m, pitch_margin)
    yaw_range, pitch_range = (y0 + m, y1 - m), (p0 + mp, p1 - mp)
    stances = _stances(plan)
    heads = np.array([[x, y, gaze.head_height] for x, y, _ in stances])
    lm = np.round(landmark, 3).tolist()
    # distance to the polyline of the heads
    a, b = heads[:-1], heads[1:]
    if len(a):
        ab = b - a
        t = np.clip(
            np.einsum("ij,ij->i", landmark - a, ab) / np.maximum((ab * ab).sum(1), 1e-300), 0, 1
        )
        closest = float(np.linalg.norm(a + t[:, None] * ab - landmark, axis=1).min())
    else:
        closest = float(np.linalg.norm(heads[0] - landmark))
    if closest < min_distance:
        raise LandmarkError(
            f"landmark {lm} is {closest:.3f} m from the head's path (head at "
            f"{gaze.head_height:g} m above the mid-stance points); the minimum is "
            f"{min_distance:g} m (params/pattern.yaml limits.min_landmark_distance)"
        )
    warning = None
    for n, ((_, _, heading), head) in enumerate(zip(stances, heads)):
        d = landmark - head
        yaw = float(wrap_angle(math.atan2(d[1], d[0]) - heading))
        pitch = -math.atan2(d[2], math.hypot(d[0], d[1]))
        where = "the initial stance" if n == 0 else f"the stance after step {n}"
        if not pitch_range[0] <= pitch <= pitch_range[1]:
            way = "below" if pitch > 0 else "above"
            raise LandmarkError(
                f"landmark {lm} is {abs(math.degrees(pitch)):.0f} deg {way} the head's horizon "
                f"from {where}; the head can face {math.degrees(pitch_range[1]):.0f} deg below "
                f"to {-math.degrees(pitch_range[0]):.0f} deg above it"
            )
        if warning is None and not yaw_range[0] <= yaw <= yaw_range[1]:
            warning = (
                f"landmark {lm} is {abs(math.degrees(yaw)):.0f} deg to the "
                f"{'left' if yaw > 0 else 'right'} of the heading from {where}, beyond the "
                f"head's yaw range ±{math.degrees(yaw_range[1]):.0f} deg: the head aims at the "
                f"nearest direction it can face"
            )
    return warning
