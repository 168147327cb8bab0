# bunker: reproduction of the AgileX Bunker Pro validation experiments (paper Figs 15-21).
#   snakemake --cores 2                      # everything in config/config.yaml
#   snakemake --cores 2 --report report.html # HTML report of the results
#   snakemake --profile profiles/slurm       # on a SLURM cluster (profiles/slurm/README.md)
from snakemake.utils import min_version, validate

from bunker.steps.config import read_config

min_version("9.0")

# Read by bunker first: a syntax error names the file and line, and 2e-3 is a number (YAML 1.2).
CONFIG = read_config(
    None if workflow.config_settings.replace_workflow_config else "config/config.yaml",
    workflow.overwrite_configfiles,
    workflow.config_settings.config,
)


configfile: "config/config.yaml"


config.update(CONFIG)
validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/inputs.smk"
include: "workflow/rules/preprocess.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/metrics.smk"
include: "workflow/rules/visualize.smk"
include: "workflow/rules/sweeps.smk"
include: "workflow/rules/reduced.smk"
include: "workflow/rules/calibrate.smk"
include: "workflow/rules/fidelity.smk"


rule all:
    default_target: True
    input:
        all_targets(),
        CALIBRATION_TARGETS,
        FIDELITY_TARGETS,
