"""benchmarks/spectra.py (issue 14, item 2): the vehicle's frequencies and the spectrum helpers.

The frequency calculator is checked against hand values of the published vehicle, the spectrum,
band RMS, peak and sampling helpers on synthetic sines of known frequency and amplitude.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_spectra", REPO / "benchmarks" / "spectra.py")
spectra = importlib.util.module_from_spec(_spec)
sys.modules["bench_spectra"] = spectra  # dataclasses look their module up
_spec.loader.exec_module(spectra)


def test_passing_frequencies_of_the_published_track():
    # 5.728 rad/s (fig21) at the element centre line 0.086 m: 0.4926 m/s
    v = 5.72846083117084 * 0.086
    f = spectra.passing_frequencies(v, 2.2268, 80, 0.0586)
    assert f["element"] == pytest.approx(v / (2.2268 / 80))
    assert f["element"] == pytest.approx(17.70, abs=0.01)
    assert f["grouser"] == pytest.approx(8.41, abs=0.01)
    assert f["element_pair"] == pytest.approx(f["element"] / 2)
    assert f["loop"] == pytest.approx(0.2212, abs=1e-4)
    # a reversing track has the same frequencies
    assert spectra.passing_frequencies(-v, 2.2268, 80, 0.0586) == f


def test_suspension_modes_from_the_vehicle_file():
    modes = {m.name: m for m in spectra.suspension_modes(spectra._vehicle())}
    heave = modes["heave"]
    # bogie: cart pivots 0.11355 m from the pivot, spring points 0.07623 m above it: (2 b / a)^2 per side
    lever = (2 * 0.07623 / 0.11355) ** 2
    assert heave.stiffness == pytest.approx(2 * 131389.9743 * lever)
    assert 149.45 < heave.inertia < 170.0  # chassis plus the sprung rollers
    assert heave.frequency == pytest.approx(math.sqrt(heave.stiffness / heave.inertia) / (2 * math.pi))
    assert heave.damping_ratio > 1.0  # d = c / 10: overdamped, two real poles
    assert len(heave.poles) == 2 and heave.poles[0] < heave.frequency < heave.poles[1]
    assert heave.poles[0] * heave.poles[1] == pytest.approx(heave.frequency**2)
    chain = modes["chain torsion"]
    assert chain.stiffness == 1.0e5 and chain.damping_ratio < 1.0 and len(chain.poles) == 1


def test_spectrum_finds_a_sine_and_its_rms():
    dt, amp, f0 = 0.004, 0.3, 17.0
    t = np.arange(0.0, 4.0, dt)
    x = 2.0 + 0.5 * t + amp * np.sin(2 * np.pi * f0 * t)  # trend removed by the linear detrend
    f, psd = spectra.spectrum(x, dt, segment_s=1.0)
    assert f[1] - f[0] == pytest.approx(1.0)
    assert spectra.band_rms(f, psd, 2.0, 125.0) == pytest.approx(amp / math.sqrt(2), rel=0.03)
    assert spectra.band_rms(f, psd, 30.0, 125.0) < 0.01 * amp
    (fp, a), *_ = spectra.peaks(f, psd, 2.0, 125.0)
    assert fp == pytest.approx(f0)


def test_peak_stays_or_moves():
    dt = 0.004
    t = np.arange(0.0, 4.0, dt)
    rng = np.random.default_rng(1)
    noise = 1e-3 * rng.standard_normal(t.size)
    fine = spectra.spectrum(0.2 * np.sin(2 * np.pi * 10 * t) + noise, dt)
    same = spectra.spectrum(0.25 * np.sin(2 * np.pi * 10 * t) + noise, dt)
    moved = spectra.spectrum(0.2 * np.sin(2 * np.pi * 14 * t) + noise, dt)
    weaker = spectra.spectrum(0.02 * np.sin(2 * np.pi * 10 * t) + noise, dt)
    pk = spectra.peaks(*fine, 2.0, 125.0, n=1)[0]
    assert spectra.peak_stays(pk, fine[0], [same])
    assert not spectra.peak_stays(pk, fine[0], [moved])
    assert not spectra.peak_stays(pk, fine[0], [same, weaker])


def test_production_sampling_means_the_imu_and_picks_the_rest():
    t = np.arange(0.0, 0.2 + 1e-9, 0.004)
    df = pd.DataFrame({"t": t, "imu_ax": np.arange(t.size, dtype=float), "speed": t * 10})
    ax = spectra.production_sampling(df, "imu_ax", 5)
    # sample k of the mean column is the mean over ((k - 1) dt, k dt]: blocks 1..5, 6..10, ...
    assert ax.tolist() == [3.0, 8.0, 13.0, 18.0, 23.0, 28.0, 33.0, 38.0, 43.0, 48.0]
    assert spectra.production_sampling(df, "speed", 5) == pytest.approx(t[::5] * 10)


def test_window_parsing_names_the_bad_value():
    assert spectra._parse_window("fig21=7.5:9.5") == ("fig21", (7.5, 9.5))
    with pytest.raises(Exception, match="fig21=7.5"):
        spectra._parse_window("fig21=7.5")


def _synthetic_run(path: Path, moving_hz: float) -> None:
    """A signals table at 4 ms: a 0.5 m/s straight run with a 10 Hz line in speed, imu_ax and pitch rate
    (the same in every run) and a line at ``moving_hz`` in the yaw rate (different per run)."""
    t = np.arange(0.0, 3.0 + 1e-9, 0.004)
    line = np.sin(2 * np.pi * 10.0 * t)
    pd.DataFrame(
        {
            "t": t,
            "speed": 0.5 + 0.01 * line,
            "yaw": 0.1 + 0.0 * t,
            "pitch": 0.02 + 0.0 * t,
            "yaw_rate": 1e-3 * np.sin(2 * np.pi * moving_hz * t),
            "imu_ax": 0.5 * line,
            "pitch_rate": 0.05 * line,
            "sprocket_right": np.full_like(t, 5.0),
            "sprocket_left": np.full_like(t, 5.0),
        }
    ).to_csv(path, index=False)


def test_analyse_tells_a_converged_line_from_one_that_moves(tmp_path, capsys):
    _synthetic_run(tmp_path / "fig21_h2000us.csv", moving_hz=30.0)
    _synthetic_run(tmp_path / "fig21_h1000us.csv", moving_hz=40.0)
    res = spectra.analyse(tmp_path, {"fig21": [(1.0, 3.0)]}, tmp_path / "s.png")
    rows = res["fig21 1-3 s"]["rows"]
    assert res["fig21 1-3 s"]["steps"] == [2e-3, 1e-3]
    for c in ("speed", "imu_ax", "pitch_rate"):
        (f0, _), stays = rows[c]["stays"][0]
        assert f0 == pytest.approx(10.0) and stays, c
    (f0, _), stays = rows["yaw_rate"]["stays"][0]
    assert f0 == pytest.approx(40.0) and not stays
    assert rows["imu_ax"]["band_rms"][1e-3] == pytest.approx(0.5 / math.sqrt(2), rel=0.03)
    # track speed 5 rad/s x 0.086 m = 0.43 m/s: element passing 0.43 x 80 / 2.2268
    assert res["fig21 1-3 s"]["freqs"]["right"]["element"] == pytest.approx(0.43 * 80 / 2.2268, rel=1e-9)
    assert (tmp_path / "s.png").stat().st_size > 0
    assert "MOVES" in capsys.readouterr().out


def test_analyse_without_runs_names_the_directory(tmp_path):
    with pytest.raises(SystemExit, match=str(tmp_path)):
        spectra.analyse(tmp_path, {}, None)


def _climb_run(path: Path, spike_at: float, size: float = 20.0) -> None:
    """A 4 ms signals table with one impact: a 20 ms imu_az pulse and a pitch step at ``spike_at``."""
    t = np.arange(0.0, 3.0 + 1e-9, 0.004)
    cols = {c: np.zeros_like(t) for c in spectra.TRANSIENT_SIGNALS}
    cols["imu_az"] = 9.8 + np.where(np.abs(t - spike_at) < 0.01, size, 0.0)
    cols["pitch"] = np.where(t > spike_at, -0.3, 0.0) + 0.01 * np.sin(2 * np.pi * t)
    cols["speed"] = 0.5 + 0.2 * np.tanh((t - spike_at) / 0.05)
    pd.DataFrame({"t": t, **cols}).to_csv(path, index=False)


def test_transient_tells_a_converged_impact_from_one_that_moves(tmp_path, capsys):
    _climb_run(tmp_path / "fig21_h2000us.csv", 1.6)  # the coarse step: the impact comes late
    _climb_run(tmp_path / "fig21_h1000us.csv", 1.5)
    _climb_run(tmp_path / "fig21_h500us.csv", 1.5)
    _climb_run(tmp_path / "lever.csv", 1.5, size=30.0)
    out = spectra.transient(
        tmp_path, "fig21", (1.0, 2.5), {"lever": tmp_path / "lever.csv"}, tmp_path / "c.png"
    )
    assert out["reference"] == "h 0.5 ms"
    tic = out["tic"]
    assert tic["h 1 ms"]["4 ms"]["pitch"] == 0.0 and tic["h 1 ms"]["20 ms"]["speed"] == 0.0
    assert tic["h 2 ms"]["4 ms"]["pitch"] > 0.1 and tic["h 2 ms"]["20 ms"]["pitch"] > 0.1
    assert tic["lever"]["4 ms"]["pitch"] == 0.0 and tic["lever"]["4 ms"]["imu_az"] > 0.01
    assert math.isnan(tic["h 2 ms"]["4 ms"]["yaw"])  # both identically zero: undefined
    t_peak, v_peak = max(out["extremes"]["h 2 ms"]["imu_az"], key=lambda e: e[1])
    assert t_peak == pytest.approx(1.6, abs=0.01) and v_peak == pytest.approx(29.8)
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    assert "TIC against h 0.5 ms" in capsys.readouterr().out
    # the fidelity file gets the table, one row per case and output
    path = spectra.record_transient(out, "synthetic", tmp_path / "fidelity.json")
    sec = json.loads(path.read_text())["climb"]
    assert sec["columns"][:2] == ["case", "output"] and len(sec["rows"]) == 3 * 2
    assert sec["conditions"] == "synthetic" and sec["commit"]
    with pytest.raises(SystemExit, match="ends at"):
        spectra.transient(tmp_path, "fig21", (1.0, 3.5), {}, None)
