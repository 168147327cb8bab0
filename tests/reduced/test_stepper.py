"""The reduced stepper (the plant's reduced path): continued runs to the last bit, one core call a step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bunker.columns import SIGNAL_COLUMNS
from bunker.reduced import model as rm
from bunker.reduced import stepper as stepper_mod
from bunker.reduced.run import run as run_reduced
from bunker.reduced.stepper import ReducedStepper
from bunker.sim.inputs import SprocketInput
from bunker.sim.run import signals_block, signals_row_at_sample
from bunker.spec import load_reduced, load_setup

RAMP = 1e-4  # the plant's motor-filter sample [s]
COMMANDS = [(6.0, 4.0), (8.0, 2.0), (-3.0, 5.0), (0.0, 0.0)]  # right, left [rad/s]


def _setup(*extra):
    setup = load_setup("fig15", overrides=["reduced.belt_path=layout", *extra])
    return dataclasses.replace(setup, reduced=load_reduced())


@pytest.mark.parametrize("start", ["settled", "layout"])
def test_stepping_equals_the_continued_runs_to_the_last_bit(start, monkeypatch):
    """Each advance gives the samples run() continued from the last state gives, bit for bit (same
    filter, same core call on the same arrays), from the settled and from the layout start; and it
    calls the compiled core once (run() calls it twice: a zero-step warm-up, then the interval)."""
    setup = _setup(f"experiment.initial_state={start}")
    stepper = ReducedStepper(setup)
    first = run_reduced(setup, stop_time=0.02, sprocket_input=_seg((0.0, 0.0), (0.0, 0.0)))
    np.testing.assert_array_equal(stepper.first[1], first.samples.rows[:1])
    calls = []
    core = rm.integrate

    def counted(*args):
        calls.append(args[0].ticks)
        return core(*args)

    state, prev = None, (0.0, 0.0)
    for cmd in COMMANDS:
        monkeypatch.setattr(stepper_mod.rm, "integrate", counted)
        t, rows, on_grid = stepper.advance(0.1, *cmd, RAMP)
        monkeypatch.undo()
        assert len(calls) == 1 and calls.pop() == 80  # 0.1 s in ticks of 1.25 ms
        one = run_reduced(setup, stop_time=0.1, sprocket_input=_seg(prev, cmd), initial_state=state)
        np.testing.assert_array_equal(t, one.samples.t[1:])
        np.testing.assert_array_equal(rows, one.samples.rows[1:])
        # the output grid's samples are the ones the run's signals read: 0.02 s apart, the last at the end
        np.testing.assert_allclose(np.diff(t[on_grid]), 0.02, atol=1e-9)
        assert on_grid[-1] and t[-1] == pytest.approx(stepper.t)
        state, prev = one.state, cmd
    assert stepper.t == pytest.approx(0.4)
    assert float(np.max(np.abs(rows[:, 3:5]))) > 0.05  # it moved (the comparison is not of rest states)


def _seg(prev, cmd) -> SprocketInput:
    return SprocketInput(
        "commanded", "test", np.array([0.0, RAMP]), np.array([prev[0], cmd[0]]), np.array([prev[1], cmd[1]])
    )


def test_the_row_at_a_sample_is_the_tables_row():
    """signals_row_at_sample (the plant's truth) gives signals_block's row at a sample time to rounding,
    also for the IMU columns (from the interval's two end samples) and the reset's row at t = 0."""
    setup = _setup()
    r = run_reduced(setup, stop_time=1.0, sprocket_input=_seg((0.0, 0.0), (7.0, 3.0)))
    geo = ReducedStepper(setup).geometry
    s = r.samples
    on = np.abs(s.t / 0.02 - np.round(s.t / 0.02)) < 1e-6
    tg, dg = s.t[on], s.rows[on]
    sin = _seg((0.0, 0.0), (7.0, 3.0))
    table = signals_block(tg, dg, sin, 0.02, 1.0, geometry=geo)
    for k in (1, 10, len(tg) - 1):
        row = signals_row_at_sample(tg[k - 1 : k + 1], dg[k - 1 : k + 1], (7.0, 3.0), 0.02, geometry=geo)
        yaw = SIGNAL_COLUMNS.index("yaw")
        np.testing.assert_allclose(row[:yaw], table[k, :yaw], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(row[yaw + 1 :], table[k, yaw + 1 :], rtol=1e-10, atol=1e-10)
        assert np.cos(row[yaw] - table[k, yaw]) == pytest.approx(1.0)
    zero = signals_row_at_sample(tg[:1], dg[:1], (0.0, 0.0), 0.02, geometry=geo)
    np.testing.assert_allclose(zero, table[0], rtol=1e-12, atol=1e-12)
