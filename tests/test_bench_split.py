"""The solver time split of run.json (issue 5): categories present, non-negative, within the solve time."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from bunker.sim.run import TIME_SPLIT_KEYS, run, time_split
from bunker.spec import load_setup


@pytest.fixture(scope="module")
def short_run(data_dir):
    return run(load_setup("fig15"), data_dir, "auto", stop_time=0.1)


def test_split_of_a_short_run(short_run):
    info = short_run.info
    split = info["time_split_s"]
    assert set(split) == set(TIME_SPLIT_KEYS)
    known = {k: v for k, v in split.items() if v is not None}
    assert {"force_laws", "python_overhead", "other"} <= set(known)
    assert all(v >= 0.0 for v in known.values())
    assert split["force_laws"] > 0.0 and split["python_overhead"] > 0.0
    assert sum(known.values()) <= info["wall_time_solve_s"] * 1.01 + 1e-3
    # the fast module compiles Exudyn's timers out: its three categories are then absent together
    exudyn = [split[k] for k in ("exudyn_residual", "jacobian", "factorisation")]
    assert all(v is None for v in exudyn) or all(v is not None for v in exudyn)


def test_split_with_exudyn_timers():
    timer = SimpleNamespace(
        ODE2RHS=3.0, ODE1RHS=0.1, AERHS=0.2, reactionForces=0.2, totalJacobian=4.0, factorization=2.0,
        newtonIncrement=0.5,
    )  # fmt: skip
    kernel = {"t_force": 1.0, "t_force_call": 1.5, "t_jac": 2.0, "t_jac_call": 2.5, "t_matrix": 0.3}
    split = time_split(timer, kernel, t_post=0.25, wall_solve=12.0)
    assert split["force_laws"] == pytest.approx(3.0)
    assert split["exudyn_residual"] == pytest.approx(2.0)  # 3.5 - the force callback
    assert split["jacobian"] == pytest.approx(1.5)  # 4.0 - the Jacobian callback
    assert split["factorisation"] == pytest.approx(2.5)
    assert split["python_overhead"] == pytest.approx(0.5 + 0.5 + 0.25)
    assert sum(split.values()) == pytest.approx(12.0)
