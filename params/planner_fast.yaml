# Footstep planner for fast walks (issue #13 item 7): `wpg plan --planner params/planner_fast.yaml`
# and the /cmd_vel limits that go with it. Keys not given here take the values of
# params/planner.yaml (wpg_core.planner.config.PlannerConfig's defaults are that file's).
step_x: {min: -0.04, max: 0.08, n: 7}     # m: 8 cm forward (params/walks/fast_forward.yaml at
                                          # 0.4 s: 20 cm/s), 4 cm back; nao_footstep_clipping's
                                          # max_step_x 0.08, min_step_x -0.04
step_y: {min: 0.10, max: 0.14, n: 3}      # m between the soles: as params/planner.yaml
step_theta: {min: -0.15, max: 0.45, n: 5} # rad: as params/planner.yaml
pace:                  # the table overrides of every planned or /cmd_vel walk (footsteps.OVERRIDE_KEYS)
  t_ss: 0.35           # s: 0.4 s a step, most of it in single support (the swing knee's rate)
  t_ds: 0.05
  z_c: 0.25            # m: knees more bent (0.26: the knees hit 6.4 rad/s at this pace)
  elevation_ratio: 0.08  # 2 cm swing height (0.15 x 0.25 = 3.75 cm: the swing knee saturates)
cmd_vel:               # per-step limits of a /cmd_vel walk at this pace (PlannerLimits): m/s =
  max_forward: 0.08    # these / 0.4 s: 20 cm/s forward,
  max_backward: 0.04   # 10 cm/s back,
  max_lateral: 0.02    # 5 cm/s sideways (the soles open by 4 cm, step_y's 0.14),
  max_turn: 0.15       # 0.375 rad/s (21 deg/s); all four at once: joints <= 87 % of their
  separation: 0.1      # velocity limits (test_fast_walk.py). bench/robustness.py --speeds, one
                       # direction alone: 0.09 forward (0.10: the knees at their bound), 0.03
                       # sideways (0.035: the ankle roll at its 25 deg), 0.20 (open loop) /
                       # 0.25 (closed) rad of turn (0.30: the feet 34 deg apart)
