# Production solver settings (EXUDYN_NOTES.md §0, §5.2): generalized-alpha, rho_inf = 0.6, h = 1 ms,
# sparse LU, modified Newton with contractivity 0.9 and relative tolerance 1e-4.
integrator: generalized_alpha
spectral_radius: 0.6
step_size_s: 1.0e-3
minimum_step_size_s: 1.0e-7
adaptive_step: true
newton:
  relative_tolerance: 1.0e-4
  absolute_tolerance: 1.0e-5
  modified_newton: true
  contractivity: 0.9
  max_modified_iterations: 12
  max_iterations: 25
threads: 1
exudyn_fast: true
reuse_pattern: true
