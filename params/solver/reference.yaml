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
connectors: exudyn
# Settled start (experiment initial_state: settled, docs/model.md §11.1): simulated time at zero input from
# the layout before t = 0. Measured at rest from the layout (fig15 linoleum, fig20 sandy loam, default
# solver): the release transient (0.13 m/s at 0.1-0.2 s) is below 1 mm/s from 1.0 s and the vertical rate
# below 3e-5 m/s from 1.2 s; what remains is a creep of 0.13 (linoleum) to 0.4 mm/s (sandy loam).
settle_time_s: 1.2
