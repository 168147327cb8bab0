# Fig 16: indoor ramp steering (V step 1 m/s, omega ramp 0 -> 1 rad/s) on linoleum. docs/model.md §11, .mo L8716-8720.
name: fig16
description: "indoor ramp steering, V = 1 m/s, omega ramp 0 -> 1 rad/s at 0.079 rad/s^2, linoleum"
vehicle: as_published
terrain: linoleum
solver: default
frame: authors_y_up
start_rp_m: [3.959935493675186, 0.45838, 3.7029394053215503]
yaw_rad: -0.023769468218072194
stop_time_s: 39.0
output_interval_s: 0.02
initial_state: settled               # settled: start in static equilibrium on the terrain (pre-roll at zero input, docs/model.md §11.1); layout: the initial layout
sinkage_sensor_element: 12           # 0-based: the 13th element's grouser -> signals.csv sinkage_grouser13_* (paper Fig 19)
inputs:
  recorded: {file: Fig_16_speeds.mat}
  commanded:                          # V step at 3.2 s; omega ramps at 0.079 rad/s^2 from the V step until 1 rad/s
    V_m_s: [[0.0, 0.0], [3.2, 0.0], [3.2, 1.0], [39.0, 1.0]]
    omega_rad_s: [[0.0, 0.0], [3.2, 0.0], [15.858227848101266, 1.0], [39.0, 1.0]]
report:                               # how the report shows the run (bunker.viz, bunker.metrics)
  figure: 16                          # the paper figure it reproduces
  panels: standard                    # standard: trajectory from above, yaw, vx, vy, speed, yaw rate (Figs 15-20)
  sinkage_plot: false                 # also the grouser-sinkage figure (paper Fig 19)
  description: "indoor ramp steering (VICON + IMU), V = 1 m/s, omega ramp 0 -> 1 rad/s"
  paper_tic:                          # TIC in the caption of the paper's Fig 16, per signals.csv column
    yaw: {label: "yaw angle", value: 0.005}
    vx: {label: "velocity of the centre of mass along x", value: 0.060}
    vy: {label: "velocity of the centre of mass along y", value: 0.048}
    speed: {label: "linear velocity V", value: 0.021}
    yaw_rate: {label: "angular velocity omega", value: 0.044}
