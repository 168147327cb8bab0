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


def write_vicon(path: Path, duration: float, rate: int) -> Path:
    """A one-object Vicon Tracker export (mm, deg), ``duration`` s at ``rate`` Hz: a turn at 0.2 m/s."""
    t = np.arange(int(duration * rate)) / rate
    yaw = 0.2 * t
    x, y = np.cumsum(0.2 * np.cos(yaw)) / rate, np.cumsum(0.2 * np.sin(yaw)) / rate
    lines = ["Objects", str(rate), ",,Global Angle Bunker:Bunker,,,,,", "Frame,Sub Frame,RX,RY,RZ,TX,TY,TZ"]
    lines.append(",,deg,deg,deg,mm,mm,mm")
    lines += [
        f"{k + 1},0,0,0,{np.degrees(yaw[k]):.6f},{1000 * x[k]:.6f},{1000 * y[k]:.6f},250"
        for k in range(t.size)
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def vicon_csv():
    """:func:`write_vicon`, the writer of a small Vicon export (for the preprocessing command)."""
    return write_vicon
