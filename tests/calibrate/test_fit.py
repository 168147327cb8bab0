"""bunker.calibrate: a fit recovers the parameters of a synthetic measurement made by the model itself,
the cache, the penalty of a failing evaluation, the outputs, bad input (CLI and Python)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from bunker.calibrate import FIT_REDUCED_OVERRIDES, CalibrationError, calibrate
from bunker.errors import ArgumentError, DataError
from bunker.spec import SpecError, load_setup

STOP = 5.0  # s: fig20's input steps at 3.9 s; 1.1 s of turning on sandy loam
TRUTH = {"terrain.soils.sandy_loam.K": 0.034, "terrain.soils.sandy_loam.phi_deg": 23.0}
SIGNALS = ["yaw_rate", "v_forward", "vx"]


@pytest.fixture(scope="module")
def measured(tmp_path_factory, data_dir):
    """measured.csv of the reduced model (fit settings) at TRUTH, fig20 0-6 s, no noise."""
    from bunker.reduced import run_reduced

    setup = load_setup("fig20", overrides=[*FIT_REDUCED_OVERRIDES, *(f"{k}={v}" for k, v in TRUTH.items())])
    sig = run_reduced(setup, data_dir=data_dir, stop_time=STOP).signals
    path = tmp_path_factory.mktemp("calib") / "measured.csv"
    sig[["t", *SIGNALS, "yaw"]].to_csv(path, index=False, float_format="%.12g")
    return path


@pytest.fixture(scope="module")
def fitted(tmp_path_factory, measured, data_dir):
    out = tmp_path_factory.mktemp("calib_out") / "fit"
    seen = []
    res = calibrate(
        ["fig20"],
        [measured],
        list(TRUTH),
        signals=SIGNALS,
        data_dir=data_dir,
        out=out,
        workers=2,
        progress=seen.append,
    )
    return res, out, seen


def test_recovers_parameters(fitted):
    res, _, seen = fitted
    assert res.status == "converged"
    for path, v in TRUTH.items():
        assert res.optimum[path] == pytest.approx(v, rel=2e-3), path
    before = res.tic_before["reduced"]["tic"]["fig20"]
    after = res.tic_after["reduced"]["tic"]["fig20"]
    assert set(after) == set(SIGNALS)
    assert all(after[s] < 1e-3 < before[s] for s in SIGNALS)
    assert seen and seen[-1]["evaluations"] == len(res.history) and seen[-1]["best"] < 1e-5
    # the optimum's difference points were evaluated with it (speculatively, 2 workers): no new ones
    assert {h["phase"] for h in res.history} == {"start", "fit", "jacobian"}
    assert len({tuple(h["x"].values()) for h in res.history}) == len(res.history)


def test_outputs_parse_and_fitted_yaml_is_an_override_file(fitted):
    res, out, _ = fitted
    assert sorted(p.name for p in out.iterdir()) == [
        "cache.json",
        "calibration.json",
        "calibration.png",
        "fitted.yaml",
    ]
    assert not out.with_name(out.name + ".partial.json").exists()
    doc = json.loads((out / "calibration.json").read_text())
    assert doc["format"] == "bunker-calibration/1" and doc["status"] == "converged"
    assert doc["start"]["terrain.soils.sandy_loam.K"] == 0.025
    stage = doc["stages"][0]
    assert set(stage["standard_error"]) == set(TRUTH)
    corr = np.array(stage["correlation"], float)
    assert corr.shape == (2, 2) and np.allclose(np.diag(corr), 1.0) and np.allclose(corr, corr.T)
    assert len(doc["history"]) == doc["evaluations"] == len(res.history)
    setup = load_setup("fig20", overrides=[f"@{out / 'fitted.yaml'}"])
    soil = setup.terrain.soils[0]
    assert soil.name == "sandy_loam"
    assert soil.K == pytest.approx(res.optimum["terrain.soils.sandy_loam.K"], rel=1e-12)
    assert math.degrees(math.atan(soil.tanphi)) == pytest.approx(
        res.optimum["terrain.soils.sandy_loam.phi_deg"]
    )


def test_rerun_hits_the_cache(fitted, measured, data_dir):
    res, out, _ = fitted
    again = calibrate(
        ["fig20"], [measured], list(TRUTH), signals=SIGNALS, data_dir=data_dir, out=out, workers=1
    )
    assert all(h["cached"] for h in again.history)
    assert again.optimum == res.optimum
    assert any("evaluations loaded" in n for n in again.settings["cache"])


def _kphi_hypercube(measured, data_dir, out, **kwargs):
    """A fit of kphi from a 3-point Latin hypercube in ln(kphi) over 1e2..2e6 whose point at 6.8e3
    N/m^(n+2) makes the vehicle sink: Newton fails there at the fixed 10 ms step (fig20 0-5 s; not at
    955 or 8.9e4) and converges at 5 ms."""
    return calibrate(
        ["fig20"],
        [measured],
        ["terrain.soils.sandy_loam.kphi"],
        bounds=["terrain.soils.sandy_loam.kphi=1e2:2e6"],
        signals=SIGNALS,
        data_dir=data_dir,
        out=out,
        workers=1,
        global_starts=3,
        **{"max_evaluations": 6, **kwargs},
    )


def test_failing_evaluation_is_a_penalty_with_its_reason(tmp_path, measured, data_dir):
    # the fit's 10 ms step without its fallbacks (fit_settings off, the same settings as overrides)
    out = tmp_path / "fit"
    res = _kphi_hypercube(measured, data_dir, out, fit_settings=False, overrides=list(FIT_REDUCED_OVERRIDES))
    failed = [h for h in res.history if h["status"] == "failed"]
    assert failed and all("did not converge" in h["reason"] for h in failed)
    assert all(h["merit"] is None and h["tic"] == {} for h in failed)
    assert res.stages[0].best_eval.ok and res.optimum["terrain.soils.sandy_loam.kphi"] > 1e5
    assert res.status == "evaluation_limit"
    assert any("evaluation limit (6)" in w for w in res.warnings)
    assert (out / "fitted.yaml").is_file()


def test_a_failing_fixed_step_is_run_again_at_a_smaller_one(tmp_path, measured, data_dir):
    """Item 4 of the twin: the point where 10 ms fails is simulated at 5 ms (its note names the step and
    the failure); from then on the stage evaluates at 5 ms, the points seen so far again, so that the
    optimiser compares evaluations of one numerical model; deterministic (a new fit, nothing cached,
    gives the same history)."""
    res = _kphi_hypercube(measured, data_dir, tmp_path / "fit", max_evaluations=12)
    hist = res.history
    assert all(h["status"] == "ok" for h in hist)
    first = hist[:4]  # the start and the Latin hypercube at 10 ms
    assert [h["level"] for h in first].count(1) == 1 and [h["level"] for h in first].count(0) == 3
    (h,) = [h for h in first if h["level"] == 1]
    assert 6e3 < h["x"]["terrain.soils.sandy_loam.kphi"] < 7e3
    assert h["note"].startswith("fig20: with reduced.step_size_s=5e-3 reduced.min_step_size_s=5e-3 (")
    assert "Newton did not converge" in h["note"] and "smallest step 0.01 s" in h["note"]
    assert [g["x"] for g in hist[4:8]] == [g["x"] for g in first]  # again, at 5 ms
    assert all(g["level"] == 1 for g in hist[4:]) and res.stages[0].level == 1
    assert res.stages[0].start_eval.level == 1 and res.stages[0].best_eval.level == 1
    doc = json.loads((tmp_path / "fit" / "calibration.json").read_text())
    assert doc["stages"][0]["fallback_level"] == 1
    assert doc["settings"]["fit_fallbacks"][0] == ["reduced.step_size_s=5e-3", "reduced.min_step_size_s=5e-3"]
    again = _kphi_hypercube(measured, data_dir, None, max_evaluations=12)
    for key in ("x", "merit", "note", "level", "phase"):
        assert [g[key] for g in again.history] == [g[key] for g in hist], key


def test_a_job_whose_fallbacks_fail_too_names_every_attempt(data_dir):
    from bunker.calibrate.evaluate import Job, simulate_job

    sink = (*FIT_REDUCED_OVERRIDES, "terrain.soils.sandy_loam.kphi=1e3")  # Newton fails at 10 ms
    job = Job(
        "reduced",
        "fig20",
        None,
        sink,
        None,
        str(data_dir),
        5.0,
        ("yaw_rate",),
        (("reduced.step_size_s=1e-2",),),
    )
    table, reason, wall, note, attempt = simulate_job(job)
    assert table is None and note == "" and attempt == 0 and wall > 0
    first, second = reason.split(" | ")
    assert first.startswith("the settings asked: SimulationError") and "did not converge" in first
    assert second.startswith("reduced.step_size_s=1e-2: SimulationError") and "did not converge" in second


def test_start_failing_everywhere_is_an_error_and_keeps_out(tmp_path, measured, data_dir):
    out = tmp_path / "fit"
    out.mkdir()
    (out / "fitted.yaml").write_text("old\n")
    with pytest.raises(CalibrationError, match="fails at the start.*did not converge"):
        calibrate(
            ["fig20"],
            [measured],
            ["terrain.soils.sandy_loam.K"],
            # without the fallback steps (5 ms converges here): the fit's 10 ms step as overrides
            overrides=[*FIT_REDUCED_OVERRIDES, "terrain.soils.sandy_loam.kphi=1e3"],
            fit_settings=False,
            signals=SIGNALS,
            data_dir=data_dir,
            out=out,
            workers=1,
        )
    assert (out / "fitted.yaml").read_text() == "old\n"
    partial = json.loads((tmp_path / "fit.partial.json").read_text())
    assert "did not converge" in partial["error"] and partial["history"][0]["status"] == "failed"


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"fit": ["terrain.soils.sandy_loam.kphx"]}, SpecError, "close matches: kphi"),
        ({"fit": ["terrain.soil_inside"]}, ArgumentError, "not a finite number"),
        (
            {"bounds": ["terrain.soils.sandy_loam.K=0.03:0.05"]},
            ArgumentError,
            "exclude its start value 0.025",
        ),
        ({"bounds": ["terrain.soils.sandy_loam.K=0.05:0.03"]}, ArgumentError, "lo < hi"),
        ({"bounds": ["terrain.soils.sandy_loam.K=a:b"]}, ArgumentError, "not numbers"),
        (
            {"bounds": ["terrain.soils.sandy_loam.n=0.5:1"]},
            ArgumentError,
            "not fitted: terrain.soils.sandy_loam.n",
        ),
        (
            {
                "bounds": ["terrain.soils.sandy_loam.phi_deg=-5:30"],
                "fit": ["terrain.soils.sandy_loam.phi_deg"],
            },
            ArgumentError,
            "lower bounds.*phi_deg",
        ),
        ({"signals": ["sinkage_left"]}, DataError, r"lacks the signal\(s\) \['sinkage_left'\]"),
        ({"signals": ["no_such_signal"]}, DataError, "not signal columns"),
        ({"model": "exact"}, ArgumentError, "reduced, full, reduced-then-full"),
        ({"measured": []}, ArgumentError, "one --measured per --experiment"),
        ({"max_evaluations": 0}, ArgumentError, "max_evaluations"),
        (
            {"fit": ["vehicle.roller_contact.friction.mu_k"], "model": "reduced-then-full"},
            ArgumentError,
            r"the reduced model reads none of \['vehicle.roller_contact.friction.mu_k'\].*--model full",
        ),
    ],
)
def test_bad_input(tmp_path, measured, kwargs, error, match):
    args = {"fit": ["terrain.soils.sandy_loam.K"], "signals": SIGNALS, "out": tmp_path / "o", **kwargs}
    fit = args.pop("fit")
    meas = args.pop("measured", [measured])
    with pytest.raises(error, match=match):
        calibrate(["fig20"], meas, fit, workers=1, **args)
    assert not (tmp_path / "o").exists()


def test_measured_without_time_or_missing_file(tmp_path):
    bad = tmp_path / "m.csv"
    pd.DataFrame({"yaw_rate": [0.0, 1.0]}).to_csv(bad, index=False)
    with pytest.raises(DataError, match="no time column 't'"):
        calibrate(["fig20"], [bad], ["terrain.soils.sandy_loam.K"], workers=1)
    with pytest.raises(DataError, match="no such file"):
        calibrate(["fig20"], [tmp_path / "none.csv"], ["terrain.soils.sandy_loam.K"], workers=1)


def test_cli_bad_input_is_one_line(tmp_path, measured, capsys):
    from bunker.cli import main

    code = main(
        [
            "calibrate",
            "--experiment",
            "fig20",
            "--measured",
            str(measured),
            "--fit",
            "terrain.soils.sandy_loam.K",
            "--bounds",
            "terrain.soils.sandy_loam.K=0.03:0.05",
            "--out",
            str(tmp_path / "o"),
            "--workers",
            "1",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith("bunker calibrate: error:") and "exclude its start value" in err


@pytest.mark.slow
def test_reduced_then_full_reports_both_optima(tmp_path, measured, data_dir):
    res = calibrate(
        ["fig20"],
        [measured],
        ["terrain.soils.sandy_loam.K"],
        signals=["yaw_rate", "v_forward"],
        model="reduced-then-full",
        full_evaluations=3,
        overrides=["terrain.soils.sandy_loam.phi_deg=23.0"],  # the truth's: only K is off
        data_dir=data_dir,
        out=tmp_path / "fit",
        workers=2,
    )
    assert [s.model for s in res.stages] == ["reduced", "full"]
    assert res.stages[0].optimum[0] == pytest.approx(TRUTH["terrain.soils.sandy_loam.K"], rel=2e-3)
    cmp = res.comparison
    row = cmp["parameters"][0]
    assert row["path"] == "terrain.soils.sandy_loam.K" and row["reduced"] == res.stages[0].optimum[0]
    assert row["full"] == res.optimum["terrain.soils.sandy_loam.K"]
    assert cmp["full_evaluations"] <= 3 and cmp["full_sum_tic2_at_reduced_optimum"] is not None
    assert row["fitted_by_reduced"] and isinstance(row["model_dependent"], bool)
    assert row["difference_in_se"] is not None
    assert {h["model"] for h in res.history} == {"reduced", "full"}
    doc = json.loads((tmp_path / "fit" / "calibration.json").read_text())
    assert doc["comparison"]["full_status"] in ("converged", "evaluation_limit")


def test_robust_standard_errors_grow_with_the_residuals_autocorrelation():
    """determination(): for white residuals the Newey-West sandwich agrees with the textbook
    s^2 (J^T J)^-1; for AR(1) residuals (rho 0.95, like a recording's) it is about sqrt((1 + rho) /
    (1 - rho)) = 6 times larger, the iid figure kept as standard_error_iid; a parameter outside the
    stage (free False) is reported not_in_model with no standard error."""
    from bunker.calibrate.fit import determination, hac_bandwidth
    from bunker.calibrate.parameters import FitParameter

    rng = np.random.default_rng(7)
    n, blocks = 4000, [2000, 2000]
    t = np.linspace(0.0, 1.0, n)
    jac = np.column_stack([np.ones(n), np.sin(7.0 * t)])  # internal coordinates = linear, range 1
    params = [FitParameter(f"a.b{j}", 0.5, 0.0, 1.0, False) for j in range(2)] + [
        FitParameter("vehicle.roller_contact.friction.mu_k", 0.3, 0.0, 0.6, False)
    ]
    x = np.array([0.5, 0.5, 0.3])
    free = [True, True, False]

    def ratios(r):
        d = determination(params, x, jac, r, blocks, free, "reduced")
        se, iid = np.array(d["standard_error"][:2]), np.array(d["standard_error_iid"][:2])
        return se / iid, d

    white = rng.standard_normal(n)
    ratio_w, d = ratios(white)
    assert np.all(np.abs(ratio_w - 1.0) < 0.15), ratio_w
    assert hac_bandwidth(white) <= 3
    rho = 0.95
    ar = np.empty(n)
    ar[0] = rng.standard_normal()
    for i in range(1, n):
        ar[i] = rho * ar[i - 1] + math.sqrt(1 - rho**2) * rng.standard_normal()
    ratio_a, d = ratios(ar)
    expect = math.sqrt((1 + rho) / (1 - rho))
    assert np.all((ratio_a > 0.6 * expect) & (ratio_a < 1.4 * expect)), (ratio_a, expect)
    assert len(d["hac_bandwidth"]) == 2 and all(20 < lag < 400 for lag in d["hac_bandwidth"])
    assert d["standard_error"][2] is None and d["free"] == free
    assert d["correlation"][2] == [None, None, None] and d["correlation"][0][0] == 1.0
    (w,) = [w for w in d["warnings"] if w["parameter"].endswith("mu_k")]
    assert w["rule"] == "not_in_model" and "reduced model does not read it" in w["message"]
    with pytest.raises(ValueError, match="do not add up"):
        determination(params, x, jac, ar, [10, 20], free)
