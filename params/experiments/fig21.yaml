# Fig 21: climbing a 0.153 m step on concrete. docs/model.md §10.2, §11, .mo L9516-9520, L9686-9711.
# No recording: both sprockets get a step to 5.72846083117084 rad/s (forward) at t = 3 s.
name: fig21
description: "step climbing, 0.153 m step at x = 0.3 m, concrete, both sprockets 5.728 rad/s from 3 s"
vehicle: as_published
terrain: concrete_step
solver: default
solver_overrides:                     # the climb's grouser impacts on the 0.2 mm step edge need h <= 1 ms: at 2 ms the
  step_size_s: 1.0e-3                 # tip-over comes 40-70 ms early (TIC pitch 0.036, speed 0.063 against h = 0.5 ms; 1 ms: 0.002, 0.007), benchmarks/README.md "The climb"
frame: authors_y_up
start_rp_m: [-1.0601, 0.45838, 0.0]
yaw_rad: 0.0
stop_time_s: 12.0
output_interval_s: 0.02
initial_state: settled               # settled: start in static equilibrium on the terrain (pre-roll at zero input, docs/model.md §11.1); layout: the initial layout
sinkage_sensor_element: 12           # 0-based: the 13th element's grouser -> signals.csv sinkage_grouser13_* (paper Fig 19)
inputs:
  commanded:
    sprocket_right_rad_s: [[0.0, 0.0], [3.0, 0.0], [3.0, 5.72846083117084], [12.0, 5.72846083117084]]
    sprocket_left_rad_s: [[0.0, 0.0], [3.0, 0.0], [3.0, 5.72846083117084], [12.0, 5.72846083117084]]
report:                               # how the report shows the run (bunker.viz, bunker.metrics)
  figure: 21                          # the paper figure it reproduces
  panels: step                        # step: side view, pitch rate, pitch (nose up +), longitudinal accel. (Fig 21)
  sinkage_plot: false                 # also the grouser-sinkage figure (paper Fig 19)
  description: "overcoming a 0.153 m step on concrete (IMU only), V = 0.5 m/s"
  paper_tic:                          # TIC in the caption of the paper's Fig 21, per signals.csv column
    pitch_rate: {label: "pitch angle rate", value: 0.229}
    pitch: {label: "pitch angle", value: 0.101}
    long_accel: {label: "longitudinal acceleration", value: 0.374}
