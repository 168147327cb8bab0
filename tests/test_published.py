"""Published data: fetch (copy from a mirror here; the download path is the same code) and checksums."""

from __future__ import annotations

import shutil

import pytest

from bunker.cli import main
from bunker.published import fetch, published_entries


def test_fetch_from_mirror_verifies_checksums(tmp_path, data_dir):
    files = fetch(tmp_path / "pub", source_dir=data_dir)
    assert sorted(f.name for f in files) == sorted(e.file.split("/")[-1] for e in published_entries())
    assert all(f.stat().st_size > 0 for f in files)
    assert main(["fetch-data", "--dest", str(tmp_path / "pub2"), "--source-dir", str(data_dir)]) == 0


def test_corrupt_mirror_is_rejected_and_leaves_nothing(tmp_path, data_dir, capsys):
    mirror = tmp_path / "mirror"
    shutil.copytree(data_dir, mirror)
    (mirror / "Fig_18_speeds.mat").chmod(0o644)
    (mirror / "Fig_18_speeds.mat").write_bytes(b"tampered")
    dest = tmp_path / "dest"
    with pytest.raises(ValueError, match="Fig_18_speeds.mat: SHA-256 .* does not match"):
        fetch(dest, source_dir=mirror)
    assert not dest.exists()  # not even created: all files or none (tests/faults/test_faults_outputs.py)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mirror"]  # no temporary directory left
    assert main(["fetch-data", "--dest", str(tmp_path / "d2"), "--source-dir", str(mirror)]) == 2
    assert "does not match" in capsys.readouterr().err
