"""The workflow's calibration run for real (config ``calibration:``, workflow/rules/calibrate.smk): a
synthetic twin of fig20 and fig18 as the measurement, Snakemake fits kphi on fig20, re-simulates both at
the defaults and fitted, scores them and reports TIC before / after beside the paper's; a second run does
nothing, a changed block refits, a fit that fails keeps the previous one.

The twin is the reduced model's (0-8 s, kphi x 0.5, noisy IMU + RTK GNSS + encoders; a step of at most
5 ms, so that it is not the fit's own 10 ms numerical model), written as a ROS 2 bag in a measured-data
directory exactly as ``bunker twin --out DIR`` writes it.
"""

from __future__ import annotations

import base64
import io
import json
import re

import pandas as pd
import pytest
import yaml
from wfhelpers import job_counts, published_dir, snakemake

from bunker.calibrate import FIT_REDUCED_OVERRIDES
from bunker.calibrate.twin import make_twin
from bunker.metrics import paper_tic_table

KPHI = "terrain.soils.sandy_loam.kphi"
KPHI_DEFAULT = 1127970.0  # params/terrain/soils.yaml sandy_loam.kphi
KPHI_TRUE = 0.5 * KPHI_DEFAULT
WINDOW_S = 8.0
LAYOUT = "reduced.belt_path=layout"  # no full-model settling of the belt path in the tests
# the twin: the fit's smooth settings with a step of at most 5 ms (the fit's is 10 ms)
TWIN_SETTINGS = [
    *FIT_REDUCED_OVERRIDES,
    "reduced.step_size_s=5e-3",
    "reduced.min_step_size_s=1.25e-3",
    LAYOUT,
]
# the fit's fixed 10 ms step may halve where Newton fails (fig20 fails at 7.8 s at the defaults without)
FIT_SETTINGS = [LAYOUT, "reduced.min_step_size_s=1.25e-3"]
TARGET = "results/calibration/summary.csv"


def _config(**calibration) -> dict:
    cal = {
        "experiments": ["fig20"],
        "held_out": ["fig18"],
        "fit": [KPHI],
        "model": "reduced",
        "overrides": FIT_SETTINGS,
    }
    return {
        "experiments": ["fig20", "fig18"],
        "variants": ["as_published"],
        "stop_time": 0.3,
        "data": {"published_dir": str(published_dir()), "download": False, "measured_dir": "twin"},
        "reduced": {"experiments": [], "overrides": [LAYOUT]},
        "outputs": {"rrd": False, "figures": False},
        "sweeps": [],
        "calibration": cal | calibration,
    }


def _run(work, cfg: dict, *args: str):
    path = work / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    # the target before --configfile (which takes every word after it as a config file)
    return snakemake(work, TARGET, *args, "--configfile", str(path))


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """The twin, one real ``snakemake --cores 2 results/calibration/summary.csv`` and its report."""
    if not (published_dir() / "Fig_20_speeds.mat").is_file():
        pytest.skip(f"published files not found in {published_dir()} (set BUNKER_DATA_DIR)")
    work = tmp_path_factory.mktemp("calibration_run")
    twin = {}
    for exp in ("fig20", "fig18"):
        twin[exp] = make_twin(
            exp,
            {KPHI: "x0.5"},
            out_dir=work / "twin",
            model="reduced",
            stop_time=WINDOW_S,
            overrides=TWIN_SETTINGS,
            data_dir=published_dir(),
            seed=1,
        )
    res = _run(work, _config(), "--cores", "2")
    assert res.returncode == 0, res.stdout[-5000:] + res.stderr[-5000:]
    rep = _run(work, _config(), "--report", str(work / "report.html"))
    assert rep.returncode == 0, rep.stdout[-3000:] + rep.stderr[-3000:]
    return work, twin, res.stdout + res.stderr


def test_the_pipeline_fits_on_the_twin(calibrated):
    work, twin, out = calibrated
    counts = job_counts(out)
    assert counts["calibrate"] == 1 and counts["calibration_summary"] == 1 and counts["preprocess"] == 2
    assert counts["calibration_run"] == 4 and counts["calibration_score"] == 4
    assert twin["fig20"]["moved"][0]["value"] == pytest.approx(KPHI_TRUE)
    fit = work / "results" / "calibration" / "fit"
    fitted = yaml.safe_load((fit / "fitted.yaml").read_text())
    doc = json.loads((fit / "calibration.json").read_text())
    assert doc["status"] == "converged" and doc["settings"]["experiments"] == ["fig20"]
    assert set(fitted) == {KPHI} and fitted[KPHI] == pytest.approx(doc["optimum"][KPHI])
    (par,) = doc["parameters"]
    assert par["lower"] == pytest.approx(KPHI_DEFAULT / 10) and par["upper"] == pytest.approx(
        KPHI_DEFAULT * 10
    )
    assert par["lower"] < fitted[KPHI] < par["upper"]
    # from the default towards the truth: within 25 % of it (found: 10 %; the GNSS noise of 8 s of data)
    assert abs(fitted[KPHI] / KPHI_TRUE - 1) < 0.25, fitted
    assert (fit / "calibration.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    attempt = work / "results" / "calibration" / "fit_attempt"
    assert (attempt / "cache.json").is_file() and (attempt / "fitted.yaml").read_text() == (
        fit / "fitted.yaml"
    ).read_text()
    assert "evaluations, best" in (work / "logs" / "calibration" / "fit.log").read_text()


def test_the_runs_before_and_after_cover_the_measurement(calibrated):
    work, _, _ = calibrated
    cal = work / "results" / "calibration"
    for exp in ("fig20", "fig18"):
        t = pd.read_csv(work / "results" / "measured" / exp / "measured.csv")["t"]
        assert 0.0 <= t.iloc[0] < 1.0 and WINDOW_S - 0.1 <= t.iloc[-1] <= WINDOW_S + 1e-9  # onset shift
        for stage in ("default", "fitted"):
            sig = pd.read_csv(cal / stage / exp / "signals.csv")
            info = json.loads((cal / stage / exp / "run.json").read_text())
            assert sig["t"].iloc[0] <= t.iloc[0] and sig["t"].iloc[-1] >= t.iloc[-1] - 1e-9, (exp, stage)
            assert info["model"] == "reduced" and info["stop_time_s"] == pytest.approx(t.iloc[-1])
            files = [f["path"] for f in info.get("override_files") or []]
            assert files == (["results/calibration/fit/fitted.yaml"] if stage == "fitted" else []), files


def test_the_summary_has_before_after_and_the_paper_for_every_signal(calibrated):
    work, _, _ = calibrated
    table = pd.read_csv(work / TARGET)
    paper = {(r.figure, r.signal): r.tic for r in paper_tic_table().itertuples(index=False)}
    for exp in ("fig20", "fig18"):
        want = {s for (f, s) in paper if f == exp}
        assert set(table[table.experiment == exp].signal) == want, exp
    assert set(table.role) == {"fitted", "held_out"}
    assert (table[table.experiment == "fig20"].role == "fitted").all()
    for r in table.itertuples(index=False):
        assert r.paper_tic == pytest.approx(paper[(r.experiment, r.signal)])
    ok = table[table.status == "ok"]
    # the outdoor twin has no yaw of a turn on the spot (GNSS course of a robot that does not travel)
    assert set(table[table.status != "ok"].signal) <= {"yaw"} and len(ok) >= 9
    assert ok[["tic_before", "tic_after"]].gt(0).all().all() and ok.tic_before.lt(1).all()
    assert ok.improvement.to_numpy() == pytest.approx((ok.tic_before / ok.tic_after).to_numpy(), rel=1e-5)
    f20 = ok[ok.experiment == "fig20"].set_index("signal")
    # the fitted experiment improves as a whole (sum TIC^2, the fit's figure of merit) and in the gyro's
    # yaw rate, the signal least covered by the sensors' noise
    assert (f20.tic_after**2).sum() < 0.9 * (f20.tic_before**2).sum(), f20
    assert f20.loc["yaw_rate", "improvement"] > 1.2, f20
    # the held-out turn on the spot is predicted better too: its yaw rate
    f18 = ok[ok.experiment == "fig18"].set_index("signal")
    assert f18.loc["yaw_rate", "improvement"] > 1.2, f18
    assert (work / "results" / "calibration" / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_report_shows_the_calibration_beside_the_paper(calibrated):
    work, _, _ = calibrated
    html = (work / "report.html").read_text(errors="replace")
    cats = re.search(r"var categories = (\{.*?\});", html)
    assert cats, "no categories in the report"
    shown = json.loads(cats.group(1))["Calibration"]["Other"]
    assert {
        "results/calibration/summary.csv",
        "results/calibration/summary.png",
        "results/calibration/fit/calibration.png",
    } <= set(shown)
    uri = re.search(r"data:text/csv;charset=utf8;filename=summary\.csv;base64,([A-Za-z0-9+/=]+)", html)
    assert uri, "summary.csv is not embedded in the report"
    embedded = pd.read_csv(io.StringIO(base64.b64decode(uri.group(1)).decode()))
    assert {"paper_tic", "tic_before", "tic_after", "improvement"} <= set(embedded.columns)
    pd.testing.assert_frame_equal(embedded, pd.read_csv(work / TARGET))
    assert "held out: fig18" in html  # the caption names the roles


def test_rerun_does_nothing_a_changed_block_refits_a_failed_fit_keeps_the_last(calibrated):
    work, _, _ = calibrated
    fit = work / "results" / "calibration" / "fit"
    before = {p.name: p.read_bytes() for p in sorted(fit.iterdir())}
    again = _run(work, _config(), "--cores", "2")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "Nothing to be done" in again.stdout + again.stderr
    # a changed calibration block redoes the fit and what depends on it (a dry run says so)
    dry = _run(work, _config(bounds={KPHI: [2e5, 5e6]}), "-n", "--cores", "2")
    assert dry.returncode == 0, dry.stderr[-3000:]
    counts = job_counts(dry.stdout + dry.stderr)
    assert counts["calibrate"] == 1 and counts["calibration_run"] == 2  # the fitted runs only
    assert "Params have changed" in dry.stdout + dry.stderr
    # a fit that stops at its evaluation limit fails the rule and leaves the last fit as it was
    failed = _run(work, _config(max_evaluations=1), "--cores", "2")
    out = failed.stdout + failed.stderr
    assert failed.returncode != 0
    assert "stopped at its evaluation limit (calibration.max_evaluations = 1)" in out, out[-3000:]
    assert {p.name: p.read_bytes() for p in sorted(fit.iterdir())} == before
    attempt = json.loads((work / "results" / "calibration" / "fit_attempt" / "calibration.json").read_text())
    assert attempt["status"] == "evaluation_limit"
    assert "calibration.max_evaluations" in (work / "logs" / "calibration" / "fit.log").read_text()
