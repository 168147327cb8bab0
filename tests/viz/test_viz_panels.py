"""Panel selection from the experiments' report sections, and sign conventions."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bunker.spec import SpecError, load_setup
from bunker.spec.world import PANEL_SETS as SPEC_PANEL_SETS
from bunker.spec.world import ReportSpec
from bunker.viz.panels import (
    PANEL_SETS,
    STEP_PANELS,
    all_panels,
    figure_number,
    has_sinkage,
    is_step,
    main_panels,
    report_of,
)


def test_layout_comes_from_the_report_section():
    assert figure_number("fig15") == 15 and figure_number("fig21") == 21
    assert is_step("fig21") and not is_step("fig15")
    assert has_sinkage("fig18") and has_sinkage("fig20") and not has_sinkage("fig16")
    # the name plays no part: an override of the section changes the layout
    spec = load_setup("fig15", overrides=["experiment.report.panels=step"]).experiment
    assert is_step(spec) and report_of(spec) is spec.report
    bare = ReportSpec()
    assert figure_number(bare) is None and not is_step(bare) and not has_sinkage(bare)
    assert tuple(PANEL_SETS) == SPEC_PANEL_SETS
    with pytest.raises(SpecError, match="unknown experiment 'fig21_step'"):
        is_step("fig21_step")


def test_panel_sets():
    assert [p.key for p in main_panels("fig15")] == ["yaw", "vx", "vy", "speed", "yaw_rate"]
    assert [p.letter for p in main_panels("fig16")] == ["b", "c", "d", "e", "f"]
    assert [p.key for p in main_panels("fig21")] == ["pitch_rate_nose_up", "pitch_nose_up", "long_accel"]
    keys = [p.key for p in all_panels("fig20")]
    assert "sinkage_grouser13_left" in keys and "sprocket_right" in keys
    assert "sinkage_grouser13_left" not in [p.key for p in all_panels("fig15")]


def test_step_panels_are_nose_up_and_fall_back_to_imu():
    rate, pitch, accel = STEP_PANELS
    table = pd.DataFrame(
        {"t": [0.0, 1.0], "pitch": [0.1, -0.2], "pitch_rate": [1.0, 2.0], "imu_ax": [3.0, 4.0]}
    )
    np.testing.assert_allclose(pitch.values(table), [-0.1, 0.2])  # paper: nose-up positive = -pitch
    np.testing.assert_allclose(rate.values(table), [-1.0, -2.0])
    np.testing.assert_allclose(accel.values(table), [3.0, 4.0])  # simulated long_accel is imu_ax
    table["long_accel"] = [5.0, 6.0]
    np.testing.assert_allclose(accel.values(table), [5.0, 6.0])
    assert accel.values(None) is None and accel.label == "longitudinal acceleration [m/s^2]"
