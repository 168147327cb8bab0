# Paper-style figures, grouser sinkage (fig18, fig20) and Rerun recordings.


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
    params:
        experiment=lambda wildcards: wildcards.experiment,
    conda:
        "../envs/bunker.yaml"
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
    params:
        experiment=lambda wildcards: wildcards.experiment,
    conda:
        "../envs/bunker.yaml"
    script:
        "../scripts/sinkage.py"


rule rerun_recording:
    input:
        signals="results/{variant}/{experiment}/signals.csv",
        scene="results/{variant}/{experiment}/scene.npz",
        published=PUBLISHED,
        measured=measured_input,
    output:
        rrd="results/{variant}/{experiment}/{experiment}_{variant}.rrd",
    log:
        "logs/{variant}/{experiment}/rerun.log",
    params:
        experiment=lambda wildcards: wildcards.experiment,
        variant=lambda wildcards: wildcards.variant,
        chassis_mesh=lambda wildcards, input: os.path.join(os.path.dirname(input.published), "chassis.stl"),
        overrides=config["overrides"],
    resources:
        mem_mb=4000,
    conda:
        "../envs/bunker.yaml"
    script:
        "../scripts/rerun_recording.py"
