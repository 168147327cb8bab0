"""One experiment's file on its own (no vehicle, terrain or solver): for the report and the workflow."""

from __future__ import annotations

from pathlib import Path

from bunker.spec._reader import SpecError, load_yaml
from bunker.spec.world import ExperimentSpec, build_experiment


def load_experiment(name: str, params_dir: Path | None = None) -> ExperimentSpec:
    """``params/experiments/<name>.yaml`` as an :class:`ExperimentSpec` (with ``params/firmware.yaml``).

    Cheaper than :func:`bunker.spec.load_setup` (which builds the vehicle too) for callers that need
    only the experiment's own settings, e.g. its ``report`` section.

    Raises:
        SpecError: unknown experiment (listing the valid ones) or an invalid file.
    """
    from bunker.spec import default_params_dir, list_experiments

    pdir = Path(params_dir or default_params_dir())
    path = pdir / "experiments" / f"{name}.yaml"
    if not path.is_file():
        raise SpecError(f"unknown experiment {name!r}; valid: {', '.join(list_experiments(pdir))}")
    fw = pdir / "firmware.yaml"
    return build_experiment(load_yaml(path), str(path), load_yaml(fw), str(fw))
