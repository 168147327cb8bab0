# Fig 15: indoor step steering (V 0.5 m/s, omega 1 rad/s) on linoleum. MODEL.md §11, .mo L8453-8457, L8703.
name: fig15
description: "indoor step steering, V = 0.5 m/s, omega = 1 rad/s, linoleum"
vehicle: as_published
terrain: linoleum
solver: default
frame: authors_y_up                  # start / yaw as in the authors' model (converted by the loader)
start_rp_m: [5.423789574846624, 0.45838, 2.5839762253052942]
yaw_rad: -0.162526466768425
stop_time_s: 39.0
output_interval_s: 0.02
inputs:
  recorded: {file: Fig_15_speeds.mat}
  commanded:                          # paper §3: steps of V and omega; motion starts at about 4.6 s
    V_m_s: [[0.0, 0.0], [4.6, 0.0], [4.6, 0.5], [39.0, 0.5]]
    omega_rad_s: [[0.0, 0.0], [4.6, 0.0], [4.6, 1.0], [39.0, 1.0]]
