"""Snakemake adapter: verified copies of the published inputs (bunker.steps.provide_published)."""

import os
import sys
from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import provide_published
from bunker.steps.config import input_notice, input_plans


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        info = provide_published(
            os.path.dirname(smk.output.inputs),
            source_dir=smk.params.source_dir,
            download=smk.params.download,
            timeout=smk.params.timeout,
        )
        print(f"published inputs: {info['source']}; notes: {info['notes']}")
    for line in input_notice(input_plans(smk.config, os.path.dirname(smk.output.inputs))):
        print(line, file=sys.stderr)  # on the terminal, not only in the log


main(snakemake)  # noqa: F821
