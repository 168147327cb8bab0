"""Parameter paths where users give them (issue 13 items 0 and 2): ``--set`` / ``--set-file`` of the CLI,
``run.json`` provenance, sweep rows and the workflow config's ``overrides`` / ``override_files``."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pandas as pd
import pytest

from bunker import steps
from bunker.cli import main
from bunker.cli.rigs import _split
from bunker.errors import ConfigError
from bunker.spec import load_setup, parameter_value
from bunker.steps.config import config_overrides
from bunker.yamlio import read_yaml

SCHEMA = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"


def _config(**kw) -> dict:
    cfg = {
        "experiments": ["fig18"],
        "variants": ["as_published"],
        "reference_variant": None,
        "overrides": [],
        "measured": {},
        "metrics": {"signals": None, "dt": 0.02},
        "sweeps": [],
    }
    cfg.update(kw)
    return cfg


def _fitted(
    tmp_path: Path, text: str = "terrain:\n  soils:\n    sandy_loam: {phi_deg: 22.0, n: 0.8}\n"
) -> Path:
    f = tmp_path / "fitted.yaml"
    f.write_text(text)
    return f


def _paths_out(capsys) -> dict[str, str]:
    rows = [line.split("\t") for line in capsys.readouterr().out.splitlines()]
    return {r[0]: r[1] for r in rows}


def test_describe_lists_the_paths_with_set_file_then_set_applied(tmp_path, capsys):
    f = _fitted(tmp_path)
    args = ["describe", "--experiment", "fig18", "--list-paths", "--set-file", str(f)]
    assert main([*args, "--set", "terrain.soils.sandy_loam.phi_deg=25"]) == 0
    values = _paths_out(capsys)
    assert values["terrain.soils.sandy_loam.phi_deg"] == "25"  # --set wins over the file
    assert values["terrain.soils.sandy_loam.n"] == "0.8"  # the file's value
    assert values["terrain.soils.lete_sand.n"] == "0.79"
    assert main(["describe", "--experiment", "fig18", "--list-paths"]) == 0
    assert _paths_out(capsys)["terrain.soils.sandy_loam.phi_deg"] == "20.0"


def test_describe_names_a_bad_override_file(tmp_path, capsys):
    f = _fitted(tmp_path, "terrain.soils.sandy_loam.phi_dg: 25\n")
    assert main(["describe", "--list-paths", "--experiment", "fig18", "--set-file", str(f)]) == 2
    err = capsys.readouterr().err
    assert "soils.yaml (override): unknown parameter" in err and "close matches: phi_deg" in err


def test_simulate_reduced_sees_the_soil_and_records_the_override_file(tmp_path, capsys):
    """The reduced model on sandy loam (fig18, at rest for its first seconds): another soil exponent n
    from an override file changes its sinkage; run.json records the applied strings, the file, its SHA-256
    and values."""
    f = _fitted(tmp_path)
    base = [
        "simulate",
        "fig18",
        "--model",
        "reduced",
        "--stop-time",
        "0.4",
        "--input",
        "commanded",
        "--quiet",
    ]
    assert main([*base, "--out", str(tmp_path / "default")]) == 0
    assert (
        main(
            [
                *base,
                "--set-file",
                str(f),
                "--set",
                "terrain.soils.sandy_loam.phi_deg=25",
                "--out",
                str(tmp_path / "soft"),
            ]
        )
        == 0
    )
    info = json.loads((tmp_path / "soft" / "run.json").read_text())
    assert info["overrides"] == [
        "terrain.soils.sandy_loam.phi_deg=22.0",
        "terrain.soils.sandy_loam.n=0.8",
        "terrain.soils.sandy_loam.phi_deg=25",
    ]
    (rec,) = info["override_files"]
    assert rec["path"] == str(f) and rec["sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
    assert rec["values"] == {"terrain.soils.sandy_loam.phi_deg": 22.0, "terrain.soils.sandy_loam.n": 0.8}
    z0 = pd.read_csv(tmp_path / "default" / "signals.csv")["z"].iloc[-1]
    z1 = pd.read_csv(tmp_path / "soft" / "signals.csv")["z"].iloc[-1]
    # n 0.9 -> 0.8: p = (kc/b + kphi) z^n is larger for a sinkage z < 1 m: it sinks less (3.5 mm at rest)
    assert z1 > z0 + 1e-3
    assert json.loads((tmp_path / "default" / "run.json").read_text())["override_files"] == []


def test_rig_set_file_splits_rig_and_setup_paths_before_set(tmp_path):
    f = _fitted(tmp_path, "rig.settle_s: 0.8\nterrain.soils.sandy_loam.phi_deg: 22\n")
    setup, rig = _split(["terrain.soils.sandy_loam.phi_deg=25", "rig.window_s=0.5"], [str(f)])
    assert setup == ["terrain.soils.sandy_loam.phi_deg=22", "terrain.soils.sandy_loam.phi_deg=25"]
    assert rig == ["settle_s=0.8", "window_s=0.5"]


# ------------------------------------------------------------------------------------------ workflow config


def test_sweep_rows_take_soil_paths():
    sweep = {
        "name": "friction_angle",
        "experiment": "fig18",
        "variant": "as_published",
        "rows": [{"terrain.soils.sandy_loam.phi_deg": 15}, {"terrain.soils.sandy_loam.phi_deg": 25}],
        "outputs": ["final_yaw"],
    }
    checked = steps.check_config(_config(sweeps=[sweep]))
    assert checked[-2:] == ["sweep friction_angle run run000", "sweep friction_angle run run001"]
    table = steps.sweep_table(sweep)
    over = steps.sweep_overrides(table, "run001")
    assert over == ["terrain.soils.sandy_loam.phi_deg=25"]
    assert parameter_value(load_setup("fig18", overrides=over), "terrain.soils.sandy_loam.phi_deg") == 25
    sweep["rows"] = [{"terrain.soils.sandy_lome.phi_deg": 15}]
    with pytest.raises(ConfigError, match=r"sweep 'friction_angle', run run000: .*close matches: sandy_loam"):
        steps.check_config(_config(sweeps=[sweep]))


def test_config_override_files_apply_before_overrides(tmp_path):
    f = _fitted(tmp_path)
    cfg = _config(override_files=[str(f)], overrides=["terrain.soils.sandy_loam.n=0.85"])
    assert config_overrides(cfg) == [f"@{f}", "terrain.soils.sandy_loam.n=0.85"]
    assert steps.check_config(cfg) == ["fig18 x as_published"]
    s = load_setup("fig18", overrides=config_overrides(cfg))
    assert parameter_value(s, "terrain.soils.sandy_loam.n") == 0.85  # the string wins
    assert parameter_value(s, "terrain.soils.sandy_loam.phi_deg") == 22.0  # the file's
    assert config_overrides(_config()) == []


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (None, r"override_files: override file .*missing\.yaml: not found"),
        ("terrain.soils.sandy_loam.phi_deg: 95\n", r"sandy_loam\.phi_deg = 95\.0 is above the maximum"),
        ("[1, 2]\n", r"override_files: override file .*expected a mapping"),
    ],
)
def test_config_override_file_problems_are_named(tmp_path, text, message):
    f = tmp_path / "missing.yaml" if text is None else _fitted(tmp_path, text)
    with pytest.raises(ConfigError, match=message):
        steps.check_config(_config(override_files=[str(f)]))


def test_schema_takes_override_files_with_a_default():
    schema = read_yaml(SCHEMA)
    prop = schema["properties"]["override_files"]
    assert prop["default"] == [] and prop["description"]
    jsonschema.validate(_config(override_files=["results/calibration/fitted.yaml"]), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(_config(override_files="fitted.yaml"), schema)


def test_workflow_dry_run_takes_override_files_and_soil_sweeps(tmp_path):
    """Snakemake parses a config with override_files and a soil sweep; the file is an input of every
    run (editing it reruns them)."""
    repo = Path(__file__).resolve().parents[2]
    shutil.copytree(repo / "config", tmp_path / "config")
    (tmp_path / "fitted.yaml").write_text("terrain.soils.sandy_loam.phi_deg: 22\n")
    sweep = {
        "name": "phi",
        "experiment": "fig18",
        "variant": "as_published",
        "stop_time": 1.0,
        "rows": [{"terrain.soils.sandy_loam.phi_deg": 15}, {"terrain.soils.sandy_loam.phi_deg": 25}],
        "outputs": ["final_yaw"],
    }
    cfg = _config(
        reduced={"experiments": []},
        calibration={"experiments": [], "held_out": []},
        override_files=["fitted.yaml"],
        sweeps=[sweep],
    )
    (tmp_path / "cfg.yaml").write_text(json.dumps(cfg))
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(repo / "Snakefile"), "--directory"]
    res = subprocess.run(
        [*cmd, str(tmp_path), "-n", "--configfile", str(tmp_path / "cfg.yaml")],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=repo,
    )
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    blocks = out.split("\nrule ")
    runs = [b for b in blocks if b.startswith(("simulate:", "sweep_run:"))]
    assert len(runs) == 3  # fig18 and the two sweep runs
    for b in runs:
        assert "fitted.yaml" in b.split("output:")[0]
    assert not (tmp_path / "results").exists()
