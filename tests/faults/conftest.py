"""Fault injection: bad files built from the synthetic recordings of ``tests/data/synth_recordings.py``.

Each test writes a good recording in the real format, breaks it the way real files break (a clock
jumping back, occlusions exported as zeros, a wrong unit, ...) and checks that the reader says so.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

# the writers of the synthetic recordings live in tests/data (imported there by its conftest)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "data"))

from synth_recordings import Truth, make_truth  # noqa: E402


@pytest.fixture(scope="session")
def truth() -> Truth:
    return make_truth()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(11)
