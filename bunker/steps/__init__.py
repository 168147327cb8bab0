"""The reproduction workflow's steps as one-call functions (``workflow/scripts/*.py`` call these).

Each function reads and writes files only through its arguments, so that it can be used and tested
without Snakemake. The workflow (``Snakefile``, ``workflow/rules/*.smk``) only wires them together:

==============  ==========================================  ==========================================
module          step                                        functions
==============  ==========================================  ==========================================
``config``      parse time                                  :func:`check_config`, :func:`measured_spec`,
                                                            :func:`sweep_table`, :func:`runtime_minutes`,
                                                            :func:`sinkage_experiments`,
                                                            :func:`run_parameter_files`
``inputs``      published inputs, preprocessing             :func:`provide_published`,
                                                            :func:`preprocess_experiment`
``simulate``    one run (full or reduced), the belt path    :func:`simulate_experiment`,
                                                            :func:`reduced_belt_path`
``metrics``     scores, summary, variants, sweeps, reduced  :func:`score_experiment`, :func:`summarise`,
                                                            :func:`compare_variants`,
                                                            :func:`sweep_summary`,
                                                            :func:`compare_reduced`
``visualize``   figures, Rerun recordings                   :func:`visualize_experiment`,
                                                            :func:`record_experiment`
==============  ==========================================  ==========================================

Result layout (relative to the working directory): ``results/published/`` (verified copies of the
published inputs and ``inputs.json``), ``results/measured/<experiment>/measured.csv``,
``results/<variant>/<experiment>/{signals.csv, run.json, scene.npz, scores.csv, figure.png,
sinkage.png, <experiment>_<variant>.rrd}``, ``results/metrics/`` and ``results/sweeps/<name>/``;
the reduced model writes ``results/reduced/{belt_path.npz, <experiment>/signals.csv, run.json}`` and
``results/metrics/reduced_vs_full.{csv,png}``. The figures themselves are drawn by :mod:`bunker.viz`.
"""

from bunker.errors import ConfigError
from bunker.steps.config import (
    MEASURED_OPTIONS_FILE,
    SWEEP_STATS,
    check_config,
    measured_spec,
    run_parameter_files,
    runtime_minutes,
    sinkage_experiments,
    sweep_overrides,
    sweep_table,
)
from bunker.steps.inputs import preprocess_experiment, provide_published
from bunker.steps.metrics import (
    DEFAULT_SIGNALS,
    REDUCED_SIGNALS,
    compare_reduced,
    compare_variants,
    paper_signals,
    score_experiment,
    summarise,
    sweep_summary,
)
from bunker.steps.simulate import reduced_belt_path, run_summary, simulate_experiment
from bunker.steps.visualize import record_experiment, visualize_experiment

__all__ = [
    "DEFAULT_SIGNALS",
    "MEASURED_OPTIONS_FILE",
    "REDUCED_SIGNALS",
    "SWEEP_STATS",
    "ConfigError",
    "check_config",
    "compare_reduced",
    "compare_variants",
    "measured_spec",
    "paper_signals",
    "preprocess_experiment",
    "provide_published",
    "record_experiment",
    "reduced_belt_path",
    "run_parameter_files",
    "run_summary",
    "runtime_minutes",
    "score_experiment",
    "simulate_experiment",
    "sinkage_experiments",
    "summarise",
    "sweep_overrides",
    "sweep_summary",
    "sweep_table",
    "visualize_experiment",
]
