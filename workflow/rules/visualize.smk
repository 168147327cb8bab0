# Paper-style figures, grouser sinkage (experiments with report.sinkage_plot) and Rerun recordings.


rule figure:
    input:
        signals="results/{variant}/{experiment}/signals.csv",
        scores="results/{variant}/{experiment}/scores.csv",
        measured=measured_input,
    output:
        figure=report(
            "results/{variant}/{experiment}/figure.png",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{variant}",
            labels={"experiment": "{experiment}", "variant": "{variant}", "figure": "paper figure"},
        ),
    log:
        "logs/{variant}/{experiment}/figure.log",
    conda:
        "../envs/bunker.yaml"
    params:
        experiment=lambda wildcards: wildcards.experiment,
    script:
        "../scripts/figure.py"


rule sinkage:
    input:
        signals="results/{variant}/{experiment}/signals.csv",
    output:
        figure=report(
            "results/{variant}/{experiment}/sinkage.png",
            caption="../report/sinkage.rst",
            category="Figures",
            subcategory="{variant}",
            labels={"experiment": "{experiment}", "variant": "{variant}", "figure": "grouser sinkage"},
        ),
    log:
        "logs/{variant}/{experiment}/sinkage.log",
    conda:
        "../envs/bunker.yaml"
    params:
        experiment=lambda wildcards: wildcards.experiment,
    script:
        "../scripts/sinkage.py"


rule rerun_recording:
    input:
        signals="results/{run_dir}/{experiment}/signals.csv",
        scene="results/{run_dir}/{experiment}/scene.npz",
        published=PUBLISHED,
        measured=measured_input,
    output:
        rrd="results/{run_dir}/{experiment}/{experiment}_{run_dir}.rrd",
    log:
        "logs/{run_dir}/{experiment}/rerun.log",
    conda:
        "../envs/bunker.yaml"
    resources:
        mem_mb=4000,
    params:
        experiment=lambda wildcards: wildcards.experiment,
        variant=run_variant,
        chassis_mesh=lambda wildcards, input: os.path.join(os.path.dirname(input.published), "chassis.stl"),
        overrides=run_overrides,
        model=run_model,
    script:
        "../scripts/rerun_recording.py"
