"""Fixtures of the visualisation tests (helpers live in vizfixtures.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from vizfixtures import TETRA_MM, write_binary_stl


@pytest.fixture
def tiny_stl(tmp_path: Path) -> Path:
    return write_binary_stl(tmp_path / "tetra.stl", TETRA_MM)
