"""bunker.atomic: one file or a whole output set appears complete or not at all, with ordinary permissions."""

from __future__ import annotations

import os
import stat

import pytest

from bunker.atomic import atomic_dir, atomic_path, atomic_write_bytes, atomic_write_text, file_mode


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_file_written_with_the_umask_and_no_temp_left(tmp_path, umask_022):
    out = atomic_write_text(tmp_path / "sub" / "a.csv", "x,y\n1,2\n")
    assert out.read_text() == "x,y\n1,2\n" and _mode(out) == 0o644 == file_mode()
    atomic_write_bytes(out, b"\x00\x01")
    assert out.read_bytes() == b"\x00\x01"
    assert [p.name for p in out.parent.iterdir()] == ["a.csv"]
    os.umask(0o077)
    assert _mode(atomic_write_text(tmp_path / "private.txt", "x")) == 0o600


def test_atomic_path_keeps_the_suffix_and_the_old_file_on_failure(tmp_path):
    target = tmp_path / "belt.npz"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="writer failed"), atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".npz" and tmp.name.startswith(".belt.npz.")
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["belt.npz"]


def test_output_set_moves_in_complete_and_keeps_other_files(tmp_path, umask_022):
    run = tmp_path / "results" / "fig15"
    with atomic_dir(run) as tmp:
        assert tmp.parent == run.parent and not run.exists()  # nothing visible while writing
        (tmp / "signals.csv").write_text("new signals")
        (tmp / "run.json").write_text("{}")
    assert sorted(p.name for p in run.iterdir()) == ["run.json", "signals.csv"]
    assert _mode(run / "signals.csv") == 0o644 and _mode(run) == 0o755
    (run / "scores.csv").write_text("scores of the old run")
    with atomic_dir(run) as tmp:
        (tmp / "signals.csv").write_text("newer signals")
    assert (run / "signals.csv").read_text() == "newer signals"
    assert (run / "scores.csv").read_text() == "scores of the old run"  # not part of the set: kept
    assert sorted(p.name for p in run.parent.iterdir()) == ["fig15"]  # no temporary directory left


def test_output_set_failure_midway_leaves_the_old_files(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "signals.csv").write_text("old signals")
    (run / "run.json").write_text("old info")
    with pytest.raises(ValueError, match="solver diverged"), atomic_dir(run) as tmp:
        (tmp / "signals.csv").write_text("new signals")  # the first file of the set is complete
        raise ValueError("solver diverged")  # ... and the run fails before the second
    assert (run / "signals.csv").read_text() == "old signals"
    assert (run / "run.json").read_text() == "old info"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_output_set_is_flat(tmp_path):
    with pytest.raises(IsADirectoryError, match="an output set is flat"), atomic_dir(tmp_path / "o") as tmp:
        (tmp / "nested").mkdir()
    assert not (tmp_path / "o").exists() and list(tmp_path.iterdir()) == []
