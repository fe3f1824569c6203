"""The step lattice: the feasible landing poses of one step, their cost, and the per-step motion
bounds and gait rates the heuristic is built on."""

from __future__ import annotations

import math

import numpy as np

from ..footsteps import MAX_TURN, Footstep, FootstepError, _check_pair, hip_spacing, leg_reach
from .config import PlannerConfig
from .errors import PlannerError
from .feet import mirror, rotate, sole_centre

PHI_BINS = 361  # table of r(φ) on [0, π]: 0.5° bins


class StepLattice:
    """Actions for a left swing (mirror for the right), filtered by validate_plan's pair checks,
    their costs, and the per-step motion bounds the heuristic needs (cached per config:
    :func:`step_lattice`)."""

    def __init__(self, cfg: PlannerConfig, nao, com_height: float):
        xs = np.linspace(cfg.step_x.min, cfg.step_x.max, cfg.step_x.n)
        ys = np.linspace(cfg.step_y.min, cfg.step_y.max, cfg.step_y.n)
        ts = np.linspace(cfg.step_theta.min, cfg.step_theta.max, cfg.step_theta.n)
        reach = 2.0 * leg_reach(nao, com_height)
        spacing = hip_spacing(nao)
        support = Footstep("right", 0.0, 0.0, 0.0)
        actions = []
        for x in xs:
            for y in ys:
                for t in ts:
                    foot = Footstep("left", float(x), float(y), float(t))
                    try:
                        _check_pair("a", foot, support, nao, MAX_TURN)
                    except FootstepError:
                        continue
                    psi = 0.5 * t
                    hips = np.array([-math.sin(psi), math.cos(psi)]) * spacing
                    if np.linalg.norm(foot.position - hips) > reach:
                        continue
                    actions.append((x, y, t))
        if not actions:
            raise PlannerError("the step lattice of params/planner.yaml has no feasible step")
        self.cfg = cfg
        self.actions = np.array(actions)  # (A, 3) for a left swing
        self.side_actions = {
            "left": self.actions,
            "right": self.actions * np.array([1.0, -1.0, -1.0]),
        }
        # the mid-stance yaw's change a step: half the step's turn
        self.mid_yaw_change = {s: 0.5 * a[:, 2] for s, a in self.side_actions.items()}
        self.costs = self.cost_of(self.actions)
        # the actions' bounding box ([x, y, θ] lowest, [x, y, θ] highest)
        self.box = (self.actions.min(axis=0).tolist(), self.actions.max(axis=0).tolist())
        # a closing step lands within the box: how far (m, rad) from the support foot at most
        self.reach_distance = math.hypot(*np.max(np.abs(np.array(self.box)), axis=0)[:2]) + 1e-9
        self.reach_turn = float(np.max(np.abs(np.array(self.box))[:, 2])) + 1e-9
        self._motion_bounds(nao, cfg.heuristic_slack)
        self._gait_rates()

    def cost_of(self, rel: np.ndarray) -> np.ndarray:
        """Step cost of landing poses (K, 3) in the support frame, left-swing convention."""
        c = self.cfg.costs
        return (
            c.step
            + c.backward * np.maximum(0.0, -rel[:, 0])
            + c.side * np.maximum(0.0, rel[:, 1] - self.cfg.separation)
            + c.turn * np.abs(rel[:, 2])
        )

    def _motion_bounds(self, nao, slack):
        """Motion per unit of cost over every pair (previous step, next step) of the lattice (the
        previous one may also be the side-by-side stance), paid by the mean of the two steps'
        costs (a splayed step's progress shows in the next one): the mid-stance frame's
        displacement (u, v) in its own frame and the sole centres' displacement. The mid-stance
        yaw moves (t_prev + t_next)/2 a step and a step turning |t| costs ≥ step + turn·|t|:
        ω = the most yaw per unit of cost. Over a walk of cost T from a stance whose last step
        cost c0, the pair means add up to ≤ T + c0/2. r(φ) = the most progress per unit of cost
        along a direction φ from the heading (a support function), made non-increasing in |φ|
        (so turning towards φ = 0 is the best a relaxation can do). ``slack`` covers the start
        stance and the closing step, which need not be lattice steps (they are within its box)."""
        previous = np.vstack([self.actions, [[0.0, self.cfg.separation, 0.0]]])
        pair_cost = 0.5 * (self.cost_of(previous)[:, None] + self.costs[None, :])
        mid_rates, centre_rate = [], 0.0
        centre = sole_centre(nao.sole, "left")
        for sgn in (1.0, -1.0):  # F is a left foot (prev was a left swing) or a right one
            prev = previous * np.array([1.0, sgn, sgn])
            new = self.actions * np.array([1.0, -sgn, -sgn])
            c_, s_ = np.cos(prev[:, 2]), np.sin(prev[:, 2])
            # the foot before F (F's support when it swung), in F's frame
            before = np.column_stack(
                [
                    -(c_ * prev[:, 0] + s_ * prev[:, 1]),
                    s_ * prev[:, 0] - c_ * prev[:, 1],
                    -prev[:, 2],
                ]
            )
            dd = 0.5 * (new[None, :, :2] - before[:, None, :2])  # mid motion, F frame
            psi0 = 0.5 * before[:, 2][:, None]
            u = (np.cos(psi0) * dd[..., 0] + np.sin(psi0) * dd[..., 1]) / pair_cost
            v = (-np.sin(psi0) * dd[..., 0] + np.cos(psi0) * dd[..., 1]) / pair_cost
            mid_rates.append(np.column_stack([u.ravel(), v.ravel()]))
            # the swing sole's centre after and before
            centre_new = new[:, :2] + rotate(new[:, 2], mirror(centre, -sgn))
            centre_old = before[:, :2] + rotate(before[:, 2], mirror(centre, -sgn))
            centre_rate = max(
                centre_rate,
                0.5
                * float(
                    np.max(
                        np.linalg.norm(centre_new[None] - centre_old[:, None], axis=2) / pair_cost
                    )
                ),
            )
        mid_rates = np.vstack(mid_rates)
        self.yaw_rate = slack * float(np.max(np.abs(self.actions[:, 2]) / self.costs))  # ω
        self.centre_rate = slack * centre_rate  # m of centre-mid / cost
        rho = float(np.max(np.linalg.norm(mid_rates, axis=1)))
        # r on [0, π] (symmetric: the lattice is mirrored), + the table's own error (ρ δ)
        self.phi = np.linspace(0.0, math.pi, PHI_BINS)
        delta = self.phi[1]
        r = np.maximum(
            0.0,
            np.max(
                np.outer(np.cos(self.phi), mid_rates[:, 0])
                + np.abs(np.outer(np.sin(self.phi), mid_rates[:, 1])),
                axis=1,
            ),
        )
        r = slack * r + rho * delta
        r = np.maximum.accumulate(r[::-1])[::-1]  # non-increasing in |φ|
        self.progress_rate, self.progress_rate_ahead = r, float(r[0])  # r(φ), r(0)
        # R(x) = ∫_0^x r: the left sum (r non-increasing) over-estimates: progress while turning
        self.progress_integral = np.concatenate([[0.0], np.cumsum(r[:-1] * delta)])

    def _gait_rates(self):
        """Sustained gaits, per unit of cost: walking forward, backward, sideways (open, close)
        and turning in place (splay out, toes in); the estimate of :meth:`cost_estimate`."""
        (x0, y0, t0), (x1, y1, t1) = self.box
        c = lambda x, y, t: float(self.cost_of(np.array([[x, y, t]]))[0])  # noqa: E731
        self.forward_rate = x1 / c(x1, y0, 0.0)
        self.backward_rate = max(-x0, 1e-6) / c(x0, y0, 0.0)
        self.side_rate = max(y1 - y0, 1e-6) / (c(0.0, y1, 0.0) + c(0.0, y0, 0.0))
        self.turn_rate = (t1 - t0) / (c(0.0, y0, t1) + c(0.0, y0, t0))

    def cost_estimate(self, d, a, b, dpsi):
        """Cost of the cheapest of: turn to face the goal (a), walk d forward, turn to the goal
        yaw (b); the same backwards; sideways; forward/back plus sideways without facing it; at
        the gait rates (not a bound: other mixes can be cheaper)."""
        w = self.turn_rate
        fwd = (a + b) / w + d / self.forward_rate
        back = (2.0 * math.pi - a - b) / w + d / self.backward_rate
        a_s, b_s = np.abs(a - 0.5 * math.pi), np.abs(b - 0.5 * math.pi)
        side = (a_s + b_s) / w + d / self.side_rate
        # no turn to face it: forward / back and side steps mixed (short goals), turning on the way
        along, across = d * np.abs(np.cos(a)), d * np.abs(np.sin(a))
        mixed = (
            np.where(a < 0.5 * math.pi, along / self.forward_rate, along / self.backward_rate)
            + across / self.side_rate
            + dpsi / w
        )
        best = np.minimum(np.minimum(np.minimum(fwd, back), side), mixed)
        return np.maximum(best, dpsi / w)

    def cost_lower_bound(self, d, a, b, dpsi):
        """Least cost to move the mid-stance frame d metres towards a point seen at |φ| = a from
        the heading now and at b from the goal yaw at the end, turning dpsi in all (relaxation:
        progress r(φ) per unit of cost, φ moving ω per unit of cost to 0 and back)."""
        w = self.yaw_rate
        R = self.progress_integral
        Ra, Rb = np.interp(a, self.phi, R), np.interp(b, self.phi, R)
        p1 = (Ra + Rb) / w  # progress while turning to 0 and back
        t1 = (a + b) / w + (d - p1) / self.progress_rate_ahead  # ... then straight on
        m = np.interp(0.5 * (Ra + Rb - d * w), R, self.phi)
        t2 = (a + b - 2.0 * m) / w  # the turns meet at |φ| = m short of 0
        return np.maximum(np.where(d >= p1, t1, t2), dpsi / w)


_LATTICES: dict = {}


def step_lattice(cfg: PlannerConfig, nao, com_height: float) -> StepLattice:
    """The :class:`StepLattice` of a config, model and CoM height (cached)."""
    key = (
        cfg.step_x,
        cfg.step_y,
        cfg.step_theta,
        cfg.separation,
        cfg.heuristic_slack,
        cfg.costs,
        id(nao),
        float(com_height),
    )
    hit = _LATTICES.get(key)
    if hit is None or hit[0] is not nao:
        if len(_LATTICES) > 16:
            _LATTICES.clear()
        hit = _LATTICES[key] = (nao, StepLattice(cfg, nao, com_height))
    return hit[1]
