# The balance stabilizer of `wpg simulate --closed-loop` and of the stabilizer node (`wpg demo
# --closed-loop`, its stabilizer_params) (wpg_core.stabilizer; its module
# docstring has the equations). SI units: m, s, rad. Read by wpg_core.config.from_dict
# (wpg_core.stabilizer.load_stabilizer_params): unknown keys are refused.

enabled: true                 # false: the commands are the feed-forward pattern's, bit for bit
dcm_gain: 2.0                 # k_dcm in p_cmd = p_ref + k_dcm (xi - xi_ref); must be > 1
                              # (BaselineWalkingController dcmGainP = 2)
velocity_filter: 0.03         # s, low-pass time constant of the CoM-error rate
cop_admittance: [8.0, 8.0]    # rad/s per m: ankle pitch from the x CoP error, roll from y
leak: 0.2                     # s, the ankle offsets' return to zero while in contact
swing_leak: 0.05              # s, ... and while the foot is in the air
gyro_gain: [0.01, 0.01]       # rad per rad/s: ankle pitch from the pitch rate, roll from roll rate
                              # (of the gyro against the plan's own base rate)
gyro_filter: 0.02             # s, gyro low-pass time constant
max_dcm_error: 0.05           # m, |xi - xi_ref| clamp
max_zmp_offset: [0.02, 0.04]  # m, p_cmd - p_ref clamped along / across the support sole: 0.04
                              # along let the ankle offsets pile up uphill (+5 deg ended 3.8 cm
                              # off the goal; 0.02: 0.7 cm, pushes and ZMP figures unchanged)
max_ankle_offset: [0.15, 0.10] # rad, each foot's total (pitch, roll) correction clamp
min_load: 5.0                 # N, total FSR load below which the FSR ZMP is not used
contact_load: 3.0             # N, a foot with less FSR load is not damped (in the air)
double_support_damping: false # CoP damping in double support too
z_c: null                     # m, LIPM height; null: the plan's CoM height over the support sole
swing_height_gain: 3.0        # K_h: the swing sole raised by K_h times its estimated height below the
                              # plan's (the body tilting towards it; wpg_core.stabilizer step 7).
                              # Forward walk, closed loop, measured ZMP rms (mm): 0: 21.4, 1: 13.7,
                              # 2: 10.2, 3: 9.6, 4: 9.3 (1 and more also halve the double-support
                              # part); with 30 ms latency 4 ends 3.9 deg off the goal, 3 1.4 deg
swing_height_filter: 0.02     # s, tau_h: its low-pass time constant, and its decay once landed
max_swing_raise: 0.01         # m, h_max
swing_height_gate: 0.02       # m, |xi - xi_ref| above which the swing foot is let down (pushed
                              # towards it, it must land: 1.5 N·s +y falls with the raise held)
