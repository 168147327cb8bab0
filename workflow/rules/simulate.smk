# One simulation per experiment x variant.


rule simulate:
    input:
        params=lambda wildcards: param_files(wildcards.experiment, wildcards.variant),
        published=PUBLISHED,
    output:
        signals="results/{variant}/{experiment}/signals.csv",
        run="results/{variant}/{experiment}/run.json",
        scene="results/{variant}/{experiment}/scene.npz",
    log:
        "logs/{variant}/{experiment}/simulate.log",
    params:
        experiment=lambda wildcards: wildcards.experiment,
        variant=lambda wildcards: wildcards.variant,
        data_dir=lambda wildcards, input: os.path.dirname(input.published),
        input_source=config["input"],
        stop_time=STOP_TIME,
        overrides=config["overrides"],
        scene=True,
    threads: 1
    resources:
        runtime=lambda wildcards: pipeline.runtime_minutes(wildcards.experiment, STOP_TIME),
        mem_mb=3000,
    conda:
        "../envs/bunker.yaml"
    script:
        "../scripts/simulate.py"
