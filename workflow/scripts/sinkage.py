"""Snakemake adapter: the grouser-sinkage figure of one run (bunker.steps.visualize_experiment)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import visualize_experiment


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        visualize_experiment(smk.input.signals, smk.params.experiment, None, sinkage_png=smk.output.figure)


main(snakemake)  # noqa: F821
