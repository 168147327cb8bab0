# Measurement recordings (when an experiment has them) -> results/measured/{experiment}/measured.csv.


rule preprocess:
    input:
        sources=measured_sources,
        options=measured_options_file,
    output:
        measured="results/measured/{experiment}/measured.csv",
        summary="results/measured/{experiment}/preprocess.json",
    log:
        "logs/measured/{experiment}/preprocess.log",
    conda:
        "../envs/bunker.yaml"
    params:
        options=lambda wildcards: MEASURED[wildcards.experiment]["options"],
    script:
        "../scripts/preprocess.py"
