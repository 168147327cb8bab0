"""bunker.version: the package version (one home) and the git commit / dirty flag of a checkout."""

from __future__ import annotations

import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

import bunker
from bunker.version import git_state, provenance, version_string

REPO = Path(__file__).resolve().parents[1]
HAS_GIT = shutil.which("git") is not None


def _git(cwd: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(cwd), *args], capture_output=True, text=True, check=True).stdout


def test_the_version_has_one_home():
    meta = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    assert meta["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "bunker.__version__"}
    assert provenance()["version"] == bunker.__version__
    assert version_string().startswith(f"bunker {bunker.__version__}")


def test_outside_a_checkout_there_is_no_commit_and_no_error(tmp_path):
    assert git_state(tmp_path) == (None, None)
    (tmp_path / ".git").mkdir()  # not a repository git can read
    assert git_state(tmp_path) == (None, None)


@pytest.mark.skipif(not HAS_GIT, reason="git is not installed")
def test_commit_and_dirty_flag_of_a_checkout(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "a.txt").write_text("one\n")
    _git(repo, "add", "a.txt")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "first")
    head = _git(repo, "rev-parse", "HEAD").strip()
    assert git_state(repo) == (head, False)
    (repo / "new.txt").write_text("untracked files do not count\n")
    assert git_state(repo) == (head, False)
    (repo / "a.txt").write_text("two\n")
    assert git_state(repo) == (head, True)


@pytest.mark.skipif(not HAS_GIT or not (REPO / ".git").exists(), reason="not run from a git checkout")
def test_provenance_of_this_checkout():
    p = provenance()
    assert p["commit"] == _git(REPO, "rev-parse", "HEAD").strip()
    assert isinstance(p["dirty"], bool)
    assert version_string() == (
        f"bunker {bunker.__version__} (git {p['commit'][:12]}{', dirty' if p['dirty'] else ''})"
    )


def test_run_json_versions_record_the_commit():
    from bunker.sim.run import _versions

    v = _versions()
    p = provenance()
    assert (v["bunker"], v["bunker_commit"], v["bunker_dirty"]) == (p["version"], p["commit"], p["dirty"])
    assert v["python"].count(".") == 2
