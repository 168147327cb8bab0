# One simulation per experiment x variant (full model) and per reduced experiment (reduced model):
# results/{run_dir}/{experiment}/ with run_dir a vehicle variant (full model) or "reduced".


rule simulate:
    input:
        params=run_params,
        belt=run_belt,
        published=PUBLISHED,
    output:
        signals="results/{run_dir}/{experiment}/signals.csv",
        run="results/{run_dir}/{experiment}/run.json",
        scene="results/{run_dir}/{experiment}/scene.npz",
    log:
        "logs/{run_dir}/{experiment}/simulate.log",
    conda:
        "../envs/bunker.yaml"
    threads: 1
    resources:
        runtime=lambda wildcards: (
            10
            if run_model(wildcards) == "reduced"
            else steps.runtime_minutes(wildcards.experiment, STOP_TIME)
        ),
        mem_mb=lambda wildcards: 2000 if run_model(wildcards) == "reduced" else 3000,
    params:
        experiment=lambda wildcards: wildcards.experiment,
        variant=run_variant,
        model=run_model,
        data_dir=lambda wildcards, input: os.path.dirname(input.published),
        input_source=config["input"],
        stop_time=STOP_TIME,
        overrides=run_overrides,
        scene=True,
    script:
        "../scripts/simulate.py"
