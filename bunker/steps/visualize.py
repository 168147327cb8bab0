"""Visualisation steps of the workflow: the paper-style figures and the Rerun recording of a run."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from bunker.errors import ArgumentError
from bunker.steps.metrics import output_set, read_table

__all__ = ["record_experiment", "visualize_experiment"]


def _tic_by_signal(scores_csv: str | Path | None) -> dict[str, float] | None:
    if scores_csv is None:
        return None
    s = pd.read_csv(scores_csv)
    ok = s[s["status"] == "ok"]
    return {str(r.signal): float(r.tic) for r in ok.itertuples()} or None


def visualize_experiment(
    signals_csv: str | Path,
    experiment: str,
    out_png: str | Path | None,
    measured_csv: str | Path | None = None,
    scores_csv: str | Path | None = None,
    sinkage_png: str | Path | None = None,
) -> list[Path]:
    """The paper-style figure of a run and/or its grouser-sinkage figure (paper Fig 19).

    Args:
        signals_csv: the run's ``signals.csv``; measured_csv: its ``measured.csv`` or None.
        experiment: experiment name (its ``report`` section picks the layout).
        out_png: the main figure, or None; sinkage_png: the sinkage figure (for the experiments with
            ``report.sinkage_plot``), or None.
        scores_csv: ``scores.csv``; the TIC of scored signals is shown in the panel titles.

    Returns:
        The written paths (both figures are committed together, :func:`bunker.steps.metrics.output_set`).
    """
    from bunker.viz.figures import plot_experiment, plot_sinkage

    sig = pd.read_csv(signals_csv)
    meas = read_table(measured_csv)
    with output_set(out_png, sinkage_png) as (t_main, t_sink):
        if t_main is not None:
            plot_experiment(sig, meas, experiment, t_main, tic=_tic_by_signal(scores_csv))
        if t_sink is not None:
            plot_sinkage(sig, experiment, t_sink, measured=meas)
    return [Path(p) for p in (out_png, sinkage_png) if p is not None]


def record_experiment(
    signals_csv: str | Path,
    scene_npz: str | Path | None,
    experiment: str,
    variant: str | None,
    out_rrd: str | Path,
    measured_csv: str | Path | None = None,
    chassis_mesh: str | Path | None = None,
    overrides: Sequence[str] = (),
    model: str = "full",
) -> Path:
    """The Rerun recording of a run: 3-D scene (with the chassis mesh when available) and signals.

    Args:
        signals_csv, scene_npz: the run's ``signals.csv`` and ``scene.npz`` (None: signals only).
        experiment, variant, overrides: as simulated (the vehicle and terrain geometry are reloaded).
        out_rrd: output ``.rrd``; its recording is named ``<experiment>_<variant>`` (``..._reduced``
            and its own recording id for ``model="reduced"``).
        measured_csv: ``measured.csv`` or None.
        chassis_mesh: the authors' ``chassis.stl``; None or a missing file draws a box.
    """
    from bunker.sim.run import MODELS
    from bunker.spec import load_setup
    from bunker.viz.from_result import load_scene_npz, scene_trajectory
    from bunker.viz.rerun_log import write_rrd

    setup = load_setup(experiment, variant, list(overrides))
    mesh = Path(chassis_mesh) if chassis_mesh is not None and Path(chassis_mesh).is_file() else None
    scene = None
    if scene_npz is not None:
        scene = scene_trajectory(load_scene_npz(scene_npz), setup.vehicle, setup.terrain, mesh)
    name = f"{experiment}_{setup.vehicle.variant}"
    rid = None
    if model == "reduced":
        from bunker.viz.rerun_log import recording_id_for

        name += "_reduced"
        rid = recording_id_for(f"{experiment}_reduced")
    elif model != "full":
        raise ArgumentError(f"record_experiment: model {model!r} unknown; valid: {', '.join(MODELS)}")
    signals = pd.read_csv(signals_csv)
    measured = read_table(measured_csv)
    return write_rrd(out_rrd, name, signals, scene, measured, recording_id=rid, layout=setup.experiment)
