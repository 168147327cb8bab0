"""Parameter layers: user directories over the packaged defaults, lookups from any directory, errors, init."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from bunker.spec import (
    ENV_VAR,
    SpecError,
    catalog,
    experiment_files,
    find_param_file,
    init_params_dir,
    list_experiments,
    list_variants,
    load_setup,
    load_terrain,
    load_vehicle,
    packaged_params_dir,
    params_layers,
)
from bunker.spec.layers import packaged_files

REPO_PARAMS = Path(__file__).resolve().parents[2] / "params"
PACKAGED_EXPERIMENTS = ["fig15", "fig16", "fig18", "fig20", "fig21"]


@pytest.fixture(autouse=True)
def _no_env_layers(monkeypatch):
    """The tests set their own layers; a BUNKER_PARAMS_DIR of the caller's shell must not leak in."""
    monkeypatch.delenv(ENV_VAR, raising=False)


def _user_dir(tmp_path: Path) -> Path:
    """A user directory that adds an experiment (my_run, on a new terrain) and replaces linoleum."""
    u = tmp_path / "user"
    (u / "experiments").mkdir(parents=True)
    (u / "terrain").mkdir()
    exp = (REPO_PARAMS / "experiments" / "fig18.yaml").read_text()
    exp = exp.replace("name: fig18", "name: my_run").replace("terrain: sandy_loam", "terrain: my_sand")
    exp = exp.replace("stop_time_s: 38.5", "stop_time_s: 2.5")
    (u / "experiments" / "my_run.yaml").write_text(exp)
    sand = (REPO_PARAMS / "terrain" / "sandy_loam.yaml").read_text()
    (u / "terrain" / "my_sand.yaml").write_text(sand)
    lin = (REPO_PARAMS / "terrain" / "linoleum.yaml").read_text()
    assert "x_m: [-2.5, 12.3]" in lin
    (u / "terrain" / "linoleum.yaml").write_text(lin.replace("x_m: [-2.5, 12.3]", "x_m: [-3.5, 20.0]"))
    return u


def test_packaged_files_are_found_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    pdir = packaged_params_dir()
    assert pdir.is_absolute() and (pdir / "experiments" / "fig15.yaml").is_file()
    assert [layer.origin for layer in params_layers()] == ["packaged"]
    assert list_experiments() == PACKAGED_EXPERIMENTS
    assert set(list_variants()) == {"as_published", "corrected"}
    s = load_setup("fig15")
    assert all(Path(f).is_absolute() and Path(f).is_file() for f in s.files)
    assert {f.layer.origin for f in s.sources} == {"packaged"}
    from bunker.published import MANIFEST, default_data_dir

    assert MANIFEST.is_file() and MANIFEST.name == "manifest.yaml"
    assert default_data_dir().is_absolute() or os.environ.get("BUNKER_DATA_DIR")


def test_files_of_an_experiment_are_named_with_their_layer():
    s = load_setup("fig15")
    names = [f.name for f in s.sources]
    assert names == [
        "experiments/fig15.yaml",
        "firmware.yaml",
        "solver/default.yaml",
        "terrain/linoleum.yaml",
        "terrain/soils.yaml",
        "vehicle/as_published.yaml",
        "vehicle/track_layout_80.yaml",
    ]
    assert list(s.files) == [f.path for f in s.sources] == experiment_files("fig15")
    info = s.params_info("reduced")
    assert info["layers"] == [{"origin": "packaged", "path": str(packaged_params_dir())}]
    assert [f["file"] for f in info["files"]] == sorted([*names, "reduced/default.yaml"])
    assert [f["file"] for f in s.params_info()["files"]] == names
    json.dumps(info)
    with pytest.raises(ValueError, match="model must be 'full' or 'reduced'"):
        s.params_info("half")


def test_user_dir_adds_and_replaces_files_and_keeps_the_defaults_visible(tmp_path):
    u = _user_dir(tmp_path)
    layers = params_layers(u)
    assert [(layer.origin, layer.path) for layer in layers] == [
        ("params_dir", u),
        ("packaged", packaged_params_dir()),
    ]
    assert list_experiments(u) == sorted([*PACKAGED_EXPERIMENTS, "my_run"])
    s = load_setup("my_run", params_dir=u)
    assert s.experiment.name == "my_run" and s.experiment.stop_time == 2.5
    assert s.terrain.name == "my_sand"
    origin = {f.name: f.layer.origin for f in s.sources}
    assert origin["experiments/my_run.yaml"] == "params_dir"
    assert origin["terrain/my_sand.yaml"] == "params_dir"
    assert origin["vehicle/as_published.yaml"] == "packaged"
    assert origin["terrain/soils.yaml"] == "packaged"
    assert s.layers == layers
    # the replaced terrain: the user's copy through the layers, the packaged one without them
    assert load_terrain("linoleum", u).area[:2] == pytest.approx((-3.5, 20.0))
    assert load_terrain("linoleum").area[:2] == pytest.approx((-2.5, 12.3))
    assert [f.layer.origin for f in load_setup("fig15", params_dir=u).sources if "linoleum" in f.name] == [
        "params_dir"
    ]
    # an unchanged packaged experiment still loads the same through the layers
    assert (
        load_setup("fig20", params_dir=u).vehicle.mass_properties()[0]
        == load_setup("fig20").vehicle.mass_properties()[0]
    )
    cat = catalog(u)
    assert cat["experiments"]["my_run"]["layer"] == "params_dir"
    assert cat["experiments"]["fig15"]["layer"] == "packaged"
    assert cat["terrain"]["linoleum"]["layer"] == "params_dir"
    assert "soils" not in cat["terrain"] and "track_layout_80" not in cat["vehicle"]


def test_vehicle_variant_in_a_user_dir_builds_on_a_packaged_base(tmp_path):
    u = tmp_path / "u"
    (u / "vehicle").mkdir(parents=True)
    (u / "vehicle" / "heavy.yaml").write_text(
        "frame: authors_y_up\nvariant: heavy\nbase: as_published.yaml\nchassis: {mass_kg: 160.0}\n"
    )
    assert "heavy" in list_variants(u)
    v = load_vehicle("heavy", u)
    base = load_vehicle("as_published")
    assert v.mass_properties()[0] == pytest.approx(base.mass_properties()[0] + 160.0 - 149.4571417177305)
    s = load_setup("fig15", "heavy", params_dir=u)
    origin = {f.name: f.layer.origin for f in s.sources}
    assert origin["vehicle/heavy.yaml"] == "params_dir" and origin["vehicle/as_published.yaml"] == "packaged"
    (u / "vehicle" / "loop.yaml").write_text("variant: loop\nbase: loop.yaml\n")
    with pytest.raises(SpecError, match=r"loop\.yaml: circular 'base' chain"):
        load_vehicle("loop", u)
    (u / "vehicle" / "orphan.yaml").write_text("variant: orphan\nbase: nowhere.yaml\n")
    with pytest.raises(
        SpecError, match=r"orphan\.yaml: base file 'nowhere\.yaml'.*not found in any parameter"
    ):
        load_vehicle("orphan", u)


def test_environment_layers_and_the_explicit_argument(tmp_path, monkeypatch):
    a, b = tmp_path / "a", tmp_path / "b"
    for d, extent in ((a, "[-9.0, 9.0]"), (b, "[-8.0, 8.0]")):
        (d / "terrain").mkdir(parents=True)
        lin = (REPO_PARAMS / "terrain" / "linoleum.yaml").read_text()
        (d / "terrain" / "linoleum.yaml").write_text(lin.replace("x_m: [-2.5, 12.3]", f"x_m: {extent}"))
    monkeypatch.setenv(ENV_VAR, f"{a}{os.pathsep}{b}")
    assert [(layer.origin, layer.path) for layer in params_layers()] == [
        (ENV_VAR, a),
        (ENV_VAR, b),
        ("packaged", packaged_params_dir()),
    ]
    assert load_terrain("linoleum").area[:2] == pytest.approx((-9.0, 9.0))  # the first one wins
    # an explicit argument replaces the environment's directories (it does not add to them)
    assert [layer.path for layer in params_layers(b)] == [b, packaged_params_dir()]
    assert load_terrain("linoleum", b).area[:2] == pytest.approx((-8.0, 8.0))
    assert [layer.path for layer in params_layers([str(b), a])] == [b, a, packaged_params_dir()]
    # the packaged directory named as a user directory is the same layer, once
    monkeypatch.setenv(ENV_VAR, str(packaged_params_dir()))
    assert [layer.origin for layer in params_layers()] == ["packaged"]
    monkeypatch.setenv(ENV_VAR, "")
    assert [layer.origin for layer in params_layers()] == ["packaged"]


def test_bad_user_dirs_name_the_directory_or_file(tmp_path, monkeypatch):
    missing = tmp_path / "nope"
    with pytest.raises(SpecError, match=rf"parameter directory {missing} \(from params_dir\) does not exist"):
        load_setup("fig15", params_dir=missing)
    monkeypatch.setenv(ENV_VAR, str(missing))
    with pytest.raises(SpecError, match=r"\(from BUNKER_PARAMS_DIR\) does not exist"):
        list_experiments()
    monkeypatch.delenv(ENV_VAR)
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(SpecError, match="is not a directory"):
        params_layers(f)
    typo = tmp_path / "typo"
    (typo / "experiment").mkdir(parents=True)
    (typo / "experiment" / "mine.yaml").write_text("name: mine\n")
    with pytest.raises(
        SpecError, match=r"mine\.yaml: .*directory 'experiment' is not one the loader reads.*experiments"
    ):
        params_layers(typo)
    yml = tmp_path / "yml"
    (yml / "experiments").mkdir(parents=True)
    (yml / "experiments" / "mine.yml").write_text("name: mine\n")
    with pytest.raises(SpecError, match=r"mine\.yml: parameter files end in \.yaml, not \.yml"):
        params_layers(yml)
    top = tmp_path / "top"
    top.mkdir()
    (top / "fig15.yaml").write_text("name: fig15\n")
    with pytest.raises(SpecError, match=r"fig15\.yaml: .*not a file the loader reads at the top level"):
        params_layers(top)
    # notes and data files that are not parameter files are left alone
    ok = tmp_path / "ok"
    (ok / "notes").mkdir(parents=True)
    (ok / "notes" / "todo.txt").write_text("x")
    (ok / "README.md").write_text("mine")
    assert [layer.origin for layer in params_layers(ok)] == ["params_dir", "packaged"]


def test_invalid_user_files_and_unknown_names(tmp_path):
    u = _user_dir(tmp_path)
    (u / "experiments" / "broken.yaml").write_text("name: broken\nstop_time_s: [unclosed\n")
    with pytest.raises(SpecError, match=rf"{u / 'experiments' / 'broken.yaml'}: not valid YAML"):
        load_setup("broken", params_dir=u)
    (u / "experiments" / "badkey.yaml").write_text(
        (u / "experiments" / "my_run.yaml").read_text().replace("name: my_run", "name: badkey")
        + "stop_tme_s: 3\n"
    )
    with pytest.raises(SpecError, match=r"badkey\.yaml: unknown key\(s\) stop_tme_s"):
        load_setup("badkey", params_dir=u)
    # an unknown name lists the valid names of every layer, each with its layer
    with pytest.raises(
        SpecError,
        match=r"unknown experiment 'fig99'.*valid: badkey, broken, my_run \(params_dir .*user\); "
        r"fig15, fig16, fig18, fig20, fig21 \(packaged ",
    ):
        load_setup("fig99", params_dir=u)
    with pytest.raises(
        SpecError,
        match=r"unknown terrain 'mud'.*linoleum, my_sand \(params_dir .*\); bumpy_field, concrete_step",
    ):
        load_terrain("mud", u)
    with pytest.raises(
        SpecError,
        match=r"unknown vehicle variant 'nope'.*\(none\) \(params_dir .*as_published, corrected \(packaged",
    ):
        load_vehicle("nope", u)
    with pytest.raises(SpecError, match="unknown experiment '../fig15'"):
        load_setup("../fig15")
    with pytest.raises(SpecError, match="parameter file rigs/brake.yaml not found in any parameter layer"):
        find_param_file("rigs/brake.yaml", u)


def test_a_user_experiment_runs_with_the_reduced_model(tmp_path):
    from bunker.reduced import run_reduced

    u = _user_dir(tmp_path)
    s = load_setup("my_run", params_dir=u, overrides=["reduced.belt_path=layout"])
    res = run_reduced(s, None, "commanded", 0.3)
    assert res.info["experiment"] == "my_run"
    assert len(res.signals) == 16 and res.signals["z"].notna().all()


def test_init_copies_the_defaults_and_refuses_to_overwrite(tmp_path):
    dest = tmp_path / "mine"
    written = init_params_dir(dest)
    every = packaged_files()
    assert "experiments/fig15.yaml" in every and "terrain/hill.csv" in every and "README.md" in every
    assert written == sorted(dest / n for n in every)
    pdir = packaged_params_dir()
    assert all((dest / n).read_bytes() == (pdir / n).read_bytes() for n in every)
    # a full copy as the top layer gives the same setup, every file from it
    s = load_setup("fig16", params_dir=dest)
    assert s.vehicle.mass_properties()[0] == load_setup("fig16").vehicle.mass_properties()[0]
    assert s.terrain.name == "linoleum"
    assert {f.layer.origin for f in s.sources} == {"params_dir"}
    (dest / "firmware.yaml").write_text("changed: true\n")
    with pytest.raises(
        SpecError, match=rf"init: {len(every)} file\(s\) already exist in {dest}.*nothing copied"
    ):
        init_params_dir(dest)
    assert (dest / "firmware.yaml").read_text() == "changed: true\n"
    init_params_dir(dest, overwrite=True)
    assert (dest / "firmware.yaml").read_bytes() == (pdir / "firmware.yaml").read_bytes()
    part = tmp_path / "part"
    assert init_params_dir(part, ["experiments/fig15.yaml", "terrain"]) == sorted(
        [part / "experiments" / "fig15.yaml", *(part / n for n in every if n.startswith("terrain/"))]
    )
    with pytest.raises(
        SpecError, match=r"init: 'experiments/fig99\.yaml' is not a packaged parameter file.*valid: "
    ):
        init_params_dir(tmp_path / "x", ["experiments/fig99.yaml"])
    assert not (tmp_path / "x").exists()
    with pytest.raises(SpecError, match="is the packaged parameter directory itself"):
        init_params_dir(pdir, overwrite=True)
