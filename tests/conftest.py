"""Project-wide fixtures: the published-data directory (found by published_data.published_dir)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from published_data import describe, published_dir

REPO = Path(__file__).resolve().parents[1]

# Select Exudyn's fast module for the whole test session (as the CLI does), before anything imports it.
sys.exudynFast = True


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """Directory with the authors' published files; tests needing it are skipped when absent."""
    d = published_dir()
    if d is None:
        pytest.skip(f"published data not found in {describe()} (set BUNKER_DATA_DIR)")
    return d


@pytest.fixture(scope="session", autouse=True)
def session_cache(tmp_path_factory):
    """One cache of settled starts and belt paths for the whole session (``$BUNKER_CACHE_DIR``,
    bunker.sim.settle): each is computed once, by the first test that needs it, and none is read from
    an earlier session. A ``BUNKER_CACHE_DIR`` set by the caller is kept (subprocesses inherit either)."""
    if os.environ.get("BUNKER_CACHE_DIR"):
        yield Path(os.environ["BUNKER_CACHE_DIR"])
        return
    mp = pytest.MonkeyPatch()
    d = tmp_path_factory.mktemp("bunker_cache")
    mp.setenv("BUNKER_CACHE_DIR", str(d))
    yield d
    mp.undo()
