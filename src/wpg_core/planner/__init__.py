"""Footstep planner: weighted A* over a footstep-action lattice, obstacle- and landmark-aware.

``plan_to_goal(stance, goal, params, nao, limits=None, first=None, obstacles=(), landmark=None)``
plans footsteps from ``stance`` to the goal pose (x, y, θ) of the mid-stance frame
(CONTRACT.md), ending with both feet side by side at the goal (``separation`` apart).

Modules: :mod:`.config` (params/planner.yaml, the node's step limits), :mod:`.obstacles` (the
obstacle file), :mod:`.distance` (exact shape–obstacle distances), :mod:`.floor_grid` (the
grid of clearance and path distance), :mod:`.obstacle_field` (every clearance test),
:mod:`.feet` (sole and stance geometry), :mod:`.lattice` (the steps and their cost),
:mod:`.heuristic`, :mod:`.head_yaw` (the landmark in view), :mod:`.search` (the A*),
:mod:`.goal` (:func:`plan_to_goal`).

Search state: the last placed foot (side, x, y, θ) and the foot that stands beside it; closed
set on ``resolution`` cells, one int key each. An action is one step of the other foot, a landing
pose (s_x, s_y, s_θ) in the support sole frame from the lattice of params/planner.yaml. Every
action is checked once against :func:`~wpg_core.footsteps.validate_plan`'s pair bounds (reach,
crossing, sole overlap, 30°), so the search only checks obstacles: the swing sweep, the whole
sole moving from its old pose to the landing pose as ``wpg_core.swing`` moves it (x, y and yaw
on one blend), landing sole included, ≥ margin from every obstacle. Its bound: the convex hull
of the sole at both poses, ≥ margin + ρφ²/8 away (φ the turn, ρ the sole's farthest corner from
its origin: :class:`~.feet.SoleGeometry` derives it). A floor grid's clearance bounds decide the
clear cases: a sole is covered by ``sole_disks`` disks, each disk's sweep has clearance ≥
(c0 + c1 − L)/2 − |d|φ²/8 from its ends' (clearance is 1-Lipschitz), and upper bounds at the
landing sole and half way fail the blocked ones; the rest get the exact test of the bound
(support functions over the hull's candidate edges, :mod:`.distance`).

Expansion: one product of the support foot's rotation with a per-side table of the actions'
points (landing soles, their centres and disks, the mid-stance points) places every successor,
one grid lookup gives their distances, clearances and ways. The successors are sorted by (f, h)
once and enter the open list one at a time (popping one pushes the next of its batch).

Cost per step (closing steps too): ``step`` + ``backward``·(backward |x|) + ``side``·(opening
wider than the stance) + ``turn``·|s_θ| + ``head_yaw``·(head yaw beyond the HeadYaw range).

Heuristic, h = max(L, κ·E) (κ = ``estimate_weight``), searched by weighted A* (ε =
``heuristic_weight``). The old max(d/d_max, |Δψ|/ψ_max) ignored heading: a goal behind cost a
search of every turn-in-place state (1–44 s). Why this one:

* L, a lower bound. (1) Turn and walk: over every pair of consecutive lattice steps, the most
  progress of the mid-stance frame per unit of cost along a direction φ from its heading, r(φ)
  (the mean cost of the pair pays: a splayed step's gain shows in the next one), and the most yaw
  per unit of cost, ω. Relaxation: φ moves at ω towards 0 and back to the goal's, progress r(φ);
  its least cost has a closed form (two tabulated integrals of r). (2) With obstacles, a sole
  centre never comes closer than half the sole width + margin to one (the swept sole is ≥ margin
  away and holds the disk of half its width about its centre), so each foot
  centre's path is at least its 16-connected grid distance to its goal centre around the inflated
  obstacles (scipy Dijkstra, the grid's error taken off); an infinite one proves the goal walled in
  (the one-line error, at once). L is admissible up to ``heuristic_slack`` (the start stance and
  the closing step need not be lattice steps) and one step of the final turn.
* E, an estimate: the cheapest of turn-walk-turn forward, backward or sideways, or forward/back
  plus side steps without facing the goal, at the lattice's sustained gait rates (forward x_max
  per ``step``, back steps, open-close side steps, splay-toe-in turns); with obstacles along the
  grid's shortest way (its direction a few cells ahead, its arrival direction and the bend
  between them). E is not a bound (mixed gaits, e.g. diagonal, can be cheaper), so with κ > 0
  the ε-bound (cost ≤ ε·best) does not hold strictly; κ = 0 gives it back. Measured
  (bench/planner.py): open-floor plans within 2–13 % of distance / longest step and behind /
  beside goals in ~5–15 ms (40–60 expansions) instead of 2–44 s.

From any state whose support foot can reach the goal pose of the other foot, a "close" successor
finishes with that foot at its goal and, if needed, the support foot beside it.
"""

from .config import (
    PLANNER_PARAMS,
    FloorGridParams,
    PlannerConfig,
    PlannerLimits,
    StepCosts,
    StepRange,
    load_planner_config,
)
from .errors import PlannerError
from .feet import mid_stance
from .goal import GoalPlan, plan_to_goal
from .head_yaw import head_yaw_along, head_yaw_needed
from .obstacles import Obstacle, circle, load_obstacles, obstacles_from_dict, polygon

__all__ = [
    "PLANNER_PARAMS",
    "FloorGridParams",
    "GoalPlan",
    "Obstacle",
    "PlannerConfig",
    "PlannerError",
    "PlannerLimits",
    "StepCosts",
    "StepRange",
    "circle",
    "head_yaw_along",
    "head_yaw_needed",
    "load_obstacles",
    "load_planner_config",
    "mid_stance",
    "obstacles_from_dict",
    "plan_to_goal",
    "polygon",
]
