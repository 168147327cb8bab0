# How far to trust the signals (issue 14): the settled start and the spectra of the pipeline's own
# full-model runs, and the benchmark tables (benchmarks/fidelity.json, measured by the benchmark scripts).

FIDELITY_BENCHMARKS = os.path.join(workflow.basedir, "benchmarks", "fidelity.json")  # beside the Snakefile

FIDELITY_TARGETS = [
    "results/metrics/fidelity_start.csv",
    "results/metrics/fidelity_spectra.png",
    "results/metrics/fidelity_spectra.csv",
    "results/metrics/fidelity_benchmarks.png",
]


rule fidelity:
    input:
        signals=run_targets("signals.csv"),
        runs=run_targets("run.json"),
        benchmarks=FIDELITY_BENCHMARKS,
    output:
        start=report(
            "results/metrics/fidelity_start.csv",
            caption="../report/fidelity_start.rst",
            category="Fidelity",
        ),
        spectra=report(
            "results/metrics/fidelity_spectra.png",
            caption="../report/fidelity_spectra.rst",
            category="Fidelity",
        ),
        peaks=report(
            "results/metrics/fidelity_spectra.csv",
            caption="../report/fidelity_spectra.rst",
            category="Fidelity",
        ),
        benchmarks=report(
            "results/metrics/fidelity_benchmarks.png",
            caption="../report/fidelity_benchmarks.rst",
            category="Fidelity",
        ),
    log:
        "logs/metrics/fidelity.log",
    conda:
        "../envs/bunker.yaml"
    params:
        runs=[(e, v) for v in VARIANTS for e in EXPERIMENTS],
        overrides=OVERRIDES,
    script:
        "../scripts/fidelity.py"
