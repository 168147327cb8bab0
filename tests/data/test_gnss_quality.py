"""GNSS fix types, per-fix sigma, the noise of position-derived signals and the TIC floor (issue 17)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from synth_recordings import GEOID_SEP, GNSS_ORIGIN, T0_EPOCH, gga_sentence

from bunker.data import gnss_quality as gq
from bunker.data.nmea import nmea_checksum, read_nmea
from bunker.data.signals import derivative
from bunker.metrics import tic
from bunker.metrics.accuracy import (
    ACCURACY_OK,
    ACCURACY_UNKNOWN,
    NOT_ASSESSED,
    RECEIVER_LIMITED,
    accuracy_flag,
    tic_floor,
)


def test_navsat_status_and_covariance_give_type_and_sigma():
    # the receiver: status SBAS, 0.81 m^2 on the diagonal, approximated
    assert gq.navsat_sigma_h(0.81, 0.81, 1) == pytest.approx(0.9)
    assert gq.navsat_sigma_h(0.81, 0.49, 2) == pytest.approx(math.sqrt(0.65))  # RMS of the two axes
    assert math.isnan(gq.navsat_sigma_h(0.81, 0.81, 0))  # COVARIANCE_TYPE_UNKNOWN
    assert math.isnan(gq.navsat_sigma_h(0.0, 0.0, 2))
    assert gq.navsat_fix_type(1, 0.9) == "sbas"
    assert gq.navsat_fix_type(0, math.nan) == "single"
    assert gq.navsat_fix_type(-1, math.nan) == "no_fix"
    # GBAS_FIX: RTK, fixed or float by the covariance, "rtk" when it is unknown
    assert gq.navsat_fix_type(2, 0.007) == "rtk_fixed"
    assert gq.navsat_fix_type(2, 0.2) == "rtk_float"
    assert gq.navsat_fix_type(2, math.nan) == "rtk"
    assert gq.navsat_fix_type(7, math.nan) == "other"


def test_gga_quality_types_and_sigma_sources():
    kinds = [gq.gga_fix_type(q) for q in (4, 5, 2, 1, 6, 0, 9)]
    assert kinds == ["rtk_fixed", "rtk_float", "sbas", "single", "dead_reckoning", "no_fix", "other"]
    sigma, source = gq.fix_sigma(
        ["sbas", "sbas", "sbas", "single", "dead_reckoning"],
        gst=[0.5, np.nan, np.nan, np.nan, np.nan],
        hdop=[1.5, 1.5, np.nan, 2.0, 1.0],
    )
    # GST first, then HDOP x EPE, then EPE alone; dead reckoning has no figure
    np.testing.assert_allclose(sigma[:4], [0.5, 1.5 * gq.EPE_M["sbas"], gq.EPE_M["sbas"], 2.0 * 4.0])
    assert math.isnan(sigma[4])
    assert list(source) == ["gst", "hdop", "fix_type", "hdop", "fix_type"]
    cov, src = gq.fix_sigma(["rtk"], covariance=[0.007], hdop=[3.0])
    assert cov[0] == 0.007 and src[0] == "covariance"


def test_accuracy_summary_fractions_and_class():
    tab = pd.DataFrame(
        {
            "gnss_fix_type": ["rtk_fixed"] * 6 + ["rtk_float"] * 3 + ["sbas"],
            "gnss_sigma_h_m": [0.01] * 6 + [0.3] * 3 + [1.0],
            "gnss_sigma_source": ["hdop"] * 10,
        }
    )
    s = gq.accuracy_summary(tab)
    assert s["fix_types"] == {"rtk_fixed": 0.6, "rtk_float": 0.3, "sbas": pytest.approx(0.1)}
    assert list(s["fix_types"]) == ["rtk_fixed", "rtk_float", "sbas"]  # best first
    assert s["main_fix_type"] == "rtk_fixed" and s["n_fixes"] == 10
    assert s["sigma_h_m"]["median"] == pytest.approx(0.01) and s["sigma_h_m"]["max"] == 1.0
    assert s["accuracy_class"] == "centimetre" and s["sigma_sources"] == {"hdop": 10}
    assert gq.accuracy_class(0.3) == "decimetre" and gq.accuracy_class(0.9) == "metre"
    assert gq.accuracy_class(math.nan) == "unknown"
    with pytest.raises(KeyError, match="gnss_sigma_h_m"):
        gq.accuracy_summary(tab.drop(columns="gnss_sigma_h_m"))


def test_slope_noise_gain_is_that_of_a_least_squares_slope():
    """The gain against a Monte Carlo of the least-squares slope of white noise."""
    assert gq.slope_noise_gain(2) == pytest.approx(math.sqrt(2.0))
    rng = np.random.default_rng(0)
    for n in (3, 5, 9):
        k = np.arange(n) - (n - 1) / 2
        slopes = rng.normal(size=(20000, n)) @ k / (k @ k)
        assert slopes.std() == pytest.approx(gq.slope_noise_gain(n), rel=0.03), n
    with pytest.raises(ValueError, match="at least 2 samples"):
        gq.slope_noise_gain(1)


@pytest.mark.parametrize(
    ("rate", "window", "method"), [(2.5, 101, "savgol"), (10.0, 25, "savgol"), (5.0, 11, "central")]
)
def test_derivative_noise_gain_is_that_of_the_preprocessing(rate, window, method):
    """Fixes of unit white noise, interpolated to 50 Hz and differentiated as preprocess does: the
    derivative's standard deviation is the gain; near the slope over the window's fixes."""
    rng = np.random.default_rng(2)
    tf = np.arange(0.0, 4000.0 / rate, 1.0 / rate)
    t = np.arange(0.0, tf[-1], 0.02)
    x = np.interp(t, tf, rng.normal(size=tf.size))
    d = derivative(x, 0.02, method=method, window=window, polyorder=2)[300:-300]
    g = gq.derivative_noise_gain(rate, 0.02, method=method, window=window, polyorder=2)
    assert d.std() == pytest.approx(g, rel=0.04)
    n = max(2, round(window * 0.02 * rate)) if method == "savgol" else 2
    assert g == pytest.approx(gq.slope_noise_gain(n) * rate, rel=0.25)


def test_signal_noise_of_positions_velocities_and_accelerations():
    noise = gq.signal_noise(0.9, 0.65, ["x", "vx", "speed", "long_accel", "yaw_rate"])
    assert set(noise) == {"x", "vx", "speed", "long_accel"}  # yaw_rate does not come from positions
    assert noise["x"]["sigma"] == 0.9
    assert noise["vx"]["sigma"] == pytest.approx(0.585) and noise["speed"]["sigma"] == pytest.approx(0.585)
    assert noise["long_accel"]["sigma"] == pytest.approx(0.9 * 0.65**2)
    assert gq.signal_noise(math.nan, 0.65, ["vx"]) == {"vx": {"sigma": None, "how": noise["vx"]["how"]}}
    pre = {"gnss_accuracy": {"signal_noise": {"vx": {"sigma": 0.5}, "x": {"sigma": None}}}}
    got = gq.noise_from_summary(pre)
    assert got["vx"] == 0.5 and math.isnan(got["x"])
    assert gq.noise_from_summary(None) == {} and gq.noise_from_summary({"gnss_accuracy": None}) == {}


def test_tic_floor_is_the_tic_of_a_perfect_model():
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 60.0, 6001)
    truth = 0.5 + 0.2 * np.sin(0.3 * t)
    for e in (0.02, 0.3, 1.0):
        meas = truth + rng.normal(0.0, e, t.size)
        rms_m = float(np.sqrt(np.mean(meas**2)))
        assert tic_floor(e, rms_m) == pytest.approx(tic(truth, meas), rel=0.02), e
    assert tic_floor(0.0, 1.0) == 0.0 and tic_floor(1.0, 0.0) == 1.0 and tic_floor(2.0, 1.0) == 1.0
    assert math.isnan(tic_floor(math.nan, 1.0))
    assert accuracy_flag(0.5, True) == RECEIVER_LIMITED and accuracy_flag(0.05, True) == ACCURACY_OK
    assert accuracy_flag(math.nan, True) == ACCURACY_UNKNOWN and accuracy_flag(0.5, False) == NOT_ASSESSED


def _gst(t_epoch: float, s_lat: float, s_lon: float) -> str:
    import datetime as dt

    tod = dt.datetime.fromtimestamp(t_epoch, tz=dt.UTC)
    hhmmss = tod.strftime("%H%M%S") + f".{int(round(tod.microsecond / 1e4)) % 100:02d}"
    body = f"GPGST,{hhmmss},1.0,{s_lat:.3f},{s_lon:.3f},0.0,{s_lat:.3f},{s_lon:.3f},{2 * s_lat:.3f}"
    return f"${body}*{nmea_checksum(body):02X}"


def test_nmea_non_rtk_log_gets_fix_types_and_sigma(tmp_path):
    """A DGPS/single log (qualities 2 and 1, HDOP 1.2 and 0.6 as written) with GST on some fixes."""
    lines = []
    for i in range(40):
        t = T0_EPOCH + 0.5 * i
        q = 2 if i < 30 else 1
        lines.append(
            gga_sentence(t, GNSS_ORIGIN[0] + 1e-6 * i, GNSS_ORIGIN[1], GNSS_ORIGIN[2] + GEOID_SEP, q)
        )
        if i < 10:
            lines.append(_gst(t, 0.6, 0.8))
    path = tmp_path / "dgps.nmea"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="nmea_accept_quality"):
        read_nmea(path)  # RTK only by default
    rec = read_nmea(path, accept_quality=(1, 2, 4, 5))
    tab = rec.table
    assert list(tab["gnss_fix_type"].unique()) == ["sbas", "single"]
    np.testing.assert_allclose(tab["hdop"], 0.6)  # the synthetic GGA's HDOP field
    np.testing.assert_allclose(tab["gnss_sigma_h_m"][:10], math.sqrt((0.36 + 0.64) / 2))  # from GST
    np.testing.assert_allclose(tab["gnss_sigma_h_m"][10:30], 0.6 * gq.EPE_M["sbas"])
    np.testing.assert_allclose(tab["gnss_sigma_h_m"][30:], 0.6 * gq.EPE_M["single"])
    assert list(tab["gnss_sigma_source"][8:12]) == ["gst", "gst", "hdop", "hdop"]
    assert gq.accuracy_summary(tab)["accuracy_class"] == "metre"


def test_nmea_rtk_fixture_is_centimetre(nmea_log):
    tab = read_nmea(nmea_log).table
    assert set(tab["gnss_fix_type"]) == {"rtk_fixed", "rtk_float"}
    fixed = tab["gnss_fix_type"] == "rtk_fixed"
    np.testing.assert_allclose(tab["gnss_sigma_h_m"][fixed], 0.6 * gq.EPE_M["rtk_fixed"])
    assert (tab["gnss_fix_type"] == "rtk_float").sum() == tab["rtk_float"].sum() > 0
    assert gq.accuracy_summary(tab)["accuracy_class"] == "centimetre"
