"""Scores against a noisy measurement: the TIC floor and the receiver-limited flag (issue 17)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bunker.metrics import RECEIVER_LIMITED, score_table, summary_table, tic_floor
from bunker.metrics.accuracy import ACCURACY_OK, ACCURACY_UNKNOWN, NOT_ASSESSED


def _tables():
    t = np.arange(0.0, 30.0, 0.02)
    sim = pd.DataFrame({"t": t, "vx": 0.5 + 0.1 * np.sin(t), "yaw": 0.1 * t, "speed": np.full_like(t, 0.5)})
    rng = np.random.default_rng(3)
    meas = sim.copy()
    meas["vx"] = sim["vx"] + rng.normal(0.0, 0.6, t.size)  # a 1 m receiver's velocity noise
    meas["speed"] = sim["speed"] + rng.normal(0.0, 0.01, t.size)
    return sim, meas


def test_score_table_marks_receiver_limited_tics():
    sim, meas = _tables()
    table = score_table(sim, meas, ["vx", "speed", "yaw"], "fig16", noise={"vx": 0.6, "speed": 0.01})
    row = table.set_index("signal")
    assert list(table.columns[-3:]) == ["noise", "tic_floor", "accuracy"]
    # the floor: the TIC of the perfect model that sim is, from the measured RMS
    rms = float(np.sqrt(np.mean(meas["vx"] ** 2)))
    assert row.loc["vx", "tic_floor"] == pytest.approx(tic_floor(0.6, rms))
    assert row.loc["vx", "tic"] == pytest.approx(row.loc["vx", "tic_floor"], rel=0.1)
    assert row.loc["vx", "accuracy"] == RECEIVER_LIMITED and row.loc["vx", "noise"] == 0.6
    assert row.loc["speed", "accuracy"] == ACCURACY_OK and row.loc["speed", "tic_floor"] < 0.02
    assert row.loc["yaw", "accuracy"] == NOT_ASSESSED and math.isnan(row.loc["yaw", "tic_floor"])
    unknown = score_table(sim, meas, ["vx"], "fig16", noise={"vx": math.nan})
    assert unknown.loc[0, "accuracy"] == ACCURACY_UNKNOWN
    plain = score_table(sim, meas, ["vx"], "fig16")  # no noise information: nothing assessed
    assert plain.loc[0, "accuracy"] == NOT_ASSESSED and math.isnan(plain.loc[0, "noise"])
    absent = score_table(sim, meas.drop(columns="vx"), ["vx"], "fig16", noise={"vx": 0.6})
    assert absent.loc[0, "accuracy"] == NOT_ASSESSED  # no measurement, nothing to judge


def test_summary_table_carries_the_flag():
    sim, meas = _tables()
    meas["vy"] = sim["vx"]
    sim["vy"] = sim["vx"]
    scores = score_table(sim, meas, ["vx", "vy"], "fig16", noise={"vx": 0.6, "vy": 0.0})
    s = summary_table(scores, ["fig16"]).set_index("signal")
    assert s.loc["vx", "accuracy"] == RECEIVER_LIMITED and s.loc["vx", "status"] == "ok"
    assert isinstance(s.loc["vx", "project_tic"], float)  # still the number, flagged beside it
    assert s.loc["vy", "accuracy"] == ACCURACY_OK
    assert s.loc["speed", "accuracy"] == NOT_ASSESSED  # not scored
