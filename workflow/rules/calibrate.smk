# Calibration (config calibration:, bunker.steps.calibration): when the experiments to fit have
# measurements, fit the parameters on them, run them and the held-out experiments at the defaults and
# with fitted.yaml, score both, and put TIC before / after beside the paper's. Nothing without them.
import sys

from bunker.steps.calibration import (
    CALIBRATION_DIR,
    STAGES,
    calibration_plan,
    calibration_run_inputs,
    calibration_targets,
)
from bunker.steps.calibration import run_model as calibration_run_model

CALIBRATION = config["calibration"]
CALIBRATION_PLAN = calibration_plan(config, MEASURED)
for line in CALIBRATION_PLAN.notes:
    print(line, file=sys.stderr)
CALIBRATION_OVERRIDES = OVERRIDES + list(CALIBRATION["overrides"])  # override files, overrides, the block's
CALIBRATION_RUN_MODEL = calibration_run_model(CALIBRATION["model"])
CALIBRATION_TARGETS = calibration_targets(CALIBRATION_PLAN)


rule calibrate:
    input:
        measured=[f"results/measured/{e}/measured.csv" for e in CALIBRATION_PLAN.fitted],
        params=lambda wildcards: sorted(
            {p for e in CALIBRATION_PLAN.fitted for p in param_files(e, CALIBRATION["variant"])}
        ),
        published=PUBLISHED,
        belt="results/reduced/belt_path.npz" if CALIBRATION["model"] != "full" else [],
    output:  # update(): kept while the fit runs, restored if it fails (bunker keeps them too)
        fitted=update(f"{CALIBRATION_DIR}/fit/fitted.yaml"),
        report=update(f"{CALIBRATION_DIR}/fit/calibration.json"),
        figure=update(
            report(
                f"{CALIBRATION_DIR}/fit/calibration.png",
                caption="../report/calibration.rst",
                category="Calibration",
                labels={"output": "fit"},
            )
        ),
    log:
        "logs/calibration/fit.log",
    conda:
        "../envs/bunker.yaml"
    threads: os.cpu_count() or 1  # Snakemake scales a rule's threads down to --cores
    params:
        experiments=list(CALIBRATION_PLAN.fitted),
        fit=list(CALIBRATION["fit"]),
        bounds=dict(CALIBRATION["bounds"]),
        model=CALIBRATION["model"],
        variant=CALIBRATION["variant"],
        signals=CALIBRATION["signals"],
        overrides=CALIBRATION_OVERRIDES,
        max_evaluations=CALIBRATION["max_evaluations"],
        data_dir=lambda wildcards, input: os.path.dirname(input.published),
    script:
        "../scripts/calibrate.py"


rule calibration_run:
    input:
        unpack(
            lambda wildcards: calibration_run_inputs(
                wildcards.stage,
                wildcards.experiment,
                param_files(wildcards.experiment, CALIBRATION["variant"]),
                PUBLISHED,
                CALIBRATION_RUN_MODEL,
                REDUCED_PARAMS,
            )
        ),
    output:
        signals=f"{CALIBRATION_DIR}/{{stage}}/{{experiment}}/signals.csv",
        run=f"{CALIBRATION_DIR}/{{stage}}/{{experiment}}/run.json",
    log:
        "logs/calibration/{stage}/{experiment}/simulate.log",
    wildcard_constraints:
        stage="|".join(STAGES),
        experiment="|".join(CALIBRATION_PLAN.experiments) or "no_calibration",
    conda:
        "../envs/bunker.yaml"
    threads: 1
    resources:
        runtime=lambda wildcards: (
            10
            if CALIBRATION_RUN_MODEL == "reduced"
            else steps.runtime_minutes(wildcards.experiment, STOP_TIME)
        ),
        mem_mb=3000,
    params:
        experiment=lambda wildcards: wildcards.experiment,
        model=CALIBRATION_RUN_MODEL,
        variant=CALIBRATION["variant"],
        overrides=CALIBRATION_OVERRIDES,
        data_dir=lambda wildcards, input: os.path.dirname(input.published),
        input_source=config["input"],
    script:
        "../scripts/calibrate_run.py"


rule calibration_score:
    input:
        signals=f"{CALIBRATION_DIR}/{{stage}}/{{experiment}}/signals.csv",
        measured="results/measured/{experiment}/measured.csv",
    output:
        scores=f"{CALIBRATION_DIR}/{{stage}}/{{experiment}}/scores.csv",
    log:
        "logs/calibration/{stage}/{experiment}/scores.log",
    wildcard_constraints:
        stage="|".join(STAGES),
        experiment="|".join(CALIBRATION_PLAN.experiments) or "no_calibration",
    conda:
        "../envs/bunker.yaml"
    params:
        experiment=lambda wildcards: wildcards.experiment,
        variant=lambda wildcards: wildcards.stage,
        signals=CALIBRATION["signals"] or config["metrics"]["signals"],
        dt=config["metrics"]["dt"],
    script:
        "../scripts/score.py"


rule calibration_summary:
    input:
        before=expand(
            f"{CALIBRATION_DIR}/default/{{experiment}}/scores.csv", experiment=CALIBRATION_PLAN.experiments
        ),
        after=expand(
            f"{CALIBRATION_DIR}/fitted/{{experiment}}/scores.csv", experiment=CALIBRATION_PLAN.experiments
        ),
        report=f"{CALIBRATION_DIR}/fit/calibration.json",
    output:
        table=report(
            f"{CALIBRATION_DIR}/summary.csv",
            caption="../report/calibration.rst",
            category="Calibration",
            labels={"output": "TIC table"},
        ),
        figure=report(
            f"{CALIBRATION_DIR}/summary.png",
            caption="../report/calibration.rst",
            category="Calibration",
            labels={"output": "TIC figure"},
        ),
    log:
        "logs/calibration/summary.log",
    conda:
        "../envs/bunker.yaml"
    params:
        roles={e: CALIBRATION_PLAN.role(e) for e in CALIBRATION_PLAN.experiments},
    script:
        "../scripts/calibrate_summary.py"
