"""Simulated vs. measured (or simulated vs. simulated) tables on a common time base."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from bunker.columns import COLUMNS
from bunker.metrics.accuracy import accuracy_flag, tic_floor
from bunker.metrics.tic import bias, n_pairs, rmse, tic

NO_MEASUREMENT = "no measurement"
"""Status of a signal the measured table does not provide."""


def _check_time(df: pd.DataFrame, name: str) -> np.ndarray:
    if "t" not in df:
        raise KeyError(f"{name}: no time column 't'; columns: {list(df.columns)}")
    t = df["t"].to_numpy(dtype=float)
    if t.size < 2:
        raise ValueError(f"{name}: needs at least 2 samples, has {t.size}")
    if not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
        raise ValueError(f"{name}: column 't' must be finite and strictly increasing")
    return t


def _interp_strict(t: np.ndarray, v: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Linear interpolation that is NaN next to a NaN sample and outside [t0, t1]; exact at samples."""
    i = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, t.size - 2)
    t0, t1 = t[i], t[i + 1]
    v0, v1 = v[i], v[i + 1]
    w = (t_new - t0) / (t1 - t0)
    out = v0 + w * (v1 - v0)
    at0 = np.abs(t_new - t0) <= 1e-9
    at1 = np.abs(t_new - t1) <= 1e-9
    out = np.where(at0, v0, np.where(at1, v1, out))
    out[(t_new < t[0] - 1e-9) | (t_new > t[-1] + 1e-9)] = np.nan
    return out


def align_on_common_time(
    sim_df: pd.DataFrame, meas_df: pd.DataFrame, columns: Sequence[str], dt: float = 0.02
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Both tables on the same times ``t = k dt`` within the overlap of their time spans.

    Values are interpolated linearly; a grid time next to a NaN sample stays NaN (gaps are not bridged).

    Args:
        sim_df: simulated table with ``t`` [s] and the columns.
        meas_df: measured table with ``t`` [s] and the columns.
        columns: columns to align (must exist in both).
        dt: grid spacing [s] (0.02 s = the 50 Hz of measured.csv).

    Returns:
        (simulated, measured) with identical ``t`` and the requested columns.

    Raises:
        KeyError: a column is missing (naming the table and the column).
        ValueError: bad ``t`` columns, non-positive ``dt`` or no overlap.
    """
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt}")
    ts = _check_time(sim_df, "simulated table")
    tm = _check_time(meas_df, "measured table")
    for name, df in (("simulated table", sim_df), ("measured table", meas_df)):
        missing = [c for c in columns if c not in df]
        if missing:
            raise KeyError(f"{name}: missing column(s) {missing}; columns: {list(df.columns)}")
    lo, hi = max(ts[0], tm[0]), min(ts[-1], tm[-1])
    if hi < lo:
        raise ValueError(
            f"no common time: simulated [{ts[0]:.3f}, {ts[-1]:.3f}] s, measured [{tm[0]:.3f}, {tm[-1]:.3f}] s"
        )
    k0, k1 = int(np.ceil(lo / dt - 1e-9)), int(np.floor(hi / dt + 1e-9))
    grid = np.arange(k0, k1 + 1) * dt
    if grid.size == 0:
        raise ValueError(f"no grid point t = k * {dt} in the common time [{lo:.4f}, {hi:.4f}] s")
    out = []
    for t, df in ((ts, sim_df), (tm, meas_df)):
        data = {"t": grid}
        for c in columns:
            data[c] = _interp_strict(t, df[c].to_numpy(dtype=float), grid)
        out.append(pd.DataFrame(data))
    return out[0], out[1]


def _scores(a: np.ndarray, b: np.ndarray) -> dict[str, float | int | str]:
    n = n_pairs(a, b)
    if n == 0:
        return {"tic": np.nan, "rmse": np.nan, "bias": np.nan, "n": 0, "status": NO_MEASUREMENT}
    return {"tic": tic(a, b), "rmse": rmse(a, b), "bias": bias(a, b), "n": n, "status": "ok"}


_SCORE_COLUMNS = [
    "experiment",
    "signal",
    "unit",
    "tic",
    "rmse",
    "bias",
    "n",
    "status",
    "noise",
    "tic_floor",
    "accuracy",
]


def _floor(sim: np.ndarray, meas: np.ndarray, noise: float) -> float:
    """:func:`bunker.metrics.accuracy.tic_floor` from the measured RMS over the scored pairs."""
    ok = np.isfinite(sim) & np.isfinite(meas)
    if not ok.any():
        return math.nan
    return tic_floor(noise, float(np.sqrt(np.mean(meas[ok] ** 2))))


def score_table(
    sim_df: pd.DataFrame,
    meas_df: pd.DataFrame,
    columns: Sequence[str],
    experiment: str,
    dt: float = 0.02,
    noise: Mapping[str, float] | None = None,
) -> pd.DataFrame:
    """TIC, RMSE, bias and number of pairs per signal of one experiment, and whether the measurement's
    accuracy lets the TIC mean anything (:mod:`bunker.metrics.accuracy`).

    A signal absent from the measured table, or NaN wherever both overlap, gets ``status`` "no
    measurement" and NaN scores with ``n = 0``. A signal with an entry in ``noise`` gets its TIC floor
    (the TIC of a perfect model against that noise, from the measured RMS over the scored pairs) and
    ``accuracy`` "ok", "receiver-limited" (floor >= :data:`bunker.metrics.accuracy.TIC_FLOOR_LIMIT`)
    or "unknown" (NaN noise); the others are "not assessed".

    Args:
        sim_df: simulated table (``t`` [s] and the columns).
        meas_df: measured table (``t`` [s] and any of the columns).
        columns: signals to score (project column names).
        experiment: experiment name written in each row.
        dt: common time base spacing [s].
        noise: RMS noise of measured signals [unit of the signal] (e.g. from GNSS positions,
            :func:`bunker.data.gnss_quality.noise_from_summary`); NaN: due but unknown.

    Returns:
        One row per signal: experiment, signal, unit, tic [-], rmse, bias (simulated - measured) [unit],
        n [-], status ("ok" or "no measurement"), noise [unit] (NaN if none), tic_floor [-], accuracy.

    Raises:
        KeyError: a signal is missing from the simulated table.
    """
    missing = [c for c in columns if c not in sim_df]
    if missing:
        raise KeyError(f"experiment {experiment!r}: simulated table lacks column(s) {missing}")
    present = [c for c in columns if c in meas_df]
    rows = []
    if present:
        sa, ma = align_on_common_time(sim_df, meas_df, present, dt)
    noise = dict(noise or {})
    for c in columns:
        unit = COLUMNS[c].unit if c in COLUMNS else ""
        e = float(noise.get(c, math.nan))
        floor = math.nan
        if c in present:
            s = _scores(sa[c].to_numpy(), ma[c].to_numpy())
            if c in noise:
                floor = _floor(sa[c].to_numpy(), ma[c].to_numpy(), e)
        else:
            s = {"tic": np.nan, "rmse": np.nan, "bias": np.nan, "n": 0, "status": NO_MEASUREMENT}
        assessed = c in noise and s["status"] == "ok"
        acc = {"noise": e, "tic_floor": floor, "accuracy": accuracy_flag(floor, assessed)}
        rows.append({"experiment": experiment, "signal": c, "unit": unit, **s, **acc})
    return pd.DataFrame(rows, columns=_SCORE_COLUMNS)


def variant_tic(
    df_a: pd.DataFrame, df_b: pd.DataFrame, columns: Sequence[str], dt: float = 0.02
) -> pd.DataFrame:
    """TIC between two simulated variants (e.g. 80 vs 40 track elements) on the common time base.

    ``df_a`` plays the role of the simulated series and ``df_b`` of the reference in eq. (6).

    Returns:
        One row per signal: signal, tic [-], rmse, bias (a - b) [unit], n [-].

    Raises:
        KeyError: a column is missing from either table.
        ValueError: no common time, or a signal NaN everywhere.
    """
    a, b = align_on_common_time(df_a, df_b, columns, dt)
    rows = []
    for c in columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        rows.append(
            {"signal": c, "tic": tic(x, y), "rmse": rmse(x, y), "bias": bias(x, y), "n": n_pairs(x, y)}
        )
    return pd.DataFrame(rows, columns=["signal", "tic", "rmse", "bias", "n"])
