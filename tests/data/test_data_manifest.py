"""raw_data/manifest.yaml and its loader."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from published_data import published_dir

from bunker.data.manifest import load_measurement_manifest, sha256_of, verify_manifest_entry
from bunker.data.preprocess import options_from_dict

REPO = Path(__file__).resolve().parents[2]
MANIFEST = REPO / "raw_data" / "manifest.yaml"


def test_repo_manifest_lists_the_published_files():
    entries = load_measurement_manifest(MANIFEST)
    names = {Path(e.file).name: e for e in entries}
    assert set(names) == {
        "Fig_15_speeds.mat",
        "Fig_16_speeds.mat",
        "Fig_18_speeds.mat",
        "Fig_20_speeds.mat",
        "chassis.stl",
    }
    assert names["chassis.stl"].rate_hz is None and names["Fig_15_speeds.mat"].rate_hz == 50.0
    assert all(e.source.startswith("https://raw.githubusercontent.com/ROSETEA-lab/") for e in entries)
    assert all(e.source.endswith(Path(e.file).name) for e in entries)
    sums_dir = published_dir("SHA256SUMS")
    if sums_dir is not None:  # the checksums are those published beside the data
        text = (sums_dir / "SHA256SUMS").read_text()
        sums = dict(reversed(line.split()) for line in text.splitlines() if line.strip())
        assert {n: e.sha256 for n, e in names.items()} == sums


def _write(tmp_path, text):
    p = tmp_path / "manifest.yaml"
    p.write_text(text)
    return p


GOOD = (
    "version: 1\nfiles:\n  - file: a.csv\n    sha256: %s\n    source: lab\n    rate_hz: 100\n"
    "    clock: vicon_frames\n    frame: W\n"
)
SHA = "ab" * 32


def test_verify_entry(tmp_path):
    data = tmp_path / "a.csv"
    data.write_text("Frame\n")
    (entry,) = load_measurement_manifest(_write(tmp_path, GOOD % sha256_of(data)))
    assert entry.clock == "vicon_frames" and entry.kind is None
    assert verify_manifest_entry(entry, tmp_path) == "ok"
    data.write_text("changed\n")
    assert verify_manifest_entry(entry, tmp_path) == "mismatch"
    data.unlink()
    assert verify_manifest_entry(entry, tmp_path) == "missing"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (GOOD % SHA + "    colour: red\n", r"unknown key\(s\) \['colour'\]"),
        (GOOD % "abc", "sha256 'abc' is not 64 hex digits"),
        ("files:\n  - {file: a.csv, sha256: " + SHA + "}\n", r"missing key\(s\) \['source'"),
        (GOOD.replace("rate_hz: 100", "rate_hz: -5") % SHA, "rate_hz -5 must be a positive number"),
        ("files: {}\n", "'files' must be a list"),
        ("whatever: 1\n", "expected a mapping with a 'files' list"),
        (GOOD.replace("version: 1", "version: 2") % SHA, "version 2 not supported"),
    ],
)
def test_bad_manifests(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        load_measurement_manifest(_write(tmp_path, text))


def test_missing_manifest(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_measurement_manifest(tmp_path / "none.yaml")


def test_readme_example_config_is_valid():
    text = (REPO / "raw_data" / "README.md").read_text()
    block = re.search(r"```yaml\n(.*?)```", text, re.S)
    assert block is not None
    opt = options_from_dict(yaml.safe_load(block.group(1)), where="raw_data/README.md")
    assert opt.gear_ratio == 30.0 and opt.initial_pose == (0.0, 0.0, 0.0)
