"""Snakemake adapter: TIC of the reduced model against the full model (bunker.steps.compare_reduced)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import compare_reduced


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        runs = list(
            zip(
                smk.params.experiments,
                smk.input.full_signals,
                smk.input.full_runs,
                smk.input.reduced_signals,
                smk.input.reduced_runs,
                strict=True,
            )
        )
        compare_reduced(runs, smk.output.table, smk.output.plot, dt=smk.params.dt)


main(snakemake)  # noqa: F821
