# Fig 20: outdoor step steering (V 0.5 m/s, omega 1 rad/s) on sandy loam. MODEL.md §11, .mo L9250-9254.
name: fig20
description: "outdoor step steering, V = 0.5 m/s, omega = 1 rad/s, sandy loam"
vehicle: as_published
terrain: sandy_loam
solver: default
frame: authors_y_up
start_rp_m: [-0.008109798761913131, 0.45838, -0.004471538484210817]
yaw_rad: 2.63916727742618
stop_time_s: 37.5
output_interval_s: 0.02
inputs:
  recorded: {file: Fig_20_speeds.mat}
  commanded:
    V_m_s: [[0.0, 0.0], [3.9, 0.0], [3.9, 0.5], [37.5, 0.5]]
    omega_rad_s: [[0.0, 0.0], [3.9, 0.0], [3.9, 1.0], [37.5, 1.0]]
