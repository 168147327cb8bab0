# The authors' published files (sprocket speeds, chassis mesh), verified copies in results/published.


rule published_inputs:
    output:
        inputs=report(
            PUBLISHED,
            caption="../report/inputs.rst",
            category="Inputs",
            labels={"table": "published inputs"},
        ),
    log:
        "logs/published/inputs.log",
    localrule: True
    conda:
        "../envs/bunker.yaml"
    params:
        source_dir=config["data"]["published_dir"],
        download=config["data"]["download"],
        timeout=config["data"]["download_timeout_s"],
    script:
        "../scripts/provide_published.py"
