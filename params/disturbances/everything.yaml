# Every key at once (a moderate dose of each).
pushes:
  - {impulse: 0.8, direction_deg: 90, at: 3.5, duration: 0.1}
  - {impulse: 0.8, direction_deg: 180, at: 6.0, duration: 0.1}
latency_ticks: 1
kp_scale: 0.7
slope_deg: 2.0
slope_direction_deg: 45.0
fsr_noise: 0.3
imu_noise: 0.002
imu_bias: 0.005
friction: 0.7
seed: 1
