# Footstep planner (wpg_core.planner, `wpg plan`): the footstep-action lattice, costs and search.
# A step is the landing pose of the swing foot in the support sole frame, written for a LEFT swing
# (x forward, y = distance between the sole origins towards the left, theta > 0 = toes out);
# a right swing is the mirror image (y -> -y, theta -> -theta). Each range is sampled at n values.
step_x: {min: -0.03, max: 0.06, n: 4}     # m. Sources (../shared/reference/nao-ros2.md):
                                          # nao_footstep_clipping.py min_step_x -0.04, max_step_x
                                          # 0.08; ALMotion default MaxStepX 0.04; mrsp/lipm_motion
                                          # MaxStepX 0.05, MinStepX -0.025. 0.06 / -0.03: inside
                                          # all but ALMotion's conservative default, close to the
                                          # seed's 0.05 steps that the pattern generator walks.
step_y: {min: 0.10, max: 0.12, n: 3}      # m between the soles: clipping min_step_y 0.088,
                                          # max_step_y 0.16; ALMotion MaxStepY 0.14; 0.10 is the
                                          # contract's stance width (side steps open up to 2 cm:
                                          # with the torso upright, 0.14 puts the swing ankle roll
                                          # at its 25 deg limit and the PIK gives up the gaze)
step_theta: {min: -0.15, max: 0.45, n: 5} # rad: clipping |theta| <= 0.5; validate_plan's 30 deg
                                          # (0.524) between the feet; ALMotion MaxStepTheta 0.35-0.52
separation: 0.1        # m between the sole origins standing side by side at the goal (contract)
margin: 0.02           # m: no sole and no swing sweep closer than this to an obstacle
costs:                 # in steps: a plain forward step costs `step`
  step: 1.0
  backward: 20.0       # extra per m of backward x (0.6 for a 3 cm back step: people rarely
                       # walk backwards far)
  side: 20.0           # extra per m that y opens wider than `separation` (0.8 for 4 cm:
                       # crabbing sideways far costs more than turning towards the goal)
  turn: 1.5            # extra per rad of |theta| (lower: splayed "duck" steps win)
  head_yaw: 3.0        # extra per rad of head yaw needed beyond the HeadYaw range, per step
head_yaw_range: null   # rad, |HeadYaw| usable to look at the landmark; null: the HeadYaw joint
                       # limits of params/nao.yaml (+-120 deg, seed Appendix E)
heuristic_weight: 2.0  # epsilon of weighted A* on h = max(lower bound, estimate_weight x estimate)
estimate_weight: 1.0   # the sustained-gait estimate's weight (0: the admissible bound alone and
                       # cost <= epsilon x best; 1: behind / beside goals in tens of ms instead
                       # of seconds, no strict bound: see the module docstring)
heuristic_slack: 1.05  # the bound's per-step motion rates x this (start stance, closing steps)
max_expansions: 30000
resolution: [0.02, 0.02, 0.1]   # lattice cell (m, m, rad) of the closed set
grid: {resolution: 0.04, pad: 0.8, sole_disks: 2}   # m: floor grid of the obstacle distance
                       # and clearance; a sole is covered by sole_disks disks along its length
                       # (2: radius 6 cm instead of the 9 cm circumcircle) for its clearance test
