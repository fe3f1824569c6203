"""Where the Zero-Moment Point is (seed sec. 2.6.3): from the robot's motion and from force sensors.

From the motion (eq. 2.116-2.121). The ground wrench, resultant f and moment τ about the world
origin, is what the momenta need beyond gravity (eq. 2.91, 2.94):

    f = Ṗ - M G,   τ = L̇ - c × M G,   G = (0, 0, -g),

and the ZMP p = (p_x, p_y, p_z) on the floor z = p_z is where the horizontal part of
τ_p = τ - p × f vanishes (eq. 2.117-2.119):

    p_x = (M g x + p_z Ṗ_x - L̇_y) / (M g + Ṗ_z)                                  (eq. 2.120)
    p_y = (M g y + p_z Ṗ_y + L̇_x) / (M g + Ṗ_z)                                  (eq. 2.121)

with c = (x, y, z) and L about the world origin. Re-derived from eq. 2.117: the seed's signs hold.
Pinocchio's centroidal momentum gives Ṗ and L̇_G, the rate of the angular momentum about the
moving CoM. With L = c × P + L_G and P = M ċ,

    L̇ = ċ × P + c × Ṗ + L̇_G = c × Ṗ + L̇_G          (ċ × M ċ = 0).

Independently, pinocchio's RNEA with the free-flyer returns in its first six torques the wrench
the root joint would have to supply, i.e. the total contact wrench (f, τ_B) in the base frame
about the base origin; moved to the world origin it gives the same (f, τ).

From force sensors (eq. 2.110-2.113): sensors at p_j measure f_j and τ_j (world axes); the
moment about p, τ(p) = Σ (p_j - p) × f_j + τ_j, has zero x and y components at

    p_x = Σ (-τ_jy - (p_jz - p_z) f_jx + p_jx f_jz) / Σ f_jz                      (eq. 2.112)
    p_y = Σ ( τ_jx - (p_jz - p_z) f_jy + p_jy f_jz) / Σ f_jz                      (eq. 2.113)

(re-derived from eq. 2.111: the seed's signs hold), and two feet combine by their vertical
loads (eq. 2.114-2.115).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from wpg_core.model import NaoModel


def _gravity(model: pin.Model) -> float:
    g = -float(model.gravity.linear[2])
    if not g > 0.0 or np.any(model.gravity.linear[:2] != 0.0):
        raise ValueError(f"the ZMP equations need gravity along -z, got {model.gravity.linear}")
    return g


def _zmp_from_wrench(f: np.ndarray, tau: np.ndarray, p_z: float) -> np.ndarray:
    """ZMP of ground wrenches (..., 3) (f, τ about the world origin): τ_p,xy = 0 (eq. 2.118-2.119).

    τ_p = τ - p × f:  x: τ_x - p_y f_z + p_z f_y = 0,  y: τ_y - p_z f_x + p_x f_z = 0.
    """
    fz = f[..., 2]
    if np.any(~(fz > 0.0)):
        k = np.flatnonzero(~(np.atleast_1d(fz) > 0.0))[0]
        raise ValueError(
            f"vertical ground force M g + dP_z = {np.atleast_1d(fz)[k]:.6g} N is "
            f"not positive (sample {k}): the feet would leave the ground, no ZMP"
        )
    px = (p_z * f[..., 0] - tau[..., 1]) / fz
    py = (p_z * f[..., 1] + tau[..., 0]) / fz
    return np.stack([px, py], axis=-1)


def _zmp_from_momentum_rates(mass, g, c, dP, dL, p_z) -> np.ndarray:
    """Eq. 2.120-2.121 from c, Ṗ, L̇ (about the origin), vectorised over leading axes."""
    den = mass * g + dP[..., 2]
    f = np.stack([dP[..., 0], dP[..., 1], den], axis=-1)  # Ṗ - M G
    tau = dL + mass * g * np.stack([c[..., 1], -c[..., 0], np.zeros_like(c[..., 0])], axis=-1)
    return _zmp_from_wrench(f, tau, p_z)  # τ = L̇ - c × M G


def multibody_zmp(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray, p_z: float = 0.0
) -> np.ndarray:
    """Multibody ZMP (eq. 2.120-2.121) of the motion (q, v, a) on the floor z = p_z: (2,)."""
    dhg = pin.computeCentroidalMomentumTimeVariation(
        model, data, np.asarray(q, float), np.asarray(v, float), np.asarray(a, float)
    )
    c = data.com[0]
    dP = dhg.linear
    dL = pin.skew(c) @ dP + dhg.angular  # L̇ = c × Ṗ + L̇_G
    return _zmp_from_momentum_rates(data.mass[0], _gravity(model), c, dP, dL, p_z)


def multibody_zmp_rnea(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, a: np.ndarray, p_z: float = 0.0
) -> np.ndarray:
    """The same ZMP from the free-flyer wrench of RNEA (the total contact wrench): (2,)."""
    _gravity(model)
    if model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ValueError("multibody_zmp_rnea needs a free-flyer root joint")
    tau = pin.rnea(model, data, np.asarray(q, float), np.asarray(v, float), np.asarray(a, float))
    wrench = data.oMi[1].act(pin.Force(tau[:6]))  # base frame -> world origin
    return _zmp_from_wrench(wrench.linear, wrench.angular, p_z)


def finite_difference_velocities(
    model: pin.Model, qs: np.ndarray, sample_time: float
) -> tuple[np.ndarray, np.ndarray]:
    """(v, a), each (K, nv), of the sampled motion ``qs`` (K, nq) by differences on the manifold.

    With D_k = q_{k+1} ⊖ q_k (pin.difference, the Lie-group log) and q_{k-1} ⊖ q_k = -D_{k-1}
    exactly (log X^-1 = -log X), inside:

        v_k = (D_k + D_{k-1}) / 2T,   a_k = (D_k - D_{k-1}) / T²       (both O(T²)),

    and at the ends the second-order one-sided formulas in the tangent space of the end sample,
    v_0 = (4 φ_1 - φ_2) / 2T, a_0 = (-5 φ_1 + 4 φ_2 - φ_3) / T² with φ_i = q_i ⊖ q_0 (mirrored at
    the last sample; K = 3 falls back to a_0 = (φ_2 - 2 φ_1) / T², O(T)). For a curve
    q(t_k + s) = q_k ⊕ φ(s), pinocchio's v = φ'(0) and a = φ''(0) (the ad-term of dexp
    vanishes on φ'(0)), so these are consistent estimates of pinocchio's v and a.
    """
    qs = np.asarray(qs, dtype=float)
    K = qs.shape[0]
    if qs.ndim != 2 or qs.shape[1] != model.nq:
        raise ValueError(f"qs must have shape (K, {model.nq}), got {qs.shape}")
    if K < 3:
        raise ValueError(f"need at least 3 samples for finite differences, got {K}")
    if not sample_time > 0.0:
        raise ValueError(f"sample_time must be positive, got {sample_time}")
    T = float(sample_time)

    def diff(i, j):
        return pin.difference(model, qs[i], qs[j])

    D = np.empty((K - 1, model.nv))
    if model.nq == model.nv:  # vector space: plain np.diff
        D[:] = np.diff(qs, axis=0)
    else:
        for k in range(K - 1):
            D[k] = diff(k, k + 1)
    v = np.empty((K, model.nv))
    a = np.empty((K, model.nv))
    v[1:-1] = (D[1:] + D[:-1]) / (2.0 * T)
    a[1:-1] = (D[1:] - D[:-1]) / T**2
    for end, step in ((0, 1), (K - 1, -1)):
        phi1 = D[0] if step == 1 else -D[-1]
        phi2 = diff(end, end + 2 * step)
        v[end] = step * (4.0 * phi1 - phi2) / (2.0 * T)
        if K >= 4:
            a[end] = (-5.0 * phi1 + 4.0 * phi2 - diff(end, end + 3 * step)) / T**2
        else:
            a[end] = (phi2 - 2.0 * phi1) / T**2
    return v, a


def multibody_zmp_central(
    model: pin.Model,
    data: pin.Data,
    q_prev: np.ndarray,
    q: np.ndarray,
    q_next: np.ndarray,
    sample_time: float,
    p_z: float = 0.0,
) -> np.ndarray:
    """Multibody ZMP (2,) of the middle of three samples: ``multibody_zmp_trajectory`` of
    (q_prev, q, q_next) at its inner sample, computed alone (one pinocchio call, not three).

    v = (D_1 + D_0) / 2T, a = (D_1 − D_0) / T² with D_0 = q ⊖ q_prev, D_1 = q_next ⊖ q, as in
    ``finite_difference_velocities``; this is what an online estimator needs per sample.
    """
    d0 = pin.difference(model, np.asarray(q_prev, float), np.asarray(q, float))
    d1 = pin.difference(model, np.asarray(q, float), np.asarray(q_next, float))
    T = float(sample_time)
    return multibody_zmp(model, data, q, (d1 + d0) / (2.0 * T), (d1 - d0) / T**2, p_z)


def multibody_zmp_trajectory(
    model: pin.Model, data: pin.Data, qs: np.ndarray, sample_time: float, p_z: float = 0.0
) -> np.ndarray:
    """Multibody ZMP (eq. 2.120-2.121) of every sample of ``qs`` (K, nq): (K, 2).

    v and a come from ``finite_difference_velocities`` (error O(T²)); one pinocchio call per
    sample for Ṗ, L̇_G and c, then eq. 2.120-2.121 vectorised.
    """
    v, a = finite_difference_velocities(model, qs, sample_time)
    qs = np.asarray(qs, dtype=float)
    K = qs.shape[0]
    c = np.empty((K, 3))
    dh = np.empty((K, 6))  # (Ṗ, L̇_G)
    for k in range(K):
        dh[k] = pin.computeCentroidalMomentumTimeVariation(model, data, qs[k], v[k], a[k]).vector
        c[k] = data.com[0]
    dP = dh[:, :3]
    dL = np.cross(c, dP) + dh[:, 3:]  # L̇ = c × Ṗ + L̇_G
    return _zmp_from_momentum_rates(data.mass[0], _gravity(model), c, dP, dL, p_z)


# -- force sensors (eq. 2.110-2.115) -------------------------------------------------------
def zmp_from_sensors(
    positions: np.ndarray, forces: np.ndarray, torques: np.ndarray | None = None, p_z: float = 0.0
) -> tuple[np.ndarray, float]:
    """ZMP (2,) and Σ f_jz of N sensors at ``positions`` (N, 3) measuring ``forces`` and
    ``torques`` (N, 3), world axes (eq. 2.112-2.113). ``torques`` None: pure force sensors."""
    p = np.atleast_2d(np.asarray(positions, dtype=float))
    f = np.atleast_2d(np.asarray(forces, dtype=float))
    t = np.zeros_like(f) if torques is None else np.atleast_2d(np.asarray(torques, dtype=float))
    if p.shape != f.shape or t.shape != f.shape or f.shape[1] != 3:
        raise ValueError(
            f"positions, forces and torques must be (N, 3) alike, got "
            f"{p.shape}, {f.shape}, {t.shape}"
        )
    fz = float(f[:, 2].sum())
    if not fz > 0.0:
        raise ValueError(f"total vertical sensor force is {fz:.6g} N: no foot is loaded, no ZMP")
    h = p[:, 2] - p_z
    px = np.sum(-t[:, 1] - h * f[:, 0] + p[:, 0] * f[:, 2]) / fz  # eq. 2.112
    py = np.sum(t[:, 0] - h * f[:, 1] + p[:, 1] * f[:, 2]) / fz  # eq. 2.113
    return np.array([px, py]), fz


def zmp_double_support(zmp_r, fz_r: float, zmp_l, fz_l: float) -> tuple[np.ndarray, float]:
    """ZMP of both feet weighted by their vertical loads (eq. 2.114-2.115) and the total load.

    A foot with zero load is ignored (its ZMP may be undefined, e.g. NaN).
    """
    loaded = [
        (np.asarray(z, dtype=float), float(f))
        for z, f in ((zmp_r, fz_r), (zmp_l, fz_l))
        if f != 0.0
    ]
    total = sum(f for _, f in loaded)
    if not total > 0.0:
        raise ValueError(f"vertical loads right {fz_r} N, left {fz_l} N: no foot is loaded")
    zmp = np.sum([z * f for z, f in loaded], axis=0) / total
    return zmp, float(total)


def zmp_from_fsr(
    nao: NaoModel,
    sole_poses: Mapping[str, pin.SE3],
    readings: Mapping[str, np.ndarray],
    p_z: float = 0.0,
) -> tuple[np.ndarray, float]:
    """ZMP (2,) and total vertical load from NAO's foot FSRs.

    ``readings[side]``: the 4 FSR forces (N, along the sole normal, LoLA order FL FR RL RR) of
    side 'left'/'right'; ``sole_poses[side]``: that sole frame in world. Each sensor sits at its
    ``nao.fsr`` position (sole plane) and pushes along the sole's z axis; each foot gives its
    own ZMP (eq. 2.112-2.113), combined by eq. 2.114-2.115. Feet without load are skipped.
    """
    zmps = {}
    for side, values in readings.items():
        if side not in ("left", "right"):
            raise ValueError(f"FSR side must be 'left' or 'right', got {side!r}")
        values = np.asarray(values, dtype=float)
        if values.shape != (4,) or not np.all(np.isfinite(values)) or np.any(values < 0.0):
            raise ValueError(f"{side} FSR readings must be 4 finite forces >= 0 N, got {values}")
        if side not in sole_poses:
            raise ValueError(f"no sole pose for the {side} foot")
        if not values.sum() > 0.0:
            zmps[side] = (np.full(2, np.nan), 0.0)
            continue
        pose = sole_poses[side]
        local = np.column_stack([nao.fsr[side], np.zeros(4)])
        positions = local @ pose.rotation.T + pose.translation
        forces = np.outer(values, pose.rotation[:, 2])
        zmps[side] = zmp_from_sensors(positions, forces, None, p_z)
    right = zmps.get("right", (np.full(2, np.nan), 0.0))
    left = zmps.get("left", (np.full(2, np.nan), 0.0))
    return zmp_double_support(right[0], right[1], left[0], left[1])
