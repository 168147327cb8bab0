# Settings of the reduced mode (rigid-track body model, bunker/reduced; issue 5 point 4).
# Implicit Euler on the six body velocities with a modified Newton iteration (6 x 6 iteration matrix by
# forward differences, refreshed only when the iteration slows down). Measured on fig15 (39 s, recorded
# input) against the same model at h = 1 ms and 1e-7 (benchmarks/bench_reduced.py):
# h = 5 ms, 3e-3 -> worst TIC 5.7e-3 (vy), 140x faster than real time; h = 10 ms does not converge at the
# step input. The step must divide every experiment's output interval (0.02 s) and be >= the terrain
# law's rate delay (1 ms): the delayed values are then those of the previous step, as in the full model.
step_size_s: 5.0e-3
belt_path: settled                    # settled: the full model's loaded track shape at rest (bunker/reduced/belt.py); layout: the initial one
settle_time_s: 1.0                    # rest time of that settling run (the full model is at rest after 0.5 s)
newton:
  max_iterations: 12                  # per step; more -> SimulationError naming the time
  iterations_before_refresh: 4        # Newton iterations with one iteration matrix before it is refreshed
  tolerance_velocity_m_s: 3.0e-3      # accept when the Newton correction is below both tolerances
  tolerance_angular_rad_s: 3.0e-3
  fd_velocity_m_s: 1.0e-5             # forward-difference steps of the iteration matrix
  fd_angular_rad_s: 1.0e-5
  broyden: true                       # rank-one secant updates of the iteration matrix between iterations
