"""Snakemake adapter: summary beside the paper's TIC, scores and runs tables (bunker.steps.summarise)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import summarise


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        summarise(
            list(smk.input.scores),
            list(smk.input.runs),
            smk.output.scores,
            smk.output.summary,
            smk.output.runs,
            smk.output.table,
            measured=smk.params.measured,
        )


main(snakemake)  # noqa: F821
