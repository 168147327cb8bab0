# Parse-time checks, names and target lists; all logic lives in bunker.steps.
import sys

from bunker import steps
from bunker.spec import find_param_file, load_reduced
from bunker.steps.config import config_overrides, input_notice, input_plans

steps.check_config(config)

# Which experiments run on commanded inputs, and why: on the terminal and at the top of the report.
INPUT_NOTICE = input_notice(input_plans(config))
for line in INPUT_NOTICE:
    print(line, file=sys.stderr)
config["report"]["input_notice"] = INPUT_NOTICE  # derived here, not a setting (the schema rejects it)


onsuccess:
    for line in input_notice(input_plans(config)):  # again at the end, as the runs were
        print(line, file=sys.stderr)


EXPERIMENTS = config["experiments"]
VARIANTS = config["variants"]
REFERENCE = config["reference_variant"] or VARIANTS[0]
STOP_TIME = config["stop_time"]
MEASURED = {e: steps.measured_spec(config, e) for e in EXPERIMENTS}
SWEEPS = {s["name"]: s for s in config["sweeps"]}
SWEEP_TABLES = {name: steps.sweep_table(s) for name, s in SWEEPS.items()}
SINKAGE_EXPERIMENTS = steps.sinkage_experiments(EXPERIMENTS)
PUBLISHED = "results/published/inputs.json"
REDUCED = config["reduced"]
REDUCED_EXPERIMENTS = list(REDUCED["experiments"])
REDUCED_VARIANT = REDUCED["variant"]
OVERRIDES = config_overrides(config)  # @<file> for each override_files entry, then overrides
OVERRIDE_FILES = list(config["override_files"])
REDUCED_OVERRIDES = OVERRIDES + list(REDUCED["overrides"])
REDUCED_PARAMS = str(find_param_file("reduced/default.yaml").path)
SETTLE_EXPERIMENT = load_reduced().settle_experiment
REDUCED_DIR = "reduced"  # results/reduced/{experiment}: the reduced model's runs


wildcard_constraints:
    experiment="|".join(EXPERIMENTS),
    variant="|".join(VARIANTS),
    run_dir="|".join([*VARIANTS, REDUCED_DIR]),
    sweep="|".join(SWEEPS) or "no_sweep",
    run="[A-Za-z0-9_.-]+",


def param_files(experiment, variant, overrides=None):
    """Every params/ file the run reads after its overrides (default: the config's), and the override
    files (its inputs: editing one reruns it)."""
    return steps.run_parameter_files(experiment, variant, OVERRIDES if overrides is None else overrides)


def run_model(wildcards):
    """The model of results/{run_dir}/...: reduced in results/reduced, else the full one."""
    return "reduced" if wildcards.run_dir == REDUCED_DIR else "full"


def run_variant(wildcards):
    """The vehicle variant of results/{run_dir}/...: the directory's, or the reduced runs' variant."""
    return REDUCED_VARIANT if wildcards.run_dir == REDUCED_DIR else wildcards.run_dir


def run_overrides(wildcards):
    """The overrides of results/{run_dir}/...: the config's (files, then strings), plus the reduced mode's
    for reduced runs."""
    return REDUCED_OVERRIDES if wildcards.run_dir == REDUCED_DIR else OVERRIDES


def run_params(wildcards):
    """Every params/ file a run reads (the reduced settings too for a reduced run)."""
    files = param_files(wildcards.experiment, run_variant(wildcards), run_overrides(wildcards))
    return files + [REDUCED_PARAMS] if run_model(wildcards) == "reduced" else files


def run_belt(wildcards):
    """The reduced model's belt path for a reduced run, else nothing."""
    return "results/reduced/belt_path.npz" if run_model(wildcards) == "reduced" else []


def measured_input(wildcards):
    """The experiment's measured.csv, or nothing when it has no measurement."""
    if MEASURED[wildcards.experiment] is None:
        return []
    return f"results/measured/{wildcards.experiment}/measured.csv"


def measured_sources(wildcards):
    spec = MEASURED.get(wildcards.experiment)
    if spec is None:
        raise ValueError(f"experiment {wildcards.experiment} has no measurement recordings")
    return spec["sources"]


def measured_options_file(wildcards):
    """The preprocess YAML of an experiment's recordings (an input: editing it reruns), if it is a file."""
    options = MEASURED[wildcards.experiment]["options"]
    return [options] if isinstance(options, str) else []


def run_targets(name):
    return expand(f"results/{{variant}}/{{experiment}}/{name}", variant=VARIANTS, experiment=EXPERIMENTS)


def all_targets():
    targets = run_targets("signals.csv") + run_targets("run.json") + run_targets("scores.csv")
    targets += ["results/metrics/summary.csv", "results/metrics/summary.png", "results/metrics/runs.csv"]
    if len(VARIANTS) > 1:
        targets += ["results/metrics/variant_tic.csv", "results/metrics/variant_tic.png"]
    if config["outputs"]["figures"]:
        targets += run_targets("figure.png")
        targets += expand(
            "results/{variant}/{experiment}/sinkage.png", variant=VARIANTS, experiment=SINKAGE_EXPERIMENTS
        )
    if config["outputs"]["rrd"]:
        targets += expand(
            "results/{variant}/{experiment}/{experiment}_{variant}.rrd",
            variant=VARIANTS,
            experiment=EXPERIMENTS,
        )
    targets += expand("results/sweeps/{sweep}/summary.{ext}", sweep=SWEEPS, ext=("csv", "png"))
    if REDUCED_EXPERIMENTS:
        targets += ["results/metrics/reduced_vs_full.csv", "results/metrics/reduced_vs_full.png"]
        if config["outputs"]["rrd"]:
            targets += expand(
                "results/reduced/{experiment}/{experiment}_reduced.rrd", experiment=REDUCED_EXPERIMENTS
            )
    return targets
