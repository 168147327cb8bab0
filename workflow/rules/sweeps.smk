# Parameter sweeps: one run per row of a table of overrides, a summary of chosen outputs per sweep.


rule sweep_run:
    input:
        params=lambda wildcards: param_files(
            SWEEPS[wildcards.sweep]["experiment"],
            SWEEPS[wildcards.sweep]["variant"],
            OVERRIDES + steps.sweep_overrides(SWEEP_TABLES[wildcards.sweep], wildcards.run),
        ),
        published=PUBLISHED,
    output:
        signals="results/sweeps/{sweep}/{run}/signals.csv",
        run="results/sweeps/{sweep}/{run}/run.json",
    log:
        "logs/sweeps/{sweep}/{run}/simulate.log",
    conda:
        "../envs/bunker.yaml"
    threads: 1
    resources:
        runtime=lambda wildcards: steps.runtime_minutes(
            SWEEPS[wildcards.sweep]["experiment"], SWEEPS[wildcards.sweep]["stop_time"]
        ),
        mem_mb=3000,
    params:
        experiment=lambda wildcards: SWEEPS[wildcards.sweep]["experiment"],
        variant=lambda wildcards: SWEEPS[wildcards.sweep]["variant"],
        data_dir=lambda wildcards, input: os.path.dirname(input.published),
        input_source=config["input"],
        stop_time=lambda wildcards: SWEEPS[wildcards.sweep]["stop_time"],
        overrides=lambda wildcards: OVERRIDES
        + steps.sweep_overrides(SWEEP_TABLES[wildcards.sweep], wildcards.run),
        scene=False,
    script:
        "../scripts/simulate.py"


rule sweep_summary:
    input:
        table=lambda wildcards: (
            [SWEEPS[wildcards.sweep]["table"]] if SWEEPS[wildcards.sweep].get("table") else []
        ),
        signals=lambda wildcards: expand(
            "results/sweeps/{sweep}/{run}/signals.csv",
            sweep=wildcards.sweep,
            run=SWEEP_TABLES[wildcards.sweep].index,
        ),
    output:
        table=report(
            "results/sweeps/{sweep}/summary.csv",
            caption="../report/sweep.rst",
            category="Sweeps",
            labels={"sweep": "{sweep}", "type": "table"},
        ),
        plot=report(
            "results/sweeps/{sweep}/summary.png",
            caption="../report/sweep.rst",
            category="Sweeps",
            labels={"sweep": "{sweep}", "type": "plot"},
        ),
    log:
        "logs/sweeps/{sweep}/summary.log",
    conda:
        "../envs/bunker.yaml"
    params:
        sweep=lambda wildcards: SWEEPS[wildcards.sweep],
    script:
        "../scripts/sweep_summary.py"
