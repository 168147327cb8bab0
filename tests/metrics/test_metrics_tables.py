"""Common time base, score tables, the paper's TIC table and the summary beside it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bunker.metrics import (
    NO_MEASUREMENT,
    NOT_SCORED,
    align_on_common_time,
    paper_tic_table,
    score_table,
    summary_table,
    tic,
    variant_tic,
)


def _sim(t0=0.0, t1=10.0, dt=0.01):
    t = np.arange(t0, t1 + dt / 2, dt)
    return pd.DataFrame({"t": t, "yaw": 0.5 * t, "speed": np.full_like(t, 0.5), "vx": np.cos(t)})


def test_align_on_common_time_grid_and_gaps():
    sim = _sim()
    tm = np.arange(2.005, 12.0, 0.02)
    meas = pd.DataFrame({"t": tm, "yaw": 0.5 * tm, "speed": np.where((tm > 5) & (tm < 6), np.nan, 0.5)})
    a, b = align_on_common_time(sim, meas, ["yaw", "speed"], dt=0.02)
    assert a["t"].equals(b["t"])
    t = a["t"].to_numpy()
    assert t[0] == pytest.approx(2.02) and t[-1] == pytest.approx(10.0)
    assert np.allclose(np.diff(t), 0.02) and np.allclose(np.round(t / 0.02), t / 0.02)
    assert np.allclose(a["yaw"], 0.5 * t) and np.allclose(b["yaw"], 0.5 * t)
    gap = (t > 4.99) & (t < 6.01)  # grid points next to a NaN sample stay NaN
    assert b["speed"][gap].isna().all() and b["speed"][~gap].notna().all()
    with pytest.raises(KeyError, match=r"measured table: missing column\(s\) \['vx'\]"):
        align_on_common_time(sim, meas, ["vx"])
    with pytest.raises(ValueError, match="no common time"):
        align_on_common_time(sim, meas.assign(t=meas["t"] + 100.0), ["yaw"])
    with pytest.raises(ValueError, match="strictly increasing"):
        align_on_common_time(sim, meas.iloc[::-1], ["yaw"])


def test_score_table_values_and_no_measurement():
    sim = _sim()
    tm = np.arange(0.0, 10.0, 0.02)
    meas = pd.DataFrame({"t": tm, "yaw": 0.5 * tm + 0.01, "speed": np.full_like(tm, 0.45)})
    table = score_table(sim, meas, ["yaw", "speed", "vx"], "fig15")
    row = table.set_index("signal")
    a, b = align_on_common_time(sim, meas, ["yaw", "speed"])
    assert row.loc["yaw", "tic"] == pytest.approx(tic(a["yaw"], b["yaw"]))
    assert row.loc["speed", "tic"] == pytest.approx(0.05 / 0.95)
    assert row.loc["speed", "bias"] == pytest.approx(0.05) and row.loc["speed", "rmse"] == pytest.approx(0.05)
    assert row.loc["speed", "unit"] == "m/s" and row.loc["speed", "n"] == len(a)
    assert (
        row.loc["vx", "status"] == NO_MEASUREMENT
        and row.loc["vx", "n"] == 0
        and np.isnan(row.loc["vx", "tic"])
    )
    assert set(table["experiment"]) == {"fig15"}
    with pytest.raises(KeyError, match="simulated table lacks"):
        score_table(sim, meas, ["pitch"], "fig21")
    all_nan = meas.assign(speed=np.nan)
    assert score_table(sim, all_nan, ["speed"], "x").loc[0, "status"] == NO_MEASUREMENT


def test_paper_tic_table():
    p = paper_tic_table()
    assert len(p) == 23
    v = p.set_index(["figure", "signal"])["tic"]
    assert (
        v[("fig15", "yaw")] == 0.004 and v[("fig15", "speed")] == 0.028 and v[("fig15", "yaw_rate")] == 0.037
    )
    assert v[("fig16", "vx")] == 0.060 and v[("fig16", "vy")] == 0.048
    assert v[("fig18", "vx")] == 0.756 and v[("fig18", "speed")] == 0.424
    assert v[("fig20", "yaw_rate")] == 0.080 and v[("fig20", "vy")] == 0.212
    assert v[("fig21", "pitch_rate")] == 0.229 and v[("fig21", "pitch")] == 0.101
    assert v[("fig21", "long_accel")] == 0.374
    assert set(p["signal"]) == {"yaw", "vx", "vy", "speed", "yaw_rate", "pitch_rate", "pitch", "long_accel"}


def test_summary_table_never_invents_numbers():
    sim = _sim()
    tm = np.arange(0.0, 10.0, 0.02)
    meas = pd.DataFrame({"t": tm, "yaw": 0.5 * tm + 0.01})
    scores = score_table(sim, meas, ["yaw", "vx", "speed"], "indoor_step")
    s = summary_table(scores, {"indoor_step": "fig15", "fig21": "fig21"})
    assert len(s) == 5 + 3
    rows = s.set_index(["figure", "signal"])
    assert isinstance(rows.loc[("fig15", "yaw"), "project_tic"], float)
    assert rows.loc[("fig15", "yaw"), "paper_tic"] == 0.004 and rows.loc[("fig15", "yaw"), "status"] == "ok"
    for sig in ("vx", "vy", "speed", "yaw_rate"):
        assert rows.loc[("fig15", sig), "project_tic"] == NO_MEASUREMENT
        assert (
            rows.loc[("fig15", sig), "status"] == NO_MEASUREMENT
            and rows.loc[("fig15", sig), "project_n"] == 0
        )
    assert (s[s["figure"] == "fig21"]["project_tic"] == NOT_SCORED).all()
    assert summary_table(scores, ["fig16"])["status"].eq(NOT_SCORED).all()
    with pytest.raises(KeyError, match="unknown paper figure"):
        summary_table(scores, {"indoor_step": "fig99"})
    with pytest.raises(KeyError, match="lacks column"):
        summary_table(scores.drop(columns="status"), ["fig15"])


def test_variant_tic():
    a = _sim()
    b = _sim(dt=0.02).assign(speed=0.4)
    v = variant_tic(a, a, ["yaw", "speed"]).set_index("signal")
    assert (v["tic"] == 0.0).all()
    v = variant_tic(a, b, ["yaw", "speed"]).set_index("signal")
    assert v.loc["yaw", "tic"] == pytest.approx(0.0, abs=1e-12)
    assert v.loc["speed", "tic"] == pytest.approx(0.1 / 0.9) and v.loc["speed", "bias"] == pytest.approx(0.1)
    with pytest.raises(KeyError):
        variant_tic(a, b, ["pitch"])
