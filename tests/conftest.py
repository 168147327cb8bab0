"""Project-wide fixtures: the published-data directory (found by published_data.published_dir)."""

from __future__ import annotations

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
