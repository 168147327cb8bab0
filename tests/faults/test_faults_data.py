"""Issue 11 items 6-8: published data checked on use, a named data directory must be usable, bounded runs.

6. A published file that fails its manifest checksum is an error before the solve (both models, the
   command line and the pipeline's input step); run.json lists path and SHA-256 of every input file.
7. ``--data-dir`` naming a missing directory, a file or one without the recording is an error; without
   ``--data-dir`` a missing recording is a warning on stderr and in run.json.
8. ``--stop-time 1e9``, a config ``stop_time: 1e9`` and a preprocess ``rate_hz: 1e9`` are refused before
   anything is allocated, with the limit named; the schema and the dry run refuse the same.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import jsonschema
import pytest
import yaml

from bunker.cli import main
from bunker.errors import ArgumentError, DataError
from bunker.limits import MAX_PREPROCESS_RATE_HZ, MAX_STOP_TIME_S, MAX_TIME_BASE_SAMPLES
from bunker.manifest import sha256_of
from bunker.published import published_checksums
from bunker.spec import load_setup

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


@pytest.fixture
def tampered(tmp_path, data_dir) -> Path:
    """A copy of the published files with Fig_20_speeds.mat edited in its text header (still readable)."""
    from bunker.sim.inputs import read_recorded_speeds

    d = tmp_path / "published"
    shutil.copytree(data_dir, d)
    f = d / "Fig_20_speeds.mat"
    f.chmod(0o644)
    data = bytearray(f.read_bytes())
    assert data[0x34:0x37] == b"Sat"  # "Created on: Sat Jul 20 ..." in the 116-byte MATLAB 5 header
    data[0x34:0x37] = b"Sun"
    f.write_bytes(bytes(data))
    assert read_recorded_speeds(f).t.size == 1901  # a reader alone would take it: only the checksum tells
    return d


# ---------------------------------------------------------------------- item 6: checksums on use


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_tampered_recording_is_refused_before_the_solve(tampered, model):
    from bunker.sim.run import run

    t0 = time.perf_counter()
    with pytest.raises(DataError) as exc:
        run(load_setup("fig20"), tampered, model=model)
    msg = str(exc.value)
    assert str(tampered / "Fig_20_speeds.mat") in msg and "does not match" in msg
    assert published_checksums()["Fig_20_speeds.mat"] in msg and "bunker fetch-data" in msg
    assert time.perf_counter() - t0 < 20.0  # refused up front, not after 37.5 s of simulation


def test_tampered_recording_on_the_command_line(tampered, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["simulate", "fig20", "--model", "reduced", "--data-dir", str(tampered), "--out", str(out)]
    assert main(argv) == 2
    assert "Fig_20_speeds.mat: SHA-256" in capsys.readouterr().err
    assert not out.exists()
    # the commanded profile does not read the file: no check, no error
    assert main([*argv[:-2], "--input", "commanded", "--stop-time", "0.2", "--out", str(out), "--quiet"]) == 0


def test_a_recording_of_ones_own_is_hashed_not_checked(tampered, tmp_path):
    from bunker.published import input_files

    (tampered / "Fig_20_speeds.mat").rename(tampered / "mine.mat")
    setup = load_setup("fig20", overrides=["experiment.inputs.recorded.file=mine.mat"])
    files = input_files(setup, tampered)
    assert files[0] == {
        "role": "recorded input",
        "path": str(tampered / "mine.mat"),
        "sha256": sha256_of(tampered / "mine.mat"),
        "checked": "not in the manifest",
    }


def test_run_json_lists_every_input_file_with_its_sha256(tmp_path, data_dir):
    out = tmp_path / "out"
    argv = ["simulate", "fig20", "--data-dir", str(data_dir), "--stop-time", "0.1", "--out", str(out)]
    assert main([*argv, "--quiet"]) == 0
    info = json.loads((out / "run.json").read_text())
    rec, *params = info["input_files"]
    assert rec == {
        "role": "recorded input",
        "path": str(data_dir / "Fig_20_speeds.mat"),
        "sha256": published_checksums()["Fig_20_speeds.mat"],
        "checked": "manifest",
    }
    assert [p["path"] for p in params] == info["parameter_files"]
    assert all(p["role"] == "parameters" and p["sha256"] == sha256_of(p["path"]) for p in params)
    assert info["data_dir"] == str(data_dir) and info["warnings"] == []


def test_reduced_run_json_lists_its_belt_path_file(tmp_path, data_dir):
    """The settled belt path (``belt_path: settled``, the user cache) is an input file too."""
    from bunker.steps import simulate_experiment

    info = simulate_experiment(
        "fig20", None, tmp_path / "out", model="reduced", data_dir=data_dir, stop_time=0.2
    )
    roles = [f["role"] for f in info["input_files"]]
    assert roles[0] == "recorded input" and roles[-1] == "belt path" and set(roles[1:-1]) == {"parameters"}
    assert info["input_files"][-1]["path"] == info["belt_path"]
    assert info["input_files"][-1]["sha256"] == sha256_of(info["belt_path"])


def test_pipeline_input_step_refuses_a_corrupt_copy(tmp_path, data_dir):
    """results/published: an edited copy without a good one to replace it fails the step (no fallback)."""
    from bunker import steps

    dest = tmp_path / "results" / "published"
    steps.provide_published(dest, source_dir=data_dir, download=False)
    before = (dest / "inputs.json").read_bytes()
    (dest / "Fig_15_speeds.mat").write_bytes(b"edited")
    with pytest.raises(
        DataError, match=r"Fig_15_speeds.mat: .*published/Fig_15_speeds.mat fails its checksum"
    ):
        steps.provide_published(dest, source_dir=tmp_path / "nowhere", download=False)
    assert (dest / "inputs.json").read_bytes() == before
    # with a good copy at hand the bad one is replaced
    info = steps.provide_published(dest, source_dir=data_dir, download=False)
    assert info["files"]["Fig_15_speeds.mat"]["origin"] == "copied"
    assert sha256_of(dest / "Fig_15_speeds.mat") == published_checksums()["Fig_15_speeds.mat"]


# ------------------------------------------------------------------------- item 7: the data directory


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: d / "missing", "no such directory"),
        (lambda d: (d / "file").write_text("x") and d / "file", "not a directory"),
        (lambda d: (d / "empty").mkdir() or d / "empty", "the recording of 'fig20' is missing"),
    ],
    ids=["missing", "a file", "no recording"],
)
def test_named_data_dir_must_be_usable(tmp_path, capsys, make, message):
    bad = make(tmp_path)
    out = tmp_path / "out"
    assert main(["simulate", "fig20", "--data-dir", str(bad), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"--data-dir {bad}" in err and message in err
    assert not out.exists()


def test_automatic_data_dir_falls_back_with_a_warning(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("BUNKER_DATA_DIR", str(tmp_path / "not_there"))
    out = tmp_path / "out"
    assert main(["simulate", "fig20", "--stop-time", "0.1", "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    expected = (
        "fig20: recorded input Fig_20_speeds.mat unavailable (the data directory "
        f"{tmp_path / 'not_there'} does not exist); running on the commanded profile"
    )
    assert f"warning: {expected}" in err
    info = json.loads((out / "run.json").read_text())
    assert info["input_source"] == "commanded" and info["warnings"][0].startswith(expected)


def test_runs_table_shows_the_warnings(tmp_path):
    from bunker import steps

    run_json = tmp_path / "run.json"
    run_json.write_text(
        json.dumps({"experiment": "fig20", "warnings": ["fig20: recorded input ... unavailable"]})
    )
    scores = tmp_path / "scores.csv"
    scores.write_text("experiment,variant,signal,tic,n,status\nfig20,as_published,yaw,0.1,10,ok\n")
    outs = [tmp_path / n for n in ("s.csv", "summary.csv", "runs.csv", "summary.png")]
    steps.summarise([scores], [run_json], *outs)
    assert "recorded input ... unavailable" in outs[2].read_text()


# ------------------------------------------------------------------------------------ item 8: bounds


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_huge_stop_time_is_refused_before_allocating(tmp_path, capsys, model):
    t0 = time.perf_counter()
    argv = ["simulate", "fig21", "--model", model, "--stop-time", "1e9", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"stop time 1e+09 s is above the limit of {MAX_STOP_TIME_S:g} s" in err
    assert "MemoryError" not in err and time.perf_counter() - t0 < 20.0


def test_experiment_stop_time_is_bounded_by_the_same_limit():
    from bunker.sim.run import stop_time_of
    from bunker.spec import SpecError

    with pytest.raises(SpecError, match=r"fig21.yaml.*stop_time_s = 1000000000.0 is above the maximum 3600"):
        load_setup("fig21", overrides=["experiment.stop_time_s=1e9"])
    setup = load_setup("fig21", overrides=[f"experiment.stop_time_s={MAX_STOP_TIME_S}"])
    assert stop_time_of(setup, None) == MAX_STOP_TIME_S == 3600.0
    from bunker.reduced import run_reduced
    from bunker.sim.run import prepare

    with pytest.raises(ArgumentError, match=r"stop time 3600.5 s is above the limit of 3600 s"):
        prepare(setup, None, stop_time=3600.5)  # before the model is built
    with pytest.raises(ArgumentError, match=r"stop time 3600.5 s is above the limit of 3600 s"):
        run_reduced(setup, stop_time=3600.5)


def test_preprocess_rate_is_bounded(tmp_path, capsys, vicon_csv):
    from bunker.data.preprocess import PreprocessOptions, preprocess

    with pytest.raises(ValueError, match=r"option rate_hz = 1000000000.0 not allowed; must be <= 10000 Hz"):
        PreprocessOptions(rate_hz=1e9)
    cfg = tmp_path / "pre.yaml"
    cfg.write_text("rate_hz: 1.0e9\n")
    src = vicon_csv(tmp_path / "v.csv", duration=2.0, rate=10)
    assert main(["preprocess", "--source", str(src), "--out", str(tmp_path / "m"), "--config", str(cfg)]) == 2
    assert "rate_hz" in capsys.readouterr().err and not (tmp_path / "m").exists()
    # a legal rate over a long recording: the time base's size is bounded before it is allocated
    long = vicon_csv(tmp_path / "long.csv", duration=1100.0, rate=10)
    with pytest.raises(ArgumentError, match=r"5\.5e\+06 samples, above the limit of 5e\+06"):
        preprocess([long], tmp_path / "m2", PreprocessOptions(rate_hz=MAX_PREPROCESS_RATE_HZ / 2))
    assert MAX_TIME_BASE_SAMPLES == 5_000_000


def test_schema_states_the_same_stop_time_limit():
    schema = yaml.safe_load(SCHEMA.read_text())
    sweep = schema["properties"]["sweeps"]["items"]["properties"]
    assert schema["properties"]["stop_time"]["maximum"] == MAX_STOP_TIME_S
    assert sweep["stop_time"]["maximum"] == MAX_STOP_TIME_S
    jsonschema.validate({"stop_time": MAX_STOP_TIME_S}, schema)
    with pytest.raises(jsonschema.ValidationError, match="1000000000.0 is greater than the maximum of 3600"):
        jsonschema.validate({"stop_time": 1e9}, schema)


def test_check_config_refuses_what_the_runs_would_refuse():
    """Without the schema (check_config is called on any mapping): the config's and a sweep's stop time."""
    from bunker.steps import ConfigError, check_config

    with pytest.raises(ConfigError, match=r"- stop_time 1e\+09 s is above the limit of 3600 s"):
        check_config({"experiments": ["fig21"], "variants": ["as_published"], "stop_time": 1e9})
    sweep = {
        "name": "long",
        "experiment": "fig21",
        "rows": [{"vehicle.chassis.mass_kg": 150.0}],
        "stop_time": 1e9,
    }
    sweep["outputs"] = ["final_yaw"]
    with pytest.raises(ConfigError, match=r"sweep 'long': stop_time 1e\+09 s is above the limit"):
        check_config({"experiments": ["fig21"], "variants": ["as_published"], "sweeps": [sweep]})


def test_dry_run_refuses_a_huge_stop_time(tmp_path):
    import sys

    sys.path.insert(0, str(REPO / "tests" / "workflow"))
    from wfhelpers import snakemake

    cfg = tmp_path / "long.yaml"
    cfg.write_text(yaml.safe_dump({"experiments": ["fig21"], "stop_time": 1e9}))
    res = snakemake(tmp_path, "-n", "--configfile", str(cfg))
    assert res.returncode != 0
    assert "1000000000.0 is greater than the maximum of 3600" in res.stdout + res.stderr
    assert not (tmp_path / "results").exists()
