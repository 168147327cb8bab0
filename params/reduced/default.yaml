# Settings of the reduced mode (rigid-track body model, bunker/reduced; issue 5 point 4).
# Implicit Euler on the six body velocities with a modified Newton iteration (6 x 6 iteration matrix by
# forward differences, Broyden updates, refreshed when the iteration slows down; a failing step is retried
# with a fresh matrix, then split into 2 and 4 substeps). The step must divide every experiment's output
# interval (0.02 s) and be >= the terrain law's rate delay (1 ms): the delayed values are then those of
# the previous step, as in the full model. Measured with benchmarks/bench_reduced.py against the same
# model at h = 1 ms, tolerances 1e-7 (39 s runs, recorded inputs): TIC on yaw 1e-3 (fig15) to 1.4e-2
# (fig16), on yaw rate 3e-3 to 2e-2; vx and vy (world frame) 0.02 to 0.2, because a small heading
# difference accumulates over 30 s of turning. The Newton tolerance (3e-3 or 1e-2) hardly changes these
# (the step does); 1e-2 is 1.5x faster. Against the full model the TIC is larger (yaw 0.015-0.055):
# the model error dominates the numerical one.
step_size_s: 5.0e-3
belt_path: settled                    # settled: the full model's loaded track shape at rest (bunker/reduced/belt.py); layout: the initial one
settle_time_s: 1.0                    # rest time of that settling run (the full model is at rest after 0.5 s)
newton:
  max_iterations: 12                  # per step; more -> SimulationError naming the time
  iterations_before_refresh: 4        # Newton iterations with one iteration matrix before it is refreshed
  tolerance_velocity_m_s: 1.0e-2      # accept when the Newton correction is below both tolerances
  tolerance_angular_rad_s: 1.0e-2
  fd_velocity_m_s: 1.0e-5             # forward-difference steps of the iteration matrix
  fd_angular_rad_s: 1.0e-5
  broyden: true                       # rank-one secant updates of the iteration matrix between iterations
