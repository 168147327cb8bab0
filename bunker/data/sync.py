"""Clock and frame alignment: pure functions of arrays.

* :func:`estimate_clock_offset`: offset between two clocks from the cross-correlation of one signal seen
  by both (e.g. the yaw rate from the IMU and from VICON).
* :func:`find_onset`: the first time a motion signal (sprocket speed, speed, command) exceeds a
  threshold, used to put the measured start of motion where the simulation's input starts moving.
* :func:`frame_alignment` / :func:`apply_frame_alignment`: the planar rotation about world z and
  translation that map the measured initial pose onto the simulation's initial pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import correlate, correlation_lags

from bunker.data.signals import interp_nan


@dataclass(frozen=True)
class ClockOffset:
    """Result of :func:`estimate_clock_offset`.

    Attributes:
        offset: seconds to **add** to the other clock to express it on the reference clock [s].
        correlation: normalised cross-correlation at the peak (1 = identical shape) [-].
        overlap: duration over which the signals overlap at that offset [s].
    """

    offset: float
    correlation: float
    overlap: float


def estimate_clock_offset(
    t_ref: np.ndarray,
    x_ref: np.ndarray,
    t_other: np.ndarray,
    x_other: np.ndarray,
    *,
    dt: float = 0.005,
    search: tuple[float, float] | None = None,
    min_overlap: float = 0.5,
) -> ClockOffset:
    """Clock offset between two recordings of the same signal, by cross-correlation.

    Both signals are resampled on ``dt`` grids, made zero-mean (NaN -> 0), and correlated at every lag;
    the correlation is normalised by the signal energies over the overlapping part. The peak is refined
    to sub-sample precision with a parabola through the three best lags.

    Args:
        t_ref, x_ref: reference clock times [s] and signal.
        t_other, x_other: other clock times [s] and the same signal (same unit).
        dt: correlation grid spacing [s].
        search: allowed range of offsets ``(lo, hi)`` [s]; None allows any offset with enough overlap.
        min_overlap: minimum overlap as a fraction of the shorter record [-].

    Returns:
        The offset such that ``t_other + offset`` is on the reference clock.

    Raises:
        ValueError: fewer than 3 finite samples in a signal, no lag with enough overlap in the search
            range, or a signal without variation.
    """
    ta = np.arange(t_ref[0], t_ref[-1] + dt / 2, dt)
    tb = np.arange(t_other[0], t_other[-1] + dt / 2, dt)
    a = interp_nan(np.asarray(t_ref, float), np.asarray(x_ref, float), ta)
    b = interp_nan(np.asarray(t_other, float), np.asarray(x_other, float), tb)
    ma, mb = np.isfinite(a), np.isfinite(b)
    if ma.sum() < 3 or mb.sum() < 3:
        raise ValueError("clock offset: each signal needs at least 3 finite samples")
    a0 = np.where(ma, a - a[ma].mean(), 0.0)
    b0 = np.where(mb, b - b[mb].mean(), 0.0)
    if not (np.any(a0 != 0) and np.any(b0 != 0)):
        raise ValueError("clock offset: a signal is constant; cross-correlation is undefined")
    c = correlate(a0, b0, mode="full", method="fft")
    ea = correlate(a0**2, mb.astype(float), mode="full", method="fft")
    eb = correlate(ma.astype(float), b0**2, mode="full", method="fft")
    ov = correlate(ma.astype(float), mb.astype(float), mode="full", method="fft")
    lags = correlation_lags(a0.size, b0.size, mode="full")
    offsets = ta[0] + lags * dt - tb[0]
    ok = ov >= min_overlap * min(ma.sum(), mb.sum()) - 0.5
    if search is not None:
        ok &= (offsets >= search[0]) & (offsets <= search[1])
    with np.errstate(invalid="ignore", divide="ignore"):
        r = c / np.sqrt(np.clip(ea, 0, None) * np.clip(eb, 0, None))
    r = np.where(ok & np.isfinite(r), r, -np.inf)
    k = int(np.argmax(r))
    if not np.isfinite(r[k]):
        raise ValueError("clock offset: no lag with enough overlap in the search range")
    frac = 0.0
    if 0 < k < r.size - 1 and np.isfinite(r[k - 1]) and np.isfinite(r[k + 1]):
        den = r[k - 1] - 2 * r[k] + r[k + 1]
        if den < 0:
            frac = float(np.clip(0.5 * (r[k - 1] - r[k + 1]) / den, -0.5, 0.5))
    return ClockOffset(
        offset=float(offsets[k] + frac * dt), correlation=float(r[k]), overlap=float(ov[k] * dt)
    )


def find_onset(t: np.ndarray, signal: np.ndarray, threshold: float, *, min_duration: float = 0.0) -> float:
    """First time ``|signal|`` rises above ``threshold`` and stays above it for ``min_duration``.

    The crossing time is interpolated linearly between the last sample below and the first above.
    NaN samples count as below the threshold.

    Args:
        t: times [s], increasing.
        signal: the motion signal (e.g. sprocket speed [rad/s] or speed [m/s]).
        threshold: level in the unit of ``signal`` (> 0).
        min_duration: how long the signal must stay above the threshold [s].

    Returns:
        The onset time [s].

    Raises:
        ValueError: non-positive threshold, or the signal never stays above it (the message gives the
            maximum of ``|signal|``).
    """
    if not threshold > 0:
        raise ValueError(f"onset threshold must be positive, got {threshold}")
    t = np.asarray(t, dtype=float)
    s = np.abs(np.asarray(signal, dtype=float))
    above = np.nan_to_num(s, nan=0.0) > threshold
    d = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]
    for i0, i1 in zip(starts, ends, strict=True):
        if t[i1 - 1] - t[i0] >= min_duration:
            if i0 == 0 or not np.isfinite(s[i0 - 1]):
                return float(t[i0])
            s0, s1 = s[i0 - 1], s[i0]
            return float(t[i0 - 1] + (threshold - s0) / (s1 - s0) * (t[i0] - t[i0 - 1]))
    peak = np.nanmax(s) if np.isfinite(s).any() else np.nan
    raise ValueError(
        f"no motion onset: |signal| never exceeds {threshold} for {min_duration} s "
        f"(max |signal| = {peak:.4g})"
    )


@dataclass(frozen=True)
class FrameAlignment:
    """Planar rigid transform ``p' = R_z(rotation) (p - initial_xy) + target_xy``, ``yaw' = yaw + rotation``.

    Attributes:
        rotation: rotation about world z [rad] (0 when no yaw target is given).
        initial: measured initial pose (x [m], y [m], yaw [rad] or None).
        target: simulation initial pose (x [m], y [m], yaw [rad] or None).
    """

    rotation: float
    initial: tuple[float, float, float | None]
    target: tuple[float, float, float | None]

    def to_dict(self) -> dict[str, object]:
        """JSON-serialisable form."""
        return {"rotation": self.rotation, "initial": list(self.initial), "target": list(self.target)}


def initial_pose(
    t: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray | None, window: float
) -> tuple[float, float, float | None]:
    """Mean pose over the first ``window`` seconds of finite samples (circular mean for yaw).

    Raises:
        ValueError: no finite position sample.
    """
    t = np.asarray(t, float)
    m = np.isfinite(x) & np.isfinite(y)
    if not m.any():
        raise ValueError("initial pose: no finite position sample")
    t0 = t[m][0]
    w = m & (t <= t0 + window)
    yaw0 = None
    if yaw is not None:
        wy = w & np.isfinite(yaw)
        if wy.any():
            yaw0 = float(np.arctan2(np.sin(yaw[wy]).mean(), np.cos(yaw[wy]).mean()))
            # keep the branch of the unwrapped measurement
            yaw0 += 2 * np.pi * np.round((yaw[wy][0] - yaw0) / (2 * np.pi))
    return float(np.mean(x[w])), float(np.mean(y[w])), yaw0


def frame_alignment(
    initial: tuple[float, float, float | None], target: tuple[float, float, float | None]
) -> FrameAlignment:
    """The transform taking the measured initial pose to the target (simulation) initial pose.

    Raises:
        ValueError: a target yaw is given but the measured initial yaw is unknown.
    """
    if target[2] is not None and initial[2] is None:
        raise ValueError("frame alignment: initial_pose has a yaw but no source provides the yaw")
    rot = 0.0 if target[2] is None else float(target[2] - initial[2])  # type: ignore[operator]
    return FrameAlignment(rotation=rot, initial=initial, target=target)


def apply_frame_alignment(
    fa: FrameAlignment, x: np.ndarray, y: np.ndarray, yaw: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Apply a :class:`FrameAlignment` to positions [m] and yaw [rad]."""
    c, s = np.cos(fa.rotation), np.sin(fa.rotation)
    dx, dy = np.asarray(x, float) - fa.initial[0], np.asarray(y, float) - fa.initial[1]
    x2 = c * dx - s * dy + fa.target[0]
    y2 = s * dx + c * dy + fa.target[1]
    yaw2 = None if yaw is None else np.asarray(yaw, float) + fa.rotation
    return x2, y2, yaw2
