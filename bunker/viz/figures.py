"""Paper-style report figures (matplotlib, Agg, no display, deterministic PNG bytes).

Simulation is drawn solid red and measurement dashed blue (the paper: red = simulation, blue =
experiment). Figures are built on a private :class:`matplotlib.figure.Figure` under the default style
(no pyplot, no global figure state) and written atomically (temporary file, then rename).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib.style as mpl_style
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from bunker.atomic import atomic_path
from bunker.spec import ExperimentSpec
from bunker.viz.panels import (
    MEASURED_COLOR,
    SIM_COLOR,
    SINKAGE_PANELS,
    Experiment,
    Panel,
    check_measured,
    check_signals,
    check_table,
    is_step,
    main_panels,
    report_of,
)

__all__ = [
    "DPI",
    "plot_experiment",
    "plot_metrics_table",
    "plot_reduced_vs_full",
    "plot_sinkage",
    "parameter_unit",
    "plot_sweep",
    "sweep_figure",
]

DPI = 110
"""Resolution of every figure [dots per inch]."""

_SIM = {
    "color": np.array(SIM_COLOR) / 255.0,
    "linestyle": "-",
    "linewidth": 1.4,
    "label": "simulation",
    "zorder": 3,
}
_MEAS = {
    "color": np.array(MEASURED_COLOR) / 255.0,
    "linestyle": "--",
    "linewidth": 1.4,
    "label": "measurement",
    "zorder": 2,
}
_PNG_METADATA = {"Software": None}


def _save(fig: Figure, out_png: str | Path, *, tight: bool = False) -> Path:
    out = Path(out_png)
    with atomic_path(out) as tmp:
        fig.savefig(
            tmp, format="png", dpi=DPI, metadata=_PNG_METADATA, bbox_inches="tight" if tight else None
        )
    return out


def _name(experiment: Experiment) -> str:
    """The experiment's name for a title ("" for a bare ``report`` section)."""
    if isinstance(experiment, ExperimentSpec):
        return experiment.name
    return experiment if isinstance(experiment, str) else ""


def _time(table: pd.DataFrame) -> np.ndarray:
    return pd.to_numeric(table["t"], errors="coerce").to_numpy(dtype=float)


def _column(table: pd.DataFrame | None, name: str) -> np.ndarray | None:
    if table is None or name not in table.columns:
        return None
    return pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)


def _title(p: Panel, tic: Mapping[str, float] | None) -> str:
    text = f"({p.letter}) {p.title}" if p.letter else p.title
    value = None if tic is None else tic.get(p.key, tic.get(p.column))
    return text if value is None else f"{text}, TIC = {float(value):.3f}"


def _plot_series(ax: Axes, p: Panel, signals: pd.DataFrame, measured: pd.DataFrame | None, tic) -> None:
    for table, style in ((signals, _SIM), (measured, _MEAS)):
        values = p.values(table)
        if values is not None:
            ax.plot(_time(table), values, **style)
    ax.set_title(_title(p, tic), fontsize=10)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(p.label)
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8, loc="best")


def _plot_path(
    ax: Axes, signals, measured, horizontal: str, vertical: str, title: str, *, equal: bool = True
) -> None:
    for table, style in ((signals, _SIM), (measured, _MEAS)):
        h, v = _column(table, horizontal), _column(table, vertical)
        if h is None or v is None:
            continue
        ok = np.isfinite(h) & np.isfinite(v)
        if not np.any(ok):
            continue
        h, v = h[ok], v[ok]
        ax.plot(h, v, **style)
        ax.plot(h[0], v[0], marker="o", color=style["color"], linestyle="none", fillstyle="none")
        ax.plot(h[-1], v[-1], marker="x", color=style["color"], linestyle="none")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(f"{horizontal} [m]")
    ax.set_ylabel(f"{vertical} [m]")
    if equal:
        ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8, loc="best")


def plot_experiment(
    signals: pd.DataFrame,
    measured: pd.DataFrame | None,
    experiment: Experiment,
    out_png: str | Path,
    *,
    tic: Mapping[str, float] | None = None,
) -> Path:
    """The paper figure of one experiment: simulation (solid) vs measurement (dashed).

    ``report.panels: standard`` (Figs 15, 16, 18, 20): (a) trajectory of RP in the horizontal plane
    (o start, x end), (b) yaw, (c) vx, (d) vy, (e) speed, (f) yaw rate. ``step`` (Fig 21): (a) RP path in the
    vertical x-z plane (the paper shows a 3-D screenshot here), (b) pitch rate, (c) pitch, both nose-up
    positive (``-pitch_rate``, ``-pitch``), (d) longitudinal acceleration (``long_accel``, else
    ``imu_ax``).

    Args:
        signals: simulated table (``bunker.columns`` names, SI units, ``t`` in s).
        measured: measured table (any subset of the columns with ``t``), or None.
        experiment: the experiment (name, spec or ``report`` section, :mod:`bunker.viz.panels`); its
            ``report`` section picks the layout and names the paper figure in the title.
        out_png: output PNG path (directory created if needed).
        tic: optional TIC per panel (keyed by column or panel key) shown in the titles.

    Returns:
        ``out_png`` as a Path. Raises ValueError (and writes nothing) on bad tables.
    """
    report = report_of(experiment)
    signals = check_signals(signals, report)
    measured = check_measured(measured)
    panels = main_panels(report)
    fig_no = report.figure
    heading = f"{_name(experiment)}" + (f" (paper Fig. {fig_no})" if fig_no else "")
    with mpl_style.context("default"):
        if is_step(report):
            fig = Figure(figsize=(11.0, 7.5))
            axes = fig.subplots(2, 2).ravel()
            _plot_path(axes[0], signals, measured, "x", "z", "(a) RP path, side view", equal=False)
        else:
            fig = Figure(figsize=(15.0, 8.0))
            axes = fig.subplots(2, 3).ravel()
            _plot_path(axes[0], signals, measured, "x", "y", "(a) trajectory in the horizontal plane")
        for ax, p in zip(axes[1:], panels, strict=True):
            _plot_series(ax, p, signals, measured, tic)
        fig.suptitle(heading)
        fig.tight_layout()
        return _save(fig, out_png)


def plot_sinkage(
    signals: pd.DataFrame,
    experiment: str | ExperimentSpec,
    out_png: str | Path,
    measured: pd.DataFrame | None = None,
) -> Path:
    """Fig 19: sinkage of the grouser of the 13th element, (a) left and (b) right track, vs time.

    Args:
        signals: simulated table with ``sinkage_grouser13_left`` and ``sinkage_grouser13_right`` [m].
        experiment: experiment name or spec (its name is shown in the title; the paper shows this for
            Figs 18 and 20, the experiments with ``report.sinkage_plot``).
        out_png: output PNG path.
        measured: optional table with the same columns (the paper has no measured sinkage).

    Returns:
        ``out_png`` as a Path. Raises ValueError (and writes nothing) if the columns are missing.
    """
    signals = check_table("signals", signals, tuple(p.column for p in SINKAGE_PANELS))
    measured = check_measured(measured)
    with mpl_style.context("default"):
        fig = Figure(figsize=(11.0, 4.0))
        axes = fig.subplots(1, 2).ravel()
        for ax, p in zip(axes, SINKAGE_PANELS, strict=True):
            _plot_series(ax, p, signals, measured, None)
        fig.suptitle(f"{_name(experiment)}: grouser sinkage (paper Fig. 19)")
        fig.tight_layout()
        return _save(fig, out_png)


def plot_metrics_table(scores_df: pd.DataFrame, out_png: str | Path, *, title: str = "") -> Path:
    """Render a table of scores (e.g. TIC per experiment and signal) as a PNG.

    Args:
        scores_df: any DataFrame; its index and columns become the row and column labels, floats are
            printed with 3 decimals.
        out_png: output PNG path.
        title: optional heading.

    Returns:
        ``out_png`` as a Path. Raises ValueError (and writes nothing) for a non-DataFrame or empty one.
    """
    if not isinstance(scores_df, pd.DataFrame) or scores_df.empty:
        raise ValueError("scores_df: expected a non-empty pandas DataFrame")

    def fmt(v: object) -> str:
        if isinstance(v, float | np.floating):
            return "" if np.isnan(v) else f"{float(v):.3f}"
        return str(v)

    cells = [[fmt(v) for v in row] for row in scores_df.itertuples(index=False)]
    n_rows, n_cols = scores_df.shape
    with mpl_style.context("default"):
        fig = Figure(figsize=(max(4.0, 1.3 * (n_cols + 1)), 0.8 + 0.32 * (n_rows + 1)))
        ax = fig.subplots()
        ax.axis("off")
        table = ax.table(
            cellText=cells,
            rowLabels=[str(i) for i in scores_df.index],
            colLabels=[str(c) for c in scores_df.columns],
            loc="center",
            cellLoc="center",
        )
        table.auto_set_font_size(False)
        table.set_fontsize(9)
        table.scale(1.0, 1.2)
        if title:
            ax.set_title(title)
        return _save(fig, out_png, tight=True)


def plot_reduced_vs_full(traces, table: pd.DataFrame, out_png: str | Path) -> Path:
    """Yaw rate and forward speed of the full and the reduced model, one row per experiment.

    Args:
        traces: ``(experiment, full signals, reduced signals)`` DataFrames.
        table: the :func:`bunker.pipeline.compare_reduced` table (TIC and speeds shown in the titles).
        out_png: output PNG path.
    """
    if not traces:
        raise ValueError("plot_reduced_vs_full: no runs to plot")
    with mpl_style.context("default"):
        fig = Figure(figsize=(10.0, 2.4 * len(traces)), layout="constrained")
        axes = fig.subplots(len(traces), 2, squeeze=False)
        for row, (exp, full, red) in zip(axes, traces, strict=True):
            t = table[table.experiment == exp]
            tic = {r.signal: r.tic for r in t.itertuples()}
            speed_up = float(t.speed_up.iloc[0]) if len(t) else float("nan")
            for ax, col, label, unit in (
                (row[0], "yaw_rate", "yaw rate", "rad/s"),
                (row[1], "v_forward", "forward speed", "m/s"),
            ):
                ax.plot(_time(full), full[col], color="C0", lw=1.0, label="full model")
                ax.plot(_time(red), red[col], color="C3", lw=1.0, ls="--", label="reduced model")
                name = "yaw_rate" if col == "yaw_rate" else "speed"
                ax.set_title(f"{exp}: {label} (TIC {tic.get(name, float('nan')):.3f})", fontsize=9)
                ax.set_ylabel(f"{label} [{unit}]")
                ax.grid(alpha=0.3)
            row[0].legend(
                fontsize=8, loc="best", title=f"reduced: {speed_up:.0f}x faster than full", title_fontsize=8
            )
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        return _save(fig, out_png)


_UNIT_SUFFIXES = (
    ("_kg_m3", "kg/m³"),
    ("_kgm2", "kg m²"),
    ("_Nms_rad", "N m s/rad"),
    ("_Nm_rad", "N m/rad"),
    ("_Ns_m", "N s/m"),
    ("_N_m", "N/m"),
    ("_rad_s", "rad/s"),
    ("_m_s", "m/s"),
    ("_Pa", "Pa"),
    ("_Hz", "Hz"),
    ("_kg", "kg"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_m", "m"),
    ("_s", "s"),
)
"""Unit of a parameter from the end of its key (``params/``: every number has its unit in the key)."""

_DIMENSIONLESS = ("mu", "mu_k", "mu_s", "spectral_radius", "relative_tolerance", "contractivity")
"""Parameter keys without a unit suffix that are dimensionless."""


def parameter_unit(key: str) -> str | None:
    """The unit of a parameter from its key: ``solver.step_size_s`` -> ``"s"``; ``"-"`` if dimensionless.

    Args:
        key: a dotted override key (``section.key``) or a bare key.

    Returns:
        The unit, ``"-"`` for a known dimensionless parameter (a friction coefficient, a ratio, a factor),
        None when the key does not say.
    """
    last = key.rsplit(".", 1)[-1]
    for suffix, unit in _UNIT_SUFFIXES:
        if last.endswith(suffix) and len(last) > len(suffix):
            return unit
    if last in _DIMENSIONLESS or last.endswith(("_ratio", "_factor")):
        return "-"
    return None


def _output_label(output: str) -> str:
    """``final_yaw`` -> ``final yaw [rad]`` (the unit of the signals.csv column)."""
    from bunker.columns import COLUMNS

    stat, _, col = output.partition("_")
    unit = COLUMNS[col].unit if col in COLUMNS else None
    return f"{stat} {col}" + (f" [{unit}]" if unit else "")


def _parameter_label(key: str) -> str:
    unit = parameter_unit(key)
    return key + (f" [{unit}]" if unit else "")


def _value_text(key: str, value) -> str:
    unit = parameter_unit(key)
    return f"{key} = {value}" + (f" {unit}" if unit and unit != "-" else "")


def _plain_axis(ax: Axes, values: np.ndarray, min_relative_span: float = 0.01) -> None:
    """Tick labels that show the values: no offset, no common exponent, a span that is readable.

    A span below ``min_relative_span`` of the largest magnitude (a converged output, equal to 1e-8 in
    every run) is widened to it about the mean, so equal values read as one value and a flat line.
    """
    v = values[np.isfinite(values)]
    if v.size:
        lo, hi = float(v.min()), float(v.max())
        scale = max(abs(lo), abs(hi))
        floor = min_relative_span * scale if scale > 0 else 1.0
        if hi - lo < floor:
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - 0.6 * floor, mid + 0.6 * floor)
    ax.ticklabel_format(axis="y", style="plain", useOffset=False)


def _geometric(values: np.ndarray) -> bool:
    """Whether sorted positive ``values`` are a geometric sweep (steps h, h/2, h/4) more than an even one."""
    if values.size < 2 or values.min() <= 0 or values.max() / values.min() < 4:
        return False
    if values.size == 2:
        return values.max() / values.min() >= 10
    d, r = np.diff(values), np.diff(np.log(values))
    return float(np.std(r) / np.mean(r)) < float(np.std(d) / np.mean(d))


def _numeric_x(ax: Axes, x: np.ndarray) -> None:
    """A numeric parameter axis: log for a geometric sweep, ticks at the swept values (up to 8 of them)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, MaxNLocator, NullLocator

    values = np.unique(x[np.isfinite(x)])
    if _geometric(values):
        ax.set_xscale("log")
        pad = (values.max() / values.min()) ** 0.08
        ax.set_xlim(values.min() / pad, values.max() * pad)
    ax.xaxis.set_minor_locator(NullLocator())
    if values.size <= 8:
        ax.xaxis.set_major_locator(FixedLocator(values))
    elif ax.get_xscale() == "log":
        ax.xaxis.set_major_locator(LogLocator(numticks=6))
    else:
        ax.xaxis.set_major_locator(MaxNLocator(6))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))


def plot_sweep(
    table: pd.DataFrame, params: list[str], outputs: list[str], out_png: str | Path, title: str = ""
) -> Path:
    """Write :func:`sweep_figure` to ``out_png``; returns ``out_png`` as a Path."""
    fig = sweep_figure(table, params, outputs, title)
    with mpl_style.context("default"):
        return _save(fig, out_png)


def sweep_figure(table: pd.DataFrame, params: list[str], outputs: list[str], title: str = "") -> Figure:
    """A sweep's outputs against its first parameter, one panel per output.

    Axes are labelled with units (the output's signals.csv column, the parameter's key suffix,
    :func:`parameter_unit`) and tick labels show the values: no offset or common exponent, and an output
    that does not change between runs is drawn flat on a span of 1 % of its value. A numeric parameter
    is a numeric axis with ticks at the swept values (logarithmic for a geometric sweep such as step
    sizes), and each combination of the other parameters one line with markers; a parameter that is
    not numeric (names, true/false) is a categorical axis with markers only, no line between the
    categories.

    Args:
        table: one row per run with the parameter and output columns
            (:func:`bunker.steps.metrics.sweep_summary`).
        params: the swept parameters; the first is the x axis, every combination of the others is one
            series.
        outputs: the output columns (``<stat>_<column>``), one panel each.
        title: the figure's title ("" for none).

    Returns:
        The figure (not written; :func:`plot_sweep` writes it).
    """
    x_name = params[0]
    x_num = pd.to_numeric(table[x_name], errors="coerce")
    numeric = bool(x_num.notna().all())
    categories = list(dict.fromkeys(table[x_name].astype(str)))
    others = params[1:]
    groups = list(table.groupby(others, sort=False)) if others else [((), table)]
    markers = "osD^vP*X"
    with mpl_style.context("default"):
        fig = Figure(figsize=(4.2 * len(outputs), 3.6))
        axes = np.atleast_1d(fig.subplots(1, len(outputs)))
        for ax, out in zip(axes, outputs, strict=True):
            for k, (key, g) in enumerate(groups):
                key = key if isinstance(key, tuple) else (key,)
                label = ", ".join(_value_text(n, v) for n, v in zip(others, key, strict=True)) or None
                y = pd.to_numeric(g[out], errors="coerce").to_numpy(dtype=float)
                style = {"marker": markers[k % len(markers)], "label": label, "color": f"C{k % 10}"}
                if numeric:
                    x = pd.to_numeric(g[x_name]).to_numpy(dtype=float)
                    order = np.argsort(x, kind="stable")
                    ax.plot(x[order], y[order], linewidth=1.2, **style)
                else:
                    dodge = 0.08 * (k - (len(groups) - 1) / 2)
                    x = np.array([categories.index(c) for c in g[x_name].astype(str)], float) + dodge
                    ax.plot(x, y, linestyle="none", markersize=7, **style)
            if numeric:
                _numeric_x(ax, x_num.to_numpy(dtype=float))
            else:
                ax.set_xticks(range(len(categories)), categories)
                ax.set_xlim(-0.5, len(categories) - 0.5)
            _plain_axis(ax, pd.to_numeric(table[out], errors="coerce").to_numpy(dtype=float))
            ax.set_xlabel(_parameter_label(x_name), fontsize=9)
            ax.set_ylabel(_output_label(out), fontsize=9)
            ax.tick_params(labelsize=8)
            ax.grid(True, linewidth=0.4, alpha=0.6)
            if others:
                ax.legend(fontsize=7)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        for ax in axes:
            _thin_xticks(fig, ax)
    return fig


def _thin_xticks(fig: Figure, ax: Axes) -> None:
    """Keep every second, third, ... x tick until no two tick labels overlap (drawn at the figure's DPI)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.ticker import FixedLocator

    canvas = FigureCanvasAgg(fig)
    ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
    for step in range(1, len(ticks) + 1):
        ax.xaxis.set_major_locator(FixedLocator(ticks[::step]))
        canvas.draw()
        boxes = sorted(
            (t.get_window_extent() for t in ax.get_xticklabels() if t.get_visible() and t.get_text()),
            key=lambda b: b.x0,
        )
        if all(a.x1 + 2 < b.x0 for a, b in zip(boxes, boxes[1:], strict=False)):
            return
