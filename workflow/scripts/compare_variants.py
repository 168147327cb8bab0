"""Snakemake adapter: TIC between vehicle variants (bunker.steps.compare_variants)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import compare_variants


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        runs = [(e, v, path) for (e, v), path in zip(smk.params.runs, smk.input.signals, strict=True)]
        compare_variants(
            runs,
            smk.params.reference,
            smk.output.table,
            smk.output.plot,
            signals=smk.params.signals,
            dt=smk.params.dt,
        )


main(snakemake)  # noqa: F821
