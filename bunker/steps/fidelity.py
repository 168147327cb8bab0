"""The report's fidelity section (issue 14): how far to trust the pipeline's full-model signals.

Three parts, all from files the pipeline already has (nothing is simulated here):

* the settled start of every full-model run (run.json ``settled_start``: sinkage, road-wheel loads, the
  residual speed; signals.csv: the largest speed and IMU deviation from g over the first 0.5 s);
* the spectra of speed, yaw rate, imu_ax (and pitch rate where the experiment shows it, ``report.panels:
  step``) of every full-model run, with the element, element-pair and grouser passing frequencies of
  both tracks at the run's track speeds (docs/model.md §14.14);
* the benchmark tables (``benchmarks/fidelity.json``: element count, pivot drift, h-convergence, the
  climb), measured by the benchmark scripts, not by this run.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.errors import DataError
from bunker.steps.metrics import output_set

__all__ = [
    "START_WINDOW_S",
    "benchmark_tables",
    "fidelity_report",
    "run_frequencies",
    "run_spectra",
    "settled_start_table",
]

START_WINDOW_S = 0.5
"""The start window of the settled-start table [s]: from t = 0."""

RIPPLE_BAND_HZ = (2.0, 25.0)
"""The band of the spectra at the production output (20 ms: Nyquist 25 Hz) [Hz]."""

MOVING_SPROCKET_RAD_S = 0.5
"""A run's spectrum window: the samples where either commanded sprocket speed exceeds this [rad/s]."""

G = 9.80665
"""Standard gravity [m/s^2] (the IMU's reading at rest)."""


def settled_start_table(runs: Sequence[tuple[str, str, str | Path, str | Path]]) -> pd.DataFrame:
    """The settled start of each full-model run, one row per run.

    Args:
        runs: (experiment, variant, signals.csv, run.json) per run.

    Returns:
        columns experiment, variant, initial_state, sinkage_left_mm, sinkage_right_mm (the settled
        state's mean sinkage of the loaded elements), road_wheel_load_min_N, road_wheel_load_max_N (over
        both sides), residual_speed_mm_s (the pre-roll's last 0.1 s), max_speed_0_5s_mm_s (the largest
        ``speed`` over the first :data:`START_WINDOW_S`), max_imu_dev_0_5s_m_s2 (the largest
        | |imu_a| - g | there); NaN where a layout start has no settled block.

    Raises:
        DataError: a run.json that is not JSON or a signals.csv without the columns.
    """
    rows = []
    for experiment, variant, signals_csv, run_json in runs:
        try:
            info = json.loads(Path(run_json).read_text())
        except (OSError, ValueError) as exc:
            raise DataError(f"{run_json}: not a readable run.json ({exc})") from None
        sig = pd.read_csv(signals_csv)
        missing = {"t", "speed", "imu_ax", "imu_ay", "imu_az"} - set(sig.columns)
        if missing:
            raise DataError(f"{signals_csv}: no column(s) {', '.join(sorted(missing))}")
        start = info.get("settled_start") or {}
        sink = start.get("sinkage_m") or {}
        loads = start.get("roller_loads_N") or {}
        wheels = [v for side in loads.values() for name, v in side.items() if name.startswith("road_wheel")]
        first = sig[sig["t"] <= START_WINDOW_S + 1e-9]
        imu = np.sqrt(first["imu_ax"] ** 2 + first["imu_ay"] ** 2 + first["imu_az"] ** 2)
        rows.append(
            {
                "experiment": experiment,
                "variant": variant,
                "initial_state": info.get("initial_state", start.get("initial_state", "")),
                "sinkage_left_mm": 1e3 * sink["left"] if "left" in sink else math.nan,
                "sinkage_right_mm": 1e3 * sink["right"] if "right" in sink else math.nan,
                "road_wheel_load_min_N": min(wheels) if wheels else math.nan,
                "road_wheel_load_max_N": max(wheels) if wheels else math.nan,
                "residual_speed_mm_s": 1e3 * (start.get("residual") or {}).get("speed_m_s", math.nan),
                "max_speed_0_5s_mm_s": 1e3 * float(first["speed"].max()),
                "max_imu_dev_0_5s_m_s2": float(np.max(np.abs(imu - G))),
            }
        )
    return pd.DataFrame(rows)


def _track(experiment: str, variant: str, overrides: Sequence[str]):
    """The run's track spec and its track speed per sprocket speed [m/rad]."""
    from bunker.sim.run import track_geometry
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, overrides=list(overrides))
    return setup, setup.vehicle.track, track_geometry(setup.vehicle).pitch_radius


def run_frequencies(
    track_speed: float, track_length: float, n_elements: int, n_grousers: int
) -> dict[str, float]:
    """Element, element-pair and grouser passing frequencies of one track [Hz].

    Args:
        track_speed: the track's speed along its loop [m/s] (sign ignored).
        track_length: the loop's length [m].
        n_elements: elements per track.
        n_grousers: grousers per track (their mean pitch track_length / n_grousers: 0.0586 m for 38 on
            2.2268 m, the grousers' pitch).

    Returns:
        ``element``, ``element_pair``, ``grouser`` [Hz] (:func:`bunker.metrics.spectra.passing_frequencies`).
    """
    from bunker.metrics.spectra import passing_frequencies

    f = passing_frequencies(track_speed, track_length, n_elements, track_length / max(n_grousers, 1))
    return {k: f[k] for k in ("element", "element_pair", "grouser")}


def _n_grousers(track) -> int:
    """Grousers per track: whole ones plus half the pieces of split ones (docs/model.md §6.6)."""
    whole = track.grouser_fr & track.grouser_fl
    return int(whole.sum()) + int((track.grouser_has & ~whole).sum()) // 2


def run_spectra(
    experiment: str, variant: str, signals: pd.DataFrame, overrides: Sequence[str] = ()
) -> tuple[dict, pd.DataFrame]:
    """Spectra of one full-model run's signals and the vehicle's frequencies at its track speeds.

    The window is where the vehicle is driven (either commanded sprocket speed above
    :data:`MOVING_SPROCKET_RAD_S`; the whole run when that is shorter than 8 samples). The track speed
    of each side is the median |sprocket speed| there times the pitch radius.

    Args:
        experiment: the experiment.
        variant: the vehicle variant.
        signals: its signals.csv.
        overrides: the run's overrides (the track they simulate).

    Returns:
        ``{"signals": {column: (f [Hz], psd)}, "lines": {"<name> <side>": f [Hz]}, "window": (t0, t1),
        "dt": output interval}`` and the peaks table (experiment, variant, signal, band_rms, then
        peak_1..3_hz and line_1..3: the largest peaks in :data:`RIPPLE_BAND_HZ` and the vehicle line
        each sits at, within 1.5 bins, or "-").
    """
    from bunker.metrics.spectra import band_rms, nearest_line, peaks, spectrum

    setup, track, radius = _track(experiment, variant, overrides)
    t = signals["t"].to_numpy()
    moving = np.maximum(np.abs(signals["sprocket_ref_left"]), np.abs(signals["sprocket_ref_right"]))
    sel = (moving > MOVING_SPROCKET_RAD_S).to_numpy()
    if sel.sum() < 8:
        sel = np.ones(len(t), bool)
    win = signals[sel]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else math.nan
    lines = {}
    for side in ("left", "right"):
        v = float(np.median(np.abs(win[f"sprocket_{side}"]))) * radius
        for name, f in run_frequencies(v, track.total_length, track.n, _n_grousers(track)).items():
            lines[f"{name} {side}"] = f
    columns = ["speed", "yaw_rate", "imu_ax"]
    if setup.experiment.report.panels == "step":
        columns.append("pitch_rate")
    out = {
        "signals": {},
        "lines": lines,
        "window": (float(win["t"].iloc[0]), float(win["t"].iloc[-1])),
        "dt": dt,
    }
    rows = []
    for c in columns:
        f, p = spectrum(win[c].to_numpy(), dt, segment_s=2.0)
        out["signals"][c] = (f, p)
        df = float(f[1] - f[0]) if len(f) > 1 else math.inf
        pk = peaks(f, p, *RIPPLE_BAND_HZ, n=3)
        row = {
            "experiment": experiment,
            "variant": variant,
            "signal": c,
            "band_rms": band_rms(f, p, *RIPPLE_BAND_HZ),
        }
        for i in range(3):
            fp = pk[i][0] if i < len(pk) else math.nan
            row[f"peak_{i + 1}_hz"] = fp
            row[f"line_{i + 1}"] = (nearest_line(fp, lines, 1.5 * df) or "-") if i < len(pk) else "-"
        rows.append(row)
    return out, pd.DataFrame(rows)


def _spectra_figure(spectra: list[tuple[str, str, dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ncol = max(len(s["signals"]) for _, _, s in spectra)
    fig, axes = plt.subplots(len(spectra), ncol, figsize=(3.6 * ncol, 2.6 * len(spectra)), squeeze=False)
    styles = {
        "element": ("tab:red", "--"),
        "element_pair": ("tab:purple", ":"),
        "grouser": ("tab:green", ":"),
    }
    for i, (exp, variant, s) in enumerate(spectra):
        for j in range(ncol):
            ax = axes[i][j]
            if j >= len(s["signals"]):
                ax.axis("off")
                continue
            c, (f, p) = list(s["signals"].items())[j]
            if len(f) > 1:
                ax.semilogy(f[1:], np.maximum(p[1:], 1e-30), lw=0.9, color="k")
            for name, fl in s["lines"].items():
                kind, side = name.rsplit(" ", 1)
                col, ls = styles[kind]
                if fl <= RIPPLE_BAND_HZ[1]:
                    label = name if j == 0 else None
                    ax.axvline(fl, color=col, ls=ls, lw=1.0 if side == "right" else 0.6, label=label)
            ax.set_xlim(0, RIPPLE_BAND_HZ[1])
            t0, t1 = s["window"]
            ax.set_title(f"{exp} ({variant}) {c}, {t0:.1f}-{t1:.1f} s", fontsize=8)
            ax.set_xlabel("f [Hz]", fontsize=7)
            ax.tick_params(labelsize=6)
            if j == 0:
                ax.set_ylabel("PSD [unit²/Hz]", fontsize=7)
                ax.legend(fontsize=5)
    fig.tight_layout()
    fig.savefig(path, dpi=80, format="png")
    plt.close(fig)


def benchmark_tables(benchmarks_json: str | Path) -> dict[str, tuple[str, pd.DataFrame, str]]:
    """The benchmark tables of ``benchmarks/fidelity.json``.

    Args:
        benchmarks_json: the file (``benchmarks/fidelity_data.py`` writes it).

    Returns:
        section -> (title, table, provenance: commit, date, command and conditions).

    Raises:
        DataError: not JSON, or a section without columns and rows of the same width.
    """
    try:
        data = json.loads(Path(benchmarks_json).read_text())
    except (OSError, ValueError) as exc:
        raise DataError(f"{benchmarks_json}: not a readable fidelity file ({exc})") from None
    out = {}
    for name, sec in data.items():
        try:
            table = pd.DataFrame(sec["rows"], columns=sec["columns"])
        except (KeyError, TypeError, ValueError) as exc:
            raise DataError(f"{benchmarks_json}: section {name!r} is not a table ({exc})") from None
        prov = (
            f"{sec.get('note', '')} Measured {sec.get('date', '?')} at commit {sec.get('commit', '?')}: "
            f"{sec.get('command', '?')}; {sec.get('conditions', '')}"
        ).strip()
        out[name] = (str(sec.get("title", name)), table, prov)
    return out


def _tables_figure(tables: dict[str, tuple[str, pd.DataFrame, str]], path: Path) -> None:
    import textwrap

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def cell(v) -> str:
        if isinstance(v, float):
            return f"{v:.3g}"
        return str(v)

    heights = [1.0 + 0.28 * (len(t) + 1) + 0.16 * len(textwrap.wrap(p, 150)) for _, t, p in tables.values()]
    fig, axes = plt.subplots(len(tables), 1, figsize=(14, sum(heights) + 0.3), squeeze=False)
    for ax, (title, table, prov) in zip(axes[:, 0], tables.values(), strict=True):
        ax.axis("off")
        ax.set_title(title, fontsize=9, loc="left")
        cells = [[cell(v) for v in row] for row in table.itertuples(index=False)]
        tab = ax.table(cellText=cells, colLabels=list(table.columns), loc="upper center", cellLoc="center")
        tab.auto_set_font_size(False)
        tab.set_fontsize(7)
        tab.auto_set_column_width(col=list(range(len(table.columns))))
        ax.text(0, 0, "\n".join(textwrap.wrap(prov, 150)), fontsize=6, va="top", transform=ax.transAxes)
    fig.tight_layout()
    fig.savefig(path, dpi=80, format="png")
    plt.close(fig)


def fidelity_report(
    runs: Sequence[tuple[str, str, str | Path, str | Path]],
    benchmarks_json: str | Path,
    out_start_csv: str | Path,
    out_spectra_png: str | Path,
    out_spectra_csv: str | Path,
    out_benchmarks_png: str | Path,
    overrides: Sequence[str] = (),
) -> pd.DataFrame:
    """The fidelity section's outputs, written together.

    Args:
        runs: (experiment, variant, signals.csv, run.json) of every full-model run.
        benchmarks_json: ``benchmarks/fidelity.json``.
        out_start_csv: the settled-start table (:func:`settled_start_table`).
        out_spectra_png: the spectra figure, one row per run (:func:`run_spectra`).
        out_spectra_csv: the spectra's peaks table.
        out_benchmarks_png: the benchmark tables as a figure (:func:`benchmark_tables`).
        overrides: the runs' overrides (the track they simulated).

    Returns:
        The settled-start table.
    """
    start = settled_start_table(runs)
    spectra, peak_rows = [], []
    for experiment, variant, signals_csv, _ in runs:
        s, table = run_spectra(experiment, variant, pd.read_csv(signals_csv), overrides)
        spectra.append((experiment, variant, s))
        peak_rows.append(table)
    tables = benchmark_tables(benchmarks_json)
    with output_set(out_start_csv, out_spectra_png, out_spectra_csv, out_benchmarks_png) as (a, b, c, d):
        start.to_csv(a, index=False, float_format="%.6g")
        _spectra_figure(spectra, b)
        pd.concat(peak_rows, ignore_index=True).to_csv(c, index=False, float_format="%.6g")
        _tables_figure(tables, d)
    return start
