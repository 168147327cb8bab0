"""The output set of a fit and its checkpoint.

``<out>/`` (written as a whole at the end, :func:`bunker.atomic.atomic_dir`; files of other tools in
it are kept):

- ``fitted.yaml``: the fitted values as an override file (``path: value``), which
  ``bunker simulate --set-file`` and the pipeline's override files take as it is;
- ``calibration.json``: settings, parameters (start, bounds, scale), optimum, status, per-signal TIC
  before and after, standard errors, correlation matrix, warnings, the comparison of the two models
  (``reduced-then-full``) and the history of every evaluation;
- ``calibration.png``: objective history, measured and simulated signals before and after, the
  correlation matrix (:mod:`bunker.calibrate.figure`);
- ``cache.json``: every evaluation's simulated signals on the measurement grid
  (:class:`bunker.calibrate.evaluate.Cache`), read by a re-run of the same fit into ``<out>``.

While a fit runs, its history and cache are kept in ``<out>.partial.json`` beside the output directory
(rewritten at most every :data:`CHECKPOINT_INTERVAL` seconds): a fit that fails or is interrupted
leaves ``<out>`` as it was and that file, with the error; a re-run of the same fit resumes from its
cache. A fit that succeeds removes it.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bunker.calibrate.evaluate import Cache, Evaluation
from bunker.calibrate.parameters import FitParameter

if TYPE_CHECKING:
    from bunker.calibrate.api import CalibrationResult
    from bunker.calibrate.fit import Objective

__all__ = [
    "FORMAT",
    "OUT_FILES",
    "Checkpoint",
    "fitted_header",
    "history_row",
    "partial_path",
    "write_outputs",
]

FORMAT = "bunker-calibration/1"
"""``format`` of calibration.json."""

OUT_FILES = ("fitted.yaml", "calibration.json", "calibration.png", "cache.json")
"""The files a fit owns in its output directory."""

CHECKPOINT_INTERVAL = 30.0
"""Seconds between rewrites of ``<out>.partial.json``."""


def partial_path(out_dir: Path) -> Path:
    """``<out>.partial.json``: the running fit's history and cache, beside the output directory."""
    out_dir = Path(out_dir)
    return out_dir.with_name(out_dir.name + ".partial.json")


def _num(v: Any) -> Any:
    """A JSON-ready number (None for NaN/inf)."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def history_row(
    i: int, ev: Evaluation, phase: str, params: Sequence[FitParameter], objective: Objective, elapsed: float
) -> dict:
    """One evaluation of the history (JSON-ready)."""
    tics = objective.tics(ev)
    merit = float(sum(v * v for v in tics.values()))
    return {
        "i": i,
        "model": ev.model,
        "phase": phase,
        "x": {p.path: float(v) for p, v in zip(params, ev.x, strict=True)},
        "status": "ok" if ev.ok else "failed",
        "reason": ev.reason,
        "merit": merit if ev.ok else None,
        "rms_tic": math.sqrt(merit / max(1, len(tics))) if ev.ok else None,
        "tic": {f"{e}:{c}": _num(v) for (e, c), v in tics.items()} if ev.ok else {},
        "cached": ev.cached,
        "wall_time_s": ev.wall_time,
        "note": ev.note,
        "level": ev.level,
        "elapsed_s": elapsed,
    }


class Checkpoint:
    """Writes ``<out>.partial.json`` (history, cache, settings; the error of a failed fit)."""

    def __init__(self, path: Path | None, history: list[dict], cache: Cache, settings: dict):
        self.path = path
        self.history = history
        self.cache = cache
        self.settings = settings
        self._last = time.monotonic()

    def maybe_write(self) -> None:
        """Rewrite the file when :data:`CHECKPOINT_INTERVAL` has passed since the last write."""
        if self.path is not None and time.monotonic() - self._last >= CHECKPOINT_INTERVAL:
            self.write()

    def write(self, error: str | None = None) -> None:
        """Rewrite the file now (with ``error``: the fit failed)."""
        if self.path is None:
            return
        from bunker.atomic import atomic_write_text

        doc = {
            "format": "bunker-calibration-partial/1",
            "error": error,
            "settings": self.settings,
            "history": self.history,
            **{k: v for k, v in self.cache.to_json().items() if k != "format"},
            "cache_format": self.cache.to_json()["format"],
        }
        try:
            atomic_write_text(self.path, json.dumps(doc) + "\n")
        except OSError:
            if error is None:  # a checkpoint that cannot be written does not stop the fit
                return
            raise
        self._last = time.monotonic()

    def remove(self) -> None:
        """Remove the file (after a successful fit)."""
        if self.path is not None:
            self.path.unlink(missing_ok=True)


def fitted_header(result: CalibrationResult) -> str:
    """The comment header of ``fitted.yaml`` (provenance: experiments, model, status, overrides)."""
    s = result.settings
    lines = [
        "Parameters fitted by bunker calibrate (calibration.json beside this file has the details).",
        f"experiments: {', '.join(s['experiments'])}; model: {s['model']}; status: {result.status}",
    ]
    if s["overrides"]:
        lines.append(f"fitted with these overrides in effect: {' '.join(s['overrides'])}")
    lines.append("use: bunker simulate EXPERIMENT --set-file fitted.yaml (or the pipeline's override_files)")
    return "\n".join(lines)


def _stage_json(result: CalibrationResult, k: int) -> dict:
    st = result.stages[k]
    unc = result.uncertainty[st.model]
    return {
        "model": st.model,
        "status": st.status,
        "message": st.message,
        "start": {p.path: float(v) for p, v in zip(result.parameters, st.start, strict=True)},
        "optimum": {p.path: float(v) for p, v in zip(result.parameters, st.optimum, strict=True)},
        "evaluations": st.evaluations,
        "least_squares_runs": st.outer_runs,
        "least_squares_nfev": st.optimizer_nfev,
        "fallback_level": st.level,
        "tic_before": result.tic_before[st.model],
        "tic_after": result.tic_after[st.model],
        "standard_error": dict(zip([p.path for p in result.parameters], unc["standard_error"], strict=True)),
        "standard_error_iid": dict(
            zip([p.path for p in result.parameters], unc["standard_error_iid"], strict=True)
        ),
        "fitted": [p.path for p, f in zip(result.parameters, unc["free"], strict=True) if f],
        "hac_bandwidth": unc["hac_bandwidth"],
        "correlation": unc["correlation"],
        "residual_variance": unc["residual_variance"],
        "dof": unc["dof"],
        "singular_values": unc["singular_values"],
        "determination_warnings": unc["warnings"],
    }


def result_json(result: CalibrationResult) -> dict:
    """The ``calibration.json`` content of a result."""
    from bunker.calibrate import fit as fitmod
    from bunker.version import version_string

    return {
        "format": FORMAT,
        "bunker": version_string(),
        "status": result.status,
        "settings": result.settings,
        "parameters": [p.as_dict() for p in result.parameters],
        "start": {p.path: p.start for p in result.parameters},
        "optimum": result.optimum,
        "objective": "sum over experiments and signals of TIC^2 (eq. 6) on the measurement grid",
        "weights": "1 / (||s_ref|| + ||m||) per signal, s_ref: the simulation at each least-squares start",
        "rules": {
            "penalty_tic": fitmod.PENALTY_TIC,
            "relative_se_limit": fitmod.RELATIVE_SE_LIMIT,
            "correlation_limit": fitmod.CORRELATION_LIMIT,
            "rank_tolerance": fitmod.RANK_TOLERANCE,
        },
        "stages": [_stage_json(result, k) for k in range(len(result.stages))],
        "comparison": result.comparison,
        "warnings": result.warnings,
        "measurements": [
            {
                "experiment": m.experiment,
                "source": m.source,
                "sha256": m.sha256,
                "signals": list(m.signals),
                "t_start_s": float(m.table["t"].iloc[0]),
                "t_end_s": m.t_end,
                "samples": int(len(m.table)),
            }  # fmt: skip
            for m in result.measurements
        ],
        "evaluations": len(result.history),
        "simulated": sum(1 for h in result.history if not h["cached"]),
        "wall_time_s": result.wall_time,
        "history": result.history,
    }


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def write_outputs(result: CalibrationResult, out_dir: Path, cache: Cache, figure: bool = True) -> None:
    """Write the output set into ``out_dir`` as one change (module docstring)."""
    from bunker.atomic import atomic_dir
    from bunker.spec import write_override_file

    doc = result_json(result)
    with atomic_dir(out_dir, owns=OUT_FILES) as tmp:
        write_override_file(tmp / "fitted.yaml", result.optimum, fitted_header(result))
        (tmp / "calibration.json").write_text(
            json.dumps(doc, indent=1, default=_json_default, allow_nan=False) + "\n"
        )
        (tmp / "cache.json").write_text(json.dumps(cache.to_json(), allow_nan=False) + "\n")
        if figure:
            from bunker.calibrate.figure import plot_calibration

            plot_calibration(result, tmp / "calibration.png")
