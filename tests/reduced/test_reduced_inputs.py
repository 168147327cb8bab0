"""bunker.reduced.inputs: the paths the reduced model does not read leave its signals byte-identical
(with the settled belt path of the full model), a path it reads changes them; the settled belt path
ignores the roller friction."""

from __future__ import annotations

import pandas as pd
import pytest

from bunker.reduced import run_reduced
from bunker.reduced.belt import SETTLE_FIXED, _vehicle_overrides, cache_key
from bunker.reduced.inputs import NOT_READ, reads
from bunker.spec import load_setup

MU_K = "vehicle.roller_contact.friction.mu_k"
STOP = 5.0  # s: fig20 turns from 3.9 s on

# one path under each prefix of NOT_READ, moved well away from its value
UNREAD = {
    "vehicle.roller_contact.friction.": [f"{MU_K}=0.39", "vehicle.roller_contact.friction.mu_s=0.6"],
    "solver.": ["solver.step_size_s=1e-3", "solver.newton.relative_tolerance=1e-4"],
}


def test_every_prefix_has_a_moved_path_here():
    assert set(UNREAD) == set(NOT_READ)
    assert all(not reads(o.split("=")[0]) for moves in UNREAD.values() for o in moves)
    assert reads("terrain.soils.sandy_loam.kphi") and reads("vehicle.roller_contact.E_rubber_Pa")
    assert reads("reduced.step_size_s") and not reads(" solver.threads")


def test_the_settled_belt_path_ignores_the_roller_friction():
    """Its key (and the overrides its full-model rest run gets) drop the roller friction; another
    vehicle override (the roller contact's rubber modulus, which shapes the loaded track) is kept."""
    base = load_setup("fig20")
    t = base.reduced.settle_time
    moved = load_setup("fig20", overrides=[f"{MU_K}=0.39", "vehicle.roller_contact.friction.v_e1_m_s=0.02"])
    assert cache_key(moved, t) == cache_key(base, t)
    assert _vehicle_overrides(moved.overrides) == []
    stiff = load_setup("fig20", overrides=["vehicle.roller_contact.E_rubber_Pa=2e7", f"{MU_K}=0.39"])
    assert _vehicle_overrides(stiff.overrides) == ["vehicle.roller_contact.E_rubber_Pa=2e7"]
    assert cache_key(stiff, t) != cache_key(base, t)
    assert SETTLE_FIXED == ("vehicle.roller_contact.friction.",)


@pytest.fixture(scope="module")
def signals(data_dir):
    def run(overrides: list[str]) -> pd.DataFrame:
        setup = load_setup("fig20", overrides=overrides)
        assert setup.reduced.belt_path == "settled"  # the full model's rest shape: the path that could leak
        return run_reduced(setup, data_dir=data_dir, stop_time=STOP).signals

    return run


@pytest.mark.parametrize("override", [o for moves in UNREAD.values() for o in moves])
def test_a_path_it_does_not_read_leaves_the_signals_byte_identical(signals, override):
    base = signals([])
    pd.testing.assert_frame_equal(signals([override]), base, check_exact=True)


def test_a_path_it_reads_changes_the_signals(signals):
    base = signals([])
    moved = signals(["terrain.soils.sandy_loam.kphi=789579"])
    assert (moved.yaw_rate - base.yaw_rate).abs().max() > 1e-3
