"""The speed figures have one home with their conditions (issue 11, item 22): benchmarks/figures.json.

The README's Performance table and the one in benchmarks/README.md are generated from it, every
measurement says when, at which commit, with which command, on how many cores and under which load it
was taken, and ``figures.py measure`` records a new one with those conditions.
"""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_figures", REPO / "benchmarks" / "figures.py")
figures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(figures)


def test_every_measurement_states_its_conditions():
    doc = figures.load()
    assert set(doc["figures"]) == set(figures.EXTRACT)
    for name, fig in doc["figures"].items():
        assert fig["measurements"], name
        assert (REPO / "benchmarks" / fig["script"]).is_file(), name
        for m in fig["measurements"]:
            assert m["cores"] == 2 and m["load"] and m["command"] and m["date"], (name, m)


def test_the_tables_are_generated_from_the_one_place():
    assert figures.render(figures.load(), check=True) == [], "run: python benchmarks/figures.py render"
    readme = (REPO / "README.md").read_text()
    assert "RTF 4.18, 302 MB (fig15 0-39 s)" in readme and "70-127x" in readme


def _outside_block(text: str) -> str:
    return text[: text.index(figures.BEGIN)] + text[text.index(figures.END) :]


def test_readme_quotes_no_speed_figure_outside_the_table():
    readme = _outside_block((REPO / "README.md").read_text())
    performance = readme[readme.index("## Performance") : readme.index("## Test rigs")]
    reduced = readme[readme.index("## Reduced mode") : readme.index("## Plant")]
    speed = re.compile(r"RTF \d|\d+(?:-\d+)?x (?:faster|real time)|\d+(?:-\d+)? min\b|\d+ ms of wall")
    for section in (performance, reduced):
        assert not speed.findall(section), speed.findall(section)


def test_a_missing_condition_is_an_error(tmp_path):
    doc = json.loads(figures.FIGURES.read_text())
    del doc["figures"]["full_rtf"]["measurements"][0]["load"]
    bad = tmp_path / "figures.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"figures\.full_rtf\.measurements\[0\] lacks load"):
        figures.load(bad)


def test_measure_records_the_value_with_date_commit_command_cores_and_load(tmp_path):
    fake = tmp_path / "fake_bench.py"
    fake.write_text(
        "import json, sys\n"
        "out = sys.argv[sys.argv.index('--json') + 1]\n"
        "runs = (('fig15', 201.0), ('fig20', 150.4))\n"
        "rows = [{'experiment': e, 'times_faster_than_real_time': x} for e, x in runs]\n"
        "json.dump(rows, open(out, 'w'))\n"
    )
    doc = json.loads(figures.FIGURES.read_text())
    doc["figures"]["reduced_speed"]["script"] = str(fake)
    path = tmp_path / "figures.json"
    path.write_text(json.dumps(doc))
    m = figures.measure("reduced_speed", ["--experiment", "fig15"], path=path)
    assert m["value"] == "150-201x real time (fig15 201, fig20 150)"
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", m["date"])
    assert re.fullmatch(r"[0-9a-f]{7,}(\+dirty)?", m["commit"])
    assert m["command"] == f"python {fake} --experiment fig15"
    assert m["cores"] >= 1 and re.match(r"load average \(1 min\) \d+\.\d mean, \d+\.\d peak", m["load"])
    recorded = figures.load(path)["figures"]["reduced_speed"]["measurements"]
    assert recorded[0] == m and len(recorded) == len(doc["figures"]["reduced_speed"]["measurements"]) + 1
    assert figures.render(figures.load(), check=True) == []  # the repository's tables untouched


def test_render_rewrites_only_the_block_and_check_finds_a_stale_one(tmp_path):
    view = tmp_path / "README.md"
    view.write_text(f"text\n{figures.BEGIN}\nold\n{figures.END}\nmore\n")
    assert figures.render(figures.load(), views=(view,), check=True) == [view]
    figures.render(figures.load(), views=(view,))
    text = view.read_text()
    assert text.startswith("text\n") and text.endswith("\nmore\n") and "| figure | value |" in text
    assert figures.main(["render", "--check"]) == 0
