# Reduced mode (rigid-track body model, bunker.reduced) beside the full model: the belt path and the TIC
# against the full model (its runs are rule simulate's results/reduced/{experiment}, its recordings rule
# rerun_recording's).


rule reduced_belt_path:
    input:
        params=lambda wildcards: param_files(SETTLE_EXPERIMENT, REDUCED_VARIANT, REDUCED_OVERRIDES)
        + [REDUCED_PARAMS],
    output:
        belt="results/reduced/belt_path.npz",
    log:
        "logs/reduced/belt_path.log",
    conda:
        "../envs/bunker.yaml"
    threads: 1
    resources:
        runtime=10,
        mem_mb=3000,
    params:
        variant=REDUCED_VARIANT,
        overrides=REDUCED_OVERRIDES,
    script:
        "../scripts/reduced_belt_path.py"


rule reduced_vs_full:
    input:
        full_signals=expand(
            "results/{variant}/{experiment}/signals.csv",
            variant=REDUCED_VARIANT,
            experiment=REDUCED_EXPERIMENTS,
        ),
        full_runs=expand(
            "results/{variant}/{experiment}/run.json",
            variant=REDUCED_VARIANT,
            experiment=REDUCED_EXPERIMENTS,
        ),
        reduced_signals=expand("results/reduced/{experiment}/signals.csv", experiment=REDUCED_EXPERIMENTS),
        reduced_runs=expand("results/reduced/{experiment}/run.json", experiment=REDUCED_EXPERIMENTS),
    output:
        table=report(
            "results/metrics/reduced_vs_full.csv",
            caption="../report/reduced_vs_full.rst",
            category="Metrics",
        ),
        plot=report(
            "results/metrics/reduced_vs_full.png",
            caption="../report/reduced_vs_full.rst",
            category="Metrics",
        ),
    log:
        "logs/metrics/reduced_vs_full.log",
    conda:
        "../envs/bunker.yaml"
    params:
        experiments=REDUCED_EXPERIMENTS,
        dt=config["metrics"]["dt"],
    script:
        "../scripts/compare_reduced.py"
