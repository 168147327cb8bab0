"""Project-wide fixtures: the published-data directory (CI points it at ../shared/raw_data/published)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# Select Exudyn's fast module for the whole test session (as the CLI does), before anything imports it.
sys.exudynFast = True


def _data_dir() -> Path | None:
    env = os.environ.get("BUNKER_DATA_DIR")
    candidates = [Path(env)] if env else []
    candidates += [REPO / "raw_data" / "published", REPO.parent / "shared" / "raw_data" / "published"]
    for c in candidates:
        if (c / "Fig_15_speeds.mat").is_file():
            return c
    return None


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """Directory with the authors' published files; tests needing it are skipped when absent."""
    d = _data_dir()
    if d is None:
        pytest.skip("published data not found (set BUNKER_DATA_DIR)")
    return d
