"""Snakemake adapter: one calibration run, at the defaults or fitted (bunker.steps.calibration)."""

import os
from contextlib import redirect_stderr, redirect_stdout

from bunker.steps.calibration import simulate_calibrated


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        simulate_calibrated(
            smk.params.experiment,
            os.path.dirname(smk.output.signals),
            smk.input.measured,
            model=smk.params.model,
            variant=smk.params.variant,
            overrides=list(smk.params.overrides),
            fitted_yaml=smk.input.get("fitted") or None,
            data_dir=smk.params.data_dir,
            input_source=smk.params.input_source,
            belt_file=smk.input.get("belt") or None,
            log=log,
        )


main(snakemake)  # noqa: F821
