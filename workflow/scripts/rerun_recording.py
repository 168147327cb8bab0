"""Snakemake adapter: the Rerun recording (.rrd) of one run (bunker.steps.record_experiment)."""

from contextlib import redirect_stderr, redirect_stdout

from bunker.steps import record_experiment


def main(smk) -> None:
    with open(smk.log[0], "w") as log, redirect_stdout(log), redirect_stderr(log):
        record_experiment(
            smk.input.signals,
            smk.input.scene,
            smk.params.experiment,
            smk.params.variant,
            smk.output.rrd,
            measured_csv=smk.input.measured or None,
            chassis_mesh=smk.params.chassis_mesh,
            overrides=list(smk.params.overrides),
            model=smk.params.get("model", "full"),
        )


main(snakemake)  # noqa: F821
