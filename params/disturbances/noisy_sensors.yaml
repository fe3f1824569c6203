# Sensor noise (seeded: the same run every time) and a slippery floor.
fsr_noise: 0.5      # N per FSR
imu_noise: 0.005    # rad/s gyro, rad attitude, 0.005 g accelerometer, per axis
imu_bias: 0.01      # rad/s on the gyro x, y; rad on the attitude's roll and pitch
friction: 0.5
seed: 7
