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
# bushings, chains and cart stops: exudyn (one Exudyn connector each, numerical Jacobians, Python user
# functions for the chains and stops) or kernel (one compiled object, exact Jacobian; bunker/model/connectors.py)
connectors: exudyn
# Settled start (experiment initial_state: settled, docs/model.md §11.1): simulated time at zero input from
# the layout before t = 0. Measured at rest from the layout (fig15 linoleum, fig20 sandy loam, default
# solver): the release transient (0.13 m/s at 0.1-0.2 s) is below 1 mm/s from 1.0 s and the vertical rate
# below 3e-5 m/s from 1.2 s; what remains is a creep of 0.13 (linoleum) to 0.4 mm/s (sandy loam).
settle_time_s: 1.2
