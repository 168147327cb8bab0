"""Metric steps of the workflow: scores per run, the summary beside the paper, variants, sweeps, the
reduced model against the full one. Tables are written with :func:`bunker.atomic.atomic_write_text`; the
files of a step with several outputs (a table and its figure) are committed together
(:func:`bunker.atomic.atomic_files`): a failure leaves the old ones."""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bunker.steps.config import SWEEP_STATS, sweep_table

__all__ = [
    "DEFAULT_SIGNALS",
    "REDUCED_SIGNALS",
    "compare_reduced",
    "compare_variants",
    "paper_signals",
    "read_table",
    "score_experiment",
    "summarise",
    "sweep_summary",
    "with_derived",
    "write_csv",
]

DEFAULT_SIGNALS = ("yaw", "vx", "vy", "speed", "yaw_rate")
"""Signals scored for an experiment without published TIC values."""

REDUCED_SIGNALS = ("yaw", "yaw_rate", "vx", "vy", "speed", "v_forward", "z", "pitch", "roll")
"""Signals compared between the reduced and the full model (issue 5: yaw, yaw rate, vx, vy, speed)."""


def write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a table atomically (``%.6g``, no index)."""
    from bunker.atomic import atomic_write_text

    return atomic_write_text(Path(path), df.to_csv(index=False, float_format="%.6g"))


@contextlib.contextmanager
def output_set(*paths: str | Path | None) -> Iterator[list[Path | None]]:
    """Temporary paths for the outputs of one step, committed together (:func:`bunker.atomic.atomic_files`).

    A None (an output not asked for) stays None.
    """
    from bunker.atomic import atomic_files

    given = [p for p in paths if p is not None]
    with atomic_files(*given) as temps:
        it = iter(temps)
        yield [None if p is None else next(it) for p in paths]


def read_table(path: str | Path | None) -> pd.DataFrame | None:
    """A CSV table, or None for None."""
    return None if path is None else pd.read_csv(path)


def with_derived(sim: pd.DataFrame) -> pd.DataFrame:
    """Simulated table plus the derived columns the paper compares (``long_accel`` = ``imu_ax``)."""
    sim = sim.copy()
    if "long_accel" not in sim and "imu_ax" in sim:
        sim["long_accel"] = sim["imu_ax"]
    return sim


def paper_signals(experiment: str, params_dir: Path | None = None) -> list[str]:
    """Signals with a TIC from the paper for ``experiment`` (its ``report.paper_tic``), else
    :data:`DEFAULT_SIGNALS`.

    Raises:
        SpecError: ``experiment`` is not an experiment of ``params_dir`` (default ``params/``).
    """
    from bunker.spec.experiment import load_experiment

    sig = [t.signal for t in load_experiment(experiment, params_dir).report.paper_tic]
    return sig or list(DEFAULT_SIGNALS)


def score_experiment(
    signals_csv: str | Path,
    out_csv: str | Path,
    experiment: str,
    variant: str = "",
    measured_csv: str | Path | None = None,
    signals: Sequence[str] | None = None,
    dt: float = 0.02,
    preprocess_json: str | Path | None = None,
) -> pd.DataFrame:
    """TIC, RMSE and bias per signal of one run against its measurement (``scores.csv``).

    Without a measurement (``measured_csv`` None) every row says "no measurement"; when the two do not
    overlap in time every row says "no common time". ``long_accel`` of the simulation is ``imu_ax``.

    The measurement's accuracy comes from ``preprocess.json`` (its ``gnss_accuracy``, written by
    :func:`bunker.data.preprocess.preprocess` beside ``measured.csv``): signals derived from GNSS
    positions get their noise, TIC floor and ``accuracy`` (:func:`bunker.metrics.score_table`), every
    row the receiver's ``gnss_accuracy`` (class, main fix type, median sigma; "" without GNSS), and each
    "receiver-limited" or "unknown" TIC a warning on stderr.

    Args:
        signals_csv: the run's ``signals.csv``.
        out_csv: output table.
        experiment, variant: written into each row.
        measured_csv: ``measured.csv`` of :func:`preprocess_experiment`, or None.
        signals: signals to score; None = :func:`paper_signals` of the experiment.
        dt: common time base [s].
        preprocess_json: the measurement's ``preprocess.json``; None: the one beside ``measured_csv``
            if there is one (no accuracy information otherwise).

    Returns:
        Columns experiment, variant, signal, unit, tic, rmse, bias, n, status, noise, tic_floor,
        accuracy, gnss_accuracy.
    """
    from bunker.data.gnss_quality import describe_accuracy, noise_from_summary
    from bunker.metrics import score_table

    sim = with_derived(pd.read_csv(signals_csv))
    cols = list(signals) if signals else paper_signals(experiment)
    meas = read_table(measured_csv)
    if meas is None:
        meas = pd.DataFrame({"t": pd.Series(dtype=float)})
    if preprocess_json is None and measured_csv is not None:
        beside = Path(measured_csv).with_name("preprocess.json")
        preprocess_json = beside if beside.is_file() else None
    pre = json.loads(Path(preprocess_json).read_text()) if preprocess_json is not None else None
    noise = noise_from_summary(pre)
    try:
        table = score_table(sim, meas, cols, experiment, dt, noise=noise)
    except ValueError as exc:
        if "no common time" not in str(exc) and "no grid point" not in str(exc):
            raise
        table = score_table(sim, pd.DataFrame({"t": pd.Series(dtype=float)}), cols, experiment, dt)
        table["status"] = "no common time"
    table.insert(1, "variant", variant)
    table["gnss_accuracy"] = describe_accuracy(pre)
    _warn_accuracy(table)
    write_csv(table, Path(out_csv))
    return table


def _warn_accuracy(table: pd.DataFrame) -> None:
    """One line on stderr per TIC that the GNSS receiver limits or whose accuracy is unknown."""
    from bunker.metrics.accuracy import ACCURACY_UNKNOWN, RECEIVER_LIMITED, TIC_FLOOR_LIMIT

    receiver = table["gnss_accuracy"].iloc[0] if len(table) else ""
    for r in table.itertuples(index=False):
        if r.accuracy == RECEIVER_LIMITED:
            print(
                f"warning: {r.experiment} {r.signal}: TIC {r.tic:.3f} is receiver-limited: the measurement "
                f"noise {r.noise:.3g} {r.unit} ({receiver}) alone gives a perfect model "
                f"TIC {r.tic_floor:.3f} >= {TIC_FLOOR_LIMIT}; the TIC measures the receiver, not the model",
                file=sys.stderr,
            )
        elif r.accuracy == ACCURACY_UNKNOWN:
            print(
                f"warning: {r.experiment} {r.signal}: from GNSS positions of unknown accuracy ({receiver}): "
                "the TIC may measure the receiver",
                file=sys.stderr,
            )


def summarise(
    score_csvs: Iterable[str | Path],
    run_jsons: Iterable[str | Path],
    out_scores_csv: str | Path,
    out_summary_csv: str | Path,
    out_runs_csv: str | Path,
    out_png: str | Path,
    measured: Mapping[str, bool] | None = None,
) -> pd.DataFrame:
    """Collect the runs' scores into the summary beside the paper's TIC, and list the runs' inputs.

    Writes ``out_scores_csv`` (every score row of every run), ``out_summary_csv``
    (:func:`bunker.metrics.summary_table` per variant: one row per published TIC with the project's TIC
    or "no measurement"), ``out_runs_csv`` (per run: input source, whether a measurement was scored,
    simulated and wall time) and ``out_png`` (the summary as a table figure).

    Args:
        score_csvs: ``scores.csv`` of :func:`score_experiment`.
        run_jsons: ``run.json`` of the same runs (any order).
        measured: experiment -> whether a measurement exists (for the runs table).

    Returns:
        The summary table (columns variant, figure, experiment, signal, paper_label, paper_tic,
        project_tic, project_n, status, accuracy); a receiver-limited TIC (``accuracy``, see
        :func:`score_experiment`) is marked "(receiver-limited)" in the figure, and ``runs.csv`` has the
        receiver's ``gnss_accuracy`` per run.
    """
    from bunker.metrics import paper_experiments, summary_table
    from bunker.viz.figures import plot_metrics_table

    scores = pd.concat([pd.read_csv(p) for p in score_csvs], ignore_index=True)
    scores["variant"] = scores["variant"].astype(object).fillna("").astype(str)
    parts = []
    with_paper = paper_experiments()
    for variant, group in scores.groupby("variant", sort=False):
        exps = [e for e in dict.fromkeys(group["experiment"]) if e in with_paper]
        if not exps:
            continue
        part = summary_table(group, exps)
        part.insert(0, "variant", variant)
        parts.append(part)
    cols = ["variant", "figure", "experiment", "signal", "paper_label", "paper_tic", "project_tic"]
    summary = (
        pd.concat(parts, ignore_index=True)
        if parts
        else pd.DataFrame(columns=[*cols, "project_n", "status", "accuracy"])
    )

    gnss = {}
    if "gnss_accuracy" in scores:
        for (exp, var), g in scores.groupby(["experiment", "variant"], sort=False):
            gnss[(exp, var)] = next((str(v) for v in g["gnss_accuracy"] if isinstance(v, str) and v), "")
    runs = []
    for p in run_jsons:
        info = json.loads(Path(p).read_text())
        exp = info.get("experiment", "")
        runs.append(
            {
                "experiment": exp,
                "variant": info.get("variant", ""),
                "input_source": info.get("input_source", ""),
                "input_description": info.get("input_description", ""),
                "measurement": "yes" if (measured or {}).get(exp) else "no measurement",
                "gnss_accuracy": gnss.get((exp, info.get("variant", "")), ""),
                "stop_time_s": info.get("stop_time_s"),
                "wall_time_s": info.get("wall_time_s"),
                "real_time_factor": info.get("real_time_factor"),
                "overrides": " ".join(info.get("overrides", [])),
                "warnings": "; ".join(info.get("warnings", [])),
            }
        )

    if summary.empty:
        shown = pd.DataFrame({"status": ["no experiment with a published TIC"]})
    else:
        shown = _summary_display(summary)
    with output_set(out_scores_csv, out_summary_csv, out_runs_csv, out_png) as (t_sc, t_su, t_ru, t_png):
        write_csv(scores, t_sc)
        write_csv(summary, t_su)
        write_csv(pd.DataFrame(runs), t_ru)
        plot_metrics_table(shown, t_png, title="TIC: paper vs project (per variant)")
    return summary


def _summary_display(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per published TIC in paper order (label: signal): figure, paper TIC, one column per variant."""
    from bunker.metrics.accuracy import RECEIVER_LIMITED

    rows: dict[tuple[str, str], dict[str, Any]] = {}
    for r in summary.itertuples(index=False):
        row = rows.setdefault((r.figure, r.signal), {"figure": r.figure, "paper TIC": r.paper_tic})
        limited = getattr(r, "accuracy", "") == RECEIVER_LIMITED
        row[str(r.variant)] = _fmt_tic(r.project_tic) + (f" ({RECEIVER_LIMITED})" if limited else "")
    return pd.DataFrame(list(rows.values()), index=[sig for _, sig in rows])


def _fmt_tic(v: Any) -> str:
    try:
        return f"{float(v):.3f}"
    except (TypeError, ValueError):
        return str(v)


def compare_variants(
    runs: Iterable[tuple[str, str, str | Path]],
    reference: str,
    out_csv: str | Path,
    out_png: str | Path | None = None,
    signals: Sequence[str] | None = None,
    dt: float = 0.02,
) -> pd.DataFrame:
    """TIC (and RMSE, bias) between each variant and the reference variant, per experiment and signal.

    Args:
        runs: ``(experiment, variant, signals_csv)`` of every run.
        reference: the variant the others are compared with (the "measured" side of eq. 6).
        out_csv: output table; out_png: optional table figure of the TIC.
        signals: signals compared; None = :func:`paper_signals` per experiment.

    Returns:
        Columns experiment, variant, reference, signal, tic, rmse, bias, n, status; ``status`` explains
        NaN rows (e.g. both series identically zero). Empty when there is only one variant.
    """
    from bunker.metrics import variant_tic

    tables: dict[tuple[str, str], pd.DataFrame] = {}
    for exp, var, path in runs:
        tables[(exp, var)] = with_derived(pd.read_csv(path))
    rows = []
    for (exp, var), df in tables.items():
        if var == reference or (exp, reference) not in tables:
            continue
        ref = tables[(exp, reference)]
        for c in list(signals) if signals else paper_signals(exp):
            row = {"experiment": exp, "variant": var, "reference": reference, "signal": c}
            try:
                r = variant_tic(df, ref, [c], dt).iloc[0]
                row.update(tic=r["tic"], rmse=r["rmse"], bias=r["bias"], n=int(r["n"]), status="ok")
            except (KeyError, ValueError) as exc:
                row.update(tic=np.nan, rmse=np.nan, bias=np.nan, n=0, status=str(exc))
            rows.append(row)
    cols = ["experiment", "variant", "reference", "signal", "tic", "rmse", "bias", "n", "status"]
    out = pd.DataFrame(rows, columns=cols)
    with output_set(out_csv, out_png) as (t_csv, t_png):
        write_csv(out, t_csv)
        if t_png is not None:
            _plot_variant_tic(out, reference, t_png)
    return out


def _plot_variant_tic(out: pd.DataFrame, reference: str, png: Path) -> None:
    """The table figure of :func:`compare_variants`: TIC per experiment and signal, one column per variant."""
    from bunker.viz.figures import plot_metrics_table

    if out.empty:
        shown = pd.DataFrame({"status": [f"one variant only ({reference}): nothing to compare"]})
    else:
        rows: dict[tuple[str, str], dict[str, Any]] = {}
        for r in out.itertuples(index=False):
            rows.setdefault((r.experiment, r.signal), {"experiment": r.experiment})[r.variant] = r.tic
        shown = pd.DataFrame(list(rows.values()), index=[sig for _, sig in rows])
    plot_metrics_table(shown, png, title=f"TIC between variants and {reference}")


def _stat(values: np.ndarray, stat: str) -> float:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return float("nan")
    return float(
        {"final": v[-1], "mean": v.mean(), "min": v.min(), "max": v.max(), "absmax": np.abs(v).max()}[stat]
    )


def sweep_summary(
    sweep: Mapping[str, Any],
    signals_csvs: Sequence[str | Path],
    out_csv: str | Path,
    out_png: str | Path,
) -> pd.DataFrame:
    """Chosen outputs of every sweep run against the swept parameters (table and plot).

    Args:
        sweep: the sweep's config entry (``name``, ``experiment``, ``table`` or ``rows``, ``outputs``:
            ``<stat>_<column>`` names with stat in :data:`SWEEP_STATS`, e.g. ``final_yaw``).
        signals_csvs: ``signals.csv`` of the runs, in the order of :func:`sweep_table`.
        out_csv: one row per run: id, the parameters, the outputs.
        out_png: one panel per output against the first swept parameter (one line per combination of
            the other parameters); a categorical axis when that parameter is not numeric.

    Returns:
        The written table.
    """
    from bunker.viz.figures import plot_sweep

    table = sweep_table(sweep)
    outputs = list(sweep["outputs"])
    if len(signals_csvs) != len(table):
        raise ValueError(
            f"sweep {sweep.get('name')!r}: {len(table)} runs but {len(signals_csvs)} signal tables"
        )
    title = f"sweep {sweep.get('name', '')}: {sweep.get('experiment', '')}"
    rows = []
    for run, path in zip(table.index, signals_csvs, strict=True):
        sig = pd.read_csv(path)
        row: dict[str, Any] = {"id": run, **table.loc[run].to_dict()}
        for out in outputs:
            stat, _, col = out.partition("_")
            if stat not in SWEEP_STATS or col not in sig:
                raise KeyError(
                    f"sweep output {out!r}: need <stat>_<column>, stat in {SWEEP_STATS}, a signals.csv column"
                )
            row[out] = _stat(sig[col].to_numpy(dtype=float), stat)
        rows.append(row)
    df = pd.DataFrame(rows)
    with output_set(out_csv, out_png) as (t_csv, t_png):
        write_csv(df, t_csv)
        plot_sweep(df, list(table.columns), list(outputs), t_png, title)
    return df


def compare_reduced(
    runs: Iterable[tuple[str, str | Path, str | Path, str | Path, str | Path]],
    out_csv: str | Path,
    out_png: str | Path | None = None,
    signals: Sequence[str] = REDUCED_SIGNALS,
    dt: float = 0.02,
) -> pd.DataFrame:
    """TIC of the reduced model against the full model, per experiment and signal, with both speeds.

    Args:
        runs: ``(experiment, full signals.csv, full run.json, reduced signals.csv, reduced run.json)``.
        out_csv: the table; out_png: yaw rate and forward speed of both models over time, per experiment.

    Returns:
        Columns experiment, signal, tic, rmse, bias, n, status, rtf_full, rtf_reduced, speed_up.
    """
    from bunker.metrics import variant_tic

    rows = []
    traces = []
    for exp, full_csv, full_json, red_csv, red_json in runs:
        full = with_derived(pd.read_csv(full_csv))
        red = with_derived(pd.read_csv(red_csv))
        rtf_f = float(json.loads(Path(full_json).read_text())["real_time_factor"])
        rtf_r = float(json.loads(Path(red_json).read_text())["real_time_factor"])
        traces.append((exp, full, red))
        for c in signals:
            row = {"experiment": exp, "signal": c}
            try:
                r = variant_tic(red, full, [c], dt).iloc[0]
                row.update(tic=r["tic"], rmse=r["rmse"], bias=r["bias"], n=int(r["n"]), status="ok")
            except (KeyError, ValueError) as exc:
                row.update(tic=np.nan, rmse=np.nan, bias=np.nan, n=0, status=str(exc))
            row.update(rtf_full=rtf_f, rtf_reduced=rtf_r, speed_up=rtf_f / rtf_r if rtf_r > 0 else np.nan)
            rows.append(row)
    cols = [
        "experiment",
        "signal",
        "tic",
        "rmse",
        "bias",
        "n",
        "status",
        "rtf_full",
        "rtf_reduced",
        "speed_up",
    ]
    out = pd.DataFrame(rows, columns=cols)
    with output_set(out_csv, out_png) as (t_csv, t_png):
        write_csv(out, t_csv)
        if t_png is not None:
            from bunker.viz.figures import plot_reduced_vs_full

            plot_reduced_vs_full(traces, out, t_png)
    return out
