"""The report's fidelity section (bunker.steps.fidelity) and the spectrum helpers (bunker.metrics.spectra)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bunker.columns import SIGNAL_COLUMNS
from bunker.errors import DataError
from bunker.metrics.spectra import band_rms, nearest_line, peaks, spectrum
from bunker.sim.run import track_geometry
from bunker.spec import load_setup
from bunker.steps.fidelity import (
    benchmark_tables,
    fidelity_report,
    run_frequencies,
    run_spectra,
    settled_start_table,
)

REPO = Path(__file__).resolve().parents[2]
G = 9.80665


def test_run_frequencies_of_the_published_track():
    """fig21's 0.493 m/s: element 17.7 Hz, element pair 8.85 Hz, grouser 8.41 Hz (38 on 2.2268 m)."""
    f = run_frequencies(0.493, 2.2268, 80, 38)
    assert f["element"] == pytest.approx(0.493 * 80 / 2.2268)
    assert f["element"] == pytest.approx(17.71, abs=0.01)
    assert f["element_pair"] == pytest.approx(f["element"] / 2)
    assert f["grouser"] == pytest.approx(0.493 / 0.0586, rel=1e-3)
    assert run_frequencies(-0.493, 2.2268, 80, 38) == f


def test_spectrum_finds_a_sine_at_its_frequency_and_level():
    dt, amp, f0 = 0.02, 0.3, 11.3  # the production 20 ms output; below its 25 Hz Nyquist
    t = np.arange(0.0, 20.0, dt)
    x = 1.5 + 0.01 * t + amp * np.sin(2 * np.pi * f0 * t)  # an offset and a drift the detrend removes
    f, psd = spectrum(x, dt, segment_s=2.0)
    assert f[-1] == pytest.approx(25.0)
    (fp, _), *_ = peaks(f, psd, 2.0, 25.0, n=3)
    assert abs(fp - f0) <= f[1] - f[0]
    assert band_rms(f, psd, 2.0, 25.0) == pytest.approx(amp / math.sqrt(2), rel=0.05)
    assert band_rms(f, psd, 15.0, 25.0) < 0.05 * amp  # nothing far from the line
    lines = {"element right": 5.65, "grouser left": 3.0}
    assert nearest_line(fp, lines, 1.5 * (f[1] - f[0])) == "2 x element right"
    assert nearest_line(fp, {"grouser left": 3.0}, 0.5, harmonics=2) is None


def _signals(t: np.ndarray, sprocket: float, ripple: dict[str, tuple[float, float]]) -> pd.DataFrame:
    """A signals table at rest then driven from 1 s at ``sprocket`` rad/s, with sines on some columns."""
    df = pd.DataFrame(0.0, index=range(len(t)), columns=list(SIGNAL_COLUMNS))
    df["t"] = t
    drive = np.where(t >= 1.0, sprocket, 0.0)
    for side in ("left", "right"):
        df[f"sprocket_ref_{side}"] = drive
        df[f"sprocket_{side}"] = drive
    df["imu_az"] = G
    for c, (f0, a) in ripple.items():
        df[c] = df[c] + np.where(t >= 1.0, a * np.sin(2 * np.pi * f0 * t), 0.0)
    return df


def test_run_spectra_marks_the_line_a_ripple_sits_at():
    """A speed ripple at the element-passing frequency of the run's track speed is named as such."""
    setup = load_setup("fig21")
    v = 5.72846 * track_geometry(setup.vehicle).pitch_radius
    fe = run_frequencies(v, 2.2268, 80, 38)["element"]
    t = np.arange(0.0, 12.0, 0.02)
    sig = _signals(t, 5.72846, {"speed": (fe, 0.05), "imu_ax": (fe / 2, 2.0)})
    spectra, table = run_spectra("fig21", "as_published", sig)
    assert list(spectra["signals"]) == ["speed", "yaw_rate", "imu_ax", "pitch_rate"]  # fig21: panels step
    assert spectra["window"][0] == pytest.approx(1.0)  # where the sprockets are driven
    assert spectra["lines"]["element right"] == pytest.approx(fe)
    row = table.set_index("signal")
    assert row.loc["speed", "line_1"].startswith("element ")
    assert abs(row.loc["speed", "peak_1_hz"] - fe) <= 0.5
    assert row.loc["imu_ax", "line_1"].startswith(("element_pair ", "grouser "))  # 8.85 and 8.41 Hz
    assert row.loc["speed", "band_rms"] == pytest.approx(0.05 / math.sqrt(2), rel=0.1)
    assert row.loc["yaw_rate", "band_rms"] == 0.0
    _, table15 = run_spectra("fig15", "as_published", sig)
    assert "pitch_rate" not in set(table15["signal"])  # panels standard


def _run_json(path: Path, settled: bool) -> Path:
    block = {"initial_state": "layout"}
    if settled:
        block = {
            "initial_state": "settled",
            "sinkage_m": {"left": 0.0047, "right": 0.0046},
            "roller_loads_N": {
                "left": {"sprocket": 9000.0, "road_wheel_1": 180.0, "road_wheel_2": 260.0},
                "right": {"sprocket": 9100.0, "road_wheel_1": 170.0, "road_wheel_2": 250.0},
            },
            "residual": {"speed_m_s": 4.0e-4},
        }
    path.write_text(json.dumps({"initial_state": block["initial_state"], "settled_start": block}))
    return path


def test_settled_start_table(tmp_path):
    t = np.arange(0.0, 2.0, 0.02)
    sig = _signals(t, 5.0, {})
    sig.loc[3, "speed"] = 0.002
    sig.loc[5, "imu_az"] = G + 0.3
    sig.to_csv(tmp_path / "signals.csv", index=False)
    runs = [
        ("fig20", "as_published", tmp_path / "signals.csv", _run_json(tmp_path / "a.json", True)),
        ("fig15", "as_published", tmp_path / "signals.csv", _run_json(tmp_path / "b.json", False)),
    ]
    table = settled_start_table(runs).set_index("experiment")
    a = table.loc["fig20"]
    assert a.initial_state == "settled"
    assert a.sinkage_left_mm == pytest.approx(4.7) and a.sinkage_right_mm == pytest.approx(4.6)
    assert a.road_wheel_load_min_N == 170.0 and a.road_wheel_load_max_N == 260.0  # not the sprocket
    assert a.residual_speed_mm_s == pytest.approx(0.4)
    assert a.max_speed_0_5s_mm_s == pytest.approx(2.0)
    assert a.max_imu_dev_0_5s_m_s2 == pytest.approx(0.3)
    b = table.loc["fig15"]
    assert (
        b.initial_state == "layout" and math.isnan(b.sinkage_left_mm) and math.isnan(b.road_wheel_load_max_N)
    )
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(DataError, match=r"bad.json: not a readable run.json"):
        settled_start_table([("fig15", "as_published", tmp_path / "signals.csv", tmp_path / "bad.json")])


def test_committed_benchmark_tables():
    """benchmarks/fidelity.json has every section the report shows, each with its provenance."""
    tables = benchmark_tables(REPO / "benchmarks" / "fidelity.json")
    assert {"element_count", "pivot_drift", "h_convergence", "climb"} <= set(tables)
    for title, table, prov in tables.values():
        assert title and len(table) > 0 and "commit" in prov
    ec = tables["element_count"][1].set_index("window")
    assert ec["yaw rate"].between(0.0075, 0.016).all()


def test_fidelity_report_writes_its_outputs(tmp_path):
    t = np.arange(0.0, 6.0, 0.02)
    _signals(t, 5.0, {"speed": (10.0, 0.02)}).to_csv(tmp_path / "signals.csv", index=False)
    runs = [("fig21", "as_published", tmp_path / "signals.csv", _run_json(tmp_path / "run.json", True))]
    bench = tmp_path / "fidelity.json"
    bench.write_text(
        json.dumps({"climb": {"title": "T", "columns": ["a", "b"], "rows": [["x", 0.01]], "commit": "abc"}})
    )
    outs = [tmp_path / n for n in ("start.csv", "spectra.png", "peaks.csv", "bench.png")]
    fidelity_report(runs, bench, *outs)
    assert pd.read_csv(outs[0])["sinkage_left_mm"].iloc[0] == pytest.approx(4.7)
    assert set(pd.read_csv(outs[2])["signal"]) == {"speed", "yaw_rate", "imu_ax", "pitch_rate"}
    for png in (outs[1], outs[3]):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bench.write_text(json.dumps({"climb": {"columns": ["a"], "rows": [["x", 1]]}}))
    with pytest.raises(DataError, match="section 'climb' is not a table"):
        benchmark_tables(bench)
