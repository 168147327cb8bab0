# Tight reference settings used to check the production settings (same integrator, h/4, 100x tighter Newton).
integrator: generalized_alpha
spectral_radius: 0.6
step_size_s: 2.5e-4
minimum_step_size_s: 1.0e-8
adaptive_step: true
newton:
  relative_tolerance: 1.0e-6
  absolute_tolerance: 1.0e-7
  modified_newton: true
  contractivity: 0.5
  max_modified_iterations: 12
  max_iterations: 40
threads: 1
exudyn_fast: true
reuse_pattern: false
