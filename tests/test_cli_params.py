"""The CLI's parameter layers, version and short-input options (``--params-dir``, ``init``, ``--version``,
``--allow-short-input``), run as a user runs them: the command line, from another directory."""

from __future__ import annotations

import json
import os

import pytest

from bunker import __version__
from bunker.cli import main
from bunker.spec import ENV_VAR


@pytest.fixture(autouse=True)
def _no_env_layer(monkeypatch, tmp_path):
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)  # not the clone: files must come from the package


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.startswith(f"bunker {__version__}")


def test_init_copies_the_defaults_and_refuses_to_overwrite(tmp_path, capsys):
    dest = tmp_path / "mine"
    assert main(["init", str(dest), "experiments/fig20.yaml", "terrain"]) == 0
    assert (dest / "experiments" / "fig20.yaml").is_file()
    assert (dest / "terrain" / "sandy_loam.yaml").is_file()
    assert not (dest / "experiments" / "fig15.yaml").exists()
    capsys.readouterr()
    assert main(["init", str(dest), "experiments/fig20.yaml"]) == 2
    assert "fig20.yaml" in capsys.readouterr().err
    assert main(["init", str(dest), "experiments/fig20.yaml", "--force"]) == 0


def _user_experiment(tmp_path):
    dest = tmp_path / "mine"
    assert main(["init", str(dest), "experiments/fig20.yaml"]) == 0
    src = dest / "experiments" / "fig20.yaml"
    text = src.read_text().replace("name: fig20", "name: my_turn")
    (dest / "experiments" / "my_turn.yaml").write_text(text)
    src.unlink()
    return dest


@pytest.mark.parametrize("before", [True, False])
def test_params_dir_runs_a_user_experiment_and_run_json_names_its_layer(tmp_path, before, capsys):
    dest = _user_experiment(tmp_path)
    out = tmp_path / "out"
    opt = ["--params-dir", str(dest)]
    cmd = ["simulate", "my_turn", "--model", "reduced", "--stop-time", "0.5", "--input", "commanded"]
    tail = ["--out", str(out), "--quiet"]
    argv = opt + cmd + tail if before else cmd + opt + tail
    assert main(argv) == 0, capsys.readouterr().err
    info = json.loads((out / "run.json").read_text())
    files = {f["file"]: f for f in info["params"]["files"]}
    assert files["experiments/my_turn.yaml"]["path"] == str(dest / "experiments" / "my_turn.yaml")
    assert files["experiments/my_turn.yaml"]["layer"] != "packaged"
    assert files["terrain/sandy_loam.yaml"]["layer"] == "packaged"
    assert info["versions"]["bunker"] == __version__


def test_unknown_experiment_lists_every_layer_and_a_missing_dir_is_named(tmp_path, capsys):
    dest = _user_experiment(tmp_path)
    assert main(["--params-dir", str(dest), "simulate", "nope", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "nope" in err and "my_turn" in err and "fig15" in err
    missing = tmp_path / "not_there"
    assert main(["describe", "--params-dir", str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_describe_says_which_files_and_layers(tmp_path, capsys):
    assert main(["describe"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["total_mass_kg"] == pytest.approx(report["spec_total_mass_kg"], rel=1e-6)
    layers = [f["layer"] for f in report["params"]["files"]]
    assert layers and set(layers) == {"packaged"}
    assert "fig15" in report["available"]["experiments"]
    assert report["bunker"]["version"] == __version__


def test_allow_short_input_holds_the_last_value_else_the_run_is_an_error(data_dir, tmp_path, capsys):
    out = tmp_path / "out"
    base = ["simulate", "fig20", "--model", "reduced", "--stop-time", "38.5", "--data-dir", str(data_dir)]
    assert main(base + ["--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "37.978" in err and "--allow-short-input" in err
    assert not out.exists()
    assert main(base + ["--allow-short-input", "--out", str(out), "--quiet"]) == 0
    info = json.loads((out / "run.json").read_text())
    assert "held at its last value" in info["input_description"]
    assert os.path.getsize(out / "signals.csv") > 0


def test_params_dir_holds_for_the_command_only(tmp_path):
    dest = _user_experiment(tmp_path)
    assert main(["--params-dir", str(dest), "describe"]) == 0
    assert ENV_VAR not in os.environ  # the layer does not leak into what runs after the command
