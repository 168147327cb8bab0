# Inertial measurement unit: an integrating MEMS IMU (docs/model.md §12.3). Each output is the mean of the
# body-frame specific force and angular rate over its output period 1 / rate_hz (as a MEMS IMU's
# delta-velocity / delta-angle outputs are), plus white noise (density / sqrt(period)), a bias random walk
# (random_walk * sqrt(period) per output) and a constant bias. IMU axes = chassis axes (FLU).
# Noise figures: Xsens MTi 100-series data sheet (gyro 0.01 deg/s/sqrt(Hz), accelerometer 60 ug/sqrt(Hz)),
# the bias random walks as OpenVINS' MTi-100 configuration (itself an estimate: the data sheet gives
# in-run bias stability, not a random walk). The paper does not name its IMU; it gives 100 Hz.
rate_hz: 100.0                                      # paper, sect. 3.1 (indoor and outdoor experiments)
mount_offset_m: [0.0, 0.0, 0.0]                     # from RP, chassis axes: the paper's IMU signals are at RP
accelerometer:
  noise_density_m_s2_per_sqrt_hz: 5.9e-4            # 60 ug/sqrt(Hz) x 9.80665
  bias_random_walk_m_s3_per_sqrt_hz: 3.0e-3         # OpenVINS MTi-100 estimate
  constant_bias_m_s2: [0.0, 0.0, 0.0]               # a calibrated unit
gyroscope:
  noise_density_rad_s_per_sqrt_hz: 1.75e-4          # 0.01 deg/s/sqrt(Hz)
  bias_random_walk_rad_s2_per_sqrt_hz: 1.94e-5      # OpenVINS MTi-100 estimate
  constant_bias_rad_s: [0.0, 0.0, 0.0]
