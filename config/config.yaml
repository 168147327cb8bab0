# Reproduction of the paper's validation experiments. Every key is described, with its default, in
# workflow/schemas/config.schema.yaml. Relative paths are relative to the working directory (the repo).
experiments: [fig15, fig16, fig18, fig20, fig21]
variants: [as_published]          # add corrected to compare the physical variant (3-5x slower: geometric element inertias)
reference_variant: as_published   # the variant the others are compared with (TIC between variants)
stop_time: null                   # [s]; null = each experiment's full duration
input: auto                       # recorded sprocket speeds when published, else the commanded profile
overrides: []                     # "section.key=value" for every run, e.g. solver.step_size_s=5e-4

data:
  published_dir: null             # null = $BUNKER_DATA_DIR, else raw_data/published (CI: ../shared/raw_data/published)
  download: true                  # download what is missing into results/published (checksums verified)
  download_timeout_s: 30
  measured_dir: raw_data/measured # <measured_dir>/<experiment>/: recordings + optional preprocess.yaml

measured: {}                      # or declare recordings per experiment: {fig15: {sources: [...], options: ...}}

reduced:                          # the reduced mode (rigid-track body model, bunker.reduced) beside the full model
  experiments: [fig15, fig16, fig18, fig20]  # fig21 is left out: its vertical step edge needs the full model's flexible track
  variant: as_published           # vehicle variant of both (its full runs are the reference)
  overrides: []                   # extra "section.key=value" for the reduced runs, e.g. reduced.error_tolerance.velocity_m_s=3e-2

calibration:                      # fit parameters to the measurements (bunker.calibrate); nothing without measured data
  experiments: [fig20]            # fitted on (jointly); each needs a measurement in data.measured_dir or measured
  held_out: [fig18]               # not fitted on: re-simulated at the fitted values and scored (when measured)
  fit: [terrain.soils.sandy_loam.kphi, terrain.soils.sandy_loam.K]  # add vehicle.roller_contact.friction.mu_k with a full model
  bounds: {}                      # {path: [low, high]}; default: bunker.calibrate's (start / 10 .. 10 x start for scale parameters)
  model: reduced                  # reduced | full | reduced-then-full; the runs before/after: reduced for reduced, else full
  variant: as_published
  signals: null                   # null = the paper's TIC signals the measurement provides
  overrides:                      # extra "section.key=value" for the fit and its runs; the fit's fixed
    - reduced.step_size_s=5e-3    # reduced step at 5 ms instead of 10: Newton fails at 10 ms on the soft
    - reduced.min_step_size_s=5e-3  # soils a fit tries (fig20, kphi x 0.5, K x 0.5), a step that may halve is not smooth
  max_evaluations: 200            # a fit that reaches it unconverged fails and keeps the previous fit

outputs:
  rrd: true
  figures: true

metrics:
  signals: null                   # null = the signals with a TIC in the paper
  dt: 0.02

sweeps:
  - name: step_size               # numerical convergence of the indoor step steering
    experiment: fig15
    variant: as_published
    stop_time: 10.0
    table: config/sweeps/step_size.tsv
    outputs: [final_yaw, mean_speed, mean_yaw_rate]
  - name: roller_friction         # roller-track kinetic friction, outdoor step steering
    experiment: fig20
    variant: as_published
    stop_time: 10.0
    rows:
      - {vehicle.roller_contact.friction.mu_k: 0.2}
      - {vehicle.roller_contact.friction.mu_k: 0.3}
      - {vehicle.roller_contact.friction.mu_k: 0.4}
    outputs: [final_yaw, mean_speed, max_sinkage_grouser13_left]

report:
  title: "bunker: reproduction of the AgileX Bunker Pro validation experiments"
