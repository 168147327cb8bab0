"""bunker.steps and bunker.viz.from_result without Snakemake and without simulating (synthetic tables)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from published_data import describe, published_dir

from bunker import steps
from bunker.columns import SIGNAL_COLUMNS
from bunker.errors import BunkerError, ConfigError, DataError
from bunker.spec import load_setup


def _signals(duration: float = 2.0, dt: float = 0.02, yaw_rate: float = 0.5, v: float = 0.4) -> pd.DataFrame:
    t = np.round(np.arange(0.0, duration + 1e-9, dt), 10)
    yaw = 0.1 + yaw_rate * t
    data = {c: np.zeros_like(t) for c in SIGNAL_COLUMNS}
    data.update(
        t=t,
        x=v * t,
        y=0.1 * t,
        z=np.full_like(t, 0.45),
        yaw=yaw,
        pitch=0.01 * np.sin(t),
        vx=v * np.cos(yaw),
        vy=v * np.sin(yaw),
        speed=np.full_like(t, v),
        yaw_rate=np.full_like(t, yaw_rate),
        pitch_rate=0.01 * np.cos(t),
        imu_ax=0.2 * np.sin(3 * t),
        imu_az=np.full_like(t, 9.81),
        sinkage_grouser13_left=0.01 + 0.001 * t,
        sinkage_grouser13_right=0.012 + 0.001 * t,
    )
    return pd.DataFrame(data)[list(SIGNAL_COLUMNS)]


def _csv(df: pd.DataFrame, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False)
    return path


def _base_config(**kw) -> dict:
    cfg = {
        "experiments": ["fig15"],
        "variants": ["as_published"],
        "reference_variant": None,
        "overrides": [],
        "measured": {},
        "metrics": {"signals": None, "dt": 0.02},
        "sweeps": [],
    }
    cfg.update(kw)
    return cfg


# ------------------------------------------------------------------------------------------ check_config


def test_check_config_accepts_a_good_config():
    config = _base_config(
        experiments=["fig15", "fig21"],
        variants=["as_published", "corrected"],
        overrides=["solver.step_size_s=5e-4"],
        reduced={"experiments": ["fig15"], "variant": "corrected", "overrides": ["reduced.belt_path=layout"]},
        sweeps=[{"name": "h", "experiment": "fig16", "rows": [{"solver.step_size_s": 1e-3}], "outputs": []}],
    )
    checked = steps.check_config(config)
    assert checked == [
        "fig15 x as_published",
        "fig15 x corrected",
        "fig21 x as_published",
        "fig21 x corrected",
        "reduced fig15 x corrected",
        "sweep h run run000",
    ]
    # the same config with one bad value is refused: the checks above did load every setup
    config["reduced"]["overrides"] = ["reduced.belt_path=straight"]
    with pytest.raises(ConfigError, match="reduced, experiment fig15.*belt_path"):
        steps.check_config(config)


def test_old_import_path_and_error_base():
    from bunker import pipeline

    assert pipeline.check_config is steps.check_config and pipeline.__all__ == steps.__all__
    assert issubclass(ConfigError, BunkerError) and issubclass(ConfigError, ValueError)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"experiments": ["fig99"]}, "unknown experiment 'fig99'; valid: fig15, fig16, fig18, fig20, fig21"),
        ({"variants": ["light"]}, "unknown vehicle variant 'light'; valid: as_published, corrected"),
        ({"reference_variant": "corrected"}, "reference_variant: 'corrected' is not one of variants"),
        ({"overrides": ["solver.no_such_key=1"]}, "no_such_key"),
        ({"metrics": {"signals": ["yaww"]}}, "metrics.signals: unknown column 'yaww'"),
        ({"measured": {"fig77": {"sources": ["a.csv"]}}}, "measured: unknown experiment 'fig77'"),
        ({"reduced": {"experiments": ["fig20"]}}, "reduced.experiments: 'fig20' is not one of experiments"),
        (
            {"reduced": {"experiments": ["fig15"], "variant": "corrected"}},
            "reduced.variant: 'corrected' is not",
        ),
        (
            {"reduced": {"experiments": ["fig15"], "overrides": ["reduced.step_size_s=-1"]}},
            "reduced, experiment fig15",
        ),
        (
            {
                "sweeps": [
                    {"name": "s", "experiment": "fig15", "rows": [{"a.b": 1}], "outputs": ["final_yawn"]}
                ]
            },
            "output 'final_yawn' must be <stat>_<column>",
        ),
        (
            {
                "sweeps": [
                    {
                        "name": "s",
                        "experiment": "fig15",
                        "rows": [{"solver.bad": 1}],
                        "outputs": ["final_yaw"],
                    }
                ]
            },
            "sweep 's', run run000",
        ),
        (
            {
                "sweeps": [
                    {"name": "s", "experiment": "fig15", "table": "missing.tsv", "outputs": ["final_yaw"]}
                ]
            },
            "table missing.tsv not found",
        ),
    ],
)
def test_check_config_names_the_problem(changes, message):
    with pytest.raises(ConfigError) as err:
        steps.check_config(_base_config(**changes))
    assert message in str(err.value)


# ---------------------------------------------------------------------------------------------- sweeps


def test_sweep_table_from_tsv_and_rows(tmp_path):
    tsv = tmp_path / "s.tsv"
    tsv.write_text(
        "id\tsolver.step_size_s\tvehicle.track.bushing.stiffening_factor\na\t1e-3\t50\nb\t5e-4\t100\n"
    )
    table = steps.sweep_table({"name": "s", "table": str(tsv)})
    assert list(table.index) == ["a", "b"] and table.index.name == "id"
    assert steps.sweep_overrides(table, "b") == [
        "solver.step_size_s=5e-4",
        "vehicle.track.bushing.stiffening_factor=100",
    ]
    rows = steps.sweep_table({"name": "r", "rows": [{"x.y": 0.3}, {"x.y": True}]})
    assert list(rows.index) == ["run000", "run001"]
    assert steps.sweep_overrides(rows, "run001") == ["x.y=true"]


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ({"name": "s", "rows": [{"a.b": 1}, {"a.c": 2}]}, "every row must set the same keys"),
        ({"name": "s", "rows": [{"id": "x", "a.b": 1}, {"id": "x", "a.b": 2}]}, "run ids must be unique"),
        ({"name": "s", "rows": [{"id": "x"}]}, "no parameter column"),
    ],
)
def test_sweep_table_errors(sweep, message):
    with pytest.raises(ConfigError, match=message):
        steps.sweep_table(sweep)


def test_sweep_summary_stats_and_plot(tmp_path):
    sweep = {"name": "s", "experiment": "fig15", "rows": [{"p.q": 1.0}, {"p.q": 2.0}, {"p.q": 3.0}]}
    sweep["outputs"] = ["final_yaw", "mean_speed", "absmax_imu_ax", "min_x"]
    csvs = [
        _csv(_signals(yaw_rate=w, v=v), tmp_path / f"r{i}.csv")
        for i, (w, v) in enumerate([(0.1, 1), (0.2, 2), (0.3, 3)])
    ]
    out = steps.sweep_summary(sweep, csvs, tmp_path / "sum.csv", tmp_path / "sum.png")
    assert list(out["id"]) == ["run000", "run001", "run002"]
    np.testing.assert_allclose(out["final_yaw"], [0.1 + 2 * w for w in (0.1, 0.2, 0.3)])
    np.testing.assert_allclose(out["mean_speed"], [1, 2, 3])
    np.testing.assert_allclose(out["min_x"], 0.0)
    assert out["absmax_imu_ax"].between(0.19, 0.2).all()
    assert pd.read_csv(tmp_path / "sum.csv").shape == (3, 6)
    assert (tmp_path / "sum.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="3 runs but 2 signal tables"):
        steps.sweep_summary(sweep, csvs[:2], tmp_path / "x.csv", tmp_path / "x.png")


def test_sweep_summary_two_parameters(tmp_path):
    rows = [{"a.b": a, "c.d": c} for a in (1, 2) for c in ("soft", "hard")]
    sweep = {"name": "s2", "experiment": "fig15", "rows": rows, "outputs": ["final_x"]}
    csvs = [_csv(_signals(v=0.1 * (i + 1)), tmp_path / f"r{i}.csv") for i in range(4)]
    out = steps.sweep_summary(sweep, csvs, tmp_path / "sum.csv", tmp_path / "sum.png")
    np.testing.assert_allclose(out["final_x"], [0.2, 0.4, 0.6, 0.8])


# ---------------------------------------------------------------------------------------------- metrics


def test_score_experiment_with_and_without_measurement(tmp_path):
    sim = _csv(_signals(), tmp_path / "signals.csv")
    meas = _signals(duration=1.0)[["t", "x", "y", "yaw", "vx", "vy", "speed"]].iloc[::1]
    meas["yaw"] += 0.01
    mpath = _csv(meas, tmp_path / "measured.csv")
    scored = steps.score_experiment(sim, tmp_path / "scores.csv", "fig15", "as_published", mpath)
    assert list(scored.columns[:3]) == ["experiment", "variant", "signal"]
    s = scored.set_index("signal")
    assert list(s.index) == ["yaw", "vx", "vy", "speed", "yaw_rate"]
    assert (s.loc[["yaw", "vx", "vy", "speed"], "status"] == "ok").all()
    assert s.loc["yaw_rate", "status"] == "no measurement"  # the measured table lacks it
    assert s.loc["yaw", "bias"] == pytest.approx(-0.01) and s.loc["vx", "tic"] == pytest.approx(
        0.0, abs=1e-12
    )
    assert s.loc["yaw", "n"] == 51
    assert pd.read_csv(tmp_path / "scores.csv").shape == scored.shape

    none = steps.score_experiment(sim, tmp_path / "s2.csv", "fig21")
    assert list(none["signal"]) == ["pitch_rate", "pitch", "long_accel"]
    assert (none["status"] == "no measurement").all() and none["tic"].isna().all()

    late = meas.assign(t=meas["t"] + 10.0)
    shifted = steps.score_experiment(
        sim, tmp_path / "s3.csv", "fig15", measured_csv=_csv(late, tmp_path / "late.csv")
    )
    assert (shifted["status"] == "no common time").all()

    custom = steps.score_experiment(
        sim, tmp_path / "s4.csv", "fig21", signals=["x", "long_accel"], measured_csv=mpath
    )
    assert list(custom["status"]) == ["ok", "no measurement"]


def test_summarise_and_compare_variants(tmp_path):
    runs, scores = [], []
    for var, w in (("as_published", 0.5), ("corrected", 0.55)):
        for exp in ("fig15", "fig21"):
            d = tmp_path / var / exp
            sig = _csv(_signals(yaw_rate=w), d / "signals.csv")
            meas = _csv(_signals(yaw_rate=0.52)[["t", "yaw", "vx", "vy", "speed", "yaw_rate"]], d / "m.csv")
            scores.append(
                steps.score_experiment(sig, d / "scores.csv", exp, var, meas if exp == "fig15" else None)
            )
            info = {
                "experiment": exp,
                "variant": var,
                "input_source": "recorded" if exp == "fig15" else "commanded",
            }
            info.update(
                input_description="x", stop_time_s=2.0, wall_time_s=9.0, real_time_factor=4.5, overrides=[]
            )
            (d / "run.json").write_text(json.dumps(info))
            runs.append((exp, var, sig))
    summary = steps.summarise(
        [tmp_path / v / e / "scores.csv" for v in ("as_published", "corrected") for e in ("fig15", "fig21")],
        [tmp_path / v / e / "run.json" for v in ("as_published", "corrected") for e in ("fig15", "fig21")],
        tmp_path / "m" / "scores.csv",
        tmp_path / "m" / "summary.csv",
        tmp_path / "m" / "runs.csv",
        tmp_path / "m" / "summary.png",
        measured={"fig15": True, "fig21": False},
    )
    assert len(summary) == 2 * (5 + 3)
    assert set(summary["variant"]) == {"as_published", "corrected"}
    f15 = summary[summary["figure"] == "fig15"]
    assert (f15["status"] == "ok").all() and pd.to_numeric(f15["project_tic"]).between(0, 1).all()
    assert (summary.loc[summary["figure"] == "fig21", "project_tic"] == "no measurement").all()
    runs_t = pd.read_csv(tmp_path / "m" / "runs.csv")
    assert list(runs_t["measurement"]) == ["yes", "no measurement", "yes", "no measurement"]
    assert (tmp_path / "m" / "summary.png").read_bytes()[:4] == b"\x89PNG"
    assert len(pd.read_csv(tmp_path / "m" / "scores.csv")) == 2 * (5 + 3)

    comp = steps.compare_variants(runs, "as_published", tmp_path / "v.csv", tmp_path / "v.png")
    assert set(comp["variant"]) == {"corrected"} and set(comp["reference"]) == {"as_published"}
    c = comp.set_index(["experiment", "signal"])
    assert c.loc[("fig15", "yaw_rate"), "tic"] == pytest.approx(0.05 / 1.05)
    assert c.loc[("fig15", "speed"), "tic"] == pytest.approx(0.0)
    assert c.loc[("fig21", "long_accel"), "status"] == "ok"  # long_accel = imu_ax
    assert (tmp_path / "v.png").is_file()
    single = steps.compare_variants(runs[:2], "as_published", tmp_path / "v1.csv", tmp_path / "v1.png")
    assert single.empty and (tmp_path / "v1.png").is_file()


# ---------------------------------------------------------------------------------------------- inputs


def test_measured_spec_discovers_and_declares(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    d = tmp_path / "meas" / "fig15"
    d.mkdir(parents=True)
    for name in ("vicon.csv", "imu.csv", "imu.units.yaml", "preprocess.yaml", "README.md", ".hidden"):
        (d / name).write_text("x")
    (d / "bag").mkdir()
    cfg = {"data": {"measured_dir": "meas"}, "measured": {}}
    spec = steps.measured_spec(cfg, "fig15")
    assert spec == {
        "sources": [str(Path("meas/fig15") / n) for n in ("bag", "imu.csv", "vicon.csv")],
        "options": str(Path("meas/fig15/preprocess.yaml")),
    }
    assert steps.measured_spec(cfg, "fig16") is None
    cfg["measured"] = {"fig16": {"sources": ["x.bag"], "options": {"gear_ratio": 30.0}}}
    assert steps.measured_spec(cfg, "fig16") == {"sources": ["x.bag"], "options": {"gear_ratio": 30.0}}


def test_provide_published_unavailable_is_not_an_error(tmp_path):
    info = steps.provide_published(tmp_path / "pub", source_dir=tmp_path / "empty", download=False)
    assert info["source"] == "unavailable"
    assert not any(f["available"] for f in info["files"].values())
    assert any("commanded profiles" in n for n in info["notes"])
    assert json.loads((tmp_path / "pub" / "inputs.json").read_text()) == info


def test_provide_published_copies_and_verifies(tmp_path):
    src = published_dir()
    if src is None:
        pytest.skip(f"published files not in {describe()}")
    info = steps.provide_published(tmp_path / "pub", source_dir=src, download=False)
    assert info["source"] == f"copied from {src}" and info["notes"] == []
    assert info["files"]["Fig_15_speeds.mat"] == {
        "available": True,
        "origin": "copied",
        "kind": "sprocket_speeds",
        "experiment": "fig15",
    }
    assert (tmp_path / "pub" / "chassis.stl").is_file()
    again = steps.provide_published(tmp_path / "pub", source_dir=tmp_path / "gone", download=False)
    assert {f["origin"] for f in again["files"].values()} == {"kept"}

    # a source with one file missing: the others are still copied
    part = tmp_path / "part"
    part.mkdir()
    for f in src.iterdir():
        if f.name != "Fig_16_speeds.mat":
            (part / f.name).write_bytes(f.read_bytes())
    info = steps.provide_published(tmp_path / "pub2", source_dir=part, download=False)
    assert info["source"] == "partial"
    avail = {k: v["available"] for k, v in info["files"].items()}
    assert avail == {
        "Fig_15_speeds.mat": True,
        "Fig_16_speeds.mat": False,
        "Fig_18_speeds.mat": True,
        "Fig_20_speeds.mat": True,
        "chassis.stl": True,
    }
    assert any(n.startswith("Fig_16_speeds.mat unavailable: ") for n in info["notes"])
    assert not any(p.name.startswith(".") for p in (tmp_path / "pub2").iterdir())
    # ... and one corrupt: an error (tests/faults/test_faults_data.py), not a commanded-input run
    (part / "Fig_18_speeds.mat").write_bytes(b"corrupt")
    with pytest.raises(DataError, match=r"Fig_18_speeds.mat: .*part/Fig_18_speeds.mat fails its checksum"):
        steps.provide_published(tmp_path / "pub3", source_dir=part, download=False)
    assert not (tmp_path / "pub3").exists()


def test_runtime_minutes():
    assert steps.runtime_minutes("fig21", 6.0) == 8
    assert steps.runtime_minutes("fig21", None) == 11  # 12 s
    assert steps.runtime_minutes("fig21", 6.0, seconds_per_second=10) == 6


def test_paper_signals(tmp_path):
    assert steps.paper_signals("fig18") == ["yaw", "vx", "vy", "speed", "yaw_rate"]
    assert steps.paper_signals("fig21") == ["pitch_rate", "pitch", "long_accel"]
    pdir = _params_with(tmp_path, "mine", "")  # no report section: no TIC from the paper
    assert steps.paper_signals("mine", pdir) == list(steps.DEFAULT_SIGNALS)
    with pytest.raises(BunkerError, match="unknown experiment 'my_experiment'"):
        steps.paper_signals("my_experiment")


def _params_with(tmp_path: Path, name: str, report: str) -> Path:
    """A copy of params/ with one more experiment: fig20's set-up under ``name`` with ``report``."""
    import shutil

    from bunker.spec import default_params_dir

    pdir = tmp_path / "params"
    shutil.copytree(default_params_dir(), pdir)
    text = (pdir / "experiments" / "fig20.yaml").read_text()
    text = text[: text.index("report:")].replace("name: fig20", f"name: {name}")
    (pdir / "experiments" / f"{name}.yaml").write_text(text + report)
    return pdir


NEW_REPORT = """report:
  figure: 42
  panels: step
  sinkage_plot: true
  description: "a new field test"
  paper_tic:
    pitch: {label: "pitch angle", value: 0.25}
    vx: {label: "velocity along x", value: 0.5}
"""


def test_an_experiment_is_a_params_file(tmp_path):
    """Panels, sinkage plot and TIC table of an experiment come from its file, not from its name."""
    from bunker.metrics import paper_experiments, paper_tic_table, summary_table
    from bunker.spec.experiment import load_experiment
    from bunker.viz.panels import all_panels, main_panels

    pdir = _params_with(tmp_path, "field_test", NEW_REPORT)
    spec = load_experiment("field_test", pdir)
    assert spec.report.figure == 42 and spec.sinkage_sensor == 12
    assert [p.key for p in main_panels(spec)] == ["pitch_rate_nose_up", "pitch_nose_up", "long_accel"]
    assert "sinkage_grouser13_left" in [p.key for p in all_panels(spec)]
    assert steps.sinkage_experiments(["fig15", "field_test", "fig20"], pdir) == ["field_test", "fig20"]
    assert steps.paper_signals("field_test", pdir) == ["pitch", "vx"]
    assert paper_experiments(pdir)["field_test"] == "a new field test"
    paper = paper_tic_table(pdir)
    mine = paper[paper.figure == "field_test"]
    assert mine[["signal", "paper_label", "tic"]].values.tolist() == [
        ["pitch", "pitch angle", 0.25],
        ["vx", "velocity along x", 0.5],
    ]
    scores = pd.DataFrame(
        {"experiment": "field_test", "signal": ["pitch", "vx"], "tic": [0.2, 0.6], "n": 10, "status": "ok"}
    )
    table = summary_table(scores, ["field_test"], pdir)
    assert table.project_tic.tolist() == [0.2, 0.6] and table.paper_tic.tolist() == [0.25, 0.5]
    # the same name without the file is not an experiment
    with pytest.raises(KeyError, match="unknown paper figure"):
        summary_table(scores, ["field_test"])


@pytest.mark.parametrize(
    ("report", "message"),
    [
        ("report:\n  panels: stepped\n", "report.panels = 'stepped' is not one of standard, step"),
        ("report:\n  sinkage: true\n", "unknown key.*report.sinkage"),
        (
            "report:\n  paper_tic: {speed_kmh: {label: v, value: 0.1}}\n",
            "paper_tic.speed_kmh: unknown signal",
        ),
        ("report:\n  paper_tic: {yaw: {label: yaw, value: 1.5}}\n", "paper_tic.yaw.value = 1.5 is above"),
        ("report:\n  figure: fifteen\n", "report.figure must be an integer"),
    ],
)
def test_bad_report_section_names_file_and_key(tmp_path, report, message):
    from bunker.spec import SpecError
    from bunker.spec.experiment import load_experiment

    pdir = _params_with(tmp_path, "bad", report)
    with pytest.raises(SpecError, match=f"bad.yaml: .*{message}"):
        load_experiment("bad", pdir)


# -------------------------------------------------------------------------------------- visualisation


def _fake_scene(n_t: int = 5) -> dict:
    """Scene arrays shaped as bunker.sim.run returns them (80 elements, 8 rollers per side)."""
    t = np.arange(n_t) * 0.02
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n_t, 1))
    scene = {"t": t, "chassis_pos": np.column_stack([t, 0 * t, 0.4 + 0 * t]), "chassis_quat_xyzw": quat}
    for key, n in (("elements", 80), ("rollers", 8)):
        scene[f"{key}_pos"] = {
            s: np.random.default_rng(1).normal(size=(n_t, n, 3)) for s in ("left", "right")
        }
        scene[f"{key}_quat_xyzw"] = {s: np.tile([0.0, 0.0, 0.0, 1.0], (n_t, n, 1)) for s in ("left", "right")}
    return scene


def test_scene_trajectory_from_arrays_and_npz(tmp_path):
    from bunker.sim.output import write_result
    from bunker.sim.run import Result
    from bunker.viz.from_result import load_scene_npz, scene_trajectory

    setup = load_setup("fig15")
    scene = _fake_scene()
    write_result(Result(_signals(0.08), {"experiment": "fig15"}, scene), tmp_path / "run")
    back = load_scene_npz(tmp_path / "run" / "scene.npz")
    np.testing.assert_array_equal(back["elements_pos"]["right"], scene["elements_pos"]["right"])
    traj = scene_trajectory(back, setup.vehicle, setup.terrain)
    assert traj.n_samples == 5 and traj.n_elements("left") == 80
    np.testing.assert_allclose(traj.element_size, [setup.vehicle.track.element_length, 0.15, 0.012])
    np.testing.assert_allclose(traj.roller_radii, [r.radius for r in setup.vehicle.rollers])
    assert traj.chassis_mesh_path is None

    scene["t"] = np.array([0.0, 0.02, 0.02, 0.06, 0.08])  # a repeated sample time is dropped
    assert scene_trajectory(scene, setup.vehicle, setup.terrain).n_samples == 4
    with pytest.raises(ValueError, match="missing key"):
        scene_trajectory({"t": scene["t"]}, setup.vehicle, setup.terrain)
    np.savez(tmp_path / "bad.npz", t=scene["t"])
    with pytest.raises(ValueError, match="chassis_pos"):
        load_scene_npz(tmp_path / "bad.npz")


def test_terrain_surface_of_each_terrain():
    from bunker.viz.from_result import terrain_surface

    step = terrain_surface(load_setup("fig21").terrain)
    assert step.heights.max() == pytest.approx(0.153) and step.heights.min() == pytest.approx(0.0)
    j = np.searchsorted(step.xs, 0.3)
    assert step.heights[1, j - 1] < 0.01 and step.heights[1, j + 1] > 0.14  # sharp edge at x = 0.3 m
    assert step.soil_names == ("concrete", "rigid_default")
    soil = terrain_surface(load_setup("fig18").terrain)
    assert soil.face_soil.tolist() == [[1, 1, 1], [1, 0, 1], [1, 1, 1]]
    flat = terrain_surface(load_setup("fig15").terrain, margin=0.0)
    assert flat.face_soil is None and flat.soil_names == ("rigid_default",)
    assert np.all(flat.heights == 0.0)


def test_visualize_and_record(tmp_path):
    from rerun.chunk import RrdReader

    from bunker.sim.output import write_result
    from bunker.sim.run import Result

    sig = _signals(0.08)
    write_result(Result(sig, {"experiment": "fig18"}, _fake_scene()), tmp_path / "run")
    meas = _csv(sig[["t", "yaw", "x", "y"]], tmp_path / "measured.csv")
    scores = steps.score_experiment(
        tmp_path / "run" / "signals.csv", tmp_path / "scores.csv", "fig18", measured_csv=meas
    )
    assert (scores["status"] == "ok").sum() == 1
    out = steps.visualize_experiment(
        tmp_path / "run" / "signals.csv",
        "fig18",
        tmp_path / "f.png",
        meas,
        tmp_path / "scores.csv",
        tmp_path / "s.png",
    )
    assert [p.name for p in out] == ["f.png", "s.png"]
    assert steps.visualize_experiment(
        tmp_path / "run" / "signals.csv", "fig18", None, sinkage_png=tmp_path / "s2.png"
    )
    rrd = steps.record_experiment(
        tmp_path / "run" / "signals.csv",
        tmp_path / "run" / "scene.npz",
        "fig18",
        None,
        tmp_path / "r.rrd",
        meas,
        chassis_mesh=tmp_path / "missing.stl",
    )
    summary = RrdReader(rrd).store().summary()
    assert "/world/tracks/right/rollers" in summary and "/signals/yaw/measured" in summary
    assert "/world/chassis/mesh" not in summary  # no mesh file: a box is drawn
    (entry,) = RrdReader(rrd).recordings()
    from bunker.viz.rerun_log import recording_id_for

    assert entry.recording_id == recording_id_for("fig18_as_published")


# ------------------------------------------------------------------------------------------- reduced mode


def test_compare_reduced_table_and_figure(tmp_path):
    full = _signals(4.0, yaw_rate=0.9, v=0.5)
    red = _signals(4.0, yaw_rate=0.99, v=0.5)
    paths = {}
    for name, df, rtf in (("full", full, 6.0), ("red", red, 0.01)):
        paths[name] = _csv(df, tmp_path / name / "signals.csv")
        (tmp_path / name / "run.json").write_text(json.dumps({"real_time_factor": rtf}))
    runs = [
        ("fig15", paths["full"], tmp_path / "full" / "run.json", paths["red"], tmp_path / "red" / "run.json")
    ]
    out = steps.compare_reduced(runs, tmp_path / "m" / "rvf.csv", tmp_path / "m" / "rvf.png")
    assert (tmp_path / "m" / "rvf.png").read_bytes()[:4] == b"\x89PNG"
    table = pd.read_csv(tmp_path / "m" / "rvf.csv")
    assert list(table.columns) == list(out.columns)
    yr = table[table.signal == "yaw_rate"].iloc[0]
    # constant series: TIC = |a - b| / (|a| + |b|)
    assert yr.tic == pytest.approx(0.09 / 1.89, rel=1e-5)  # the table keeps 6 digits
    assert yr.speed_up == pytest.approx(600.0)
    assert table[table.signal == "speed"].iloc[0].tic == pytest.approx(0.0, abs=1e-12)


def test_run_parameter_files_follow_the_overrides(tmp_path):
    base = steps.run_parameter_files("fig20", "as_published")
    assert any(p.endswith("terrain/sandy_loam.yaml") for p in base)
    assert base == [str(p) for p in load_setup("fig20", "as_published").files]
    moved = steps.run_parameter_files("fig20", "as_published", ["experiment.terrain=linoleum"])
    assert any(p.endswith("terrain/linoleum.yaml") for p in moved)
    assert not any(p.endswith("terrain/sandy_loam.yaml") for p in moved)
    ref = steps.run_parameter_files("fig20", None, ["experiment.solver=reference"])
    assert any(p.endswith("solver/reference.yaml") for p in ref)
    assert not any(p.endswith("solver/default.yaml") for p in ref)
    # an override file is an input too, after the setup's files
    ov = tmp_path / "fitted.yaml"
    ov.write_text("terrain.soils.sandy_loam.kphi: 1.0e6\n")
    with_file = steps.run_parameter_files("fig20", None, [f"@{ov}"])
    assert with_file[-1] == str(ov)
    assert with_file[:-1] == base
    with pytest.raises(BunkerError, match="step_size"):
        steps.run_parameter_files("fig20", None, ["solver.step_size=1e-3"])
