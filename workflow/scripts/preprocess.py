"""Snakemake adapter: recordings -> measured.csv, preprocess.json (bunker.steps.preprocess_experiment)."""

import os
from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import preprocess_experiment


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        preprocess_experiment(
            list(smk.input.sources), os.path.dirname(smk.output.measured), options=smk.params.options
        )


main(snakemake)  # noqa: F821
