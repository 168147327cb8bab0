"""The Snakemake workflow: config schema, parse-time errors, lint, dry run, SLURM profile, and one tiny
end-to-end run (2 simulations of 0.3 s + a 2-run sweep of 0.2 s, with a synthetic Vicon measurement)."""

from __future__ import annotations

import copy
import importlib.util
import json
import re
from pathlib import Path

import jsonschema
import pandas as pd
import pytest
import yaml
from wfhelpers import REPO, copy_repo_config, job_counts, published_dir, snakemake, write_vicon_csv

from bunker.steps import ConfigError, check_config, sinkage_experiments

SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"
TINY = Path(__file__).with_name("config_tiny.yaml")


def _schema() -> dict:
    return yaml.safe_load(SCHEMA.read_text())


def _validated(config: dict) -> dict:
    """Validate like snakemake.utils.validate (draft 2020-12, defaults filled in)."""
    validator = jsonschema.Draft202012Validator
    props = validator.VALIDATORS["properties"]

    def set_defaults(v, properties, instance, schema):
        for name, sub in properties.items():
            if "default" in sub and isinstance(instance, dict):
                instance.setdefault(name, copy.deepcopy(sub["default"]))
        yield from props(v, properties, instance, schema)

    cls = jsonschema.validators.extend(validator, {"properties": set_defaults})
    config = copy.deepcopy(config)
    cls(_schema()).validate(config)
    return config


# ------------------------------------------------------------------------------------------------ schema


def test_schema_is_valid_and_documents_every_key():
    schema = _schema()
    jsonschema.Draft202012Validator.check_schema(schema)

    def walk(node: dict, where: str) -> None:
        for name, sub in node.get("properties", {}).items():
            assert "description" in sub, f"{where}.{name} has no description"
            walk(sub, f"{where}.{name}")
        if isinstance(node.get("items"), dict):
            walk(node["items"], f"{where}[]")

    walk(schema, "config")


@pytest.mark.parametrize("path", [REPO / "config" / "config.yaml", TINY], ids=["config", "config_tiny"])
def test_config_files_validate_and_check(path, monkeypatch):
    config = _validated(yaml.safe_load(path.read_text()))
    assert config["outputs"] == {"rrd": True, "figures": True}
    monkeypatch.chdir(REPO if path.parent.name == "config" else path.parent)
    check_config(config)


def test_schema_fills_defaults():
    config = _validated({})
    assert config["experiments"] == ["fig15", "fig16", "fig18", "fig20", "fig21"]
    assert config["variants"] == ["as_published", "corrected"]
    assert config["stop_time"] is None and config["input"] == "auto"
    assert config["data"]["measured_dir"] == "raw_data/measured"
    assert config["metrics"]["dt"] == 0.02


@pytest.mark.parametrize(
    "bad",
    [
        {"input": "recordedd"},
        {"stop_time": 0},
        {"experimentz": ["fig15"]},
        {"overrides": ["no_equals_sign"]},
        {"sweeps": [{"name": "s", "experiment": "fig15", "outputs": ["final_yaw"]}]},  # no table, no rows
        {"sweeps": [{"name": "s", "experiment": "fig15", "rows": [{"a.b": 1}], "outputs": ["last_yaw"]}]},
    ],
)
def test_schema_rejects(bad):
    with pytest.raises(jsonschema.ValidationError):
        _validated(bad)


def test_unknown_experiment_is_a_clear_error():
    config = _validated({"experiments": ["fig15", "fig99"]})
    with pytest.raises(
        ConfigError, match=r"unknown experiment 'fig99'; valid: fig15, fig16, fig18, fig20, fig21"
    ):
        check_config(config)


def test_unknown_experiment_fails_at_parse_time(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump({"experiments": ["fig99"], "variants": ["as_publishd"]}))
    res = snakemake(tmp_path, "-n", "--configfile", str(cfg))
    assert res.returncode != 0
    out = res.stdout + res.stderr
    assert "unknown experiment 'fig99'; valid: fig15, fig16, fig18, fig20, fig21" in out
    assert "unknown vehicle variant 'as_publishd'; valid: as_published, corrected" in out
    assert not (tmp_path / "results").exists()


def test_bad_override_fails_at_parse_time(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump({"experiments": ["fig21"], "overrides": ["solver.step_size=1e-3"]}))
    res = snakemake(tmp_path, "-n", "--configfile", str(cfg))
    assert res.returncode != 0
    assert "step_size" in res.stdout + res.stderr


# ---------------------------------------------------------------------------------------- lint, dry run


def test_lint_is_clean(tmp_path):
    copy_repo_config(tmp_path)
    res = snakemake(tmp_path, "--lint")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Congratulations, your workflow is in a good condition!" in res.stdout + res.stderr


def test_dry_run_lists_the_whole_reproduction(tmp_path):
    cfg = yaml.safe_load(copy_repo_config(tmp_path).read_text())
    res = snakemake(tmp_path, "-n", "--cores", "2")
    assert res.returncode == 0, res.stdout + res.stderr
    counts = job_counts(res.stdout + res.stderr)
    n_runs = len(cfg["experiments"]) * len(cfg["variants"])
    sinkage = sinkage_experiments(cfg["experiments"])
    assert sinkage == ["fig18", "fig20"]  # report.sinkage_plot in their files
    n_reduced = len(cfg["reduced"]["experiments"])
    n_sweep_runs = sum(
        len(s.get("rows") or pd.read_csv(tmp_path / s["table"], sep="\t")) for s in cfg["sweeps"]
    )
    expected = {
        "published_inputs": 1,
        "simulate": n_runs + n_reduced,  # one rule for both models
        "score": n_runs,
        "figure": n_runs,
        "sinkage": len(sinkage) * len(cfg["variants"]),
        "rerun_recording": n_runs + n_reduced,
        "summary": 1,
        "sweep_run": n_sweep_runs,
        "sweep_summary": len(cfg["sweeps"]),
        "fidelity": 1,  # the report's fidelity section over every full-model run
        "all": 1,
        "total": sum(counts.values()) - counts["total"],
    }
    if len(cfg["variants"]) > 1:
        expected["variant_tic"] = 1
    if n_reduced:
        expected.update(reduced_belt_path=1, reduced_vs_full=1)
    assert counts == expected
    assert n_reduced == 4  # fig21 needs the full model (vertical step edge)
    assert counts["simulate"] == 5 * len(cfg["variants"]) + 4 and counts["sweep_run"] == 6
    for exp in cfg["reduced"]["experiments"]:  # the reduced runs keep their paths
        assert f"results/reduced/{exp}/signals.csv" in res.stdout + res.stderr
        assert f"results/reduced/{exp}/{exp}_reduced.rrd" in res.stdout + res.stderr
    assert not (tmp_path / "results").exists()


# ---------------------------------------------------------------------------------------------- profile


def test_slurm_profile_keys_are_snakemake_options(tmp_path):
    profile = yaml.safe_load((REPO / "profiles" / "slurm" / "config.yaml").read_text())
    assert profile["executor"] == "slurm"
    assert {"slurm_partition", "runtime", "mem_mb"} <= set(profile["default-resources"])
    help_text = snakemake(tmp_path, "--help").stdout
    for key in profile:
        assert re.search(rf"--{re.escape(key)}\b", help_text), (
            f"profile key {key!r} is not a snakemake option"
        )


@pytest.mark.skipif(
    importlib.util.find_spec("snakemake_executor_plugin_slurm") is None,
    reason="snakemake-executor-plugin-slurm not installed",
)
def test_slurm_profile_dry_run(tmp_path):
    cfg = yaml.safe_load(copy_repo_config(tmp_path).read_text())
    res = snakemake(tmp_path, "--profile", str(REPO / "profiles" / "slurm"), "-n")
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout + res.stderr
    n_runs = len(cfg["experiments"]) * len(cfg["variants"]) + len(cfg["reduced"]["experiments"])
    assert job_counts(out)["simulate"] == n_runs
    assert re.search(r"slurm_partition=main.*runtime=\d+", out)


# ---------------------------------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny config run end to end in a scratch directory, then its report; fig15 has a measurement."""
    if not (published_dir() / "Fig_15_speeds.mat").is_file():
        pytest.skip(f"published files not found in {published_dir()} (set BUNKER_DATA_DIR)")
    work = tmp_path_factory.mktemp("tiny")
    cfg = yaml.safe_load(TINY.read_text())
    cfg["data"]["published_dir"] = str(published_dir())
    (work / "config_tiny.yaml").write_text(yaml.safe_dump(cfg))
    write_vicon_csv(work / cfg["data"]["measured_dir"] / "fig15" / "vicon.csv")
    (work / cfg["data"]["measured_dir"] / "fig15" / "preprocess.yaml").write_text(
        "initial_pose: [1.0, 2.0, 0.5]\n"
    )
    res = snakemake(work, "--cores", "2", "--configfile", str(work / "config_tiny.yaml"))
    assert res.returncode == 0, res.stdout[-5000:] + res.stderr[-5000:]
    rep = snakemake(
        work, "--configfile", str(work / "config_tiny.yaml"), "--report", str(work / "report.html")
    )
    assert rep.returncode == 0, rep.stdout[-5000:] + rep.stderr[-5000:]
    return work, res.stdout + res.stderr


def test_tiny_run_jobs(tiny_run):
    _, out = tiny_run
    counts = job_counts(out)
    # 2 full-model runs + 1 reduced run, one rule; the same for the recordings
    assert counts["simulate"] == 3 and counts["sweep_run"] == 2 and counts["preprocess"] == 1
    assert counts["reduced_belt_path"] == 1 and counts["reduced_vs_full"] == 1
    assert counts["rerun_recording"] == 3 and counts["fidelity"] == 1
    assert "variant_tic" not in counts and "sinkage" not in counts


def test_tiny_run_simulations(tiny_run):
    work, _ = tiny_run
    from bunker.columns import SIGNAL_COLUMNS

    for exp, source in (("fig15", "recorded"), ("fig21", "commanded")):
        run_dir = work / "results" / "as_published" / exp
        sig = pd.read_csv(run_dir / "signals.csv")
        assert tuple(sig.columns) == SIGNAL_COLUMNS
        assert sig["t"].iloc[-1] == pytest.approx(0.3)
        info = json.loads((run_dir / "run.json").read_text())
        assert info["input_source"] == source and info["stop_time_s"] == 0.3
        assert (run_dir / "scene.npz").is_file()
        log = (work / "logs" / "as_published" / exp / "simulate.log").read_text()
        assert f"{exp}: 0.3 s simulated in" in log and "variant as_published" in log
    red = work / "results" / "reduced" / "fig15"
    sig = pd.read_csv(red / "signals.csv")
    assert tuple(sig.columns) == SIGNAL_COLUMNS and sig["t"].iloc[-1] == pytest.approx(0.3)
    info = json.loads((red / "run.json").read_text())
    assert info["model"] == "reduced" and info["input_source"] == "recorded"
    assert (
        "fig15 (reduced): 0.3 s simulated in"
        in (work / "logs" / "reduced" / "fig15" / "simulate.log").read_text()
    )
    assert info["belt_path"].endswith("results/reduced/belt_path.npz")
    table = pd.read_csv(work / "results" / "metrics" / "reduced_vs_full.csv")
    assert set(table["experiment"]) == {"fig15"} and {"yaw", "yaw_rate", "vx", "vy", "speed"} <= set(
        table["signal"]
    )
    assert (table["speed_up"] > 1).all()
    inputs = json.loads((work / "results" / "published" / "inputs.json").read_text())
    assert inputs["source"].startswith("copied from") and all(
        f["available"] for f in inputs["files"].values()
    )


def test_tiny_run_measurement_is_picked_up_and_scored(tiny_run):
    work, _ = tiny_run
    measured = pd.read_csv(work / "results" / "measured" / "fig15" / "measured.csv")
    assert {"x", "y", "yaw", "vx", "vy", "speed", "yaw_rate"} <= set(measured.columns)
    pre = json.loads((work / "results" / "measured" / "fig15" / "preprocess.json").read_text())
    assert pre["options"]["initial_pose"] == [1.0, 2.0, 0.5]
    scores = pd.read_csv(work / "results" / "as_published" / "fig15" / "scores.csv")
    assert list(scores["signal"]) == ["yaw", "vx", "vy", "speed", "yaw_rate"]
    assert (scores["status"] == "ok").all() and (scores["n"] == 16).all()
    assert scores["tic"].between(0, 1).all() and scores["rmse"].notna().all()
    summary = pd.read_csv(work / "results" / "metrics" / "summary.csv")
    f15, f21 = summary[summary["figure"] == "fig15"], summary[summary["figure"] == "fig21"]
    assert len(f15) == 5 and len(f21) == 3
    assert pd.to_numeric(f15["project_tic"]).between(0, 1).all()
    assert (f21["project_tic"] == "no measurement").all() and (f21["paper_tic"] > 0).all()
    runs = pd.read_csv(work / "results" / "metrics" / "runs.csv").set_index("experiment")
    assert runs.loc["fig15", "measurement"] == "yes" and runs.loc["fig21", "measurement"] == "no measurement"
    assert runs.loc["fig21", "input_source"] == "commanded"


def test_tiny_run_figures_recordings_sweep_report(tiny_run):
    from rerun.chunk import RrdReader

    work, _ = tiny_run
    res = work / "results"
    for png in [
        res / "as_published" / "fig15" / "figure.png",
        res / "as_published" / "fig21" / "figure.png",
        res / "metrics" / "summary.png",
        res / "sweeps" / "bushing" / "summary.png",
        res / "metrics" / "reduced_vs_full.png",
        res / "metrics" / "fidelity_spectra.png",
        res / "metrics" / "fidelity_benchmarks.png",
    ]:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    for exp in ("fig15", "fig21"):
        rrd = res / "as_published" / exp / f"{exp}_as_published.rrd"
        summary = RrdReader(rrd).store().summary()
        assert "/world/chassis/mesh" in summary and "/world/tracks/left/elements" in summary
        assert "/world/terrain" in summary and "/signals/yaw/sim" in summary
    reduced = RrdReader(res / "reduced" / "fig15" / "fig15_reduced.rrd").store().summary()
    assert "/world/tracks/left/elements" in reduced and "/world/tracks/right/rollers" in reduced
    assert "/signals/yaw/sim" in reduced
    assert (
        "/signals/yaw/measured"
        in RrdReader(res / "as_published" / "fig15" / "fig15_as_published.rrd").store().summary()
    )
    sweep = pd.read_csv(res / "sweeps" / "bushing" / "summary.csv")
    assert list(sweep["id"]) == ["run000", "run001"]
    assert list(sweep["vehicle.track.bushing.stiffening_factor"]) == [50, 100]
    assert sweep[["final_pitch", "mean_speed", "absmax_imu_ax"]].notna().all().all()
    html = (work / "report.html").read_text(errors="replace")
    assert len(html) > 100_000
    start = pd.read_csv(res / "metrics" / "fidelity_start.csv").set_index("experiment")
    assert list(start.index) == ["fig15", "fig21"] and (start["initial_state"] == "settled").all()
    assert (start["sinkage_left_mm"] > 0).all() and (start["max_speed_0_5s_mm_s"] < 5).all()  # at rest
    peaks = pd.read_csv(res / "metrics" / "fidelity_spectra.csv")
    assert set(peaks[peaks["experiment"] == "fig21"]["signal"]) == {
        "speed",
        "yaw_rate",
        "imu_ax",
        "pitch_rate",
    }
    for needle in ("no measurement", "sprocket input used", "Parameter sweep", "not this run"):
        assert needle in html or needle.replace(" ", "&#32;") in html, needle


def test_run_inputs_follow_a_file_naming_override(tmp_path):
    """A config override that names another terrain file makes that file the run's input (editing it
    reruns the run), not the experiment's own terrain file."""
    copy_repo_config(tmp_path)
    ov = tmp_path / "ov.yaml"
    ov.write_text(
        yaml.safe_dump(
            {
                "experiments": ["fig20"],
                "variants": ["as_published"],
                "overrides": ["experiment.terrain=linoleum"],
                "sweeps": [],
                "reduced": {"experiments": []},
                "calibration": {"experiments": [], "held_out": []},
            }
        )
    )
    res = snakemake(
        tmp_path,
        "-n",
        "--configfile",
        str(tmp_path / "config" / "config.yaml"),
        str(ov),
        "--",
        "results/as_published/fig20/signals.csv",
    )
    assert res.returncode == 0, res.stdout + res.stderr
    lines = (res.stdout + res.stderr).splitlines()
    i = lines.index("rule simulate:")
    inputs = next(line for line in lines[i:] if line.strip().startswith("input:"))
    assert "params/terrain/linoleum.yaml" in inputs
    assert "params/terrain/sandy_loam.yaml" not in inputs
    assert "params/experiments/fig20.yaml" in inputs
