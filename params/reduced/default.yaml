# Settings of the reduced mode (rigid-track body model, bunker/reduced; issue 5 point 4).
# Implicit Euler on the six body velocities with a modified Newton iteration (6 x 6 iteration matrix by
# forward differences, Broyden updates, refreshed when the iteration slows down) and a variable step:
# step_size_s / 2^k down to min_step_size_s. Newton starts from the last velocities. A step is rejected
# and halved when its local error estimate (half the difference between the converged velocities and the
# linear extrapolation of the last two steps) exceeds error_tolerance; a step whose Newton iteration
# fails is retried once with a fresh matrix, then halved; one that needed more than 3 iterations halves
# the next ones. The step doubles again after 4 calm steps (bunker/reduced/model.py, integrate). Every step
# must divide the experiments' output interval (0.02 s) and be >= the terrain law's rate delay (1 ms).
# Measured with benchmarks/bench_reduced.py (39 s runs, recorded inputs, idle machine; numerical TIC
# against the same model at a fixed h = 1 ms with tolerances 1e-7, model TIC against the full model):
#   these settings: 154-244x faster than real time (fig20 slowest); numerical TIC yaw 1.9e-3-1.2e-2,
#     yaw rate 8e-3-2.3e-2, speed 9.5e-3-1.9e-2 (fig18: 0.13, its speed is only 0.02 m/s); against the
#     full model yaw 0.014-0.052, yaw rate 0.024-0.055, speed 0.011-0.019 (fig18: 0.35).
#   error_tolerance 3e-2: 61-169x (fig16 takes 3.3 ms steps), numerical yaw rate <= 2e-2.
#   Newton tolerances 1e-2: 74-142x, numerical yaw rate 1.5e-3-2e-2.
#   the earlier fixed h = 5 ms, Newton tolerance 1e-2, extrapolated Newton start: 44-126x.
#   Against the full model all of these are within +-0.01 of the numbers above.
# The model error (against the full model) dominates the numerical one in every setting.
step_size_s: 1.0e-2                   # largest step (the first one, and whenever the error allows)
min_step_size_s: 1.25e-3              # smallest: step_size_s / 2^k, >= the terrain law's rate delay (1 ms)
error_tolerance:                      # local error estimate per step: |v - predictor| / 2
  velocity_m_s: 0.1
  angular_rad_s: 0.1
belt_path: settled                    # settled: the full model's loaded track shape at rest (bunker/reduced/belt.py); layout: the initial one
settle_time_s: 1.0                    # rest time of that settling run (the full model is at rest after 0.5 s)
settle_experiment: fig15              # whose set-up the settling run uses (rigid floor, sprockets at rest until 4.6 s)
settled_start:                        # the run's start at rest (experiment initial_state: settled, docs/model.md §11.1)
  time_s: 2.0                         # pre-roll at zero input from the layout pose (sandy loam: z settles within 1.2 s)
  # Newton tolerances of the pre-roll: with the run's 3e-2 the body at rest keeps a 2-step limit cycle
  # (fig18, sandy loam: vz +-3.5 mm/s every 10 ms step, which the 0.02 s output grid samples in one phase:
  # imu_az 9.06 instead of 9.81 m/s^2); 1e-5 converges to the equilibrium, from which the run stays at rest
  newton_tolerance_velocity_m_s: 1.0e-5
  newton_tolerance_angular_rad_s: 1.0e-5
newton:
  max_iterations: 12                  # per step; more -> SimulationError naming the time
  iterations_before_refresh: 4        # Newton iterations with one iteration matrix before it is refreshed
  tolerance_velocity_m_s: 3.0e-2      # accept when the Newton correction is below both tolerances
  tolerance_angular_rad_s: 3.0e-2
  fd_velocity_m_s: 1.0e-5             # forward-difference steps of the iteration matrix
  fd_angular_rad_s: 1.0e-5
  broyden: true                       # rank-one secant updates of the iteration matrix between iterations
