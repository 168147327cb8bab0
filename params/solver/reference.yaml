# Tight reference for accuracy checks: h = 0.5 ms (4x smaller) and Newton tolerances 100x tighter.
integrator: generalized_alpha
spectral_radius: 0.6
step_size_s: 5.0e-4
minimum_step_size_s: 1.0e-8
adaptive_step: true
newton:
  relative_tolerance: 1.0e-5
  absolute_tolerance: 1.0e-4
  modified_newton: true
  contractivity: 0.5
  max_modified_iterations: 12
  max_iterations: 40
  jacobian_update_per_step: true
threads: 1
exudyn_fast: true
reuse_pattern: false
