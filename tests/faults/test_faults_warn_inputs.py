"""Fault injection: the workflow without the published recordings says so (issue 11, item 20).

Without the recorded sprocket speeds every experiment runs on its commanded (V, omega) profile; the
dry run, the run and the report's header name the experiments and why, instead of saying nothing.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from jinja2 import Environment

from bunker.steps.config import InputPlan, input_notice, input_plans, read_config

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "workflow"))

from wfhelpers import snakemake  # noqa: E402

RECORDED = ("fig15", "fig16", "fig18", "fig20")


def _config(tmp_path: Path, **data) -> dict:
    config = read_config(REPO / "config" / "config.yaml")
    config["data"] = {**config["data"], "published_dir": str(tmp_path / "empty"), **data}
    (tmp_path / "empty").mkdir(exist_ok=True)
    return config


def test_no_data_and_no_download_means_commanded_for_every_experiment(tmp_path):
    plans = input_plans(_config(tmp_path, download=False), published=tmp_path / "results" / "published")
    assert [p.experiment for p in plans] == [*RECORDED, "fig21"]
    assert {p.input for p in plans} == {"commanded"}
    lines = input_notice(plans)
    assert lines[0].startswith(f"WARNING: {', '.join(RECORDED)} run on their commanded (V, omega) profiles")
    assert "BUNKER_DATA_DIR" in lines[0]
    assert (
        f"  fig15: commanded: Fig_15_speeds.mat not in {tmp_path / 'empty'} and data.download is false"
        in lines
    )
    assert "  fig21: commanded: no recording of it was published" in lines


def test_no_data_with_download_warns_that_a_failed_download_means_commanded(tmp_path):
    lines = input_notice(input_plans(_config(tmp_path, download=True), published=tmp_path / "none"))
    assert lines[0].startswith(
        "WARNING: fig15, fig16, fig18, fig20 run on their commanded profiles if the download"
    )
    assert any("fig20: download: Fig_20_speeds.mat not in" in line for line in lines)


def test_inputs_json_of_an_earlier_job_is_what_the_runs_read(tmp_path):
    published = tmp_path / "results" / "published"
    published.mkdir(parents=True)
    files = {f"Fig_{e[3:]}_speeds.mat": {"available": e != "fig18"} for e in RECORDED}
    for name, f in files.items():
        if f["available"]:
            (published / name).write_bytes(b"MATLAB 5.0")
    notes = ["Fig_18_speeds.mat unavailable: /x not found; download failed: timed out"]
    (published / "inputs.json").write_text(json.dumps({"files": files, "notes": notes}))
    plans = {p.experiment: p for p in input_plans(_config(tmp_path), published=published)}
    assert plans["fig15"].input == "recorded"
    assert plans["fig18"].input == "commanded"
    assert "download failed: timed out" in plans["fig18"].reason and "inputs.json" in plans["fig18"].reason
    assert input_notice(plans.values())[0].startswith("WARNING: fig18 run on their commanded")
    (published / "inputs.json").write_text("{damaged")  # the files still say what the runs read
    plans = {p.experiment: p for p in input_plans(_config(tmp_path, download=False), published=published)}
    assert plans["fig15"].input == "recorded" and plans["fig18"].input == "commanded"


def test_input_recorded_without_data_says_the_runs_fail(tmp_path):
    config = {**_config(tmp_path, download=False), "input": "recorded"}
    plans = input_plans(config, published=tmp_path / "none")
    assert {p.input for p in plans if p.published} == {"missing"}
    assert "stop with an error" in input_notice(plans)[0]


def test_input_commanded_by_choice_gives_no_data_advice(tmp_path):
    plans = input_plans({**_config(tmp_path), "input": "commanded"}, published=tmp_path / "none")
    lines = input_notice(plans)
    assert "config input: commanded" in lines[1] and "BUNKER_DATA_DIR" not in lines[0]


def test_all_recordings_available_gives_no_warning(data_dir, tmp_path):
    plans = input_plans(_config(tmp_path, published_dir=str(data_dir)), published=tmp_path / "none")
    assert [p.input for p in plans] == ["recorded"] * 4 + ["commanded"]
    assert input_notice(plans) == []


def _workdir(tmp_path: Path) -> None:
    cfg = tmp_path / "config" / "config.yaml"
    cfg.parent.mkdir()
    (tmp_path / "empty").mkdir()
    cfg.write_text(
        "experiments: [fig15, fig21]\nstop_time: 0.1\n"
        f"data: {{published_dir: {tmp_path / 'empty'}, download: false}}\n"
        "reduced: {experiments: []}\nsweeps: []\noutputs: {rrd: false, figures: false}\n"
    )


def test_dry_run_without_data_warns_on_the_terminal(tmp_path):
    _workdir(tmp_path)
    res = snakemake(tmp_path, "-n")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "WARNING: fig15 run on their commanded (V, omega) profiles" in res.stderr
    assert f"fig15: commanded: Fig_15_speeds.mat not in {tmp_path / 'empty'}" in res.stderr


def test_published_inputs_job_warns_on_the_terminal(tmp_path):
    _workdir(tmp_path)
    res = snakemake(tmp_path, "--cores", "1", "results/published/inputs.json")
    assert res.returncode == 0, res.stdout + res.stderr
    assert (tmp_path / "results" / "published" / "inputs.json").is_file()
    # at parse time, by the job (now from its inputs.json) and at the end of the run
    assert res.stderr.count("WARNING: fig15 run on their commanded") == 3, res.stderr
    assert "(says results/published/inputs.json; delete it to look again)" in res.stderr
    assert res.stderr.rindex("WARNING: fig15") > res.stderr.index("1 of 1 steps (100%) done"), res.stderr


@pytest.mark.parametrize("notice", [True, False])
def test_report_header_carries_the_warning(tmp_path, notice):
    from docutils.core import publish_parts

    config = _config(tmp_path, download=False)
    plans = (
        input_plans(config, published=tmp_path / "none") if notice else [InputPlan("fig15", "recorded", "")]
    )
    config["report"] = {"title": "bunker", "input_notice": input_notice(plans)}

    class Snakemake:  # what Snakemake's report gives the workflow description
        pass

    Snakemake.config = config
    env = Environment(trim_blocks=True, lstrip_blocks=True)  # as snakemake.report
    text = env.from_string((REPO / "workflow" / "report" / "workflow.rst").read_text()).render(
        snakemake=Snakemake
    )
    html = publish_parts(text, writer="html")["html_body"]
    assert ('<div class="admonition warning">' in html) is notice
    if notice:
        head = html[: html.index("The workflow simulates")]
        assert "fig15, fig16, fig18, fig20 run on their commanded (V, omega) profiles" in head
        assert "<li>fig21: commanded: no recording of it was published</li>" in head
