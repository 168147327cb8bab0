"""Snakemake adapter: TIC before / after the calibration beside the paper's (bunker.steps.calibration)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps.calibration import calibration_summary


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        calibration_summary(
            list(smk.input.before),
            list(smk.input.after),
            dict(smk.params.roles),
            smk.input.report,
            smk.output.table,
            smk.output.figure,
        )


main(snakemake)  # noqa: F821
