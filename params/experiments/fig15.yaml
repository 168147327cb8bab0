# Fig 15: indoor step steering (V 0.5 m/s, omega 1 rad/s) on linoleum. docs/model.md §11, .mo L8453-8457, L8703.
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
initial_state: settled               # settled: start in static equilibrium on the terrain (pre-roll at zero input, docs/model.md §11.1); layout: the initial layout
sinkage_sensor_element: 12           # 0-based: the 13th element's grouser -> signals.csv sinkage_grouser13_* (paper Fig 19)
inputs:
  recorded: {file: Fig_15_speeds.mat}
  commanded:                          # paper §3: steps of V and omega; motion starts at about 4.6 s
    V_m_s: [[0.0, 0.0], [4.6, 0.0], [4.6, 0.5], [39.0, 0.5]]
    omega_rad_s: [[0.0, 0.0], [4.6, 0.0], [4.6, 1.0], [39.0, 1.0]]
report:                               # how the report shows the run (bunker.viz, bunker.metrics)
  figure: 15                          # the paper figure it reproduces
  panels: standard                    # standard: trajectory from above, yaw, vx, vy, speed, yaw rate (Figs 15-20)
  sinkage_plot: false                 # also the grouser-sinkage figure (paper Fig 19)
  description: "indoor step steering (VICON + IMU), V = 0.5 m/s, omega = 1 rad/s"
  paper_tic:                          # TIC in the caption of the paper's Fig 15, per signals.csv column
    yaw: {label: "yaw angle", value: 0.004}
    vx: {label: "velocity of the centre of mass along x", value: 0.039}
    vy: {label: "velocity of the centre of mass along y", value: 0.046}
    speed: {label: "linear velocity V", value: 0.028}
    yaw_rate: {label: "angular velocity omega", value: 0.037}
