# Walking pattern generator parameters: the seed's ch. 4 values unless a comment says otherwise.
# Loaded by wpg_core.config.load_pattern_params into typed dataclasses; a footstep file may
# override any top-level key of `timing` or `com_height` (e.g. t_ss, t_ds, z_c).

sample_time: 0.01          # T (s), ch. 4
com_height: 0.26           # z_c (m). The seed's ch. 4 uses 0.27, but in its own model (Appendix
                           # E, params/nao.yaml) the CoM of NAO standing with straight legs is at
                           # 0.269 m: 0.27 needs straight knees (a singularity, sec. 2.5.6: "biped
                           # robots work with their legs slightly bent") and raised arms. 0.26
                           # with the torso upright (ik.torso_*) keeps the knees bent (0.57-1.4
                           # rad) through the walks; at 0.25 the upright swing leg's ankle roll
                           # reaches its 25 deg limit (the legs are shorter for the same sway)
zmp_height: 0.0            # p_z (m), ch. 4: the floor

preview:                   # Kajita's preview controller, eq. 2.137
  q_e: 1.0                 # Q_e
  q_x: 0.0                 # Q_x (times the 3x3 identity)
  r: 1.0e-6                # R
  horizon: 160             # N_L samples (1.6 s at T = 0.01 s)
  # The second preview controller (stage 2, on the ZMP deviation, Fig. 3.6) is the first one
  # with two changes (ours; the seed uses the same controller twice):
  r_correction: 1.0e-9     # its R. The model error it cancels jumps by ~30 mm within 1-2
                           # samples at every lift-off and touch-down (the swing leg's
                           # acceleration steps, eq. 3.17); R = 1e-6 spreads the correction over
                           # ~10 samples and leaves 11 mm of it (1e-7: 7 mm, 1e-8: 2.6 mm,
                           # 1e-9: 0.4 mm, linear prediction on the forward walk's error)
  correction_inertia: 0.30 # kappa: its cart-table height is z_c (1 + kappa). The PIK moves the
                           # CoM partly by rotating the limbs, so a CoM correction carries
                           # centroidal angular momentum L_G = kappa M z_c c_dot, and its multibody
                           # ZMP moves by c - z_c (1 + kappa) c_ddot / g (eq. 2.120 with L_G), not
                           # the cart-table's c - z_c c_ddot / g: with kappa = 0 stage 2
                           # overshoots by ~30 %. 0.30 = the PIK's own ratio at the upright still
                           # stance (0.28 in x, 0.32 in y; test_pattern.py derives it from the
                           # centroidal momentum matrix); 0.43 before the torso level

timing:
  t_ss: 0.6                # single support (s), ch. 4
  t_ds: 0.1                # double support (s), ch. 4
  # Not in the seed (its walks start and end on a footstep): a start that shifts the weight
  # out of double support, and an end that brings the CoM to rest between the last two feet.
  start_hold: 1.6          # still in double support, ZMP midway between the feet (s). = N_L T:
                           # the preview sees the weight shift coming (0.1 s gave an 11 cm
                           # ZMP_pc jump), and an online walk equals the offline one (online.py)
  start_shift: 0.3         # ZMP moves from midway onto the first support foot (s)
  end_shift: 0.1           # ZMP moves from the last support foot to midway between the feet (s),
                           # as fast as a step's double support moves it (t_ds). With the torso
                           # upright, 0.3 let the CoM stay over the support foot as the last
                           # swing landed: the swing knee nearly straightened (0.08 rad), hit its
                           # velocity bound, and stage 2's max cut fell to 2.9x on forward and
                           # curve (0.1: 7.6x and 8.5x)
  end_hold: 0.8            # still in double support while the CoM settles (s; 0.8 with the
                           # 0.1 s end shift: the walk ends when it did with 0.3 + 0.6)

swing:
  profile: cubic           # cubic (eqs. 3.17-3.18) or linear (eqs. 3.15-3.16)
  elevation_ratio: 0.15    # z_elev = 0.15 z_c, ch. 4

landmark: [1.0, 1.0, 0.5]  # default landmark (m), ch. 4

ik:
  solver: qp               # qp (Alg. 2.5, proxsuite) or nullspace (Alg. 2.4)
  cv_tol: 0.01             # cvTol of ch. 4 (norm of the whole error, m and rad mixed): kept for
                           # the record, not used: it would accept a 1 cm foot error. Replaced by
                           # the per-task tol_* below (10x tighter than the accuracy targets).
  cvd_tol: 1.0e-6          # cvdTol: stop when the total error changes by less, ch. 4
  cvd_rel: 1.0e-3          # ... or falls by less than this fraction of itself, or rises (ours)
  cv_gain: 0.5             # cvG: convergence gain (the Delta_t of eq. 2.50), ch. 4; used from a
                           # cold start (initial_configuration)
  warm_gain: 1.0           # gain when warm-started from the previous sample (ours): full Newton
                           # steps, 1-2 iterations per sample instead of ~5 at 0.5
  try_max: 500             # Try_max: iterations per sample at most, ch. 4
  sample_iterations: 1     # a walk sample (warm-started, PikStream) takes exactly this many
                           # full Newton steps, with no tolerance test (ours, instead of the
                           # cvTol/cvdTol loop of Alg. 2.3/2.4): the residual is then a smooth
                           # O(|target motion|^2) function of the targets (<= 0.2 mm, 0.5 mrad
                           # along the seed's walks), where a loop stopping at a tolerance leaves
                           # a residual that jumps whenever a sample takes one step more, which
                           # the multibody ZMP (second differences of q) turns into ~10 mm spikes;
                           # and online = offline cannot hinge on a tolerance test. 0 = the loop.
  sample_tolerance_scale: 5.0  # ... after them the loop goes on only if a task is beyond this
                           # times its tol_* (0.5 mm, 5 mrad; never along the seed's walks)
  step_tolerance: 1.0e-7   # a sample steps at least once unless its total error is below this
                           # (ours): no 0.1 mm stop-and-go saw-tooth, which the multibody ZMP
                           # (q_ddot) would amplify to centimetres
  velocity_dt: 0.01        # per solve() the joints move <= velocity_limit * this (s; the sample
                           # time; ours, 0 = off): no arm flicks faster than NAO's motors
  damping: 0.5             # lambda_ps of the damped pseudo-inverse, eq. 2.61, ch. 4 ...
  damping_scale: 0.01      # ... times this length (m): lambda = 0.005 (null-space solver); the
                           # seed's 0.5 on NAO's ~0.1 m Jacobians would cut steps 10-600x
  regularization: 2.5e-5   # lambda of eq. 2.79 on every QP level = (damping * damping_scale)^2,
                           # the same damping as the null-space solver
  adaptive_damping: true   # plus ||e_i||^2 per level (Levenberg-Marquardt, Sugihara 2011): no
                           # effect at mm errors, tames unreachable lower-level targets
  tol_position: 1.0e-4     # CoM and feet position tolerance (m); target <= 1 mm
  tol_orientation: 1.0e-3  # feet orientation tolerance (rad, 0.06 deg); target <= 0.5 deg
  tol_gaze: 1.0e-3         # head yaw/pitch tolerance (rad); target <= 1 deg
  tol_torso: 1.0e-3        # torso (base) roll/pitch tolerance (rad); target within 3 deg
  torso_roll: 0.0          # the torso task's target (ours, not in the seed): the base's ZYX roll
  torso_pitch: 0.0         # and pitch (rad), upright, ...
  torso_roll_lean: 1.0     # ... leaning this many rad per metre of the CoM target's lateral
                           # offset from the soles' midpoint over the support foot (~2.5 deg at
                           # the 4.7 cm of the seed's walks; wpg_core.pattern.torso_target): held
                           # exactly upright, the swing leg's ankle roll needs 26.7 deg, beyond
                           # its 25 deg limit (then the QP cascade, > 2 s per sample)
  collision_security: 0.03 # d_s (m), eq. 3.9, ch. 4
  collision_influence: 0.04  # d_i (m), eq. 3.9, ch. 4
  collision_gain: 0.005    # xi of eq. 3.9 (m per step; not given in the seed): a pair may close
                           # half of its gap to d_s per full step
  balance_margin: 0.0      # d_s of eq. 3.12 (m; not given in the seed). 0, not more: the
                           # preview CoM passes within 5 mm of the support foot's inner edge at
                           # lift-off; a 5 mm margin makes static balance fight the CoM task
                           # (level 1, slack: ~1 mm CoM error on 4 % of the forward walk)
  static_balance_single_support: false  # eq. 3.12 in double support only (see ik/tasks.py)
  contact_height: 1.0e-3   # a sole whose target z is below this is in contact (support polygon)
  posture_gain: 0.05       # lowest-priority pull to the posture reference, per iteration

gaze:                      # the head's aim (wpg_core.gaze_tracking.GazeSmoother), offline as the
                           # head_tracker node aims online: keep equal to its parameters of the
                           # same names in params/nodes.yaml
  head_height: 0.42        # m: approximate height of the head frame above the floor
  angular_speed: 1.0       # rad/s: how fast the aim turns (along the head's reach)
  range_margin: 0.05       # rad kept inside the HeadYaw/HeadPitch limits: a landmark the head
                           # cannot face from a stance (behind, far below) is aimed at the nearest
                           # direction it can face, with a warning

limits:                    # what wpg generate / simulate / demo accept (docs/interfaces.md, CLI)
  max_steps: 2500          # footsteps of one walk (a 100 m goal plans ~2000)
  max_duration: 2000.0     # s of one walk, start and end holds included (200000 samples at
                           # T = 0.01 s; ~100 s to generate at the README's speed)
  min_landmark_distance: 0.15  # m: a landmark closer than this to the head (above the
                           # mid-stance point at gaze.head_height) at any stance of the walk is
                           # refused: the gaze direction turns too fast to follow there
  landmark_pitch_margin: 0.15  # rad: a landmark further below (or above) the head's horizon
                           # than the HeadPitch limits less this, from any stance, is refused:
                           # the head frame's pitch is HeadPitch plus the torso's lean (~8 deg
                           # back), so the last degrees of HeadPitch cannot aim it
