"""Snakemake adapter: TIC / RMSE / bias of one run (bunker.steps.score_experiment)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import score_experiment


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        score_experiment(
            smk.input.signals,
            smk.output.scores,
            smk.params.experiment,
            smk.params.variant,
            measured_csv=smk.input.measured or None,
            signals=smk.params.signals,
            dt=smk.params.dt,
        )


main(snakemake)  # noqa: F821
