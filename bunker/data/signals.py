"""Pure signal helpers: time grids, gap-aware resampling, derivatives and the derived columns.

Derived columns follow the definitions of :mod:`bunker.columns` (world z up, body FLU, Z-Y-X angles with
pitch positive nose down):

* ``vx, vy`` = d/dt of the RP position ``x, y``; ``speed = sqrt(vx^2 + vy^2)`` (horizontal);
* ``v_forward`` = velocity along the chassis x axis,
  ``cos(pitch) (vx cos(yaw) + vy sin(yaw)) - sin(pitch) vz`` (pitch, vz taken as 0 when unknown);
* ``yaw_rate`` = d/dt of the unwrapped yaw; with no yaw source (or a yaw fused from the GNSS course and
  the IMU rate, ``yaw_rate_from_imu``), the IMU rate about world z,
  ``-sin(pitch) gx + cos(pitch) sin(roll) gy + cos(pitch) cos(roll) gz`` (roll, pitch 0 when unknown);
* ``pitch_rate, roll_rate`` = IMU ``gy, gx`` (body rates) when an IMU is present, else the body rates
  from the Euler-angle rates ``roll_rate = roll' - sin(pitch) yaw'``,
  ``pitch_rate = cos(roll) pitch' + sin(roll) cos(pitch) yaw'``;
* ``long_accel`` = IMU ``ax`` (specific force along body x, the simulated ``imu_ax``) when an IMU is
  present, else ``d v_forward/dt - g sin(pitch)``, the specific force an IMU would have measured.

Derivatives use a Savitzky-Golay filter (default: 0.2 s window, polynomial order 2) on the uniform grid,
applied to each run of finite samples separately; runs shorter than the window use central differences
(:func:`numpy.gradient`), so NaN gaps are never bridged.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import savgol_filter

from bunker.conventions import G_N

DERIVATIVES = ("savgol", "central")
"""Allowed derivative methods."""


def time_grid(t_start: float, t_end: float, dt: float) -> np.ndarray:
    """Multiples of ``dt`` within ``[t_start, t_end]`` (a 1e-9 s tolerance at both ends) [s]."""
    if not dt > 0:
        raise ValueError(f"time step must be positive, got {dt}")
    if t_end < t_start:
        raise ValueError(f"empty time span [{t_start}, {t_end}]")
    k0 = int(np.ceil(t_start / dt - 1e-9))
    k1 = int(np.floor(t_end / dt + 1e-9))
    return np.arange(k0, k1 + 1) * dt


def interp_nan(t_src: np.ndarray, v: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Linear interpolation over the finite samples of ``v``; NaN outside their span."""
    t_src = np.asarray(t_src, dtype=float)
    v = np.asarray(v, dtype=float)
    m = np.isfinite(v)
    out = np.full(np.shape(t_new), np.nan)
    if m.sum() == 0:
        return out
    ts, vs = t_src[m], v[m]
    out = np.interp(t_new, ts, vs)
    out[(t_new < ts[0] - 1e-12) | (t_new > ts[-1] + 1e-12)] = np.nan
    return out


def box_mean(t: np.ndarray, v: np.ndarray, width: float) -> np.ndarray:
    """Centred moving average over ``[t - width/2, t + width/2]`` [s] (NaN samples ignored).

    The window holds as many samples before as after each sample; it shrinks near the ends of the
    record, so a linear signal passes unchanged.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    m = np.isfinite(v)
    cs = np.concatenate([[0.0], np.cumsum(np.where(m, v, 0.0))])
    cn = np.concatenate([[0], np.cumsum(m)])
    eps = 1e-6  # > rounding of epoch times (~2e-7 s), so that both window ends count alike
    lo = np.searchsorted(t, t - width / 2 - eps, side="left")
    hi = np.searchsorted(t, t + width / 2 + eps, side="right")
    # as many samples on each side (truncated at record ends and gaps): no shift of sloped signals
    i = np.arange(t.size)
    k = np.minimum(i - lo, hi - 1 - i)
    lo, hi = i - k, i + k + 1
    n = cn[hi] - cn[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (cs[hi] - cs[lo]) / n
    out[~m] = np.nan
    return out


@dataclass(frozen=True)
class GapReport:
    """A gap of a source on the output time base.

    Attributes:
        start: last valid sample before the gap [s].
        end: first valid sample after the gap [s].
        filled: True when it was bridged by linear interpolation (duration <= the limit), False when the
            output is NaN inside it.
    """

    start: float
    end: float
    filled: bool

    @property
    def duration(self) -> float:
        """Length of the gap [s]."""
        return self.end - self.start

    def to_dict(self) -> dict[str, float | bool]:
        """JSON-serialisable form."""
        return {"start": self.start, "end": self.end, "duration": self.duration, "filled": self.filled}


def resample(
    t_src: np.ndarray,
    columns: Mapping[str, np.ndarray],
    t_new: np.ndarray,
    *,
    max_gap: float,
    antialias: float | None = None,
) -> dict[str, np.ndarray]:
    """Resample columns onto new times, interpolating only across short gaps.

    Between two consecutive finite samples more than ``max(max_gap, 2 * nominal spacing)`` apart the
    output is NaN; shorter holes are bridged linearly. Outside the span of the finite samples the output
    is NaN. Angles must be unwrapped by the caller.

    Args:
        t_src: source times [s], strictly increasing.
        columns: source values per column, same length as ``t_src``.
        t_new: output times [s].
        max_gap: longest hole that is interpolated [s].
        antialias: when given and the source is sampled faster than 1.5 / antialias, a centred moving
            average of this width [s] is applied first (box anti-alias filter before decimation).

    Returns:
        The resampled columns.
    """
    t_src = np.asarray(t_src, dtype=float)
    t_new = np.asarray(t_new, dtype=float)
    nominal = float(np.median(np.diff(t_src))) if t_src.size > 1 else np.inf
    limit = max(max_gap, 2.0 * nominal) if np.isfinite(nominal) else max_gap
    out: dict[str, np.ndarray] = {}
    for name, v in columns.items():
        v = np.asarray(v, dtype=float)
        if antialias is not None and nominal < antialias / 1.5:
            v = box_mean(t_src, v, antialias)
        r = interp_nan(t_src, v, t_new)
        m = np.isfinite(v)
        tv = t_src[m]
        if tv.size > 1:
            idx = np.nonzero(np.diff(tv) > limit)[0]
            lo = np.searchsorted(t_new, tv[idx], side="right")
            hi = np.searchsorted(t_new, tv[idx + 1], side="left")
            for a, b in zip(lo, hi, strict=True):
                r[a:b] = np.nan
        out[name] = r
    return out


def gap_reports(gaps: list[tuple[float, float]], max_gap: float) -> tuple[GapReport, ...]:
    """Classify gaps ``(start, end)`` [s] as filled (duration <= ``max_gap``) or not."""
    return tuple(GapReport(float(a), float(b), bool(b - a <= max_gap)) for a, b in gaps)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index ranges of consecutive True values."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0], strict=True))


def derivative(
    v: np.ndarray, dt: float, *, method: str = "savgol", window: int = 11, polyorder: int = 2
) -> np.ndarray:
    """Time derivative of a uniformly sampled signal with NaN gaps [unit of v / s].

    Args:
        v: samples on a uniform grid.
        dt: grid spacing [s].
        method: ``savgol`` (Savitzky-Golay, ``window`` samples, odd, > ``polyorder``) or ``central``
            (central differences, one-sided at the ends).
        window: Savitzky-Golay window length [samples].
        polyorder: Savitzky-Golay polynomial order [-].
    """
    if method not in DERIVATIVES:
        raise ValueError(f"derivative method must be one of {DERIVATIVES}, got {method!r}")
    if method == "savgol" and (window % 2 == 0 or window <= polyorder):
        raise ValueError(f"Savitzky-Golay window must be odd and > polyorder={polyorder}, got {window}")
    v = np.asarray(v, dtype=float)
    out = np.full(v.shape, np.nan)
    for a, b in _runs(np.isfinite(v)):
        seg = v[a:b]
        if seg.size < 2:
            continue
        if method == "savgol" and seg.size >= window:
            out[a:b] = savgol_filter(seg, window, polyorder, deriv=1, delta=dt, mode="interp")
        else:
            out[a:b] = np.gradient(seg, dt)
    return out


def savgol_samples(window_s: float, dt: float, polyorder: int) -> int:
    """Odd Savitzky-Golay window length [samples] closest to ``window_s`` [s], at least polyorder + 2."""
    n = int(round(window_s / dt))
    n = max(n, polyorder + 2)
    return n if n % 2 == 1 else n + 1


def derive_signals(
    df: pd.DataFrame,
    dt: float,
    *,
    method: str = "savgol",
    window: int = 11,
    polyorder: int = 2,
    windows: Mapping[str, int] | None = None,
    yaw_rate_from_imu: bool = False,
) -> tuple[pd.DataFrame, dict[str, str]]:
    """Add the derived columns to a table on a uniform grid (see the module docstring).

    Args:
        df: column ``t`` [s] (uniform, spacing ``dt``) and any of x, y, z, roll, pitch, yaw, imu_*.
        dt: grid spacing [s].
        method, window, polyorder: derivative settings (:func:`derivative`).
        windows: Savitzky-Golay window [samples] per differentiated column (x, y, z, roll, pitch, yaw,
            v_forward), overriding ``window``; e.g. longer for positions from a 5-10 Hz GNSS.
        yaw_rate_from_imu: take ``yaw_rate`` from the IMU rates even when there is a yaw (a heading
            fused from the GNSS course and the IMU rate, whose slow offset corrections are no rate).

    Returns:
        A new table with the derived columns that the inputs allow, and for each derived column the
        formula used.
    """
    out = df.copy()
    how: dict[str, str] = {}

    win = dict(windows or {})
    win.setdefault("v_forward", max(win.get("x", window), win.get("y", window)))

    def d(name: str) -> np.ndarray:
        n = win.get(name, window)
        return derivative(out[name].to_numpy(float), dt, method=method, window=n, polyorder=polyorder)

    def deriv_of(name: str) -> str:
        if method != "savgol":
            return f"central-difference derivative of {name}"
        return f"savgol derivative of {name} (window {win.get(name, window)} samples, order {polyorder})"

    def col(name: str) -> np.ndarray | None:
        return out[name].to_numpy(float) if name in out else None

    if "x" in out and "y" in out:
        out["vx"], out["vy"] = d("x"), d("y")
        out["speed"] = np.hypot(out["vx"], out["vy"])
        how["vx"], how["vy"] = deriv_of("x"), deriv_of("y")
        how["speed"] = "sqrt(vx^2 + vy^2)"
        if "yaw" in out:
            yaw = out["yaw"].to_numpy(float)
            pitch = col("pitch")
            vz = d("z") if "z" in out else None
            horiz = out["vx"].to_numpy() * np.cos(yaw) + out["vy"].to_numpy() * np.sin(yaw)
            if pitch is not None:
                vzz = vz if vz is not None else 0.0
                out["v_forward"] = np.cos(pitch) * horiz - np.sin(pitch) * vzz
                how["v_forward"] = "cos(pitch) (vx cos(yaw) + vy sin(yaw)) - sin(pitch) vz"
            else:
                out["v_forward"] = horiz
                how["v_forward"] = "vx cos(yaw) + vy sin(yaw) (no pitch source)"
    roll, pitch = col("roll"), col("pitch")
    if "yaw" in out and not (yaw_rate_from_imu and "imu_gz" in out):
        out["yaw_rate"] = d("yaw")
        how["yaw_rate"] = deriv_of("yaw") + " (unwrapped)"
    elif "imu_gz" in out:
        r = roll if roll is not None else 0.0
        p = pitch if pitch is not None else 0.0
        gx = col("imu_gx") if "imu_gx" in out else 0.0
        gy = col("imu_gy") if "imu_gy" in out else 0.0
        out["yaw_rate"] = -np.sin(p) * gx + np.cos(p) * np.sin(r) * gy + np.cos(p) * np.cos(r) * col("imu_gz")
        how["yaw_rate"] = "IMU rate about world z: -sin(pitch) gx + cos(pitch) (sin(roll) gy + cos(roll) gz)"
    yaw_dot = d("yaw") if "yaw" in out else None
    if "imu_gy" in out:
        out["pitch_rate"] = out["imu_gy"]
        how["pitch_rate"] = "IMU gy (body y rate)"
    elif pitch is not None:
        pr = d("pitch")
        if roll is not None and yaw_dot is not None:
            pr = np.cos(roll) * pr + np.sin(roll) * np.cos(pitch) * yaw_dot
            how["pitch_rate"] = f"cos(roll) pitch' + sin(roll) cos(pitch) yaw' ({deriv_of('pitch')})"
        else:
            how["pitch_rate"] = deriv_of("pitch")
        out["pitch_rate"] = pr
    if "imu_gx" in out:
        out["roll_rate"] = out["imu_gx"]
        how["roll_rate"] = "IMU gx (body x rate)"
    elif roll is not None:
        rr = d("roll")
        if pitch is not None and yaw_dot is not None:
            rr = rr - np.sin(pitch) * yaw_dot
            how["roll_rate"] = f"roll' - sin(pitch) yaw' ({deriv_of('roll')})"
        else:
            how["roll_rate"] = deriv_of("roll")
        out["roll_rate"] = rr
    if "imu_ax" in out:
        out["long_accel"] = out["imu_ax"]
        how["long_accel"] = "IMU ax (specific force along body x, as the simulated imu_ax)"
    elif "v_forward" in out:
        p = pitch if pitch is not None else 0.0
        out["long_accel"] = d("v_forward") - G_N * np.sin(p)
        how["long_accel"] = f"{deriv_of('v_forward')} - g sin(pitch)" + (
            "" if pitch is not None else " (pitch = 0)"
        )
    return out, how
