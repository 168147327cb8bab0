"""The reduced model stepped interval by interval in one process (the plant's reduced path, issue 12).

:func:`bunker.reduced.run.run` continued from its ``result.state`` gives the same numbers, but sets up
per call what does not change between calls (belt path, lumped vehicle, the compiled core's constants,
its warm-up) and builds the run's DataFrame and run.json block. :class:`ReducedStepper` keeps all of it
and the core's state (pose, velocities, belt coordinates, the motor filter, contact states, the
integrator's memory) between calls and makes one core call per interval, returning the raw truth
samples (:class:`bunker.sensors.TruthSamples` rows, the layout of :func:`bunker.sim.run.signals_table`).

The arithmetic is that of ``run`` with ``initial_state``: the same input filter (the motor filter's
table from the interval's start, :func:`bunker.reduced.run.belt_drive`), the same core call on the same
arrays, so stepping equals the continued runs to the last bit and one run to rounding.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bunker.conventions import GRAVITY_W
from bunker.forces import track_element as te
from bunker.reduced import model as rm
from bunker.reduced.run import (
    _model_consts,
    _start_arrays,
    _tick_grid,
    belt_drive,
    newton_settings,
    start_state,
    track_soil_approximation,
)
from bunker.sim.inputs import SprocketInput
from bunker.sim.run import SimulationError, sinkage_element, track_geometry
from bunker.spec import Setup


class ReducedStepper:
    """The reduced model's state and constants, continued by :meth:`advance` (one core call each).

    Args:
        setup: the experiment, with ``setup.reduced`` (:func:`bunker.spec.load_reduced`).
        belt_file: where the settled belt path is read from (default: the user cache,
            :mod:`bunker.reduced.belt`).

    The start is the experiment's (its settled start, :mod:`bunker.sim.settle`, or the layout pose),
    at rest, t = 0. Attributes: ``t`` (simulated time [s]), ``first`` (the truth samples at t = 0:
    times (1,) [s], rows (1, 33)), ``sample_interval`` (the truth's sample interval [s]),
    ``geometry`` (:class:`bunker.sim.run.TrackGeometry`), ``start_yaw`` (the start's unwrapped yaw
    [rad]: the ``yaw`` signal at t = 0).

    Raises:
        SpecError: step sizes that do not fit the output interval (:func:`bunker.reduced.run.run`).
    """

    def __init__(self, setup: Setup, belt_file: Path | None = None):
        from bunker.reduced.belt import belt_path

        if setup.reduced is None:
            raise ValueError("ReducedStepper: setup.reduced is None (load it with bunker.spec.load_reduced)")
        self.setup = setup
        self._name = setup.experiment.name
        cfg = setup.reduced
        self._hmin, self._nlev, self._stride, self._rec_stride = _tick_grid(setup)
        self.sample_interval = self._rec_stride * self._hmin
        path = belt_path(setup, belt_file)
        self._rv, self._P = _model_consts(setup, path)
        st0, _info = start_state(setup, path, None, belt_file)
        self._belt = np.zeros(2) if st0 is None else np.array(st0.belt, float)
        self._motor = None if st0 is None else np.array(st0.motor_speed, float)
        r0, R0, nu0, st_c, self._mem, self._t0 = _start_arrays(setup, path, self._rv, st0)
        ne = setup.vehicle.track.n
        self._committed = te.PointStates(*st_c, np.zeros((2 * ne, 4)))
        self._trial = te.point_states(2 * ne)
        self._scratch = rm.scratch()
        self._settings = newton_settings(cfg)
        rv = self._rv
        self._body = rm.Body(float(rv.mass), np.ascontiguousarray(rv.inertia), np.asarray(GRAVITY_W, float))
        self._recording = rm.Recording(
            np.asarray(setup.vehicle.chassis.reference_point, float), sinkage_element(setup)
        )
        self.geometry = track_geometry(setup.vehicle, rv.pitch_radius)
        self.start_yaw = None if st0 is None else float(st0.yaw)
        self._ticks = 0  # ticks of hmin since the start
        self._cmd = (0.0, 0.0)  # the reference held at the end of the last interval (right, left) [rad/s]
        # the start's sample (and numba's loading of the core): a zero-tick call of the same types
        rest = SprocketInput("commanded", "plant start", np.zeros(1), np.zeros(1), np.zeros(1))
        drive = rm.Drive(*belt_drive(setup, rv, rest, np.zeros(1), 0.0, self._belt, self._motor)[:3])
        out = np.zeros((2, rm.N_OUT))
        self._pose = (r0, np.ascontiguousarray(R0), nu0)  # where the next interval starts
        n = rm.integrate(
            rm.Grid(self._hmin, self._nlev, 0, self._rec_stride), *self._pose,
            self._body, drive, self._P, self._committed, self._trial, self._scratch, self._recording,
            self._settings, out, np.zeros(rm.N_STATS, np.int64), self._mem.copy(),
        )  # fmt: skip
        self.first = self._rows(out[:n])

    @property
    def t(self) -> float:
        """Simulated time [s] (from the start at t = 0)."""
        return self._ticks * self._hmin

    def advance(self, duration: float, right: float, left: float, ramp: float) -> tuple:
        """Simulate ``duration`` seconds with the reference ramping from the held one to (right, left).

        Args:
            duration: interval [s], a multiple of the smallest step.
            right, left: the new sprocket speed references [rad/s], reached ``ramp`` [s] after the
                interval's start (linear from the last ones) and held to its end.
            ramp: [s] (the plant's motor-filter sample).

        Returns:
            (t, rows, on_grid): the truth samples after the interval's start, times (n,) [s] and rows
            (n, 33) (the last one at the interval's end), and which of them are on the output grid
            (n,) bool (the samples :func:`bunker.sim.run.signals_table` reads).

        Raises:
            SimulationError: Newton did not converge (the stepper is then unusable: its state is partly
                advanced).
        """
        hmin = self._hmin
        nticks = int(math.ceil(duration / hmin - 1e-9))
        tk = np.arange(nticks + 1) * hmin
        seg = SprocketInput(
            "commanded",
            "plant step",
            np.array([0.0, ramp]),
            np.array([self._cmd[0], right]),
            np.array([self._cmd[1], left]),
        )
        s_belt, u_belt, spr, motor_end = belt_drive(
            self.setup, self._rv, seg, tk, duration, self._belt, self._motor
        )
        mem = self._mem
        r0, R0, nu0 = self._pose
        self._committed.pressure[:] = 0.0  # as a run starts (its committed pressure is not a state)
        out = np.zeros((nticks // self._rec_stride + 2, rm.N_OUT))
        stats = np.zeros(rm.N_STATS, np.int64)
        grid = rm.Grid(hmin, self._nlev, nticks, self._rec_stride)
        n = rm.integrate(
            grid, r0, R0, nu0, self._body, rm.Drive(s_belt, u_belt, spr), self._P, self._committed,
            self._trial, self._scratch, self._recording, self._settings, out, stats, mem,
        )  # fmt: skip
        t_here = self._t0 + self._ticks * hmin
        if stats[3] >= 0:
            raise SimulationError(
                f"experiment {self._name} (reduced model): Newton did not converge at "
                f"t = {t_here + stats[3] * hmin:.4f} s (smallest step {hmin} s, "
                f"{self.setup.reduced.max_iterations} iterations; {self.setup.reduced.source})"
            )
        data = out[1:n]  # the first sample is the state it continued from
        if not np.all(np.isfinite(data)):
            raise SimulationError(f"experiment {self._name} (reduced model): non-finite state in the outputs")
        # where it ended (the core writes the final pose and velocities into its memory)
        self._pose = (
            mem[rm.MEM_R : rm.MEM_R + 3].copy(),
            mem[rm.MEM_ROT : rm.MEM_ROT + 9].reshape(3, 3).copy(),
            mem[rm.MEM_NU : rm.MEM_NU + 6].copy(),
        )
        self._belt = s_belt[:, nticks].copy()
        self._motor = motor_end
        self._cmd = (float(right), float(left))
        t_abs, rows = self._rows(data, t_here)
        # the output grid's samples (the interval starts on it: a whole number of output intervals)
        on_grid = (np.round(data[:, 0] / hmin).astype(np.int64) + self._ticks) % self._stride == 0
        self._ticks += nticks
        return t_abs, rows, on_grid

    def _rows(self, data: np.ndarray, t_start: float = 0.0) -> tuple:
        """Core samples (n, N_OUT) -> times [s] and truth rows (with the track-soil approximation)."""
        rows = np.concatenate(
            [data[:, 1:], track_soil_approximation(data[:, 1:], self.setup.vehicle, self._rv)], axis=1
        )
        return np.round(data[:, 0] + t_start, 12), rows
