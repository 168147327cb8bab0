"""Snakemake adapter: the calibration's fit -> fitted.yaml, calibration.json, calibration.png
(bunker.steps.calibration.fit_experiments)."""

import os
from contextlib import redirect_stderr, redirect_stdout

from bunker.steps.calibration import fit_experiments


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        fit_experiments(
            list(smk.params.experiments),
            list(smk.input.measured),
            os.path.dirname(smk.output.fitted),
            fit=list(smk.params.fit),
            bounds=dict(smk.params.bounds),
            model=smk.params.model,
            variant=smk.params.variant,
            signals=smk.params.signals,
            overrides=list(smk.params.overrides),
            data_dir=smk.params.data_dir,
            workers=smk.threads,
            max_evaluations=smk.params.max_evaluations,
            log=log,
        )


# The fit's worker processes are spawned: each re-imports this script as __mp_main__, which must not
# start the fit again (without the guard every worker died at its start).
if __name__ == "__main__":
    main(snakemake)  # noqa: F821
