"""The figure of a fit (``calibration.png``): objective history, signals before and after, correlations.

Built like :mod:`bunker.viz.figures` (a private matplotlib Figure, Agg, no pyplot; measurement dashed
blue, simulation red; the start's simulation grey): the top row is the figure of merit of every
evaluation (log scale, failed evaluations as crosses at the top) and the correlation matrix of the
parameters at the last stage's optimum; below, one panel per fitted (experiment, signal).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from bunker.calibrate.api import CalibrationResult

__all__ = ["plot_calibration"]


def plot_calibration(result: CalibrationResult, png: str | Path) -> Path:
    """Write the figure of ``result`` to ``png`` (see the module docstring)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from bunker.viz.figures import _MEAS, _SIM, _save

    pairs = [(i, m, c) for i, m in enumerate(result.measurements) for c in m.signals]
    ncol = 2
    nrow = 1 + math.ceil(len(pairs) / ncol)
    fig = Figure(figsize=(11, 3.0 * nrow))
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(nrow, ncol)

    ax = fig.add_subplot(gs[0, 0])
    hist = result.history
    for model, marker in (("reduced", "o"), ("full", "s")):
        ok = [(h["i"], h["merit"]) for h in hist if h["model"] == model and h["status"] == "ok"]
        if ok:
            i, v = zip(*ok, strict=True)
            ax.semilogy(i, np.maximum(v, 1e-16), marker, ms=3, ls="", label=f"{model} model")
            best = np.minimum.accumulate(np.maximum(v, 1e-16))
            ax.semilogy(i, best, "-", lw=1, color="k" if model == "reduced" else "0.4")
    failed = [h["i"] for h in hist if h["status"] != "ok"]
    if failed:
        top = max((h["merit"] for h in hist if h["status"] == "ok"), default=1.0)
        ax.semilogy(failed, [max(top, 1e-16) * 2] * len(failed), "x", color="tab:red", label="failed")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("sum of TIC$^2$ (eq. 6)")
    ax.set_title(f"objective ({result.status}, {len(hist)} evaluations)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)

    ax = fig.add_subplot(gs[0, 1])
    last = result.stages[-1].model
    corr = result.uncertainty[last]["correlation"]
    names = [p.path.rsplit(".", 1)[-1] for p in result.parameters]
    if corr is not None:
        c = np.array([[np.nan if v is None else v for v in row] for row in corr], float)
        im = ax.imshow(c, vmin=-1, vmax=1, cmap="RdBu_r")
        for a in range(c.shape[0]):
            for b in range(c.shape[1]):
                ax.text(
                    b,
                    a,
                    "-" if not np.isfinite(c[a, b]) else f"{c[a, b]:+.2f}",
                    ha="center",
                    va="center",
                    fontsize=8,
                )
        fig.colorbar(im, ax=ax, fraction=0.046)
    else:
        ax.text(0.5, 0.5, "no Jacobian at the optimum", ha="center", va="center", transform=ax.transAxes)
    ax.set_xticks(range(len(names)), names, rotation=30, fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_title(f"correlation at the optimum ({last} model)")

    st = result.stages[-1]
    for k, (i, m, col) in enumerate(pairs):
        ax = fig.add_subplot(gs[1 + k // ncol, k % ncol])
        t = m.table["t"].to_numpy(float)
        ax.plot(t, m.table[col].to_numpy(float), **_MEAS)
        if st.start_eval.ok:
            tb = result.tic_before[st.model]["tic"][m.experiment][col]
            ax.plot(t, st.start_eval.sims[i][col], color="0.6", lw=1.0, label=f"start (TIC {tb:.3f})")
        if st.best_eval.ok:
            ta = result.tic_after[st.model]["tic"][m.experiment][col]
            ax.plot(t, st.best_eval.sims[i][col], **{**_SIM, "label": f"fitted (TIC {ta:.3f})"})
        ax.set_title(f"{m.experiment}: {col}", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(fig, png)
