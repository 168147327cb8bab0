"""Sprocket inputs: recorded files, commanded profiles, the 50 Hz filter, bad files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.io

from bunker.sim.inputs import InputError, commanded_speeds, filter_drive, read_recorded_speeds, select_input
from bunker.spec import load_setup


def test_recorded_fig15_statistics(data_dir):
    s = read_recorded_speeds(data_dir / "Fig_15_speeds.mat")
    assert s.source == "recorded" and len(s.t) == 2001
    w = (s.t >= 7) & (s.t <= 38.9)
    assert s.right[w].mean() == pytest.approx(9.8776, abs=2e-3)  # docs/model.md §10.1: speed0 = right
    assert s.left[w].mean() == pytest.approx(1.6988, abs=2e-3)
    moving = (np.abs(s.right) > 0) | (np.abs(s.left) > 0)
    assert s.t[np.flatnonzero(moving)[0]] == pytest.approx(4.617, abs=0.01)


def test_commanded_profiles_use_the_firmware_mapping():
    s = commanded_speeds(load_setup("fig15").experiment)
    r, b = 0.0866, 0.707
    right, left = s.at(np.array([4.0, 10.0]))
    assert right[0] == 0.0 and left[0] == 0.0
    assert right[1] == pytest.approx((0.5 + b / 2) / r)
    assert left[1] == pytest.approx((0.5 - b / 2) / r)
    s16 = commanded_speeds(load_setup("fig16").experiment)
    r16, l16 = s16.at(9.5)
    omega = 0.079 * (9.5 - 3.2)
    assert (r16 - l16) * r / b == pytest.approx(omega, rel=1e-3)
    s21 = commanded_speeds(load_setup("fig21").experiment)
    assert s21.at(2.99)[0] == 0.0 and s21.at(3.0)[0] == pytest.approx(5.72846083117084)


def test_commanded_is_the_fallback(tmp_path, data_dir):
    exp = load_setup("fig15").experiment
    assert select_input(exp, tmp_path).source == "commanded"
    assert select_input(exp, data_dir).source == "recorded"
    assert select_input(exp, data_dir, "commanded").source == "commanded"
    with pytest.raises(FileNotFoundError, match="Fig_15_speeds.mat"):
        select_input(exp, tmp_path, "recorded")


def test_filter_step_response_closed_form():
    wc = 2 * math.pi * 50
    f = filter_drive(np.array([0.0, 0.1, 0.1, 1.0]), np.array([0.0, 0.0, 2.0, 2.0]), wc, 0.2)
    t = np.array([0.101, 0.105, 0.12])
    expect = 2.0 * (1 - np.exp(-wc * (t - 0.1)))
    got = np.array([f.speed_at(x) for x in t])
    np.testing.assert_allclose(got, expect, atol=2e-3 * 2.0 + 2.0 * wc * 1e-4)
    # angle = integral of the speed
    expect_phi = 2.0 * ((0.2 - 0.1) - (1 - math.exp(-wc * 0.1)) / wc)
    assert f.angle_at(0.2) == pytest.approx(expect_phi, abs=2.0 * 1e-4)  # step smeared over one 1e-4 s cell


def test_filter_ramp_closed_form_and_compiled_recursion():
    """Ramp reference a t: w = a (t - (1 - exp(-wc t)) / wc) exactly at the samples; the compiled
    recursion gives the same bits as the plain Python one it replaced."""
    wc, a = 40.0, 3.0
    f = filter_drive(np.array([0.0, 1.0]), np.array([0.0, a]), wc, 0.5)
    t = f.t[f.t <= 1.0]
    np.testing.assert_allclose(f.speed[: t.size], a * (t - (1 - np.exp(-wc * t)) / wc), rtol=0, atol=1e-12)
    u = np.interp(f.t, [0.0, 1.0], [0.0, a])
    e = math.exp(-wc * 1e-4)
    w = [u[0]]
    for k in range(u.size - 1):
        s = (u[k + 1] - u[k]) / 1e-4
        w.append(u[k + 1] - s / wc + (w[k] - u[k] + s / wc) * e)
    assert np.array_equal(np.asarray(w), f.speed)


def test_bad_recorded_files(tmp_path):
    p = tmp_path / "Fig_15_speeds.mat"
    p.write_bytes(b"not a mat file at all")
    with pytest.raises(InputError, match="Fig_15_speeds.mat: not a readable MATLAB file"):
        read_recorded_speeds(p)
    t = np.linspace(0, 1, 11)
    scipy.io.savemat(p, {"t": t, "speed0": np.zeros(11)})
    with pytest.raises(InputError, match="'speed1' missing"):
        read_recorded_speeds(p)
    bad = np.zeros(11)
    bad[4] = np.nan
    scipy.io.savemat(p, {"t": t, "speed0": bad, "speed1": np.zeros(11)})
    with pytest.raises(InputError, match="'speed0' has non-finite value nan at index 4"):
        read_recorded_speeds(p)
    scipy.io.savemat(p, {"t": t, "speed0": np.zeros(10), "speed1": np.zeros(11)})
    with pytest.raises(InputError, match="differ in length"):
        read_recorded_speeds(p)
    scipy.io.savemat(p, {"t": t, "speed0": np.full(11, 500.0), "speed1": np.zeros(11)})
    with pytest.raises(InputError, match="wrong unit"):
        read_recorded_speeds(p)


def test_terrain_extent_check():
    import pandas as pd

    from bunker.sim.run import footprint_half_length, terrain_extent_check
    from bunker.spec import load_vehicle

    reach = footprint_half_length(load_vehicle())
    assert 0.5 < reach < 1.064 / 2  # within the paper's length of 1.064 m (Table A.2)
    df = pd.DataFrame({"x": [-1.06, 0.0, 3.0], "y": [0.0, 0.1, -0.2]})
    area = (-4.0, 4.0, -4.0, 4.0)
    assert terrain_extent_check(df, area, reach) == pytest.approx(1.0 - reach)
    df.loc[2, "x"] = 3.9
    assert terrain_extent_check(df, area, reach) < 0  # the front of the track is beyond x = 4 m
