"""Snakemake adapter: the report's fidelity section (bunker.steps.fidelity.fidelity_report)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps.fidelity import fidelity_report


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        runs = [
            (experiment, variant, signals, run)
            for (experiment, variant), signals, run in zip(
                smk.params.runs, smk.input.signals, smk.input.runs, strict=True
            )
        ]
        fidelity_report(
            runs,
            smk.input.benchmarks,
            smk.output.start,
            smk.output.spectra,
            smk.output.peaks,
            smk.output.benchmarks,
            overrides=smk.params.overrides,
        )


main(snakemake)  # noqa: F821
