"""Issue 11 item 19: every test finds the published files where the README puts them."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import published_data
import pytest

TESTS = Path(__file__).resolve().parents[1]


def _fake_published(d: Path, *names: str) -> Path:
    d.mkdir(parents=True)
    for n in names or ("Fig_15_speeds.mat", "chassis.stl", "SHA256SUMS"):
        (d / n).write_bytes(b"x")
    return d


@pytest.fixture
def fake_repo(tmp_path):
    """``tmp/shared/raw_data/published`` beside a fake repository ``tmp/repo``."""
    repo = tmp_path / "repo"
    repo.mkdir()
    return repo


def test_readme_place_is_found_without_the_environment(fake_repo):
    readme = _fake_published(fake_repo / "raw_data" / "published")
    assert published_data.published_dir(repo=fake_repo, env="") == readme


def test_order_environment_repo_shared(fake_repo, tmp_path):
    env = _fake_published(tmp_path / "env")
    readme = _fake_published(fake_repo / "raw_data" / "published")
    shared = _fake_published(tmp_path / "shared" / "raw_data" / "published")
    assert published_data.candidate_dirs(repo=fake_repo, env=str(env)) == [env, readme, shared]
    assert published_data.published_dir(repo=fake_repo, env=str(env)) == env
    assert published_data.published_dir(repo=fake_repo, env=str(tmp_path / "empty")) == readme
    assert published_data.published_dir(repo=fake_repo, env="") == readme
    (readme / "Fig_15_speeds.mat").unlink()
    assert published_data.published_dir(repo=fake_repo, env="") == shared
    assert published_data.published_dir("chassis.stl", repo=fake_repo, env="") == readme


def test_nothing_found(fake_repo):
    assert published_data.published_dir(repo=fake_repo, env="") is None
    assert str(fake_repo / "raw_data" / "published") in published_data.describe(repo=fake_repo, env="")


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"_faults_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_test_helper_looks_in_the_readme_place(fake_repo, monkeypatch):
    """The workflow, viz and pipeline tests and the data_dir fixture all use published_data."""
    readme = _fake_published(fake_repo / "raw_data" / "published")
    monkeypatch.delenv("BUNKER_DATA_DIR", raising=False)
    monkeypatch.setattr(published_data, "REPO", fake_repo)
    assert published_data.published_dir() == readme
    assert _load(TESTS / "workflow" / "wfhelpers.py").published_dir() == readme
    assert _load(TESTS / "viz" / "vizfixtures.py").real_chassis_stl() == readme / "chassis.stl"
    conftest = _load(TESTS / "conftest.py")
    assert conftest.data_dir.__wrapped__() == readme
