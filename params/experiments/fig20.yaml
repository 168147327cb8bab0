# Fig 20: outdoor step steering (V 0.5 m/s, omega 1 rad/s) on sandy loam. docs/model.md §11, .mo L9250-9254.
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
initial_state: settled               # settled: start in static equilibrium on the terrain (pre-roll at zero input, docs/model.md §11.1); layout: the initial layout
sinkage_sensor_element: 12           # 0-based: the 13th element's grouser -> signals.csv sinkage_grouser13_* (paper Fig 19)
inputs:
  recorded: {file: Fig_20_speeds.mat}
  commanded:
    V_m_s: [[0.0, 0.0], [3.9, 0.0], [3.9, 0.5], [37.5, 0.5]]
    omega_rad_s: [[0.0, 0.0], [3.9, 0.0], [3.9, 1.0], [37.5, 1.0]]
report:                               # how the report shows the run (bunker.viz, bunker.metrics)
  figure: 20                          # the paper figure it reproduces
  panels: standard                    # standard: trajectory from above, yaw, vx, vy, speed, yaw rate (Figs 15-20)
  sinkage_plot: true                  # also the grouser-sinkage figure (paper Fig 19)
  description: "outdoor step steering (RTK GPS + IMU), V = 0.5 m/s, omega = 1 rad/s"
  paper_tic:                          # TIC in the caption of the paper's Fig 20, per signals.csv column
    yaw: {label: "yaw angle", value: 0.012}
    vx: {label: "velocity of the centre of mass along x", value: 0.216}
    vy: {label: "velocity of the centre of mass along y", value: 0.212}
    speed: {label: "linear velocity V", value: 0.068}
    yaw_rate: {label: "angular velocity omega", value: 0.080}
