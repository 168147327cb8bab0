"""Snakemake adapter: outputs of a sweep's runs against its parameters (bunker.steps.sweep_summary)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import sweep_summary


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        sweep_summary(smk.params.sweep, list(smk.input.signals), smk.output.table, smk.output.plot)


main(snakemake)  # noqa: F821
