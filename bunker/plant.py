"""The vehicle as a plant: one stepping interface for the full and the reduced model (issue 12).

::

    from bunker.plant import Plant
    from bunker.spec import load_setup

    plant = Plant(load_setup("fig15"), model="reduced")
    obs = plant.reset()
    while obs.t < 5.0:
        obs = plant.step(0.02, v=0.5, omega=0.2)      # or right=..., left=... [rad/s]
        obs.imu.t, obs.imu.values                      # IMU readings due in the step (own timestamps)
    table = plant.signals()                            # the ground truth so far (signals.csv columns)

Commands are held over the control period ``dt`` (zero-order hold) and pass through the same 50 Hz motor
filter as every run: the reference moves from the previous command to the new one over the filter's
sample ``FILTER_DT`` at the start of the interval, so :meth:`Plant.sprocket_input` (the commands as a
:class:`~bunker.sim.inputs.SprocketInput`) given to :func:`bunker.sim.run.run` replays the same run.

Sensors (:mod:`bunker.sensors`, ``params/sensors/*.yaml``): every observation carries the IMU, GNSS,
motion-capture and encoder readings due in its interval (t0, t1], each with its own timestamps, with
noise from streams spawned from the plant's seed (one per sensor: the readings do not depend on how the
time is cut into steps); :func:`bunker.sensors.readings_for_run` gives the same readings for a batch run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from bunker.columns import SIGNAL_COLUMNS
from bunker.errors import BunkerError
from bunker.sensors import SensorSuite, TruthSamples
from bunker.sensors.encoders import CHANNELS as ENCODER_CHANNELS
from bunker.sensors.gnss import CHANNELS as GNSS_CHANNELS
from bunker.sensors.imu import CHANNELS as IMU_CHANNELS
from bunker.sensors.mocap import CHANNELS as MOCAP_CHANNELS
from bunker.sensors.readings import Readings
from bunker.sensors.suite import active_sensors
from bunker.sim.inputs import SprocketInput, _filter_response, _interp
from bunker.sim.run import (
    MODELS,
    SimulationError,
    signals_block,
    signals_row_at_sample,
    signals_table,
    truth_sample_interval,
)
from bunker.spec import Setup

FILTER_DT = 1e-4
"""Sample of the motor filter's output table [s] (:func:`bunker.sim.inputs.filter_drive`'s ``dt``)."""

MAX_SPROCKET_SPEED = 100.0
"""Largest |sprocket speed reference| accepted [rad/s]. params/ holds no motor limit yet: this is the
bound the recorded-input reader applies (:func:`bunker.sim.inputs.read_recorded_speeds`)."""

HORIZON = 1.0e5
"""Longest simulated time of a full-model plant [s] (sets Exudyn's step size as horizon / steps)."""


class PlantError(BunkerError, ValueError):
    """A rejected plant call: bad command or period, or a plant that failed or was not reset."""


__all__ = [
    "ENCODER_CHANNELS",
    "GNSS_CHANNELS",
    "IMU_CHANNELS",
    "MOCAP_CHANNELS",
    "LazyTruth",
    "Observation",
    "Plant",
    "PlantError",
    "Readings",
]


@dataclass(frozen=True)
class Observation:
    """What the plant returns after reset and every step.

    Attributes:
        t: simulated time at the end of the interval [s].
        truth: the noise-free ground truth at ``t`` (the ``signals.csv`` columns, SI units).
        imu, gnss, mocap, encoders: the sensor readings due in the interval (t0, t1] (channels:
            :data:`IMU_CHANNELS`, :data:`GNSS_CHANNELS`, :data:`MOCAP_CHANNELS`,
            :data:`ENCODER_CHANNELS` plus motor rpm with a gear ratio; :mod:`bunker.sensors`); empty
            after ``reset``.
    """

    t: float
    truth: Mapping[str, float]
    imu: Readings = field(default_factory=lambda: Readings.empty(IMU_CHANNELS))
    gnss: Readings = field(default_factory=lambda: Readings.empty(GNSS_CHANNELS))
    mocap: Readings = field(default_factory=lambda: Readings.empty(MOCAP_CHANNELS))
    encoders: Readings = field(default_factory=lambda: Readings.empty(ENCODER_CHANNELS))


class LazyTruth(Mapping):
    """The reduced plant's ``obs.truth``: a read-only mapping of the signals row at one instant.

    The pose columns (``t``, ``x``, ``y``, ``z``, ``yaw``) are the last truth sample's values, kept as
    they are; the whole row (:func:`bunker.sim.run.signals_row_at_sample`: angles, IMU means, slip,
    ICRs, ...) is computed when any other column is first read, and then kept. The values are those of
    the row computed at once (the pose columns are the row's own numbers), so a controller that reads
    the pose only does not pay for the rest. ``dict(obs.truth)`` gives a plain dict of every column (as
    do pickling and ``copy.deepcopy``).
    """

    __slots__ = ("_pose", "_make", "_row")

    def __init__(self, pose: dict[str, float], make):
        self._pose = pose
        self._make = make
        self._row: dict[str, float] | None = None

    def _full(self) -> dict[str, float]:
        if self._row is None:
            self._row = {**self._make(), **self._pose}
            self._make = None
        return self._row

    def __getitem__(self, key: str) -> float:
        v = self._pose.get(key)
        return v if v is not None else self._full()[key]

    def __iter__(self):
        return iter(SIGNAL_COLUMNS)

    def __len__(self) -> int:
        return len(SIGNAL_COLUMNS)

    def __contains__(self, key) -> bool:
        return key in _SIGNAL_SET

    def __repr__(self) -> str:
        return f"LazyTruth({self._full()!r})"

    def __reduce__(self):
        """Pickled and deep-copied as the plain dict of the whole row."""
        return (dict, (self._full(),))


_SIGNAL_SET = frozenset(SIGNAL_COLUMNS)


class _Filter:
    """The 50 Hz motor filter of one side, extended interval by interval (same table as a batch run).

    The table holds w and phi at k * FILTER_DT up to the current time; :func:`filter_drive` of the whole
    command history gives the same numbers (the recurrence is the same, sample by sample).
    """

    def __init__(self, omega_c: float):
        self.omega_c = omega_c
        self.e = math.exp(-omega_c * FILTER_DT)
        self.t = np.zeros(1)
        self.speed = np.zeros(1)
        self.angle = np.zeros(1)
        self.n = 1

    def extend(self, k_end: int, tp: np.ndarray, vp: np.ndarray) -> None:
        """Extend the table to sample ``k_end`` with the reference breakpoints (tp, vp)."""
        k0 = self.n - 1
        tk = np.arange(k0, k_end + 1) * FILTER_DT
        u = _interp(tk, tp, vp)
        w = _filter_response(u, self.omega_c, FILTER_DT, self.e, self.speed[k0])
        phi = np.cumsum(np.concatenate([[self.angle[k0]], 0.5 * (w[1:] + w[:-1]) * FILTER_DT]))
        need = k_end + 1
        if need > self.t.shape[0]:
            cap = max(need, 2 * self.t.shape[0])
            for name in ("t", "speed", "angle"):
                a = np.zeros(cap)
                a[: self.n] = getattr(self, name)[: self.n]
                setattr(self, name, a)
        self.t[k0:need] = tk
        self.speed[k0:need] = w
        self.angle[k0:need] = phi
        self.n = need

    def speed_at(self, t: float) -> float:
        return float(np.interp(t, self.t[: self.n], self.speed[: self.n]))

    def angle_at(self, t: float) -> float:
        return float(np.interp(t, self.t[: self.n], self.angle[: self.n]))


class Plant:
    """The vehicle as a plant: it owns its state and simulated time and steps on commands.

    Args:
        setup: the experiment (:func:`bunker.spec.load_setup`): vehicle, terrain, start pose, solver
            settings, output interval and the firmware map of ``params/firmware.yaml``.
        model: ``"full"`` (Exudyn, 80 elements per track; its integrator goes on across calls) or
            ``"reduced"`` (:class:`bunker.reduced.stepper.ReducedStepper`: its constants, compiled core
            and state kept between calls, one core call per step; the same numbers as
            :func:`bunker.reduced.run_reduced` continued from its ``result.state``).
        seed: seed of the plant's :class:`numpy.random.Generator` and of the sensor suite's streams
            (:class:`bunker.sensors.SensorSuite`): same seed, same readings.
        noise: False: ideal sensors (the noise-free truth at the sensors' instants, no outages).
        sensors: the sensors read (names of :data:`bunker.sensors.SENSORS`: ``imu``, ``gnss``,
            ``mocap``, ``encoders``); None: all; ``()``: none (a controller that reads the ground truth
            only: the readings cost about half of a reduced-model step). The others' readings are
            empty; the active sensors read the same values for a seed whichever others are read.

    Raises:
        PlantError: unknown model or sensor name.
    """

    def __init__(
        self,
        setup: Setup,
        model: str = "full",
        seed: int = 0,
        noise: bool = True,
        sensors: tuple[str, ...] | list[str] | None = None,
    ):
        if model not in MODELS:
            raise PlantError(f"Plant: model {model!r} unknown; valid: {', '.join(MODELS)}")
        try:
            self.active_sensors = active_sensors(sensors)
        except ValueError as exc:
            raise PlantError(f"Plant: {exc}") from None
        self.setup = setup
        self.model = model
        self.seed = seed
        self.noise = bool(noise)
        self.rng = np.random.default_rng(seed)
        if setup.sensors is None:
            import dataclasses

            from bunker.spec import load_sensors

            self.setup = dataclasses.replace(setup, sensors=load_sensors(setup.layers or None)[0])
        self.dt_out = float(setup.experiment.output_interval)
        k = self.dt_out / FILTER_DT
        if abs(k - round(k)) > 1e-6 * k:
            raise PlantError(
                f"{setup.experiment.source}: output_interval_s = {self.dt_out} is not a multiple of the "
                f"motor filter's sample {FILTER_DT} s"
            )
        self._ticks_out = int(round(k))
        self._ready = False
        self.failed: str | None = None
        """Why the plant stopped (a solver failure), or None; a failed plant only takes reset()."""

    # ----------------------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self._k * FILTER_DT

    def reset(self) -> Observation:
        """Start again at the experiment's start pose, at rest with zero command, t = 0."""
        self.rng = np.random.default_rng(self.seed)
        self.sensors = SensorSuite(self.setup.sensors, self.seed, self.noise, self.active_sensors)
        self._k = 0  # time in filter samples
        self._tp = [0.0]
        self._right = [0.0]
        self._left = [0.0]
        self._cmd = (0.0, 0.0)
        self.failed = None
        self._steps = 0
        if self.model == "full":
            self._reset_full()
        else:
            self._reset_reduced()
        self._ready = True
        self._no_readings = self.sensors.empty()  # zero-length arrays: shared by the steps without readings
        return Observation(t=0.0, truth=self._truth_rows[-1], **self._no_readings)

    def sprocket_input(self) -> SprocketInput:
        """The commands so far as sprocket speed references (right, left) [rad/s] (replayable by ``run``)."""
        return SprocketInput(
            "commanded",
            "plant commands (held over each step)",
            np.array(self._tp),
            np.array(self._right),
            np.array(self._left),
        )

    def step(
        self,
        dt: float,
        *,
        v: float | None = None,
        omega: float | None = None,
        right: float | None = None,
        left: float | None = None,
    ) -> Observation:
        """Hold a command for ``dt`` seconds and simulate; returns the observation at the interval's end.

        Args:
            dt: control period [s], a positive multiple of the experiment's output interval.
            v, omega: commanded linear [m/s] and angular [rad/s] velocity, mapped by the firmware map
                omega_R,L = (v +- omega B/2) / r (``params/firmware.yaml``); or
            right, left: sprocket speed references [rad/s], positive forward.

        Raises:
            PlantError: bad period or command (the plant is unchanged), a plant not reset, or one that
                failed before.
            SimulationError: the solver failed in this interval; the plant is then failed (``failed``).
        """
        if self.failed is not None:
            raise PlantError(f"Plant.step: the plant failed ({self.failed}); call reset()")
        if not self._ready:
            raise PlantError("Plant.step: call reset() first")
        n_ticks = self._check_dt(dt)
        r_cmd, l_cmd = self._command(v, omega, right, left)
        k0, k1 = self._k, self._k + n_ticks
        t0 = k0 * FILTER_DT
        # the reference ramps from the held command to the new one over one filter sample
        new_t, new_r, new_l = [t0, (k0 + 1) * FILTER_DT], [self._cmd[0], r_cmd], [self._cmd[1], l_cmd]
        try:
            if self.model == "full":
                self._step_full(k0, k1, self._tp + new_t, self._right + new_r, self._left + new_l)
            else:
                self._step_reduced(k0, k1, (r_cmd, l_cmd))
        except SimulationError as exc:
            self.failed = str(exc)
            raise
        # the history grows in place (a copy per step would cost in proportion to the steps so far)
        self._tp.extend(new_t)
        self._right.extend(new_r)
        self._left.extend(new_l)
        self._cmd = (r_cmd, l_cmd)
        self._k = k1
        self._steps += 1
        t1 = self.t
        # no sensor: no truth window to gather
        if self.sensors.active:
            readings = self.sensors.read(self._truth_samples(t0), t1)
        else:
            readings = self._no_readings
        return Observation(t=t1, truth=self._truth_rows[-1], **readings)

    def _truth_samples(self, t0: float) -> TruthSamples:
        """The truth samples the readings due after ``t0`` need (from the longest look-back on)."""
        since = t0 - self.sensors.longest_period - self._sample_dt
        if self.model == "full":
            return self._integ.truth(since)
        return self._samples.since(since)

    def signals(self) -> pd.DataFrame:
        """The ground truth so far at the output interval (the columns of ``signals.csv``).

        Built when asked, from the samples kept since ``reset()`` (the reduced model: one table of its
        output-grid samples; the rows equal the observations' ``truth`` to rounding)."""
        if not self._ready:
            raise PlantError("Plant.signals: call reset() first")
        if self.model == "full":
            t, d = self._integ.samples()
            return signals_table(
                t, d, self.sprocket_input(), self.dt_out, max(self.t, 0.0), geometry=self._integ.geometry
            )
        return self._reduced_signals()

    # ----------------------------------------------------------------------------------------------
    def _check_dt(self, dt) -> int:
        try:
            dt_f = float(dt)
        except (TypeError, ValueError):
            raise PlantError(f"Plant.step: dt = {dt!r} is not a number of seconds") from None
        if not (dt_f > 0 and math.isfinite(dt_f)):
            raise PlantError(f"Plant.step: dt = {dt!r} must be a positive number of seconds")
        m = dt_f / self.dt_out
        if abs(m - round(m)) > 1e-6 * max(m, 1.0) or round(m) < 1:
            raise PlantError(
                f"Plant.step: dt = {dt_f} s is not a multiple of the output interval {self.dt_out} s "
                f"({self.setup.experiment.source})"
            )
        if self.model == "full" and self.t + dt_f > HORIZON:
            raise PlantError(f"Plant.step: t + dt = {self.t + dt_f} s beyond the plant's horizon {HORIZON} s")
        return int(round(m)) * self._ticks_out

    def _command(self, v, omega, right, left) -> tuple[float, float]:
        vel = v is not None or omega is not None
        spr = right is not None or left is not None
        if vel == spr:
            raise PlantError("Plant.step: give either v and omega, or right and left")
        names = ("v", "omega") if vel else ("right", "left")
        vals = (v, omega) if vel else (right, left)
        out = []
        for name, x in zip(names, vals, strict=True):
            if x is None:
                raise PlantError(f"Plant.step: {name} is missing (give {' and '.join(names)})")
            try:
                xf = float(x)
            except (TypeError, ValueError):
                raise PlantError(f"Plant.step: {name} = {x!r} is not a number") from None
            if not math.isfinite(xf):
                raise PlantError(f"Plant.step: {name} = {x!r} is not finite")
            out.append(xf)
        if vel:
            cm = self.setup.experiment.commanded
            r, B = cm.wheel_radius, cm.track_base
            out = [(out[0] + out[1] * B / 2) / r, (out[0] - out[1] * B / 2) / r]
        for side, x in zip(("right", "left"), out, strict=True):
            if abs(x) > MAX_SPROCKET_SPEED:
                via = f" (from v = {v}, omega = {omega} via the firmware map)" if vel else ""
                raise PlantError(
                    f"Plant.step: {side} sprocket speed {x:.4g} rad/s{via} beyond the limit "
                    f"+-{MAX_SPROCKET_SPEED} rad/s"
                )
        return out[0], out[1]

    # ---- full model ------------------------------------------------------------------------------
    def _reset_full(self) -> None:
        from bunker.sim.run import Integration, prepare

        wc = self.setup.vehicle.drive.filter_omega
        self._filters = {"right": _Filter(wc), "left": _Filter(wc)}
        built, _sin, _drives, _t = prepare(
            self.setup,
            None,
            "commanded",
            stop_time=HORIZON,
            drives=self._filters,
            sprocket_input=self._zero(),
        )
        self._sample_dt = truth_sample_interval(self.setup)
        self._integ = Integration(built, self.setup, HORIZON, sample_interval=self._sample_dt)
        self._integ.start()
        t, d = self._integ.samples()
        self._truth_rows = [self._truth(t, d, 0.0, 0.0)]

    def _zero(self) -> SprocketInput:
        return SprocketInput("commanded", "plant", np.array([0.0]), np.array([0.0]), np.array([0.0]))

    def _step_full(self, k0, k1, tp, rr, ll) -> None:
        tpa = np.array(tp)
        self._filters["right"].extend(k1, tpa, np.array(rr))
        self._filters["left"].extend(k1, tpa, np.array(ll))
        t0, t1 = k0 * FILTER_DT, k1 * FILTER_DT
        self._integ.advance(t1)
        # from one output interval before t0: the window's IMU columns average over it
        t, d = self._integ.samples(since=t0 - self.dt_out)
        self._truth_rows.append(self._truth(t, d, t0, t1, tp, rr, ll))

    def _truth(self, t, d, t0, t1, tp=(0.0,), rr=(0.0,), ll=(0.0,)) -> dict:
        sin = SprocketInput("commanded", "plant", np.array(tp), np.array(rr), np.array(ll))
        table = signals_table(t, d, sin, self.dt_out, t1, geometry=self._integ.geometry, t_start=t0)
        row = {c: float(x) for c, x in table.iloc[-1].items()}
        if self._k > 0:  # the window's yaw is unwrapped on its own: go on from the last one
            last = self._truth_rows[-1]["yaw"]
            row["yaw"] += 2 * np.pi * np.round((last - row["yaw"]) / (2 * np.pi))
        return row

    # ---- reduced model ---------------------------------------------------------------------------
    def _reset_reduced(self) -> None:
        import dataclasses

        from bunker.reduced.stepper import ReducedStepper

        if self.setup.reduced is None:
            from bunker.spec import load_reduced

            self.setup = dataclasses.replace(self.setup, reduced=load_reduced())
        self._stepper = ReducedStepper(self.setup)
        self._sample_dt = self._stepper.sample_interval
        t, rows = self._stepper.first
        self._samples = TruthSamples(t, rows, self._sample_dt)
        # the output grid's samples so far (signals() interpolates them once, when asked)
        self._grid_t: list[np.ndarray] = [t]
        self._grid_rows: list[np.ndarray] = [rows]
        self._tail = (t, rows)  # the last two of them (the ends of the truth's IMU window)
        self._yaw = self._stepper.start_yaw  # the last truth's unwrapped yaw [rad] (None: not yet)
        self._truth_rows = [self._reduced_truth(t, rows, (0.0, 0.0))]

    def _step_reduced(self, k0, k1, cmd) -> None:
        t, rows, on_grid = self._stepper.advance((k1 - k0) * FILTER_DT, cmd[0], cmd[1], FILTER_DT)
        keep = self._samples.since(k0 * FILTER_DT - self.sensors.longest_period - 2 * self._sample_dt)
        self._samples = TruthSamples(
            np.concatenate([keep.t, t]), np.concatenate([keep.rows, rows]), self._sample_dt
        )
        # the truth at the end from the last two output-grid samples (the IMU columns average over the
        # output interval between them)
        gt = np.concatenate([self._tail[0], t[on_grid]])[-2:]
        grows = np.concatenate([self._tail[1], rows[on_grid]])[-2:]
        self._tail = (gt, grows)
        self._grid_t.append(t[on_grid])
        self._grid_rows.append(rows[on_grid])
        self._truth_rows[-1:] = [self._reduced_truth(gt, grows, cmd)]

    def _reduced_truth(self, t: np.ndarray, rows: np.ndarray, cmd) -> LazyTruth:
        """The signals row at the last of the output-grid samples (t, rows), with the reference ``cmd``
        (right, left) [rad/s] held; its yaw goes on from the last truth's (or the start's).

        The pose columns now (the expressions :func:`signals_row_at_sample` uses, on the same arrays),
        the rest of the row when first read (:class:`LazyTruth`)."""
        R = rows[-1:, 12:21].reshape(-1, 3, 3)
        yaw = float(np.arctan2(R[:, 1, 0], R[:, 0, 0])[0])
        if self._yaw is not None:  # the window's yaw is unwrapped on its own: go on from the last one
            yaw += 2 * np.pi * np.round((self._yaw - yaw) / (2 * np.pi))
        self._yaw = yaw
        p = rows[-1, 0:3].tolist()
        pose = {"t": float(np.round(t[-1:], 10)[0]), "x": p[0], "y": p[1], "z": p[2], "yaw": yaw}
        geometry, dt_out = self._stepper.geometry, self.dt_out

        def row() -> dict[str, float]:
            values = signals_row_at_sample(t, rows, cmd, dt_out, geometry=geometry)
            return dict(zip(SIGNAL_COLUMNS, values.tolist(), strict=True))

        return LazyTruth(pose, row)

    def _reduced_signals(self) -> pd.DataFrame:
        """The reduced plant's signals: one table of the output-grid samples so far."""
        t = np.concatenate(self._grid_t)
        block = signals_block(
            t,
            np.concatenate(self._grid_rows),
            self.sprocket_input(),
            self.dt_out,
            max(self.t, 0.0),
            geometry=self._stepper.geometry,
        )
        start = self._stepper.start_yaw
        if start is not None:  # continue the start's unwrapped yaw (a run from a state does the same)
            j = SIGNAL_COLUMNS.index("yaw")
            block[:, j] += 2 * np.pi * np.round((start - block[0, j]) / (2 * np.pi))
        return pd.DataFrame(block, columns=list(SIGNAL_COLUMNS))

    def truth_samples_since(self, t0: float) -> TruthSamples:
        """The recorded truth samples from ``t0`` [s] on (at least those after the last step's start; the
        bag recorder :class:`bunker.data.bag_out.PlantRecorder` keeps them step by step)."""
        if not self._ready:
            raise PlantError("Plant.truth_samples_since: call reset() first")
        if self.model == "full":
            return self._integ.truth(t0 - 1e-12)
        return self._samples.since(t0)
