"""Fault injection: YAML files with numbers in scientific notation, syntax errors and repeated keys.

Every YAML file the project reads goes through :mod:`bunker.yamlio` (issue 11, items 14 and 15): a
``2e-3`` is a number in parameter files, preprocess options and the workflow config alike (as in
``--set``), and a syntax error names the file, the line and the column.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from bunker.data.preprocess import load_options
from bunker.errors import ConfigError
from bunker.spec import SpecError, load_setup
from bunker.steps.config import read_config
from bunker.yamlio import YamlError, parse_yaml, read_yaml

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "workflow"))

from wfhelpers import snakemake  # noqa: E402

BROKEN = "experiments: [fig15]\nvariants: [as_published\nstop_time: 1.0\n"
"""A flow sequence left open on line 2: PyYAML notices at line 3, column 10."""


@pytest.mark.parametrize(
    ("text", "value"),
    [("2e-3", 2e-3), ("1E5", 1e5), ("-3.5e+2", -350.0), (".5e-1", 0.05), ("2.0e-3", 2e-3), ("10", 10)],
)
def test_scientific_notation_is_a_number(text, value):
    got = parse_yaml(f"x: {text}\n")["x"]
    assert got == value and type(got) is type(value)


def test_other_scalars_stay_as_in_yaml_1_1():
    doc = parse_yaml("a: yes\nb: .inf\nc: d6798e2d\nd: '2e-3'\ne: 1_000\nf: null\n")
    assert doc == {"a": True, "b": float("inf"), "c": "d6798e2d", "d": "2e-3", "e": 1000, "f": None}


def test_every_yaml_file_of_the_repository_reads_as_before():
    import yaml

    files = [p for p in REPO.glob("**/*.yaml") if "results" not in p.parts and ".git" not in p.parts]
    assert len(files) > 20
    for p in files:
        assert read_yaml(p) == yaml.safe_load(p.read_text()), p


def test_parameter_file_accepts_scientific_notation(tmp_path):
    solver = tmp_path / "solver" / "default.yaml"
    solver.parent.mkdir()
    text = (REPO / "params" / "solver" / "default.yaml").read_text()
    solver.write_text(text.replace("step_size_s: 2.0e-3", "step_size_s: 5e-4"))
    assert "step_size_s: 5e-4" in solver.read_text()
    assert load_setup("fig15", params_dir=tmp_path).solver.step_size == 5e-4


def test_preprocess_options_accept_scientific_notation(tmp_path):
    path = tmp_path / "preprocess.yaml"
    path.write_text("onset_threshold: 5e-2\ninitial_window_s: 2e-1\n")
    opt = load_options(path)
    assert opt.onset_threshold == 0.05 and opt.initial_window_s == 0.2


def test_workflow_config_accepts_scientific_notation(tmp_path):
    from snakemake.utils import validate

    path = tmp_path / "config.yaml"
    path.write_text("experiments: [fig15]\nstop_time: 2e-1\ndata:\n  download_timeout_s: 3e1\n")
    config = read_config(path)
    validate(config, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
    assert config["stop_time"] == 0.2 and config["data"]["download_timeout_s"] == 30.0


def test_workflow_config_layers_merge_like_snakemake(tmp_path):
    base, mine = tmp_path / "config.yaml", tmp_path / "mine.yaml"
    base.write_text("experiments: [fig15]\ndata: {download: true, download_timeout_s: 30}\n")
    mine.write_text("data:\n  download_timeout_s: 1e1\n")
    config = read_config(base, [mine], {"stop_time": 0.5})
    assert config == {
        "experiments": ["fig15"],
        "data": {"download": True, "download_timeout_s": 10.0},
        "stop_time": 0.5,
    }


def test_syntax_error_names_file_line_and_column(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(BROKEN)
    with pytest.raises(YamlError, match=r"bad\.yaml: not valid YAML at line 3, column 10: .*line 2") as err:
        read_yaml(path)
    assert (err.value.line, err.value.column) == (3, 10)
    assert "'stop_time: 1.0'" in str(err.value)  # the line is quoted


def test_syntax_error_in_each_reader_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(BROKEN)
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML at line 3"):
        read_config(path)
    with pytest.raises(ValueError, match=r"bad\.yaml: not valid YAML at line 3"):
        load_options(path)
    exp = tmp_path / "params" / "experiments" / "fig15.yaml"
    exp.parent.mkdir(parents=True)
    exp.write_text((REPO / "params" / "experiments" / "fig15.yaml").read_text() + "\n\tbad: tab\n")
    with pytest.raises(SpecError, match=r"fig15\.yaml: not valid YAML at line \d+, column 1: .*'\\t'"):
        load_setup("fig15", params_dir=tmp_path / "params")


def test_tab_indentation_and_binary_files_are_named(tmp_path):
    path = tmp_path / "tabs.yaml"
    path.write_text("a:\n\tb: 1\n")
    with pytest.raises(YamlError, match=r"tabs\.yaml: not valid YAML at line 2, column 1: .*'\\t'"):
        read_yaml(path)
    path.write_bytes(b"\xff\xfe\x00a: 1")
    with pytest.raises(YamlError, match=r"tabs\.yaml: not valid YAML: not UTF-8 text"):
        read_yaml(path)


def test_repeated_key_is_an_error_naming_both_lines(tmp_path):
    path = tmp_path / "twice.yaml"
    path.write_text("stop_time: 1.0\nvariants: [as_published]\nstop_time: 2.0\n")
    with pytest.raises(
        ConfigError, match=r"twice\.yaml: not valid YAML at line 3, .*'stop_time' given twice"
    ):
        read_config(path)
    # a merge key's values may be overridden: not a repeat
    assert parse_yaml("a: &x {p: 1, q: 2}\nb:\n  <<: *x\n  q: 3\n")["b"] == {"p": 1, "q": 3}


def _workdir(tmp_path: Path, **replace: str) -> Path:
    """A work directory with a one-run ``config/config.yaml`` (fig21, no sweeps, no reduced runs)."""
    cfg = tmp_path / "config" / "config.yaml"
    cfg.parent.mkdir()
    text = (
        "experiments: [fig21]\n"
        "variants: [as_published]\n"
        "stop_time: null\n"
        f"data: {{published_dir: {tmp_path / 'none'}, download: false}}\n"
        "reduced: {experiments: []}\n"
        "sweeps: []\n"
    )
    for old, new in replace.items():
        text = text.replace(old, new)
    cfg.write_text(text)
    return cfg


def test_snakemake_config_syntax_error_names_file_and_line(tmp_path):
    _workdir(tmp_path, **{"variants: [as_published]": "variants: [as_published"})
    res = snakemake(tmp_path, "-n")
    out = res.stdout + res.stderr
    assert res.returncode != 0
    assert "config/config.yaml: not valid YAML at line 3, column 10" in out, out
    assert "not valid JSON or YAML" not in out


def test_snakemake_config_accepts_scientific_notation(tmp_path):
    _workdir(tmp_path, **{"stop_time: null": "stop_time: 2e-1"})
    mine = tmp_path / "mine.yaml"
    mine.write_text("data:\n  download_timeout_s: 3e1\n")
    res = snakemake(tmp_path, "-n", "--configfile", str(mine))
    assert res.returncode == 0, res.stdout + res.stderr
    assert "simulate" in res.stdout
