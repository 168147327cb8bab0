$schema: "https://json-schema.org/draft/2020-12/schema"
title: bunker workflow configuration
description: >-
  Configuration of the reproduction workflow (config/config.yaml). Relative paths are relative to the
  working directory of Snakemake (the repository root, or --directory). Experiment and variant names are
  checked against params/ when the workflow is parsed (bunker.steps.check_config).
type: object
additionalProperties: false
properties:
  experiments:
    description: Experiments to reproduce, names of params/experiments/*.yaml (fig15, fig16, fig18, fig20, fig21).
    type: array
    items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
    minItems: 1
    uniqueItems: true
    default: [fig15, fig16, fig18, fig20, fig21]
  variants:
    description: Vehicle variants (params/vehicle/<variant>.yaml); every experiment is run with each.
    type: array
    items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
    minItems: 1
    uniqueItems: true
    default: [as_published, corrected]
  reference_variant:
    description: >-
      Variant the others are compared with (TIC between variants); null = the first of `variants`.
    type: [string, "null"]
    default: null
  stop_time:
    description: >-
      Simulated time of every run [s]; null = each experiment's full stop time. At most 3600 s
      (bunker.limits.MAX_STOP_TIME_S).
    type: [number, "null"]
    exclusiveMinimum: 0
    maximum: 3600
    default: null
  input:
    description: >-
      Sprocket input: auto (the published recording when it is available, else the commanded profile),
      recorded (fail without the recording) or commanded (always the commanded profile).
    enum: [auto, recorded, commanded]
    default: auto
  overrides:
    description: >-
      Parameter overrides "path=value" applied to every run (e.g. solver.step_size_s=5e-4,
      terrain.soils.sandy_loam.phi_deg=25; every number of params/ has a path, docs/parameters.md).
    type: array
    items: {type: string, pattern: "^[a-z_]+\\..+=.+$"}
    default: []
  override_files:
    description: >-
      Override files applied to every run before the overrides strings (which win): YAML mappings of
      parameter paths to values, flat ("terrain.soils.sandy_loam.phi_deg: 25") or nested, e.g. a
      calibration's fitted.yaml (docs/parameters.md). Each run's run.json records the file's path,
      SHA-256 and the values applied; editing a file reruns the runs.
    type: array
    items: {type: string, minLength: 1}
    default: []
  data:
    description: Where the inputs come from.
    type: object
    additionalProperties: false
    default: {}
    properties:
      published_dir:
        description: >-
          Directory holding the authors' published files (Fig_XX_speeds.mat, chassis.stl); null =
          $BUNKER_DATA_DIR, else raw_data/published. They are verified against raw_data/manifest.yaml and
          copied into results/published (tests/CI: ../shared/raw_data/published).
        type: [string, "null"]
        default: null
      download:
        description: Download missing published files into results/published (checksums verified).
        type: boolean
        default: true
      download_timeout_s:
        description: Timeout of each download [s].
        type: number
        exclusiveMinimum: 0
        default: 30
      measured_dir:
        description: >-
          Directory of measurement recordings, one sub-directory per experiment (e.g.
          raw_data/measured/fig15/ with bags, Vicon/IMU CSV or NMEA logs and an optional
          preprocess.yaml of bunker.data.preprocess options). Never written by the workflow.
        type: string
        default: raw_data/measured
  measured:
    description: >-
      Measurement recordings declared per experiment (instead of, or in addition to, measured_dir);
      sources are files or ROS 2 bag directories, options a preprocess.yaml path or a mapping.
    type: object
    default: {}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [sources]
      properties:
        sources:
          type: array
          items: {type: string}
          minItems: 1
        options:
          description: >-
            Path of a preprocess YAML, or the options as a mapping (bunker.data.preprocess options, e.g.
            imu_mount_rpy_deg, imu_mount_xyz_m, heading_source, strict_frames; validated by
            bunker.data.preprocess.options_from_dict).
          type: [string, object, "null"]
          default: null
  reduced:
    description: >-
      The reduced mode (rigid-track body model for control design) run beside the full model, and its
      TIC against it (results/metrics/reduced_vs_full.csv). An empty experiment list turns it off.
    type: object
    additionalProperties: false
    default: {}
    properties:
      experiments:
        description: Experiments to run with the reduced model (each must also be in experiments).
        type: array
        items: {type: string}
        default: []
      variant:
        description: Vehicle variant of the reduced runs and of the full runs they are compared with.
        type: string
        default: as_published
      overrides:
        description: Extra section.key=value overrides of the reduced runs (after the global overrides).
        type: array
        items: {type: string}
        default: []
  calibration:
    description: >-
      Calibration of model parameters to measured recordings (bunker.calibrate, docs/calibration.md).
      When every experiment of `experiments` has a measurement (data.measured_dir or measured), the
      workflow fits the parameters `fit` on them (results/calibration/fit/: fitted.yaml,
      calibration.json, figure), re-simulates the model at the fitted values on them and on the
      `held_out` experiments that have a measurement, scores both against their measurements and
      reports TIC before (the defaults) and after beside the paper's (results/calibration/summary.csv).
      Without measurements it does nothing; an empty `experiments` list turns it off.
    type: object
    additionalProperties: false
    default: {}
    properties:
      experiments:
        description: Experiments the parameters are fitted on (jointly); each must be in experiments.
        type: array
        items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
        uniqueItems: true
        default: []
      held_out:
        description: >-
          Experiments not fitted on, re-simulated at the fitted values and scored (the prediction
          check); each must be in experiments and not among the fitted ones.
        type: array
        items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
        uniqueItems: true
        default: []
      fit:
        description: >-
          Parameter paths to fit (the --set syntax, e.g. terrain.soils.sandy_loam.kphi); at least one
          when experiments is not empty.
        type: array
        items: {type: string, pattern: "^[a-z_]+\\..+$"}
        uniqueItems: true
        default: []
      bounds:
        description: >-
          Bounds per fitted path, [low, high] in the parameter's unit; a path without bounds gets
          bunker.calibrate's defaults (the start / 10 .. 10 x the start for scale parameters).
        type: object
        default: {}
        additionalProperties:
          type: array
          items: {type: number}
          minItems: 2
          maxItems: 2
      model:
        description: >-
          Model of the fit: reduced (cheap), full, or reduced-then-full (the reduced optimum refined
          by a few full-model evaluations). The runs before and after the fit use the reduced model
          for reduced and the full model otherwise.
        enum: [reduced, full, reduced-then-full]
        default: reduced
      variant:
        description: Vehicle variant of the fit and of its runs (must be one of variants).
        type: string
        default: as_published
      signals:
        description: >-
          Signals the fit compares and the summary scores (bunker.columns names); null = the paper's
          TIC signals of each experiment that its measurement provides.
        type: [array, "null"]
        items: {type: string}
        default: null
      overrides:
        description: >-
          Extra section.key=value overrides of the fit and of its runs, after the global overrides
          (e.g. tighter reduced.* tolerances for a smoother objective).
        type: array
        items: {type: string, pattern: "^[a-z_]+\\..+=.+$"}
        default: []
      max_evaluations:
        description: >-
          Evaluation limit of the fit (model runs of every fitted experiment, cache hits included).
          A fit that reaches it without converging fails the rule and leaves
          results/calibration/fit/ as it was (the attempt is in results/calibration/fit_attempt/;
          a re-run with a higher limit resumes from its cache).
        type: integer
        minimum: 1
        default: 200
  outputs:
    description: Which optional outputs to make.
    type: object
    additionalProperties: false
    default: {}
    properties:
      rrd:
        description: Rerun recording (.rrd) per experiment with the 3-D scene and the chassis mesh.
        type: boolean
        default: true
      figures:
        description: Paper-style PNG figures (and the sinkage figure for fig18/fig20).
        type: boolean
        default: true
  metrics:
    description: Agreement metrics.
    type: object
    additionalProperties: false
    default: {}
    properties:
      signals:
        description: Signals to score (bunker.columns names); null = those with a TIC in the paper.
        type: [array, "null"]
        items: {type: string}
        default: null
      dt:
        description: Common time base of simulation and measurement [s].
        type: number
        exclusiveMinimum: 0
        default: 0.02
  sweeps:
    description: >-
      Parameter sweeps: each runs one experiment once per row of a table of overrides and summarises
      chosen outputs against the swept parameters.
    type: array
    default: []
    items:
      type: object
      additionalProperties: false
      required: [name, experiment, outputs]
      properties:
        name:
          description: Sweep name (results/sweeps/<name>/).
          type: string
          pattern: "^[A-Za-z0-9_]+$"
        experiment:
          description: Experiment to run.
          type: string
        variant:
          description: Vehicle variant; null = the experiment's.
          type: [string, "null"]
          default: null
        stop_time:
          description: Simulated time of each run [s]; null = the experiment's. At most 3600 s.
          type: [number, "null"]
          exclusiveMinimum: 0
          maximum: 3600
          default: null
        table:
          description: >-
            TSV file, one column per override key (section.key) and one row per run; an optional column
            `id` names the runs (default run000, run001, ...).
          type: string
        rows:
          description: "The table inline, a list of {section.key: value} mappings (instead of `table`)."
          type: array
          items: {type: object, minProperties: 1}
          minItems: 1
        outputs:
          description: >-
            Quantities summarised per run, STAT_COLUMN with STAT one of final, mean, min, max, absmax and
            COLUMN a signals.csv column, e.g. final_yaw, mean_speed.
          type: array
          items: {type: string, pattern: "^(final|mean|min|max|absmax)_[a-z0-9_]+$"}
          minItems: 1
      oneOf:
        - required: [table]
        - required: [rows]
  report:
    description: Options of the Snakemake HTML report (snakemake --report report.html).
    type: object
    additionalProperties: false
    default: {}
    properties:
      title:
        description: Heading of the report's workflow description.
        type: string
        default: "bunker: reproduction of the AgileX Bunker Pro validation experiments"
