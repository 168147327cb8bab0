"""Write a run's or a rig's outputs as one set (:func:`bunker.atomic.atomic_dir`): nothing already
computed is overwritten by a failed run, and other files in the output directory are kept."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from bunker.atomic import atomic_dir
from bunker.sim.run import Result

RIG_TABLES = {"drawbar": "slips.csv", "sinkage": "elements.csv"}
"""File name of a rig's table (:attr:`bunker.sim.rigs.RigResult.table`), by rig."""

RUN_FILES = ("signals.csv", "run.json", "scene.npz")
"""The files of a run's output set (:func:`write_result`); ``scene.npz`` only with a scene."""


def rig_files(rig: str) -> tuple[str, ...]:
    """The files of a rig's output set (:func:`write_rig_result`)."""
    table = (RIG_TABLES[rig],) if rig in RIG_TABLES else ()
    return ("summary.json", "series.csv", *table, f"{rig}.png")


def write_result(result: Result, out_dir: Path) -> Path:
    """Write ``signals.csv``, ``run.json`` (and ``scene.npz`` when the result has a scene) into ``out_dir``.

    The files replace the old ones as one set once all of them are complete (a failure leaves the old
    set); a ``scene.npz`` of an earlier run is removed when this result has none; other files already
    in ``out_dir`` are kept.
    """
    with atomic_dir(out_dir, owns=RUN_FILES) as tmp:
        result.signals.to_csv(tmp / "signals.csv", index=False, float_format="%.9g")
        (tmp / "run.json").write_text(json.dumps(result.info, indent=2, sort_keys=True) + "\n")
        if result.scene is not None:
            import numpy as np

            flat = {
                "t": result.scene["t"],
                "chassis_pos": result.scene["chassis_pos"],
                "chassis_quat_xyzw": result.scene["chassis_quat_xyzw"],
            }
            for key in ("elements_pos", "elements_quat_xyzw", "rollers_pos", "rollers_quat_xyzw"):
                for side, arr in result.scene[key].items():
                    flat[f"{key}__{side}"] = arr
            np.savez_compressed(tmp / "scene.npz", **flat)
    return Path(out_dir)


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _finite_or_none(o):
    """Replace non-finite floats by None (strict JSON)."""
    if isinstance(o, dict):
        return {k: _finite_or_none(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_finite_or_none(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def write_rig_result(result, out_dir: Path, plot: Callable[[object, Path], None]) -> Path:
    """Write a rig's ``summary.json``, ``series.csv``, its table and its figure ``<rig>.png`` as one set.

    Args:
        result: a :class:`bunker.sim.rigs.RigResult`.
        out_dir: the output directory; other files in it are kept (the rig's own files of an earlier
            run that this one does not write are removed).
        plot: draws the figure, called as ``plot(result, path)`` (:data:`bunker.viz.rig_plots.PLOTS`).

    ``summary.json`` is strict JSON: non-finite numbers are written as null.
    """
    import numpy as np

    with atomic_dir(out_dir, owns=rig_files(result.rig)) as tmp:
        from bunker.version import provenance

        summary = {**result.summary, "info": result.info, "bunker": provenance()}
        plain = json.loads(json.dumps(summary, default=_json_default))
        text = json.dumps(_finite_or_none(plain), indent=2, allow_nan=False)
        (tmp / "summary.json").write_text(text + "\n")
        result.series.to_csv(tmp / "series.csv", index=False, float_format="%.9g")
        if result.table is not None:
            result.table.replace([np.inf, -np.inf], np.nan).to_csv(
                tmp / RIG_TABLES[result.rig], index=False, float_format="%.9g"
            )
        plot(result, tmp / f"{result.rig}.png")
    return Path(out_dir)
