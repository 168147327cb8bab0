"""Snakemake adapter: the reduced model's belt path (bunker.steps.reduced_belt_path)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import reduced_belt_path


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        reduced_belt_path(smk.params.variant, smk.output.belt, list(smk.params.overrides))


main(snakemake)  # noqa: F821
