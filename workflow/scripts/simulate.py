"""Snakemake adapter: one run -> signals.csv, run.json, scene.npz (bunker.pipeline.simulate_experiment)."""

import os
from contextlib import redirect_stderr, redirect_stdout

from bunker.pipeline import simulate_experiment


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        simulate_experiment(
            smk.params.experiment,
            smk.params.variant,
            os.path.dirname(smk.output.signals),
            data_dir=smk.params.data_dir,
            input_source=smk.params.input_source,
            stop_time=smk.params.stop_time,
            overrides=list(smk.params.overrides),
            scene=smk.params.scene,
            log=log,
        )


main(snakemake)  # noqa: F821
