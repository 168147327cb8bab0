# Fig 18: outdoor pivot turn (V 0, omega 1 rad/s) on sandy loam. MODEL.md §11, .mo L8979-8983.
name: fig18
description: "outdoor pivot turn, V = 0, omega = 1 rad/s, sandy loam"
vehicle: as_published
terrain: sandy_loam
solver: default
frame: authors_y_up
start_rp_m: [-0.00838931800339814, 0.45838, -0.00527926685977642]
yaw_rad: 2.58039403953889
stop_time_s: 38.5
output_interval_s: 0.02
inputs:
  recorded: {file: Fig_18_speeds.mat}
  commanded:
    V_m_s: [[0.0, 0.0], [38.5, 0.0]]
    omega_rad_s: [[0.0, 0.0], [3.9, 0.0], [3.9, 1.0], [38.5, 1.0]]
