"""Self-collision avoidance as linear inequalities (seed sec. 3.2.3, eqs. 3.6-3.9).

Each body that can collide is a capsule (a segment swept by a sphere) fixed to its joint, sized
from the model's link lengths (Appendix E offsets and end points). For a pair (O_1, O_2) with
closest points p_1, p_2 (from coal), distance d and n = (p_1 - p_2) / d, the distance changes as

    d_dot = n^T (J_p1 - J_p2) x                         (eq. 3.7-3.8, both bodies move)

and eq. 3.9 keeps it from closing faster than the gap to the security distance allows:

    -n^T (J_p1 - J_p2) x <= xi (d - d_s) / (d_i - d_s),    only for pairs with d < d_i.

``xi`` is in metres per step (the seed gives no value): with xi = d_i - d_s a pair may close the
whole remaining gap to d_s in one full step; the default is half of that.

All pairs are evaluated by coal in one call through pinocchio's geometry module (a few
microseconds); rows are built only for the pairs closer than d_i. In a normal stance there are
none.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ..model import NaoModel

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class CapsuleSpec:
    """A capsule on joint ``joint``: segment a -> b in the joint frame, radius r."""

    name: str
    joint: str | None  # None: the base (free-flyer joint)
    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float


def _body(nao: NaoModel, name: str):
    return next(b for b in nao.params.bodies if b.name == name)


def nao_capsules(nao: NaoModel) -> list[CapsuleSpec]:
    """Capsules of the legs (tibia, thigh, foot), forearms and torso, sized from the model.

    Radii are those of the *cores* of the links, smaller than the real shells, so that the
    default stance (soles 0.1 m apart, arms hanging away from the body) has every pair beyond
    d_i and eq. 3.9 only acts when two links really close in.
    """
    sole = nao.sole
    specs = []
    for side, s in (("R", -1.0), ("L", 1.0)):
        tibia = _body(nao, f"{side}Tibia").end_point
        thigh = _body(nao, f"{side}Thigh").end_point
        ankle = _body(nao, "r_ankle" if side == "R" else "l_ankle").end_point  # sole point
        forearm = _body(nao, f"{side}ForeArm").end_point
        r_foot = 0.03
        y_c = s * 0.5 * (sole.outer - sole.inner)  # sole rectangle centre, outward
        z_f = ankle[2] + 0.02  # axis 2 cm above the sole
        specs += [
            CapsuleSpec(f"{side}Tibia", f"{side}KneePitch", (0, 0, 0), tuple(tibia), 0.025),
            CapsuleSpec(f"{side}Thigh", f"{side}HipPitch", (0, 0, 0), tuple(thigh), 0.025),
            CapsuleSpec(
                f"{side}Foot",
                f"{side}AnkleRoll",
                (-sole.back + 0.02, y_c, z_f),
                (sole.front - 0.03, y_c, z_f),
                r_foot,
            ),
            CapsuleSpec(f"{side}ForeArm", f"{side}ElbowRoll", (0, 0, 0), tuple(forearm), 0.015),
        ]
    specs.append(CapsuleSpec("Torso", None, (-0.01, 0, -0.03), (-0.01, 0, 0.11), 0.04))
    return specs


#: Pairs checked (Table 4-2 level 2: legs against each other, forearms against torso/thighs).
DEFAULT_PAIRS = (
    ("RTibia", "LTibia"),
    ("RFoot", "LFoot"),
    ("RTibia", "LFoot"),
    ("LTibia", "RFoot"),
    ("RForeArm", "Torso"),
    ("LForeArm", "Torso"),
    ("RForeArm", "RThigh"),
    ("LForeArm", "LThigh"),
)


class SelfCollision:
    """Distances and eq. 3.9 rows for a fixed list of capsule pairs.

    The capsules are coal shapes in a pinocchio ``GeometryModel`` on the robot's joints, so one
    ``updateGeometryPlacements`` + ``computeDistances`` call evaluates every pair in C++ (coal's
    GJK for capsules); only the closest pair's distance is read back unless it is within d_i.
    """

    def __init__(
        self,
        nao: NaoModel,
        security: float,
        influence: float,
        gain: float,
        specs: list[CapsuleSpec] | None = None,
        pairs=DEFAULT_PAIRS,
    ):
        if not 0.0 <= security < influence:
            raise ValueError("collision distances need 0 <= d_s < d_i (eq. 3.6)")
        self.model = nao.model
        self.d_s, self.d_i, self.xi = security, influence, gain
        specs = specs if specs is not None else nao_capsules(nao)
        self.names = [s.name for s in specs]
        self.geometry = pin.GeometryModel()
        index = {}
        for spec in specs:
            a, b = np.asarray(spec.a, dtype=float), np.asarray(spec.b, dtype=float)
            length = float(np.linalg.norm(b - a))
            R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), (b - a) / length)
            joint = 1 if spec.joint is None else int(self.model.getJointId(spec.joint))
            obj = pin.GeometryObject(
                spec.name,
                joint,
                pin.SE3(R.matrix(), 0.5 * (a + b)),
                coal.Capsule(spec.radius, length),
            )  # axis = local z
            index[spec.name] = self.geometry.addGeometryObject(obj)
        self.pair_names = tuple(pairs)
        for p, q in pairs:
            self.geometry.addCollisionPair(pin.CollisionPair(index[p], index[q]))
        self.pairs = np.array([(index[p], index[q]) for p, q in pairs], dtype=int)
        self._joint = [
            int(self.geometry.geometryObjects[int(k)].parentJoint) for k in self.pairs.ravel()
        ]
        self.n_pairs = len(self.pairs)
        self.geometry_data = pin.GeometryData(self.geometry)
        self.min_distance = np.inf

    def update(self, data) -> float:
        """All pair distances at the placements in ``data``; returns the smallest."""
        pin.updateGeometryPlacements(self.model, data, self.geometry, self.geometry_data)
        closest = int(pin.computeDistances(self.geometry, self.geometry_data))
        self.min_distance = float(self.geometry_data.distanceResults[closest].min_distance)
        return self.min_distance

    def distances(self, data) -> np.ndarray:
        """Distance of every pair (m; data: after forward kinematics)."""
        self.update(data)
        return np.array([r.min_distance for r in self.geometry_data.distanceResults])

    def _normal_row(self, data, joint: int, p: np.ndarray, n: np.ndarray) -> np.ndarray:
        """n^T J_p (nv,) for the point p fixed to ``joint``: n^T (J_v - [r]x J_w) =
        [n; r x n]^T J (eq. 3.8 projected on the normal, r = p - joint origin)."""
        J = pin.getJointJacobian(self.model, data, joint, LWA)
        (rx, ry, rz) = (p - data.oMi[joint].translation).tolist()
        nx, ny, nz = n.tolist()
        w = np.array([nx, ny, nz, ry * nz - rz * ny, rz * nx - rx * nz, rx * ny - ry * nx])
        return w @ J

    def rows(self, data, compute: bool = True) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Eq. 3.9 rows (C, d) for pairs within d_i; (None, None) if none.

        ``data`` must hold the joint placements and Jacobians (``computeJointJacobians``);
        the distances are those of the last ``update(data)`` (``compute=True``: update first).
        """
        results = self.geometry_data.distanceResults
        if compute:
            self.update(data)
        if self.min_distance >= self.d_i:
            return None, None
        C, d = [], []
        for k in range(self.n_pairs):
            res = results[k]
            dist = res.min_distance
            if dist >= self.d_i:
                continue
            p1, p2 = res.getNearestPoint1(), res.getNearestPoint2()
            n = -res.normal  # coal: from O_1 to O_2; eq. 3.7: 2 -> 1
            C.append(
                self._normal_row(data, self._joint[2 * k + 1], p2, n)  # -n^T J_rel
                - self._normal_row(data, self._joint[2 * k], p1, n)
            )
            d.append(self.xi * (dist - self.d_s) / (self.d_i - self.d_s))  # eq. 3.9
        return np.array(C), np.array(d)
