# Fig 18: outdoor pivot turn (V 0, omega 1 rad/s) on sandy loam. docs/model.md §11, .mo L8979-8983.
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
initial_state: settled               # settled: start in static equilibrium on the terrain (pre-roll at zero input, docs/model.md §11.1); layout: the initial layout
sinkage_sensor_element: 12           # 0-based: the 13th element's grouser -> signals.csv sinkage_grouser13_* (paper Fig 19)
inputs:
  recorded: {file: Fig_18_speeds.mat}
  commanded:
    V_m_s: [[0.0, 0.0], [38.5, 0.0]]
    omega_rad_s: [[0.0, 0.0], [3.9, 0.0], [3.9, 1.0], [38.5, 1.0]]
report:                               # how the report shows the run (bunker.viz, bunker.metrics)
  figure: 18                          # the paper figure it reproduces
  panels: standard                    # standard: trajectory from above, yaw, vx, vy, speed, yaw rate (Figs 15-20)
  sinkage_plot: true                  # also the grouser-sinkage figure (paper Fig 19)
  description: "outdoor pivot turn (RTK GPS + IMU), V = 0, omega = 1 rad/s"
  paper_tic:                          # TIC in the caption of the paper's Fig 18, per signals.csv column
    yaw: {label: "yaw angle", value: 0.012}
    vx: {label: "velocity of the centre of mass along x", value: 0.756}
    vy: {label: "velocity of the centre of mass along y", value: 0.740}
    speed: {label: "linear velocity V", value: 0.424}
    yaw_rate: {label: "angular velocity omega", value: 0.037}
