"""Pure preprocessing helpers: onset, clock offset, frame alignment, resampling, derivatives."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bunker.data.signals import derivative, derive_signals, interp_nan, resample, savgol_samples, time_grid
from bunker.data.sync import (
    apply_frame_alignment,
    estimate_clock_offset,
    find_onset,
    frame_alignment,
    initial_pose,
)


def test_find_onset_interpolates_and_ignores_spikes():
    t = np.arange(0.0, 5.0, 0.02)
    s = np.clip(t - 2.0, 0.0, None) * 2.0  # ramp from 2 s, crosses 0.5 at 2.25 s
    s[50] = 10.0  # a 1-sample spike at 1.0 s
    assert find_onset(t, s, 0.5, min_duration=0.1) == pytest.approx(2.25)
    assert find_onset(t, s, 0.5) == pytest.approx(t[49] + (0.5 / 10.0) * 0.02)
    assert find_onset(t, -s, 0.5, min_duration=0.1) == pytest.approx(2.25)  # |signal|
    with pytest.raises(ValueError, match=r"never exceeds 100.*max \|signal\| = 10"):
        find_onset(t, s, 100.0)
    with pytest.raises(ValueError, match="threshold must be positive"):
        find_onset(t, s, 0.0)


def test_estimate_clock_offset_recovers_known_offset():
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 30.0, 0.01)
    w = np.sin(0.7 * t) * (t > 5) + 0.5 * np.sin(2.3 * t + 1) * (t > 12)
    ti = np.arange(2.0, 25.0, 0.005)
    wi = np.interp(ti, t, w) + rng.normal(0, 0.02, ti.size)
    offset = 123.4567  # other clock reads true time - offset
    est = estimate_clock_offset(t, w, ti - offset, wi)
    assert est.offset == pytest.approx(offset, abs=2e-3)
    assert est.correlation > 0.95
    est = estimate_clock_offset(t, w, ti - offset, wi, search=(120.0, 125.0))
    assert est.offset == pytest.approx(offset, abs=2e-3)
    with pytest.raises(ValueError, match="no lag"):
        estimate_clock_offset(t, w, ti - offset, wi, search=(0.0, 1.0), min_overlap=0.99)
    with pytest.raises(ValueError, match="constant"):
        estimate_clock_offset(t, np.ones_like(t), ti, wi)


def test_frame_alignment_maps_initial_pose():
    t = np.arange(0.0, 3.0, 0.02)
    yaw = 0.8 + 0.3 * t
    x = 2.0 + np.cumsum(np.cos(yaw)) * 0.01
    y = -1.0 + np.cumsum(np.sin(yaw)) * 0.01
    init = initial_pose(t, x, y, yaw, window=0.001)  # the first sample only
    fa = frame_alignment(init, (0.0, 0.0, 0.0))
    x2, y2, yaw2 = apply_frame_alignment(fa, x, y, yaw)
    assert (x2[0], y2[0], yaw2[0]) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    # distances and relative headings preserved
    assert np.hypot(np.diff(x2), np.diff(y2)) == pytest.approx(np.hypot(np.diff(x), np.diff(y)))
    assert np.arctan2(y2[-1] - y2[0], x2[-1] - x2[0]) == pytest.approx(
        np.arctan2(y[-1] - y[0], x[-1] - x[0]) - 0.8
    )
    only_xy = frame_alignment((init[0], init[1], None), (5.0, 6.0, None))
    x3, y3, _ = apply_frame_alignment(only_xy, x, y)
    assert (x3[0], y3[0]) == pytest.approx((5.0, 6.0)) and fa.rotation == pytest.approx(-0.8)
    with pytest.raises(ValueError, match="no source provides the yaw"):
        frame_alignment((0.0, 0.0, None), (0.0, 0.0, 1.0))
    # an unwrapped yaw beyond pi: the circular mean stays on the measured branch
    _, _, y0 = initial_pose(t[:3], x[:3], y[:3], np.array([9.42, 9.43, 9.44]), window=1.0)
    assert y0 == pytest.approx(9.43, abs=1e-9)


def test_resample_fills_short_gaps_only():
    t = np.arange(0.0, 10.0, 0.01)
    keep = ~(((t > 2.0) & (t < 2.05)) | ((t > 5.0) & (t < 5.6)))
    ts, v = t[keep], 3.0 * t[keep]
    grid = time_grid(-1.0, 11.0, 0.02)
    assert grid[0] == pytest.approx(-1.0) and np.allclose(np.diff(grid), 0.02)
    out = resample(ts, {"v": v}, grid, max_gap=0.1)["v"]
    inside = (grid >= 0) & (grid <= ts[-1])
    assert np.all(np.isnan(out[~inside]))
    long_gap = (grid > 5.0 + 1e-9) & (grid < 5.6 - 1e-9)
    assert np.all(np.isnan(out[long_gap]))
    ok = inside & ~long_gap
    assert np.allclose(out[ok], 3.0 * grid[ok])  # short gap bridged linearly
    # box anti-alias for a faster source keeps a linear signal unchanged
    out_aa = resample(ts, {"v": v}, grid, max_gap=0.1, antialias=0.02)["v"]
    assert np.allclose(out_aa[ok & (grid > 0.1) & (grid < 9.8)], out[ok & (grid > 0.1) & (grid < 9.8)])
    assert np.all(np.isnan(interp_nan(ts, np.full(ts.size, np.nan), grid)))


def test_derivative_savgol_and_nan_runs():
    dt = 0.02
    t = np.arange(0.0, 4.0, dt)
    v = np.sin(t)
    d = derivative(v, dt, window=savgol_samples(0.2, dt, 2))
    assert np.max(np.abs(d - np.cos(t))[5:-5]) < 1.5e-3
    assert np.max(np.abs(d - np.cos(t))) < 5e-3  # polynomial fit at the record ends
    v[100:110] = np.nan
    d = derivative(v, dt, method="central")
    assert np.all(np.isnan(d[100:110])) and np.isfinite(d[:100]).all() and np.isfinite(d[110:]).all()
    with pytest.raises(ValueError, match="derivative method"):
        derivative(v, dt, method="spline")
    with pytest.raises(ValueError, match="odd"):
        derivative(v, dt, window=10)


def test_derive_signals_on_a_circle():
    dt = 0.02
    t = np.arange(0.0, 6.0, dt)
    V, W = 0.5, 0.5
    yaw = 0.3 + W * t
    x = (V / W) * np.sin(yaw)
    y = -(V / W) * np.cos(yaw)
    pitch = 0.05 * np.ones_like(t)
    df = pd.DataFrame({"t": t, "x": x, "y": y, "yaw": yaw, "pitch": pitch})
    out, how = derive_signals(df, dt, window=11, polyorder=2)
    core = slice(10, -10)
    assert out["speed"].to_numpy()[core] == pytest.approx(V, abs=5e-4)  # Savitzky-Golay bias on curvature
    assert out["yaw_rate"].to_numpy()[core] == pytest.approx(W, abs=1e-6)
    assert out["vx"].to_numpy()[core] == pytest.approx(V * np.cos(yaw[core]), abs=5e-4)
    assert out["v_forward"].to_numpy()[core] == pytest.approx(V * np.cos(0.05), abs=5e-4)
    assert out["pitch_rate"].to_numpy()[core] == pytest.approx(0.0, abs=1e-9)
    # long_accel without an IMU: d(v_forward)/dt - g sin(pitch)
    assert out["long_accel"].to_numpy()[core] == pytest.approx(-9.80665 * np.sin(0.05), abs=1e-3)
    assert "savgol" in how["vx"] and "sin(pitch)" in how["long_accel"]
    imu = pd.DataFrame({"t": t, "imu_gz": np.full_like(t, 0.4), "imu_ax": np.full_like(t, 0.1)})
    out, how = derive_signals(imu, dt)
    assert out["yaw_rate"].to_numpy() == pytest.approx(0.4) and out["long_accel"].to_numpy() == pytest.approx(
        0.1
    )
    assert "speed" not in out
