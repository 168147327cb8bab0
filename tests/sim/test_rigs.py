"""Test rigs (drawbar pull, static sinkage, steady turning): theory, set-up, named errors and short runs.

The simulated cases are short (settling 0.8-1.0 s, windows 0.2-0.5 s) but assert physics: thrust grows
with slip and stays at or below the soil limit without grousers, sinkage grows with load and is near
Bekker's value, the yaw rate of a skid-steer turn is below the no-slip value. The full-length runs are in
``benchmarks/rigs_report.py`` and behind ``-m slow``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bunker.rigs_cli import main
from bunker.sim import rigs
from bunker.spec import SpecError, default_params_dir, load_setup

SHORT_DRAWBAR = ["rig.settle_s=0.8", "rig.ramp_s=0.2", "rig.transient_s=0.8", "rig.window_s=0.4"]
SHORT_TURNING = ["rig.settle_s=0.8", "rig.ramp_s=0.2", "rig.transient_s=0.3", "rig.window_s=0.5"]


# ---------------------------------------------------------------------------------------------------------
# theory and set-up (no simulation)
# ---------------------------------------------------------------------------------------------------------


def test_rig_files_load_and_unknown_keys_are_named(tmp_path):
    for name in rigs.RIGS:
        spec = rigs.load_rig(name)
        assert spec.rig == name and spec.base_experiment == "fig21"
    assert rigs.load_rig("drawbar").slips == (0.02, 0.05, 0.1, 0.2, 0.3, 0.5)
    assert rigs.load_rig("drawbar", ["settle_s=0.5"]).settle_s == 0.5
    with pytest.raises(SpecError, match="unknown parameter 'sttle_s'.*valid:.*settle_s"):
        rigs.load_rig("drawbar", ["sttle_s=0.5"])
    with pytest.raises(SpecError, match="unknown rig 'brake'"):
        rigs.load_rig("brake")
    with pytest.raises(SpecError, match=r"slips: slip 1.5 is outside \(0, 1\]"):
        rigs.load_rig("drawbar", [("slips", [0.1, 1.5])])
    with pytest.raises(SpecError, match="settle_s must be > 0"):
        rigs.load_rig("sinkage", ["settle_s=0"])
    # a stray key in a rig file is named with the file
    pdir = tmp_path / "params"
    (pdir / "rigs").mkdir(parents=True)
    text = (default_params_dir() / "rigs" / "turning.yaml").read_text()
    (pdir / "rigs" / "turning.yaml").write_text(text + "windows_s: 3\n")
    with pytest.raises(SpecError, match=r"turning.yaml: unknown key\(s\) windows_s"):
        rigs.load_rig("turning", params_dir=pdir)


def test_start_height_reproduces_the_experiments_clearance():
    """1.5 mm clearance at the grouser tips gives the experiments' RP height; without grousers h_g lower."""
    rig = rigs.load_rig("sinkage")
    zero = [(0.0, 0.0), (2.0, 0.0)]
    setup, info = rigs.rig_setup(rig, "sandy_loam", True, 1.0, (zero, zero))
    assert info["start_rp_m"][2] == pytest.approx(load_setup("fig18").experiment.start_rp[2], abs=1e-5)
    assert setup.terrain.name == "sandy_loam" and setup.experiment.stop_time == 1.0
    assert setup.experiment.commanded.sprocket_right is not None
    bare, info0 = rigs.rig_setup(rig, "sandy_loam", False, 1.0, (zero, zero))
    assert not bare.vehicle.track.grouser_has.any()
    h_g = setup.vehicle.track.grouser_height
    assert info["start_rp_m"][2] - info0["start_rp_m"][2] == pytest.approx(h_g, abs=1e-6)


def _outputs(path):
    return path.exists() and any(path.iterdir())


def test_bad_arguments_give_named_errors_and_write_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as ex:
        main(["rig", "drawbar", "--slips", "0.1,1.5", "--out", str(out)])
    assert ex.value.code == 2
    assert "argument --slips: slip 1.5 is outside (0, 1]" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["rig", "drawbar", "--slips", "0.1,ten", "--out", str(out)])
    assert "argument --slips: slips: 'ten' is not a number" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["rig", "turning", "--sprocket-speeds", "5", "--out", str(out)])
    assert "argument --sprocket-speeds" in capsys.readouterr().err and not out.exists()
    cases = [
        (["sinkage", "--terrain", "moon_dust"], "unknown terrain 'moon_dust'"),
        (["sinkage", "--set", "rig.settle=2"], "unknown parameter 'settle'"),
        (["sinkage", "--set", "rigs.settle_s=2"], "SECTION one of vehicle, terrain, solver, experiment, rig"),
        (["sinkage", "--set", "vehicle.chassis.mas_kg=200"], "unknown parameter 'chassis.mas_kg'"),
        (["drawbar", "--terrain", "concrete_step", "--set", "rig.start_xy_m=[0, 0]"], "is not level"),
        (["turning", "--data-dir", str(tmp_path / "nowhere")], "--data-dir"),
    ]
    for argv, message in cases:
        assert main(["rig", *argv, "--out", str(out)]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and f"bunker rig {argv[0]}: error:" in err, (argv, err)
        assert not _outputs(out)


# ---------------------------------------------------------------------------------------------------------
# short simulations
# ---------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def drawbar_bare(tmp_path_factory):
    """Drawbar on sandy loam without grousers at 5 % and 50 % slip, through the CLI."""
    out = tmp_path_factory.mktemp("drawbar") / "out"
    argv = ["rig", "drawbar", "--terrain", "sandy_loam", "--no-grousers", "--slips", "0.05,0.5", "--quiet"]
    for o in SHORT_DRAWBAR:
        argv += ["--set", o]
    assert main([*argv, "--out", str(out)]) == 0
    return out


def test_drawbar_thrust_grows_with_slip_and_stays_below_the_soil_limit(drawbar_bare):
    sm = json.loads((drawbar_bare / "summary.json").read_text())
    assert {"slip", "dp_over_w", "wong_over_w", "grousers"} <= set(sm)
    assert sm["grousers"] is False and sm["slip"] == [0.05, 0.5]
    lo, hi = sm["dp_over_w"]
    limit = sm["soil_limit_over_w"][1]
    assert limit == pytest.approx(math.tan(math.radians(20)), rel=1e-9)  # sandy loam: c = 0
    assert 0.02 < lo < hi <= limit  # grows with slip, at most the Mohr-Coulomb limit W tan(phi)
    assert hi > 0.6 * limit  # and close to it at 50 % slip (saturation)
    w_lo, w_hi = sm["wong_over_w"]
    assert w_lo < w_hi < limit and hi < w_hi + 0.02  # pull = thrust - resistance <= Wong's thrust
    assert sm["slip_measured"] == pytest.approx(sm["slip"], abs=0.01)
    assert all(0.5 < L < 0.9 for L in sm["contact_length_m"])  # the lower run on soft soil, m
    assert sm["weight_n"] == pytest.approx(177.5034 * 9.80665, rel=1e-6)  # without the grouser pieces
    for f in ("series.csv", "slips.csv", "drawbar.png"):
        assert (drawbar_bare / f).stat().st_size > 0


@pytest.fixture(scope="module")
def sinkage_two_loads():
    rig = rigs.load_rig("sinkage", ["settle_s=1.0", "window_s=0.2"])
    base = 149.4571417177305  # params/vehicle/as_published.yaml chassis.mass_kg
    return [
        rigs.run_sinkage(rig, "sandy_loam", grousers=False, overrides=[f"vehicle.chassis.mass_kg={m}"])
        for m in (base, base + 100.0)
    ]


def test_sinkage_grows_with_load_and_is_near_bekker(sinkage_two_loads):
    light, heavy = (r.summary for r in sinkage_two_loads)
    assert heavy["weight_n"] - light["weight_n"] == pytest.approx(100.0 * 9.80665, rel=1e-9)
    assert heavy["mean_sinkage_m"] > 1.3 * light["mean_sinkage_m"] > 0.0
    for sm in (light, heavy):
        assert sm["mean_sinkage_m"] == pytest.approx(sm["bekker_sinkage_m"], rel=0.15)
        assert sm["supported_load_n"] == pytest.approx(sm["weight_n"], rel=0.03)  # static equilibrium
        assert sm["grousers"] is False and sm["bearing_area_m2"] == pytest.approx(sm["contact_area_m2"])
        assert 1e-3 < sm["mean_sinkage_m"] < 1e-2
    el = sinkage_two_loads[0].table
    assert set(el.side) == {"left", "right"} and len(el) == 160
    assert np.isfinite(el.sinkage_m).all() and el.grouser_sinkage_m.isna().all()


def test_turning_yaw_rate_below_no_slip(tmp_path):
    out = tmp_path / "turn"
    argv = ["rig", "turning", "--terrain", "linoleum", "--sprocket-speeds", "9.8776,1.6988", "--quiet"]
    for o in SHORT_TURNING:
        argv += ["--set", o]
    assert main([*argv, "--out", str(out)]) == 0
    sm = json.loads((out / "summary.json").read_text())
    assert {"yaw_rate", "no_slip_yaw_rate", "radius_m", "side_slip_m_s"} <= set(sm)
    assert sm["no_slip_yaw_rate"] == pytest.approx(1.2254, abs=1e-4)
    assert 0.5 * sm["no_slip_yaw_rate"] < sm["yaw_rate"] < 0.95 * sm["no_slip_yaw_rate"]  # skid
    assert sm["forward_speed_m_s"] == pytest.approx(sm["no_slip_speed_m_s"], rel=0.1)
    assert sm["radius_m"] > sm["no_slip_radius_m"] > 0  # a wider turn than the kinematic one
    assert abs(sm["side_slip_m_s"]) < 0.1
    for f in ("series.csv", "turning.png"):
        assert (out / f).stat().st_size > 0


# ---------------------------------------------------------------------------------------------------------
# full length (benchmarks/rigs_report.py runs all cases)
# ---------------------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_drawbar_full_length_follows_wong_without_grousers():
    """Default windows, bare track: the pull rises with slip, stays below the soil limit and sits below
    Wong's thrust by a small, nearly constant motion resistance (< 8 % of W)."""
    res = rigs.run_drawbar(rigs.load_rig("drawbar"), "sandy_loam", False, [0.02, 0.2, 0.5])
    sm = res.summary
    dp, wong = np.array(sm["dp_over_w"]), np.array(sm["wong_over_w"])
    assert np.all(np.diff(dp) > 0) and np.all(dp <= np.array(sm["soil_limit_over_w"]))
    assert np.all((wong - dp > 0) & (wong - dp < 0.08))
