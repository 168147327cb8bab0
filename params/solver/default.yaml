# Production solver settings (EXUDYN_NOTES.md §0, §5.2): generalized-alpha, rho_inf = 0.6, h = 1 ms,
# sparse LU, modified Newton with contractivity 0.9. Newton tolerance 1e-3 relative as the authors'
# CVODE run (MODEL.md §11); against h = 0.5 ms with 1e-4 the turning run differs by TIC < 1e-3
# (benchmarks/accuracy.py checks this against params/solver/reference.yaml).
integrator: generalized_alpha
spectral_radius: 0.6
step_size_s: 1.0e-3
minimum_step_size_s: 1.0e-7
adaptive_step: true
newton:
  relative_tolerance: 1.0e-3
  absolute_tolerance: 1.0e-2
  modified_newton: true
  contractivity: 0.9
  max_modified_iterations: 12
  max_iterations: 25
threads: 1
exudyn_fast: true
reuse_pattern: true
