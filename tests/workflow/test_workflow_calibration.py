"""The workflow's calibration block (config ``calibration:``, workflow/rules/calibrate.smk): schema,
parse-time checks, which experiments take part, the DAG with and without measurements, the summary."""

from __future__ import annotations

import copy

import jsonschema
import pandas as pd
import pytest
import yaml
from test_workflow import _validated
from wfhelpers import job_counts, snakemake, write_vicon_csv

from bunker.steps import ConfigError, check_config
from bunker.steps.calibration import calibration_plan, calibration_summary, run_model

KPHI = "terrain.soils.sandy_loam.kphi"
K = "terrain.soils.sandy_loam.K"
BASE = {
    "experiments": ["fig18", "fig20"],
    "variants": ["as_published"],
    "stop_time": 1.0,
    "reduced": {"experiments": []},
    "sweeps": [],
    "outputs": {"rrd": False, "figures": False},
    "data": {"download": False, "measured_dir": "measured"},
    "calibration": {"experiments": ["fig20"], "held_out": ["fig18"], "fit": [KPHI, K]},
}


def _config(**calibration) -> dict:
    cfg = copy.deepcopy(BASE)
    cfg["calibration"].update(calibration)
    return cfg


def test_schema_defaults_turn_the_calibration_off():
    cal = _validated({})["calibration"]
    assert cal == {
        "experiments": [],
        "held_out": [],
        "fit": [],
        "bounds": {},
        "model": "reduced",
        "variant": "as_published",
        "signals": None,
        "overrides": [],
        "max_evaluations": 200,
    }
    assert not calibration_plan(_validated({}), {"fig20": {"sources": ["x"]}}).active


@pytest.mark.parametrize(
    "bad",
    [
        {"model": "fast"},
        {"bounds": {KPHI: [1.0]}},
        {"fit": ["kphi"]},  # not a section.key path
        {"overrides": ["reduced.step_size_s"]},  # no value
        {"held_outt": ["fig18"]},
        {"max_evaluations": 0},
        {"max_evaluations": 2.5},
    ],
)
def test_schema_rejects(bad):
    with pytest.raises(jsonschema.ValidationError):
        _validated(_config(**bad))


@pytest.mark.parametrize(
    ("calibration", "message"),
    [
        ({"experiments": ["fig16"]}, "calibration.experiments: 'fig16' is not one of experiments"),
        ({"held_out": ["fig20"]}, r"calibration.held_out: \['fig20'\] are also fitted on"),
        ({"fit": []}, "calibration.fit: no parameter to fit"),
        ({"bounds": {"terrain.soils.sandy_loam.c": [0, 1]}}, "is not one of calibration.fit"),
        ({"bounds": {K: [0.05, 0.01]}}, f"calibration.bounds.{K}: low 0.05 must be below high 0.01"),
        ({"bounds": {K: [-1.0, 0.05]}}, f"calibration.bounds.{K}: -1.0 for fig20"),
        (
            {"fit": ["terrain.soils.sandy_loam.kphee"]},
            r"calibration.fit: '\S+kphee' \(experiment fig20\): .*kphee",
        ),
        (
            {"fit": ["terrain.soils.sand.kphi"]},
            "calibration.fit: 'terrain.soils.sand.kphi' .*no key 'sand'.*valid: .*sandy_loam",
        ),
        (
            {"fit": ["vehicle.description"]},
            r"calibration.fit: \['vehicle.description'\] of fig20 are not numbers",
        ),
        (
            {"bounds": {K: [0.05, 0.1]}},  # K = 0.025 m
            rf"calibration.bounds.{K} \[0.05, 0.1\] with the start value 0.025 of fig20: .*exclude its start",
        ),
        (
            {"bounds": {KPHI: [0.0, 2e6]}},  # a log-scale parameter
            rf"calibration.bounds.{KPHI} \[0.0, 2000000.0\] .*needs positive bounds",
        ),
        (
            {"overrides": ["terrain.soils.sandy_loam.phi_deg=-5"]},
            r"calibration.overrides \['\S+phi_deg=-5'\] \(experiment fig20\): .*phi_deg",
        ),
        ({"variant": "corrected"}, "calibration.variant: 'corrected' is not one of variants"),
        ({"signals": ["yaw_rat"]}, "calibration.signals: unknown column 'yaw_rat'"),
        ({"experiments": [], "held_out": ["fig18"]}, "calibration.experiments is empty"),
    ],
)
def test_check_config_names_bad_calibration_entries(calibration, message):
    with pytest.raises(ConfigError, match=message):
        check_config(_validated(_config(**calibration)))


def test_check_config_loads_every_calibration_setup():
    checked = check_config(_validated(_config(bounds={K: [0.01, 0.1]})))
    assert {"calibration fig20", "calibration fig18"} <= set(checked)


def test_plan_takes_the_experiments_with_measurements():
    cfg = _validated(_config())
    rec = {"sources": ["r.bag"], "options": None}
    plan = calibration_plan(cfg, {"fig20": rec, "fig18": rec})
    assert plan.active and plan.fitted == ("fig20",) and plan.held_out == ("fig18",) and not plan.notes
    assert plan.experiments == ("fig20", "fig18") and plan.role("fig18") == "held_out"
    plan = calibration_plan(cfg, {"fig20": rec, "fig18": None})
    assert plan.held_out == () and plan.notes == (
        "calibration: held-out fig18 has no measurement, so it is not scored",
    )
    plan = calibration_plan(cfg, {"fig20": None, "fig18": rec})
    assert not plan.active and plan.experiments == ()
    assert plan.notes == (
        "calibration: no experiment of calibration.experiments (fig20) has a measurement; nothing fitted",
    )
    joint = _validated(_config(experiments=["fig20", "fig18"], held_out=[]))
    with pytest.raises(
        ConfigError, match=r"calibration.experiments: \['fig18'\] have no measurement .*measured/fig18/"
    ):
        calibration_plan(joint, {"fig20": rec, "fig18": None})  # a joint fit that would drop one
    assert calibration_plan(joint, {"fig20": None, "fig18": None}).notes  # none: off, with a note
    with pytest.raises(ConfigError, match="input: 'commanded' with the calibration"):
        calibration_plan(_validated(_config() | {"input": "commanded"}), {"fig20": rec, "fig18": rec})
    assert [run_model(m) for m in ("reduced", "full", "reduced-then-full")] == ["reduced", "full", "full"]
    with pytest.raises(ValueError, match="calibration model 'fast' unknown"):
        run_model("fast")


def _write_config(work, cfg) -> str:
    path = work / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def test_dry_run_calibrates_only_with_measurements(tmp_path):
    """Without recordings the calibration adds no job; with recordings of fig20 and fig18 it adds the fit,
    the runs at the defaults and fitted (reduced model: the fit's) of both, their scores and the summary."""
    cfg = _config(overrides=["reduced.belt_path=layout"])
    res = snakemake(tmp_path, "-n", "--cores", "2", "--configfile", _write_config(tmp_path, cfg))
    assert res.returncode == 0, res.stdout + res.stderr
    counts = job_counts(res.stdout + res.stderr)
    assert not {"calibrate", "calibration_run", "calibration_score", "calibration_summary"} & set(counts)
    assert "calibration: no experiment of calibration.experiments (fig20) has a measurement" in res.stderr

    for exp in ("fig20", "fig18"):
        write_vicon_csv(tmp_path / "measured" / exp / "vicon.csv")
    res = snakemake(tmp_path, "-n", "--cores", "2", "--configfile", _write_config(tmp_path, cfg))
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout + res.stderr
    counts = job_counts(out)
    assert counts["calibrate"] == 1 and counts["calibration_summary"] == 1
    assert counts["calibration_run"] == 4 and counts["calibration_score"] == 4
    assert counts["preprocess"] == 2 and counts["reduced_belt_path"] == 1  # the reduced fit's belt path
    for stage in ("default", "fitted"):
        for exp in ("fig20", "fig18"):
            assert f"results/calibration/{stage}/{exp}/scores.csv" in out
    assert "results/calibration/fit/fitted.yaml" in out and "results/calibration/summary.png" in out
    assert not (tmp_path / "results").exists()


def test_a_joint_fit_missing_a_measurement_fails_at_parse_time(tmp_path):
    """Fitting fig20 and fig18 jointly with a recording of fig20 only is an error naming the key and
    the experiment, before any job runs (fitting fig20 alone would answer another question)."""
    write_vicon_csv(tmp_path / "measured" / "fig20" / "vicon.csv")
    cfg = _config(experiments=["fig20", "fig18"], held_out=[])
    res = snakemake(tmp_path, "-n", "--cores", "2", "--configfile", _write_config(tmp_path, cfg))
    assert res.returncode != 0
    assert "calibration.experiments: ['fig18'] have no measurement" in res.stdout + res.stderr
    assert not (tmp_path / "results").exists()


def test_summary_puts_before_and_after_beside_the_paper(tmp_path):
    def scores(name, tics):
        rows = [
            {"experiment": e, "variant": name, "signal": s, "unit": "-", "tic": v, "rmse": 0, "bias": 0}
            | {"n": 100, "status": "ok"}
            for (e, s), v in tics.items()
        ]
        rows.append({"experiment": "fig20", "variant": name, "signal": "yaw", "tic": None, "n": 0})
        rows[-1]["status"] = "no measurement"
        path = tmp_path / f"{name}.csv"
        pd.DataFrame(rows).to_csv(path, index=False)
        return path

    before = scores("default", {("fig20", "yaw_rate"): 0.06, ("fig18", "yaw_rate"): 0.05})
    after = scores("fitted", {("fig20", "yaw_rate"): 0.01, ("fig18", "yaw_rate"): 0.02})
    table = calibration_summary(
        [before],
        [after],
        {"fig20": "fitted", "fig18": "held_out"},
        None,
        tmp_path / "s.csv",
        tmp_path / "s.png",
    )
    row = table.set_index(["experiment", "signal"]).loc[("fig20", "yaw_rate")]
    assert row.role == "fitted" and row.paper_tic == 0.080 and row.improvement == pytest.approx(6.0)
    held = table.set_index(["experiment", "signal"]).loc[("fig18", "yaw_rate")]
    assert held.role == "held_out" and held.paper_tic == 0.037 and held.improvement == pytest.approx(2.5)
    yaw = table.set_index(["experiment", "signal"]).loc[("fig20", "yaw")]
    assert yaw.status == "no measurement" and pd.isna(yaw.tic_before) and pd.isna(yaw.improvement)
    assert pd.read_csv(tmp_path / "s.csv").shape == (3, 9)
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
