"""TIC (paper eq. 6), RMSE and bias against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bunker.metrics import bias, rmse, tic


def test_tic_hand_computed():
    y, ym = [1.0, 2.0, 3.0], [1.0, 2.0, 4.0]
    # sqrt(0 + 0 + 1) / (sqrt(1 + 4 + 9) + sqrt(1 + 4 + 16))
    assert tic(y, ym) == pytest.approx(1.0 / (math.sqrt(14.0) + math.sqrt(21.0)))
    assert tic([3.0, -4.0], [0.0, 0.0]) == pytest.approx(1.0)  # worst case: one series zero
    assert tic([1.0, 2.0], [-1.0, -2.0]) == pytest.approx(1.0)  # opposite sign
    assert tic([0.5, 0.7, 0.9], [0.5, 0.7, 0.9]) == 0.0


def test_tic_properties():
    rng = np.random.default_rng(11)
    y = rng.normal(size=200)
    ym = y + rng.normal(scale=0.1, size=200)
    assert tic(y, ym) == pytest.approx(tic(ym, y))  # symmetric
    assert tic(3.0 * y, 3.0 * ym) == pytest.approx(tic(y, ym))  # scale invariant
    assert tic(-y, -ym) == pytest.approx(tic(y, ym))  # sign convention does not matter (Fig 21 pitch)
    assert 0.0 < tic(y, ym) < 0.3


def test_nan_pairs_are_ignored():
    y = np.array([1.0, np.nan, 3.0, 4.0, 5.0])
    ym = np.array([1.1, 2.0, np.nan, 4.2, 4.9])
    keep = [0, 3, 4]
    assert tic(y, ym) == pytest.approx(tic(y[keep], ym[keep]))
    assert rmse(y, ym) == pytest.approx(math.sqrt((0.01 + 0.04 + 0.01) / 3))
    assert bias(y, ym) == pytest.approx((-0.1 - 0.2 + 0.1) / 3)


def test_rmse_and_bias_hand_computed():
    assert rmse([1.0, 2.0, 3.0], [2.0, 2.0, 5.0]) == pytest.approx(math.sqrt(5.0 / 3.0))
    assert bias([1.0, 2.0, 3.0], [2.0, 2.0, 5.0]) == pytest.approx(-1.0)  # simulated - measured


@pytest.mark.parametrize("f", [tic, rmse, bias])
def test_bad_inputs(f):
    with pytest.raises(ValueError, match="length mismatch: simulated has 3 samples, measured 2"):
        f([1.0, 2.0, 3.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="no pair without NaN"):
        f([np.nan, 1.0], [1.0, np.nan])
    with pytest.raises(ValueError, match="infinite"):
        f([np.inf, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="1-D"):
        f(np.ones((2, 2)), np.ones((2, 2)))


def test_tic_undefined_for_two_zero_series():
    with pytest.raises(ValueError, match="identically zero"):
        tic([0.0, 0.0], [0.0, 0.0])
