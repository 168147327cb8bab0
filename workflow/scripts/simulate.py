"""Snakemake adapter: one run of either model -> signals.csv, run.json, scene.npz (bunker.steps)."""

import os
from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import simulate_experiment


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        belt = smk.input.get("belt")
        simulate_experiment(
            smk.params.experiment,
            smk.params.variant,
            os.path.dirname(smk.output.signals),
            model=smk.params.get("model", "full"),
            data_dir=smk.params.data_dir,
            input_source=smk.params.input_source,
            stop_time=smk.params.stop_time,
            overrides=list(smk.params.overrides),
            scene=smk.params.scene,
            belt_file=belt if isinstance(belt, str) and belt else None,
            log=log,
        )


main(snakemake)  # noqa: F821
