"""The sweep figure reads like the paper's (issue 11, item 23): units on both axes, tick labels that show
the values (no offset text, none overlapping), markers without lines for a categorical parameter."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from bunker.viz.figures import parameter_unit, plot_sweep, sweep_figure

STEP = pd.DataFrame(
    {
        "id": ["h2e-3", "h1e-3", "h5e-4"],
        "solver.step_size_s": ["2.0e-3", "1.0e-3", "5.0e-4"],  # as sweep_table reads the TSV: strings
        "final_yaw": [1.41098e-2 + 3e-9, 1.41098e-2 + 1e-8, 1.41098e-2],  # converged to 1e-8
        "mean_speed": [0.30121, 0.30119, 0.30118],
        "mean_yaw_rate": [0.0141, 0.01412, 0.01413],
    }
)
STEP_OUT = ["final_yaw", "mean_speed", "mean_yaw_rate"]

SOILS = pd.DataFrame(
    {
        "terrain.soil": ["sandy_loam", "clay", "sandy_loam", "clay"],
        "solver.step_size_s": [1e-3, 1e-3, 2e-3, 2e-3],
        "final_yaw": [1.2, 1.25, 1.31, 1.3],
        "max_sinkage_grouser13_left": [0.012, 0.013, 0.0125, 0.0131],
    }
)


def _drawn(fig):
    FigureCanvasAgg(fig).draw()
    return fig


def _labels(ticks) -> list[str]:
    return [t.get_text() for t in ticks if t.get_visible() and t.get_text()]


def test_axes_carry_units():
    fig = _drawn(sweep_figure(STEP, ["solver.step_size_s"], STEP_OUT))
    assert [ax.get_xlabel() for ax in fig.axes] == ["solver.step_size_s [s]"] * 3
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "final yaw [rad]",
        "mean speed [m/s]",
        "mean yaw_rate [rad/s]",
    ]
    fig = _drawn(sweep_figure(SOILS, ["terrain.soil", "solver.step_size_s"], ["max_sinkage_grouser13_left"]))
    assert fig.axes[0].get_ylabel() == "max sinkage_grouser13_left [m]"
    assert fig.axes[0].get_xlabel() == "terrain.soil"  # a name: no unit
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["solver.step_size_s = 0.001 s", "solver.step_size_s = 0.002 s"]


def test_no_offset_text_and_the_values_readable():
    fig = _drawn(sweep_figure(STEP, ["solver.step_size_s"], STEP_OUT))
    for ax in fig.axes:
        assert ax.xaxis.get_offset_text().get_text() == ""
        assert ax.yaxis.get_offset_text().get_text() == ""
    yaw = fig.axes[0]
    ticks = [float(t) for t in _labels(yaw.get_yticklabels())]
    lo, hi = yaw.get_ylim()
    assert hi - lo >= 0.01 * 1.41098e-2  # a converged output is drawn flat, not blown up to 1e-8
    assert min(ticks) < 1.41098e-2 < max(ticks)
    assert len(set(_labels(yaw.get_yticklabels()))) == len(ticks)  # every label different


def test_step_size_ticks_are_the_swept_values_and_do_not_overlap():
    fig = _drawn(sweep_figure(STEP, ["solver.step_size_s"], STEP_OUT))
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        assert ax.get_xscale() == "log"  # a geometric sweep
        assert _labels(ax.get_xticklabels()) == ["0.0005", "0.001", "0.002"]
        boxes = [t.get_window_extent(renderer) for t in ax.get_xticklabels() if t.get_text()]
        boxes.sort(key=lambda b: b.x0)
        assert all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:], strict=False)), [(b.x0, b.x1) for b in boxes]
        assert _labels(ax.get_xticklabels(minor=True)) == []


def test_numeric_parameter_is_a_line_with_markers_in_order():
    fig = _drawn(sweep_figure(STEP, ["solver.step_size_s"], ["mean_speed"]))
    (line,) = fig.axes[0].get_lines()
    assert line.get_linestyle() == "-" and line.get_marker() == "o"
    np.testing.assert_allclose(line.get_xdata(), [5e-4, 1e-3, 2e-3])
    np.testing.assert_allclose(line.get_ydata(), [0.30118, 0.30119, 0.30121])


def test_categorical_parameter_has_markers_without_lines():
    fig = _drawn(sweep_figure(SOILS, ["terrain.soil", "solver.step_size_s"], ["final_yaw"]))
    ax = fig.axes[0]
    lines = ax.get_lines()
    assert len(lines) == 2
    assert all(line.get_linestyle() == "None" and line.get_marker() not in (None, "None") for line in lines)
    assert _labels(ax.get_xticklabels()) == ["sandy_loam", "clay"]
    # the two series side by side about each category, not on top of each other
    assert np.all(np.abs(lines[0].get_xdata() - np.array([0, 1])) < 0.2)
    assert np.all(lines[0].get_xdata() < lines[1].get_xdata())


@pytest.mark.parametrize(
    ("key", "unit"),
    [
        ("solver.step_size_s", "s"),
        ("vehicle.roller_contact.friction.mu_k", "-"),
        ("terrain.soil.rho_kg_m3", "kg/m³"),
        ("vehicle.motor.speed_rad_s", "rad/s"),
        ("vehicle.track.bushing.stiffening_factor", "-"),
        ("terrain.soil.kc", None),
        ("s", None),
    ],
)
def test_parameter_unit_from_the_key(key, unit):
    assert parameter_unit(key) == unit


def test_sweep_png_is_written_and_deterministic(tmp_path):
    a = plot_sweep(STEP, ["solver.step_size_s"], STEP_OUT, tmp_path / "a.png", title="sweep step_size: fig15")
    b = plot_sweep(STEP, ["solver.step_size_s"], STEP_OUT, tmp_path / "b.png", title="sweep step_size: fig15")
    assert a.read_bytes() == b.read_bytes() and a.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "steps",
    [1e-3 * 2.0 ** -np.arange(8), 1e-3 * 2.0 ** -np.arange(12), np.linspace(0.1, 0.6, 11)],
    ids=["8 geometric", "12 geometric", "11 even"],
)
def test_many_values_in_one_narrow_panel_do_not_overlap(steps):
    table = pd.DataFrame({"solver.step_size_s": steps, "final_yaw": 1.0 + steps})
    fig = _drawn(sweep_figure(table, ["solver.step_size_s"], ["final_yaw"]))
    ax = fig.axes[0]
    assert ax.get_xscale() == ("linear" if steps[0] == 0.1 else "log")
    boxes = sorted(
        (t.get_window_extent(fig.canvas.get_renderer()) for t in ax.get_xticklabels() if t.get_text()),
        key=lambda b: b.x0,
    )
    assert len(boxes) >= 3
    assert all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:], strict=False))
