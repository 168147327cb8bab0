"""The synthetic twin (bunker.calibrate.twin, ``bunker twin``): a recording of the model at moved
parameters, read back as a field recording; bad moves named; an earlier twin kept when one fails."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bunker import cli
from bunker.calibrate import FIT_REDUCED_OVERRIDES, calibrate
from bunker.calibrate.twin import TWIN_FILE, make_twin, parse_move, read_twin, resolve_moves
from bunker.data.preprocess import load_options, preprocess
from bunker.data.rosbag import bag_topics
from bunker.errors import ArgumentError
from bunker.spec import SpecError

KPHI = "terrain.soils.sandy_loam.kphi"
K = "terrain.soils.sandy_loam.K"
MU = "vehicle.roller_contact.friction.mu_k"
LAYOUT = ["reduced.belt_path=layout"]  # no full-model settling of the belt path in the tests
TWIN_SETTINGS = [*FIT_REDUCED_OVERRIDES, "reduced.step_size_s=5e-3", "reduced.min_step_size_s=1.25e-3"]


@pytest.fixture(scope="module")
def twin20(tmp_path_factory, data_dir):
    """The reduced model's noisy twin of fig20, 0-12 s, at kphi = 789579 (x 0.7) and the roller friction
    mu_k x 1.3 (which the reduced model, without rollers, does not read: bunker.reduced.inputs); a step
    of at most 5 ms, so that the twin is not the fit's own numerical model (10 ms)."""
    out = tmp_path_factory.mktemp("twin")
    doc = make_twin(
        "fig20",
        {KPHI: 789579.0, MU: "x1.3"},
        out_dir=out,
        model="reduced",
        stop_time=12.0,
        overrides=TWIN_SETTINGS,
        data_dir=data_dir,
        seed=3,
    )
    return out, doc


def test_twin_directory_holds_a_recording_its_options_and_the_truth(twin20):
    out, doc = twin20
    exp = out / "fig20"
    assert sorted(p.name for p in exp.iterdir()) == ["fig20_twin", "preprocess.yaml", TWIN_FILE]
    assert read_twin(exp) == doc == json.loads((exp / TWIN_FILE).read_text())
    moved = {m["path"]: m for m in doc["moved"]}
    assert moved[MU]["default"] == 0.3 and moved[MU]["factor"] == 1.3
    assert moved[MU]["value"] == pytest.approx(0.39)
    assert moved[KPHI] == {"path": KPHI, "default": 1127970.0, "value": 789579.0, "factor": None}
    assert doc["overrides"][-2:] == [f"{KPHI}=789579.0", f"{MU}={0.3 * 1.3!r}"]
    assert doc["model"] == "reduced" and doc["noise"] and doc["seed"] == 3 and doc["stop_time_s"] == 12.0
    # the run itself used the moved soil (run.json lists the applied overrides)
    run = json.loads((out / "truth" / "fig20" / "run.json").read_text())
    assert f"{KPHI}=789579.0" in run["overrides"]
    # the bag has every topic of the writer; the recording's options keep the instruments only
    topics = bag_topics(exp / "fig20_twin")
    assert {"/imu/data", "/fix", "/bunker_status", "/ground_truth/odom", "/tf"} <= set(topics)
    opts = load_options(exp / "preprocess.yaml")
    assert opts.bag_topics == ("/imu/data", "/fix", "/bunker_status")
    assert opts.onset_signal == "sprocket" and 3.5 < opts.sim_onset_time < 4.5  # fig20 starts at ~3.9 s


def test_the_recording_reads_back_as_a_field_recording(twin20, tmp_path):
    """preprocess with the twin's options: GNSS positions and IMU rates on the run's time base; the yaw
    rate and speed follow the noise-free run to the sensors' noise (TIC as the pipeline scores it)."""
    from bunker.steps.metrics import score_experiment

    out, _ = twin20
    summary = preprocess(
        [out / "fig20" / "fig20_twin"], tmp_path, load_options(out / "fig20" / "preprocess.yaml")
    )
    assert set(summary["selection"]) == {"gnss", "imu", "motors"}  # no pose: the truth is not read
    measured = pd.read_csv(tmp_path / "measured.csv")
    assert {"x", "y", "vx", "vy", "speed", "yaw_rate", "imu_gz"} <= set(measured.columns)
    # no pose and no IMU orientation: the yaw is the GNSS course fused with the IMU rate (bunker.data.frames)
    assert summary["frames"]["heading"]["source"] == "gnss_course" and summary["warnings"] == []
    assert (
        abs(summary["onset"]["t_onset_reference_clock"] - 1.7e9 - summary["onset"]["sim_onset_time"]) < 0.03
    )
    truth = out / "truth" / "fig20" / "signals.csv"
    table = score_experiment(
        truth,
        tmp_path / "s.csv",
        "fig20",
        measured_csv=tmp_path / "measured.csv",
        signals=["yaw_rate", "speed"],
    )
    tic = dict(zip(table.signal, table.tic, strict=True))
    assert tic["yaw_rate"] < 0.01, tic  # a 0.01 deg/s/sqrt(Hz) gyro
    assert tic["speed"] < 0.06, tic  # RTK positions (7 mm) differentiated over 1 s windows
    assert tic["speed"] > 1e-3, tic  # but noisy: the noise is on


def test_moves_are_parsed_and_resolved_with_clear_errors():
    assert parse_move("terrain.soils.sandy_loam.kphi=x0.6") == (KPHI, "x0.6")
    assert parse_move(f"{K}=*1.8") == (K, "x1.8")
    assert parse_move(f"{K}=0.04") == (K, 0.04)
    for bad, match in [
        ("kphi", "give PATH=VALUE or PATH=xFACTOR"),
        ("=x2", "give PATH=VALUE"),
        (f"{K}=big", "'big' is not a number"),
        (f"{K}=xbig", "'xbig' is not a number"),
        (f"{K}=nan", "not a finite number"),
    ]:
        with pytest.raises(ArgumentError, match=match):
            parse_move(bad)
    (m,) = resolve_moves("fig20", {"vehicle.roller_contact.friction.mu_k": "x1.3"})
    assert (m.default, m.factor) == (0.3, 1.3) and m.value == pytest.approx(0.39)
    with pytest.raises(ArgumentError, match="no parameter moved"):
        resolve_moves("fig20", {})
    with pytest.raises(SpecError, match="kphee"):
        resolve_moves("fig20", {"terrain.soils.sandy_loam.kphee": "x2"})
    with pytest.raises(ArgumentError, match="give a number or 'x<factor>'"):
        resolve_moves("fig20", {K: "double"})
    with pytest.raises(ArgumentError, match="not a number; only numbers move"):
        resolve_moves("fig20", {"experiment.terrain": 2.0})


def test_bad_arguments_and_a_failed_twin_keep_the_earlier_one(twin20, tmp_path, data_dir):
    out, doc = twin20
    before = {p.name: p.stat().st_mtime_ns for p in (out / "fig20").iterdir()}
    with pytest.raises(ArgumentError, match=r"sensors \['lidar'\] unknown"):
        make_twin("fig20", {K: 0.03}, out_dir=out, model="reduced", sensors=("imu", "lidar"))
    with pytest.raises(ArgumentError, match="must include encoders"):
        make_twin("fig20", {K: 0.03}, out_dir=out, model="reduced", sensors=("imu", "gnss"))
    with pytest.raises(ArgumentError, match="model 'rigid' unknown"):
        make_twin("fig20", {K: 0.03}, out_dir=out, model="rigid")
    with pytest.raises(SpecError, match="K"):  # out of its range: the spec's check, before any run
        make_twin("fig20", {K: -1.0}, out_dir=out, model="reduced", overrides=LAYOUT)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "fig20").iterdir()} == before
    assert read_twin(out / "fig20") == doc
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary directory left
    with pytest.raises(ArgumentError, match="no twin file"):
        read_twin(tmp_path)


def test_cli_twin_makes_the_directory_and_names_bad_moves(tmp_path, capsys, data_dir):
    args = ["twin", "fig20", "--model", "reduced", "--stop-time", "5", "--noise", "off", "--quiet"]
    args += ["--set", LAYOUT[0], "--data-dir", str(data_dir), "--out", str(tmp_path)]
    assert cli.main([*args, "--move", f"{K}=x1.8", "--move", f"{KPHI}=700000"]) == 0
    line = capsys.readouterr().out
    assert "fig20: twin of the reduced model, 5 s, ideal imu+gnss+encoders" in line
    assert f"{K} 0.025 -> 0.045 (x1.8)" in line and f"{KPHI} 1.12797e+06 -> 700000" in line
    doc = read_twin(tmp_path / "fig20")
    assert not doc["noise"] and [m["path"] for m in doc["moved"]] == [K, KPHI]
    signals = pd.read_csv(tmp_path / "truth" / "fig20" / "signals.csv")
    assert np.isclose(signals.t.iloc[-1], 5.0)
    assert cli.main([*args, "--move", f"{K}=x1.8", "--move", f"{K}=x2"]) == 2
    assert f"{K} is moved twice" in capsys.readouterr().err
    assert cli.main([*args, "--move", "terrain.soils.sandy_loam.kphee=x2"]) == 2
    assert "kphee" in capsys.readouterr().err
    short = [a if a != "5" else "2" for a in args]  # fig20's sprockets start at 3.9 s
    assert cli.main([*short, "--out", str(tmp_path / "short"), "--move", f"{K}=x1.8"]) == 2
    assert "no motion onset up to 2 s" in capsys.readouterr().err
    assert not (tmp_path / "short" / "fig20").exists()


def test_calibration_recovers_what_the_twin_determines(twin20, tmp_path, data_dir):
    """Item 4, short: from the defaults, a fit of kphi and mu_k on the twin's recording (preprocessed as a
    field recording) finds kphi within 15 %, reports mu_k (the reduced model has no roller-track contact:
    bunker.reduced.inputs) as not in the model and leaves it at its start, brings the worst TIC of fig20
    down by at least 3x, and improves the held-out fig18 (a turn on the spot on the same soil, its own
    twin) with the fitted values: the sum of TIC^2 over its meaningful signals (noise floor below 0.1)."""
    from bunker.calibrate.twin import held_out_improvement
    from bunker.steps.calibration import simulate_calibrated
    from bunker.steps.metrics import score_experiment

    out, _ = twin20
    pre = tmp_path / "fig20"
    preprocess([out / "fig20" / "fig20_twin"], pre, load_options(out / "fig20" / "preprocess.yaml"))
    signals = ["yaw_rate", "speed", "vx", "vy"]
    res = calibrate(
        ["fig20"],
        [pre / "measured.csv"],
        [KPHI, MU],
        model="reduced",
        signals=signals,
        out=tmp_path / "fit",
        data_dir=data_dir,
        workers=2,
        max_evaluations=40,  # 32 on 2026-12-18: found in 10, then re-weighted runs within 0.05 %
    )
    assert res.status == "converged", res.warnings
    assert res.optimum[KPHI] == pytest.approx(789579.0, rel=0.15), res.optimum
    assert res.optimum[MU] == 0.3  # kept at its start, not fitted
    rules = {w["parameter"]: w["rule"] for w in res.uncertainty["reduced"]["warnings"]}
    assert rules == {MU: "not_in_model"}, res.uncertainty["reduced"]["warnings"]
    assert any(MU in w and "rule not_in_model" in w for w in res.warnings), res.warnings
    assert all(h["x"][MU] == 0.3 for h in res.history)
    # the robust standard error of the recording's autocorrelated residuals is the larger
    unc = res.uncertainty["reduced"]
    assert unc["standard_error"][0] > 2.0 * unc["standard_error_iid"][0], unc
    assert unc["standard_error"][1] is None and unc["free"] == [True, False]
    before = res.tic_before["reduced"]["tic"]["fig20"]
    after = res.tic_after["reduced"]["tic"]["fig20"]
    assert max(before.values()) >= 3.0 * max(after.values()), (before, after)

    make_twin(
        "fig18", {KPHI: 789579.0, MU: "x1.3"}, out_dir=out, model="reduced", stop_time=8.0,
        overrides=TWIN_SETTINGS, data_dir=data_dir, seed=4,
    )  # fmt: skip
    held = tmp_path / "fig18"
    preprocess([out / "fig18" / "fig18_twin"], held, load_options(out / "fig18" / "preprocess.yaml"))
    tic = {}
    runs = {"truth": out / "truth" / "fig18"}
    for stage, fitted in (("default", None), ("fitted", tmp_path / "fit" / "fitted.yaml")):
        runs[stage] = tmp_path / stage
        simulate_calibrated(
            "fig18", runs[stage], held / "measured.csv", model="reduced", variant=None,
            overrides=TWIN_SETTINGS, fitted_yaml=fitted, data_dir=data_dir,
        )  # fmt: skip
    for stage, run in runs.items():
        table = score_experiment(
            run / "signals.csv", tmp_path / f"{stage}.csv", "fig18", measured_csv=held / "measured.csv",
            signals=signals,
        )  # fmt: skip
        tic[stage] = dict(zip(table.signal, table.tic.astype(float), strict=True))
    verdict = held_out_improvement(tic["default"], tic["fitted"], tic["truth"])
    assert verdict["meaningful"] == ["yaw_rate"], tic  # fig18 turns on the spot: the yaw rate tells
    assert verdict["improved"], (verdict, tic)


def test_held_out_improvement_counts_the_meaningful_signals_only():
    from bunker.calibrate.twin import held_out_improvement

    floor = {"yaw_rate": 0.003, "vx": 0.6}
    better = held_out_improvement({"yaw_rate": 0.04, "vx": 0.56}, {"yaw_rate": 0.01, "vx": 0.62}, floor)
    assert better == {"meaningful": ["yaw_rate"], "sum_tic2_before": pytest.approx(0.0016),
                      "sum_tic2_after": pytest.approx(1e-4), "improved": True}  # fmt: skip
    worse = held_out_improvement({"yaw_rate": 0.01, "vx": 0.9}, {"yaw_rate": 0.02, "vx": 0.6}, floor)
    assert not worse["improved"]
    assert not held_out_improvement({"vx": 0.9}, {"vx": 0.1}, floor)["improved"]  # nothing meaningful
    with pytest.raises(ArgumentError, match=r"no noise floor for \['vy'\]"):
        held_out_improvement({"vy": 0.1}, {"vy": 0.1}, floor)
