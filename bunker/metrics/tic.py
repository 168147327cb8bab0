"""Agreement measures of a simulated and a measured series: Theil's inequality coefficient and friends.

All functions take two equally long 1-D sequences (simulated first), ignore the pairs where either
value is NaN, and raise ValueError on a length mismatch, on infinite values or when no pair is left.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def paired(simulated: ArrayLike, measured: ArrayLike, what: str = "metric") -> tuple[np.ndarray, np.ndarray]:
    """The pairs (y_i, y_i,m) where both are finite, as two float arrays.

    Raises:
        ValueError: not 1-D, different lengths, infinite values, or no pair without NaN.
    """
    y = np.asarray(simulated, dtype=float)
    ym = np.asarray(measured, dtype=float)
    if y.ndim != 1 or ym.ndim != 1:
        raise ValueError(f"{what}: expected 1-D series, got shapes {y.shape} and {ym.shape}")
    if y.shape != ym.shape:
        raise ValueError(f"{what}: length mismatch: simulated has {y.size} samples, measured {ym.size}")
    if np.isinf(y).any() or np.isinf(ym).any():
        raise ValueError(
            f"{what}: infinite values in the {'simulated' if np.isinf(y).any() else 'measured'} series"
        )
    m = ~(np.isnan(y) | np.isnan(ym))
    if not m.any():
        raise ValueError(f"{what}: no pair without NaN among {y.size} samples")
    return y[m], ym[m]


def tic(simulated: ArrayLike, measured: ArrayLike) -> float:
    """Theil's inequality coefficient U1, eq. (6) of the paper [-].

    ``TIC = sqrt(sum_i (y_i - y_i,m)^2) / (sqrt(sum_i y_i^2) + sqrt(sum_i y_i,m^2))`` with ``y_i``
    simulated and ``y_i,m`` measured, over the pairs where neither is NaN. 0 is a perfect match, 1 the
    worst; the paper calls TIC < 0.3 good agreement. (The 1/n factors of the usual RMS form cancel.)

    Raises:
        ValueError: see :func:`paired`; also when both series are identically zero (0/0).
    """
    y, ym = paired(simulated, measured, "tic")
    den = np.sqrt(np.sum(y**2)) + np.sqrt(np.sum(ym**2))
    if den == 0.0:
        raise ValueError("tic: undefined, both series are identically zero")
    return float(np.sqrt(np.sum((y - ym) ** 2)) / den)


def rmse(simulated: ArrayLike, measured: ArrayLike) -> float:
    """Root-mean-square error ``sqrt(mean((y - y_m)^2))`` [unit of the series]."""
    y, ym = paired(simulated, measured, "rmse")
    return float(np.sqrt(np.mean((y - ym) ** 2)))


def bias(simulated: ArrayLike, measured: ArrayLike) -> float:
    """Mean error ``mean(y - y_m)``, simulated minus measured [unit of the series]."""
    y, ym = paired(simulated, measured, "bias")
    return float(np.mean(y - ym))


def n_pairs(simulated: ArrayLike, measured: ArrayLike) -> int:
    """Number of pairs where neither value is NaN (0 allowed, unlike the metrics)."""
    y = np.asarray(simulated, dtype=float)
    ym = np.asarray(measured, dtype=float)
    if y.shape != ym.shape:
        raise ValueError(f"n_pairs: length mismatch: simulated has {y.size} samples, measured {ym.size}")
    return int(np.sum(~(np.isnan(y) | np.isnan(ym))))
