# Production solver settings. Generalized-alpha (rho_inf = 0.6) with a sparse LU and modified Newton
# (EXUDYN_NOTES.md §0, §5.2). Measured on this model (project notes / benchmarks/):
# * a fresh Jacobian at the start of every step (the sprocket windows and the Stribeck/Janosi laws
#   change the contact Jacobian within one step): steady turning RTF 16.5 -> 10 at h = 1 ms;
# * then h = 2 ms: RTF 10 -> 6;
# * Newton relative tolerance 1e-2 (was 1e-3, the authors' CVODE tolerance, docs/model.md §11): half the
#   Newton iterations per step, RTF -18 % (fig15) / -12 % (fig20) with the worst TIC against the
#   reference unchanged (benchmarks/levers.py, benchmarks/README.md "Levers measured for issue 5").
# benchmarks/accuracy.py compares these settings with params/solver/reference.yaml (TIC < 0.01).
integrator: generalized_alpha
spectral_radius: 0.6
step_size_s: 2.0e-3
minimum_step_size_s: 1.0e-7
adaptive_step: true
newton:
  relative_tolerance: 1.0e-2
  absolute_tolerance: 1.0e-2
  modified_newton: true
  contractivity: 0.9
  max_modified_iterations: 12
  max_iterations: 25
  jacobian_update_per_step: true
threads: 1
exudyn_fast: true
reuse_pattern: true
