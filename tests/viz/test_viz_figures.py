"""Paper-style figures: written, deterministic, bad inputs rejected before writing."""

from __future__ import annotations

import pandas as pd
import pytest
from vizfixtures import make_measured, make_signals

from bunker.viz.figures import plot_experiment, plot_metrics_table, plot_sinkage

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    return path.is_file() and path.stat().st_size > 5_000 and path.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize("experiment", ["fig15", "fig21"])
def test_plot_experiment_written_and_deterministic(tmp_path, experiment):
    signals, measured = make_signals(60), make_measured(50)
    tic = {"yaw": 0.004}
    a = plot_experiment(signals, measured, experiment, tmp_path / "a" / f"{experiment}.png", tic=tic)
    b = plot_experiment(signals, measured, experiment, tmp_path / "b.png", tic=tic)
    assert _is_png(a) and a.read_bytes() == b.read_bytes()
    assert b"Software" not in a.read_bytes()
    assert sorted(p.name for p in a.parent.iterdir()) == [f"{experiment}.png"]


def test_plot_experiment_without_measurement(tmp_path):
    assert _is_png(plot_experiment(make_signals(20), None, "fig16", tmp_path / "f16.png"))


def test_plot_sinkage_and_table(tmp_path):
    assert _is_png(plot_sinkage(make_signals(40), "fig18", tmp_path / "sink.png"))
    scores = pd.DataFrame(
        {"yaw": [0.004, 0.005], "vx": [0.039, float("nan")], "note": ["ok", "-"]}, index=["fig15", "fig16"]
    )
    out = plot_metrics_table(scores, tmp_path / "scores.png", title="TIC")
    assert out.is_file() and out.read_bytes()[:8] == PNG_MAGIC


def test_bad_inputs_write_nothing(tmp_path):
    with pytest.raises(ValueError, match=r"signals: missing columns \['speed'\]"):
        plot_experiment(make_signals(10).drop(columns=["speed"]), None, "fig15", tmp_path / "x.png")
    with pytest.raises(ValueError, match="pitch"):
        plot_experiment(make_signals(10).drop(columns=["pitch"]), None, "fig21", tmp_path / "x.png")
    with pytest.raises(ValueError, match=r"measured: missing columns \['t'\]"):
        plot_experiment(make_signals(10), make_measured(10).drop(columns=["t"]), "fig15", tmp_path / "x.png")
    with pytest.raises(ValueError, match="sinkage_grouser13_right"):
        plot_sinkage(make_signals(10).drop(columns=["sinkage_grouser13_right"]), "fig18", tmp_path / "x.png")
    with pytest.raises(ValueError, match="non-empty pandas DataFrame"):
        plot_metrics_table(pd.DataFrame(), tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []
