"""How good is a GNSS fix, and is it good enough for a TIC? (issue 17, docs/model.md §12.4)

The paper's outdoor receiver is an RTK GNSS with 7 mm horizontal standard deviation; a TIC of ``vx``,
``vy`` against its positions measures the model. A recording from a non-RTK receiver (SBAS, about 1 m)
gives velocities whose noise is as large as the signal: their TIC measures the receiver. This module

1. **classifies every fix** (:data:`FIX_TYPES`) from the ``sensor_msgs/NavSatFix`` status (and its
   covariance) or the NMEA GGA quality,
2. gives each fix a **horizontal standard deviation** ``gnss_sigma_h_m`` [m, per horizontal axis], from
   the first available of: the NavSatFix ``position_covariance`` (type APPROXIMATED, DIAGONAL_KNOWN or
   KNOWN): ``sqrt((c_EE + c_NN) / 2)``; an NMEA GST sentence (latitude and longitude error 1-sigma);
   the GGA HDOP x :data:`EPE_M` of the fix type; :data:`EPE_M` alone (HDOP taken as 1),
3. **summarises** a stream (:func:`accuracy_summary`: fraction of fixes per type, median and 95th
   percentile sigma, the accuracy class of :data:`ACCURACY_CLASSES`) for ``preprocess.json``,
4. turns sigma into the **noise of each position-derived signal** (:func:`signal_noise`), from which
   scoring computes the **TIC floor** (:func:`bunker.metrics.accuracy.tic_floor`): the TIC a perfect
   model would score against that noise alone.

Per-fix columns of a GNSS recording (beside x, y, z, ``fix_quality``):

* ``gnss_fix_type``: one of :data:`FIX_TYPES` [-];
* ``gnss_sigma_h_m``: horizontal standard deviation per axis [m] (NaN when unknown);
* ``gnss_sigma_source``: ``covariance``, ``gst``, ``hdop`` or ``fix_type`` [-].

**The rule** (scoring: :mod:`bunker.metrics.accuracy`): positions are taken to carry independent
(white) errors of standard deviation sigma (the median ``gnss_sigma_h_m``) per axis at the fix rate.
Velocities are their derivative as :mod:`bunker.data.preprocess` computes it (linear interpolation to
the grid, Savitzky-Golay derivative over the window); the chain is linear, so its white-noise gain ``g``
(:func:`derivative_noise_gain`) gives ``sigma_v = g sigma``; ``g`` is close to the least-squares slope
over the ``n`` fixes of the window, ``sqrt(12 / (n (n^2 - 1))) / dt_fix`` (:func:`slope_noise_gain`;
``sqrt(2) / dt_fix`` for consecutive fixes); an acceleration differentiates once more (``g^2``,
approximate). A perfect model ``s`` against ``m = s + noise`` of RMS ``e`` scores ``TIC = e / (rms(s) +
rms(m))`` with ``rms(s) = sqrt(rms(m)^2 - e^2)``: the floor, from the measured RMS. A TIC whose floor
is at least :data:`bunker.metrics.accuracy.TIC_FLOOR_LIMIT` (0.1) is marked ``receiver-limited``: the
receiver, not the model, decides it. Errors of a non-RTK receiver are correlated in time (slow wander),
so for velocities the white-noise figure is an upper bound and for positions it is the actual scale.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

FIX_TYPES: tuple[str, ...] = (
    "rtk_fixed",
    "rtk_float",
    "rtk",
    "sbas",
    "single",
    "dead_reckoning",
    "other",
    "no_fix",
)
"""Fix types, best first. ``rtk``: RTK, fixed or float not told (NavSatFix GBAS_FIX without
covariance); ``sbas``: SBAS or code-differential (NavSatFix SBAS_FIX, GGA 2 DGPS); ``single``: a
stand-alone fix (NavSatFix STATUS_FIX, GGA 1 GPS and 3 PPS); ``other``: GGA 7 (manual input), 8
(simulator) and unknown codes."""

EPE_M: dict[str, float] = {
    "rtk_fixed": 0.01,
    "rtk_float": 0.3,
    "rtk": 0.02,
    "sbas": 1.0,
    "single": 4.0,
    "dead_reckoning": math.nan,
    "other": math.nan,
    "no_fix": math.nan,
}
"""Horizontal standard deviation per axis at HDOP 1 by fix type [m] (sigma = HDOP x EPE, the
convention of ros-drivers/nmea_navsat_driver, whose defaults are 0.02 m for RTK fixed and 4.0 m for a
GPS fix). RTK fixed: the paper's receiver (7 mm + 1 ppm, sect. 3.2), rounded up; RTK float: decimetres
(assumed; the simulator uses 0.2 m); ``rtk`` unknown fixed/float: nmea_navsat_driver's RTK fixed value
(drivers report GBAS_FIX for both, most of the time fixed); SBAS/DGPS: 1 m (assumed; issue 17's SBAS
receiver reported 0.81 m^2, 0.9 m); single: nmea_navsat_driver's 4 m. NaN: no meaningful figure."""

RTK_FIXED_MAX_SIGMA_M = 0.05
"""A NavSatFix GBAS_FIX whose covariance gives sigma up to this [m] is RTK fixed, above it RTK float."""

NAVSAT_STATUS: dict[int, str] = {-1: "no_fix", 0: "single", 1: "sbas", 2: "rtk"}
"""``sensor_msgs/NavSatStatus.status`` -> fix type (GBAS_FIX = 2 is refined by the covariance)."""

GGA_QUALITY: dict[int, str] = {
    0: "no_fix",
    1: "single",
    2: "sbas",
    3: "single",
    4: "rtk_fixed",
    5: "rtk_float",
    6: "dead_reckoning",
    7: "other",
    8: "other",
}
"""NMEA GGA fix quality -> fix type."""

COVARIANCE_UNKNOWN = 0
"""``NavSatFix.position_covariance_type`` without a usable covariance (APPROXIMATED 1, DIAGONAL_KNOWN 2
and KNOWN 3 are used)."""

ACCURACY_CLASSES: tuple[tuple[str, float], ...] = (
    ("centimetre", 0.05),
    ("decimetre", 0.5),
    ("metre", math.inf),
)
"""Accuracy class of a stream by its median sigma: the first whose bound [m] is not exceeded."""

SIGMA_SOURCES = ("covariance", "gst", "hdop", "fix_type")
"""Where a fix's sigma came from, most direct first."""

POSITION_SIGNALS = ("x", "y")
"""Measured columns that are the GNSS positions (noise sigma) [m]."""
VELOCITY_SIGNALS = ("vx", "vy", "speed", "v_forward")
"""Measured columns differentiated once from the positions (noise g sigma) [m/s]."""
ACCELERATION_SIGNALS = ("long_accel",)
"""Measured columns differentiated twice when no IMU gives them (noise g^2 sigma, approximate) [m/s^2]."""


def navsat_sigma_h(cov_ee: float, cov_nn: float, cov_type: int) -> float:
    """Horizontal standard deviation per axis from a NavSatFix covariance [m], NaN when unknown.

    Args:
        cov_ee: ``position_covariance[0]``, the east variance [m^2].
        cov_nn: ``position_covariance[4]``, the north variance [m^2].
        cov_type: ``position_covariance_type`` (0 unknown, 1 approximated, 2 diagonal known, 3 known).
    """
    if cov_type == COVARIANCE_UNKNOWN or not (cov_ee > 0 and cov_nn > 0):
        return math.nan
    if not (math.isfinite(cov_ee) and math.isfinite(cov_nn)):
        return math.nan
    return math.sqrt(0.5 * (cov_ee + cov_nn))


def navsat_fix_type(status: int, sigma_h: float) -> str:
    """Fix type of a NavSatFix: :data:`NAVSAT_STATUS`, GBAS_FIX split by :data:`RTK_FIXED_MAX_SIGMA_M`."""
    kind = NAVSAT_STATUS.get(int(status), "other")
    if kind == "rtk" and math.isfinite(sigma_h):
        return "rtk_fixed" if sigma_h <= RTK_FIXED_MAX_SIGMA_M else "rtk_float"
    return kind


def gga_fix_type(quality: int) -> str:
    """Fix type of an NMEA GGA quality (:data:`GGA_QUALITY`; unknown codes are ``other``)."""
    return GGA_QUALITY.get(int(quality), "other")


def fix_sigma(
    fix_type: Sequence[str],
    *,
    covariance: Sequence[float] | None = None,
    gst: Sequence[float] | None = None,
    hdop: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-fix sigma [m] and its source (:data:`SIGMA_SOURCES`), first available per fix.

    Args:
        fix_type: fix types (:data:`FIX_TYPES`), one per fix.
        covariance: sigma from the NavSatFix covariance [m] (NaN where unknown), or None.
        gst: sigma from NMEA GST [m] (NaN where absent), or None.
        hdop: GGA horizontal dilution of precision [-] (NaN where absent), or None.

    Returns:
        (sigma [m], source) arrays; sigma is NaN only where the fix type has no :data:`EPE_M`.
    """
    kinds = list(fix_type)
    epe = np.array([EPE_M.get(k, math.nan) for k in kinds], dtype=float)
    n = len(kinds)
    sigma = epe.copy()
    source = np.full(n, "fix_type", dtype=object)
    if hdop is not None:
        h = np.asarray(hdop, dtype=float)
        ok = np.isfinite(h) & (h > 0) & np.isfinite(epe)
        sigma[ok], source[ok] = h[ok] * epe[ok], "hdop"
    for name, values in (("gst", gst), ("covariance", covariance)):
        if values is not None:
            v = np.asarray(values, dtype=float)
            ok = np.isfinite(v) & (v > 0)
            sigma[ok], source[ok] = v[ok], name
    return sigma, source


def quality_columns(fix_type: Sequence[str], sigma: np.ndarray, source: np.ndarray) -> dict[str, Any]:
    """The per-fix columns ``gnss_fix_type``, ``gnss_sigma_h_m`` and ``gnss_sigma_source``."""
    return {
        "gnss_fix_type": np.asarray(list(fix_type), dtype=object),
        "gnss_sigma_h_m": np.asarray(sigma, dtype=float),
        "gnss_sigma_source": np.asarray(source, dtype=object),
    }


def accuracy_class(sigma_m: float) -> str:
    """``centimetre``, ``decimetre`` or ``metre`` (:data:`ACCURACY_CLASSES`), ``unknown`` for NaN."""
    if not math.isfinite(sigma_m):
        return "unknown"
    return next(name for name, bound in ACCURACY_CLASSES if sigma_m <= bound)


def accuracy_summary(table: pd.DataFrame) -> dict[str, Any]:
    """Summary of a GNSS stream's per-fix quality columns for ``preprocess.json``.

    Args:
        table: a GNSS recording's table with ``gnss_fix_type`` and ``gnss_sigma_h_m``
            (``gnss_sigma_source`` optional).

    Returns:
        ``n_fixes``, ``fix_types`` (fraction of fixes per type, in :data:`FIX_TYPES` order, types
        present only), ``main_fix_type`` (the most frequent), ``sigma_h_m`` (median, p95, max over the
        fixes with a sigma [m]), ``sigma_sources`` (count per source), ``accuracy_class`` (of the median).

    Raises:
        KeyError: the table lacks the quality columns.
    """
    for c in ("gnss_fix_type", "gnss_sigma_h_m"):
        if c not in table:
            raise KeyError(f"GNSS table lacks column {c!r}; columns: {list(table.columns)}")
    kinds = table["gnss_fix_type"].astype(str)
    n = len(kinds)
    counts = kinds.value_counts()
    fractions = {k: float(counts[k]) / n for k in FIX_TYPES if k in counts}
    fractions.update({k: float(v) / n for k, v in counts.items() if k not in FIX_TYPES})
    sig = table["gnss_sigma_h_m"].to_numpy(float)
    sig = sig[np.isfinite(sig)]
    stats = (
        {"median": float(np.median(sig)), "p95": float(np.percentile(sig, 95)), "max": float(sig.max())}
        if sig.size
        else {"median": None, "p95": None, "max": None}
    )
    sources = (
        {str(k): int(v) for k, v in table["gnss_sigma_source"].astype(str).value_counts().items()}
        if "gnss_sigma_source" in table
        else {}
    )
    main = max(fractions, key=lambda k: fractions[k]) if fractions else None
    median = stats["median"] if stats["median"] is not None else math.nan
    return {
        "n_fixes": n,
        "fix_types": fractions,
        "main_fix_type": main,
        "sigma_h_m": stats,
        "sigma_sources": sources,
        "accuracy_class": accuracy_class(median),
    }


def slope_noise_gain(n_fixes: int) -> float:
    """Noise of a least-squares slope over ``n_fixes`` equally spaced white samples, per sigma and
    spacing: ``sqrt(12 / (n (n^2 - 1)))`` [-] (``sqrt(2)`` for 2 samples).

    Raises:
        ValueError: fewer than 2 samples.
    """
    if n_fixes < 2:
        raise ValueError(f"a slope needs at least 2 samples, got {n_fixes}")
    return math.sqrt(12.0 / (n_fixes * (n_fixes**2 - 1)))


def derivative_noise_gain(
    fix_rate_hz: float, dt: float, *, method: str = "savgol", window: int = 11, polyorder: int = 2
) -> float:
    """Noise of the preprocessed derivative of positions, per unit of white position noise [1/s].

    The chain of :mod:`bunker.data.preprocess`: fixes at ``fix_rate_hz`` interpolated linearly onto the
    grid of spacing ``dt``, then :func:`bunker.data.signals.derivative` (``method``, ``window``
    samples, ``polyorder``). The chain is linear: the response to each fix's unit impulse gives the
    variance at every grid point; the result is its RMS over one fix interval. Close to
    :func:`slope_noise_gain` of the fixes within the window divided by the fix spacing.

    Args:
        fix_rate_hz: fix rate [Hz].
        dt: grid spacing [s].
        method: the derivative's method.
        window: the derivative's window.
        polyorder: the derivative's polynomial order.
    """
    from bunker.data.signals import derivative

    dt_fix = 1.0 / fix_rate_hz
    span = (window + 2) * dt if method == "savgol" else 2 * dt
    k = int(math.ceil(span / dt_fix)) + 3
    fixes = np.arange(-k, k + 1) * dt_fix
    grid = np.arange(int(np.floor(fixes[0] / dt)), int(np.ceil(fixes[-1] / dt)) + 1) * dt
    grid = grid[(grid >= fixes[0]) & (grid <= fixes[-1])]
    eye = np.eye(fixes.size)
    resp = np.column_stack(
        [
            derivative(np.interp(grid, fixes, eye[i]), dt, method=method, window=window, polyorder=polyorder)
            for i in range(fixes.size)
        ]
    )
    mid = (grid >= 0.0) & (grid < dt_fix)
    return float(np.sqrt(np.mean(np.sum(resp[mid] ** 2, axis=1))))


def signal_noise(sigma_h_m: float, gain_per_s: float, columns: Iterable[str]) -> dict[str, dict[str, Any]]:
    """Noise standard deviation of each position-derived signal (the module's rule).

    Args:
        sigma_h_m: horizontal standard deviation per axis [m] (NaN: unknown).
        gain_per_s: :func:`derivative_noise_gain` of the preprocessing [1/s].
        columns: measured columns that come from the GNSS positions; those of :data:`POSITION_SIGNALS`,
            :data:`VELOCITY_SIGNALS` and :data:`ACCELERATION_SIGNALS` get an entry.

    Returns:
        ``{column: {"sigma": noise [unit of the column] or None, "how": formula}}``.
    """
    known = math.isfinite(sigma_h_m)
    out: dict[str, dict[str, Any]] = {}
    for c in columns:
        if c in POSITION_SIGNALS:
            value, how = sigma_h_m, "sigma_h"
        elif c in VELOCITY_SIGNALS:
            value, how = sigma_h_m * gain_per_s, f"sigma_h g, g = {gain_per_s:.4g} 1/s (derivative gain)"
        elif c in ACCELERATION_SIGNALS:
            value, how = sigma_h_m * gain_per_s**2, f"sigma_h g^2 (approximate), g = {gain_per_s:.4g} 1/s"
        else:
            continue
        out[c] = {"sigma": float(value) if known else None, "how": how}
    return out


RULE = (
    "noise of x, y = sigma_h (median per-axis sigma of the fixes); of vx, vy, speed, v_forward = sigma_h g, "
    "g = white-noise gain of interpolation + derivative (~ sqrt(12 / (n (n^2 - 1))) / dt_fix over the n "
    "fixes of the window); scoring: bunker.metrics.accuracy.tic_floor"
)
"""The rule of the module docstring in one line (``preprocess.json``, score warnings)."""


def stream_accuracy(
    table: pd.DataFrame, fix_rate_hz: float | None, columns: Iterable[str], gain_per_s: float | None
) -> dict[str, Any]:
    """``gnss_accuracy`` of ``preprocess.json``: :func:`accuracy_summary` of the stream, the measured
    columns that come from its positions and their noise (:func:`signal_noise`).

    Args:
        table: the GNSS recording's table (with the per-fix quality columns).
        fix_rate_hz: its nominal fix rate [Hz] (None: a single fix).
        columns: measured columns derived from its positions (empty when a pose stream gives them).
        gain_per_s: :func:`derivative_noise_gain` of the preprocessing [1/s] (None: no derivatives).
    """
    out = accuracy_summary(table)
    cols = list(columns)
    median = out["sigma_h_m"]["median"]
    sigma = float(median) if median is not None else math.nan
    out["used_for"] = cols
    out["fix_rate_hz"] = fix_rate_hz
    out["derivative_gain_per_s"] = gain_per_s
    out["signal_noise"] = signal_noise(sigma, gain_per_s, cols) if gain_per_s and cols else {}
    out["rule"] = RULE
    return out


def noise_from_summary(summary: Mapping[str, Any] | None) -> dict[str, float]:
    """Per-signal noise [unit of the signal] from ``preprocess.json`` (its ``gnss_accuracy``); NaN for
    a GNSS-derived signal of unknown sigma; empty when no signal comes from GNSS positions."""
    acc = (summary or {}).get("gnss_accuracy") or {}
    out: dict[str, float] = {}
    for c, v in (acc.get("signal_noise") or {}).items():
        s = v.get("sigma") if isinstance(v, Mapping) else None
        out[str(c)] = float(s) if s is not None else math.nan
    return out


def describe_accuracy(summary: Mapping[str, Any] | None) -> str:
    """One line on the GNSS of a ``preprocess.json``, e.g. ``metre: sbas (100% of fixes), median sigma
    0.90 m, positions used`` ; "" when it has no GNSS stream."""
    acc = (summary or {}).get("gnss_accuracy")
    if not acc:
        return ""
    main = acc.get("main_fix_type")
    share = (acc.get("fix_types") or {}).get(main, 0.0)
    med = (acc.get("sigma_h_m") or {}).get("median")
    sigma = f"median sigma {med:.3g} m" if med is not None else "sigma unknown"
    used = "positions used" if acc.get("used_for") else "positions not used"
    return f"{acc.get('accuracy_class')}: {main} ({100 * share:.0f}% of fixes), {sigma}, {used}"


__all__ = [
    "ACCURACY_CLASSES",
    "EPE_M",
    "FIX_TYPES",
    "GGA_QUALITY",
    "NAVSAT_STATUS",
    "accuracy_class",
    "accuracy_summary",
    "derivative_noise_gain",
    "describe_accuracy",
    "fix_sigma",
    "gga_fix_type",
    "navsat_fix_type",
    "navsat_sigma_h",
    "noise_from_summary",
    "quality_columns",
    "signal_noise",
    "slope_noise_gain",
    "stream_accuracy",
]
