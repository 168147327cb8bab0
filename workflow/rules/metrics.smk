# TIC / RMSE / bias per run, the summary beside the paper's TIC, TIC between variants.


rule score:
    input:
        signals="results/{variant}/{experiment}/signals.csv",
        measured=measured_input,
    output:
        scores="results/{variant}/{experiment}/scores.csv",
    log:
        "logs/{variant}/{experiment}/scores.log",
    conda:
        "../envs/bunker.yaml"
    params:
        experiment=lambda wildcards: wildcards.experiment,
        variant=lambda wildcards: wildcards.variant,
        signals=config["metrics"]["signals"],
        dt=config["metrics"]["dt"],
    script:
        "../scripts/score.py"


rule summary:
    input:
        scores=run_targets("scores.csv"),
        runs=run_targets("run.json"),
    output:
        scores=report("results/metrics/scores.csv", caption="../report/scores.rst", category="Metrics"),
        summary=report("results/metrics/summary.csv", caption="../report/summary.rst", category="Metrics"),
        runs=report("results/metrics/runs.csv", caption="../report/runs.rst", category="Metrics"),
        table=report("results/metrics/summary.png", caption="../report/summary_table.rst", category="Metrics"),
    log:
        "logs/metrics/summary.log",
    conda:
        "../envs/bunker.yaml"
    params:
        measured={e: MEASURED[e] is not None for e in EXPERIMENTS},
    script:
        "../scripts/summarise.py"


rule variant_tic:
    input:
        signals=run_targets("signals.csv"),
    output:
        table=report(
            "results/metrics/variant_tic.csv", caption="../report/variant_tic.rst", category="Metrics"
        ),
        plot=report(
            "results/metrics/variant_tic.png", caption="../report/variant_tic.rst", category="Metrics"
        ),
    log:
        "logs/metrics/variant_tic.log",
    conda:
        "../envs/bunker.yaml"
    params:
        runs=[(e, v) for v in VARIANTS for e in EXPERIMENTS],
        reference=REFERENCE,
        signals=config["metrics"]["signals"],
        dt=config["metrics"]["dt"],
    script:
        "../scripts/compare_variants.py"
