"""Run an experiment: inputs, solver settings, sensors -> :class:`Result` (no files, no printing)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.columns import SIGNAL_COLUMNS
from bunker.errors import ArgumentError, BunkerError
from bunker.sensors.imu import imu_columns, imu_mean
from bunker.sensors.truth import TruthSamples, TruthState
from bunker.sim.inputs import SprocketInput, filter_drive, select_input
from bunker.spec import SIDES, Setup, SpecError


class SimulationError(BunkerError, RuntimeError):
    """The solver failed (Newton divergence, step size below the minimum, non-finite state)."""


@dataclass
class Result:
    """Outcome of a run.

    Attributes:
        signals: DataFrame with the columns of :data:`bunker.columns.SIGNAL_COLUMNS` at the output interval.
        info: run metadata (the content of run.json).
        scene: raw arrays for the 3D scene (t, chassis pose, element and roller poses) or None.
        extra: rows of the ``extra_sample`` callback of :func:`simulate` (with a ``t`` column) or None.
        state: where the run ended, to continue from (reduced mode: :class:`bunker.reduced.ReducedState`),
            or None.
        samples: the recorded truth samples (:class:`bunker.sensors.TruthSamples`, at the setup's sensor
            sample interval) that :func:`bunker.sensors.readings_for_run` reads, or None.
    """

    signals: pd.DataFrame
    info: dict
    scene: dict | None = None
    extra: pd.DataFrame | None = None
    state: object | None = None
    samples: object | None = None


@dataclass
class _Recorder:
    t: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    scene: list = field(default_factory=list)
    output: list = field(default_factory=list)  # per sample: True for the output schedule's samples


MODELS = ("full", "reduced")
"""The models :func:`run` runs: ``full`` (the Exudyn model, 80 elements per track) and ``reduced``
(the rigid-track body model, :mod:`bunker.reduced`)."""


def stop_time_of(setup: Setup, stop_time: float | None) -> float:
    """The simulated time of a run [s]: ``stop_time``, or the experiment's when None.

    Raises:
        ArgumentError: not a positive finite number.
    """
    t_end = float(stop_time if stop_time is not None else setup.experiment.stop_time)
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ArgumentError(f"stop time must be a positive number of seconds, got {stop_time!r}")
    return t_end


def sinkage_element(setup: Setup) -> int:
    """The element whose grouser sinkage the signals record (``sinkage_sensor_element``, 0-based).

    The experiment's index counts on the published layout of
    :data:`~bunker.spec.world.SENSOR_LAYOUT_ELEMENTS` (80) elements. On a track of that count it is the
    element itself; on another count (``vehicle.track.n_elements``) the element carrying the same
    piece of the belt, the same grouser (:func:`bunker.spec.vehicle.equivalent_element`, docs/model.md
    §6.7: element 12 of 80 is element 18 of 120), found on the setup loaded again at the published count.

    Raises:
        SpecError: the index is not an element of the published layout.
    """
    from bunker.spec.world import SENSOR_LAYOUT_ELEMENTS

    i, n = setup.experiment.sinkage_sensor, setup.vehicle.track.n
    if not 0 <= i < SENSOR_LAYOUT_ELEMENTS:
        raise SpecError(
            f"{setup.experiment.source}: sinkage_sensor_element = {i} is not an element of the "
            f"{SENSOR_LAYOUT_ELEMENTS}-element track (0 ... {SENSOR_LAYOUT_ELEMENTS - 1}; the index counts "
            "on the published layout whatever vehicle.track.n_elements)"
        )
    if n == SENSOR_LAYOUT_ELEMENTS:
        return i
    from bunker.spec import load_setup
    from bunker.spec.vehicle import equivalent_element

    published = load_setup(
        setup.experiment.name,
        variant=setup.vehicle.variant,
        overrides=[*setup.overrides, f"vehicle.track.n_elements={SENSOR_LAYOUT_ELEMENTS}"],
        params_dir=setup.layers,
    )
    return equivalent_element(published.vehicle.track, i, n)


def sinkage_sensor_info(setup: Setup, element: int) -> dict:
    """run.json's ``sinkage_sensor`` block.

    Args:
        setup: the run's setup.
        element: the simulated track's sensor element, :func:`sinkage_element` of ``setup`` (0-based).

    Returns:
        ``experiment_element`` (the experiment's index on the published layout), ``layout_elements``
        (that layout's count), ``element`` and ``n_elements`` (the simulated track's count).
    """
    from bunker.spec.world import SENSOR_LAYOUT_ELEMENTS

    return {
        "experiment_element": setup.experiment.sinkage_sensor,
        "layout_elements": SENSOR_LAYOUT_ELEMENTS,
        "element": int(element),
        "n_elements": setup.vehicle.track.n,
    }


def prepare(
    setup: Setup,
    data_dir: Path | None,
    input_source: str = "auto",
    stop_time: float | None = None,
    assemble: bool = True,
    sprocket_input: SprocketInput | None = None,
    drives: dict | None = None,
    allow_short_input: bool = False,
):
    """Inputs and the built model of a setup. Returns (model, sprocket_input, drives, t_end).

    With ``assemble=False`` the caller may add items (e.g. a test-rig constraint) and must call
    ``model.mbs.Assemble()`` before :func:`simulate`; the model then starts from its layout (a settled
    state belongs to the system without those items). With ``assemble=True`` and the experiment's
    ``initial_state: settled`` the model starts from its settled state (:mod:`bunker.sim.settle`,
    computed or read from the cache; ``model.start`` says which). ``sprocket_input`` replaces the experiment's
    input (as in :func:`run`). ``drives`` (side -> an object with ``angle_at(t)`` [rad] and
    ``speed_at(t)`` [rad/s], e.g. the plant's growing filter output) replaces the filtered input;
    ``allow_short_input`` as in :func:`run`.
    """
    from bunker.model.build import DriveFunctions, build_model

    exp = setup.experiment
    t_end = stop_time_of(setup, stop_time)
    if drives is None:  # the filter's grid below grows with t_end: bounded before it is allocated
        from bunker.limits import check_stop_time

        check_stop_time(t_end)
    sinkage_element(setup)
    sin = (
        sprocket_input
        if sprocket_input is not None
        else select_input(exp, data_dir, input_source, t_end=t_end, allow_short_input=allow_short_input)
    )
    wc = setup.vehicle.drive.filter_omega
    if drives is None:
        drives = {
            "right": filter_drive(sin.t, sin.right, wc, t_end + 0.1),
            "left": filter_drive(sin.t, sin.left, wc, t_end + 0.1),
        }
    fns = DriveFunctions(
        angle={s: drives[s].angle_at for s in SIDES},
        speed={s: drives[s].speed_at for s in SIDES},
    )
    model = build_model(
        setup.vehicle, setup.terrain, exp.start_rp, exp.yaw, fns, connectors=setup.solver.connectors
    )
    if assemble:
        model.mbs.Assemble()
        if exp.initial_state == "settled":
            from bunker.sim.settle import apply_full

            model.start = apply_full(model, setup)
    return model, sin, drives, t_end


def _settings(setup: Setup, t_end: float):
    import exudyn as exu

    sol = setup.solver
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.endTime = t_end
    ti.numberOfSteps = max(1, int(round(t_end / sol.step_size)))
    ti.verboseMode = 0
    ti.adaptiveStep = sol.adaptive_step
    ti.minimumStepSize = sol.minimum_step_size
    ti.newton.relativeTolerance = sol.relative_tolerance
    ti.newton.absoluteTolerance = sol.absolute_tolerance
    ti.newton.useModifiedNewton = sol.modified_newton
    ti.newton.modifiedNewtonContractivity = sol.contractivity
    ti.newton.maxModifiedNewtonIterations = sol.max_modified_iterations
    ti.newton.maxIterations = sol.max_iterations
    ti.newton.modifiedNewtonJacUpdatePerStep = sol.jacobian_update_per_step
    # The initial state is far from equilibrium (pre-stretched track, docs/model.md §6.4): consistent initial
    # accelerations of ~1e5 m/s^2 make the first predictor useless, so the integrator starts from zero
    # algorithmic accelerations (positions and velocities are the specified ones).
    ti.generalizedAlpha.computeInitialAccelerations = False
    if sol.integrator == "generalized_alpha":
        ti.generalizedAlpha.spectralRadius = sol.spectral_radius
        solver_type = exu.DynamicSolverType.GeneralizedAlpha
    else:
        solver_type = exu.DynamicSolverType.TrapezoidalIndex2
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.linearSolver.reuseAnalyzedPattern = sol.reuse_pattern
    ss.solution.file.write = False
    ss.parallel.numberOfThreads = sol.threads
    return ss, solver_type


def run(
    setup: Setup,
    data_dir: Path | None = None,
    input_source: str = "auto",
    stop_time: float | None = None,
    record_scene: bool = False,
    progress: Callable[[float, float, float], None] | None = None,
    *,
    model: str = "full",
    sprocket_input: SprocketInput | None = None,
    belt_file: Path | None = None,
    initial_state: object | None = None,
    allow_short_input: bool = False,
) -> Result:
    """Simulate an experiment with the full or the reduced model: the project's one runner.

    Args:
        setup: the loaded experiment (:func:`bunker.spec.load_setup`).
        data_dir: directory with the published recordings (None: commanded inputs).
        input_source: "auto" | "recorded" | "commanded".
        stop_time: override of the experiment's stop time [s] (reduced model with ``initial_state``:
            the duration from that state's time).
        record_scene: also return element/roller poses at the output interval (for Rerun).
        progress: called as progress(t_sim, t_end, wall_seconds) about every 2 s of wall time (full
            model; a reduced run is over before the first call would be due).
        model: one of :data:`MODELS`; ``reduced`` runs :func:`bunker.reduced.run_reduced` with the
            settings ``setup.reduced``.
        sprocket_input: reference sprocket speeds instead of the experiment's (e.g. a controller's
            plan; times from the start of this run).
        belt_file: reduced model only: its belt path file (see :func:`bunker.reduced.run_reduced`).
        initial_state: reduced model only: continue from an earlier run's ``result.state``.
        allow_short_input: a recorded input that ends before the stop time is held at its last value
            (said in run.json's ``input_description``) instead of being an error.

    Raises:
        ArgumentError: unknown model, or a reduced-model argument for the full model.
        DataError: the recorded input is a published file that fails its checksum (before the solve;
            :func:`bunker.published.input_files`).
        SimulationError: the solver failed; the message gives the simulated time reached.
    """
    if model == "reduced":
        from bunker.reduced.run import run as run_reduced

        return run_reduced(
            setup,
            data_dir,
            input_source,
            stop_time,
            belt_file=belt_file,
            sprocket_input=sprocket_input,
            initial_state=initial_state,
            record_scene=record_scene,
            allow_short_input=allow_short_input,
        )
    if model != "full":
        raise ArgumentError(f"run: model {model!r} unknown; valid: {', '.join(MODELS)}")
    reduced_only = [
        k for k, v in (("belt_file", belt_file), ("initial_state", initial_state)) if v is not None
    ]
    if reduced_only:
        raise ArgumentError(f"run: {', '.join(reduced_only)} apply to model='reduced' only")
    wall0 = time.perf_counter()
    if sprocket_input is None:  # a published recording must match the manifest's checksum
        from bunker.published import recorded_input_path, verify_published

        rec = recorded_input_path(setup.experiment, data_dir, input_source)
        if rec is not None:
            verify_published(rec)
    built, sin, drives, t_end = prepare(
        setup,
        data_dir,
        input_source,
        stop_time,
        sprocket_input=sprocket_input,
        allow_short_input=allow_short_input,
    )
    return simulate(built, setup, sin, t_end, record_scene=record_scene, progress=progress, wall0=wall0)


def simulate(
    model,
    setup: Setup,
    sin: SprocketInput,
    t_end: float,
    record_scene: bool = False,
    progress: Callable[[float, float, float], None] | None = None,
    extra_sample: Callable[[object, float], dict] | None = None,
    wall0: float | None = None,
) -> Result:
    """Integrate an assembled model (from :func:`prepare`) to t_end and collect the signals.

    Args:
        extra_sample: called as extra_sample(mbs, t) at every output time; its dicts become
            ``result.info["extra"]`` columns (returned as ``result.extra``, a DataFrame on the same grid).
    """
    integ = Integration(
        model,
        setup,
        t_end,
        record_scene=record_scene,
        progress=progress,
        extra_sample=extra_sample,
        wall0=wall0,
        sample_interval=truth_sample_interval(setup),
    )
    integ.solve_all()
    return integ.result(sin)


@dataclass(frozen=True)
class TrackGeometry:
    """What the ground-truth columns need of the vehicle (MODEL.md §6, §12.1).

    Attributes:
        pitch_radius: track (lower run) speed per sprocket speed [m/rad].
        track_y: lateral position of the left and right track centre lines relative to RP, body y [m].
    """

    pitch_radius: float
    track_y: tuple[float, float]


def track_geometry(vehicle, pitch_radius: float | None = None) -> TrackGeometry:
    """The :class:`TrackGeometry` of a vehicle; ``pitch_radius`` default: the initial layout's."""
    if pitch_radius is None:
        from bunker.reduced.model import lumped_vehicle

        pitch_radius = lumped_vehicle(vehicle).pitch_radius
    rp_y = float(vehicle.chassis.reference_point[1])
    return TrackGeometry(
        float(pitch_radius), (vehicle.side_offset("left") - rp_y, vehicle.side_offset("right") - rp_y)
    )


N_SAMPLE = 33
"""Values per recorded sample (without the time), the layout :func:`signals_table` reads."""


def truth_sample_interval(setup: Setup) -> float:
    """How often a run of ``setup`` records its truth [s]: often enough for its sensors
    (:func:`bunker.sensors.sample_interval`; the output interval without ``setup.sensors``)."""
    from bunker.sensors.truth import sample_interval

    return sample_interval(setup.experiment.output_interval, setup.sensors)


class Integration:
    """An assembled full model under Exudyn's implicit solver: the batch run and the plant's stepping.

    The post-step function commits the contact kernel's states, records a sample at every output time
    and reports progress. :meth:`solve_all` runs ``SolveSystem`` to the end (a batch run);
    :meth:`start` + :meth:`advance` enter the same solver again and again with a later end time, so the
    integrator keeps its memory (step size, algorithmic accelerations) across calls.

    Args:
        model: the built and assembled model (:func:`prepare`).
        setup: its setup.
        t_end: the end time of a batch run, or the horizon of a stepped one (sets the step size
            ``t_end / round(t_end / step_size)``) [s].
        record_scene, progress, extra_sample, wall0: as in :func:`simulate`.
        sample_interval: how often the truth is recorded [s] (a divisor of the output interval; default
            the output interval; :func:`truth_sample_interval` for the setup's sensors). Samples are
            taken at the first step at or after each multiple; the signals read only the output
            schedule's samples (the first step at or after each output time), as without sensors.
    """

    def __init__(
        self,
        model,
        setup: Setup,
        t_end: float,
        record_scene: bool = False,
        progress: Callable[[float, float, float], None] | None = None,
        extra_sample: Callable[[object, float], dict] | None = None,
        wall0: float | None = None,
        sample_interval: float | None = None,
    ):
        import exudyn as exu

        self.wall0 = time.perf_counter() if wall0 is None else wall0
        self.model, self.setup, self.t_end = model, setup, t_end
        self.record_scene, self.progress, self.extra_sample = record_scene, progress, extra_sample
        self.extra_rows: list[dict] = []
        self.extra_t: list[float] = []
        self.rec = _Recorder()
        self.state = {"next": 0.0, "last_print": time.perf_counter(), "t_post": 0.0, "t_commit": -math.inf}
        self.dt_out = setup.experiment.output_interval
        self.dt_sample = float(self.dt_out if sample_interval is None else sample_interval)
        self._ovt = exu.OutputVariableType
        self._sensor = sinkage_element(setup)
        self.geometry = track_geometry(setup.vehicle)
        model.mbs.SetPostStepUserFunction(self._post_step)
        self.ss, solver_type = _settings(setup, t_end)
        # Exudyn's solver timers (solver.timer): compiled out of the fast module, where this costs nothing
        self.ss.show.computationTime = True
        self.sample(0.0)
        self._n_next = 1  # the next truth sample is due at _n_next * dt_sample
        self.state["next"] = self.dt_out  # the next output sample (the signals read these only)
        self.state["next_truth"] = self.dt_sample
        self.t_build = time.perf_counter() - self.wall0
        self.solver = exu.MainSolverImplicitSecondOrder()
        if solver_type == exu.DynamicSolverType.TrapezoidalIndex2:
            ti = self.ss.timeIntegration
            ti.generalizedAlpha.useNewmark = True
            ti.generalizedAlpha.useIndex2Constraints = True
            ti.generalizedAlpha.spectralRadius = 1.0
        self.wall_solve = 0.0
        self.cpu_solve = 0.0
        self._k0 = kernel_clock(model.kernel, model.connectors)
        self._started = False

    def sample(self, t: float, output: bool = True) -> None:
        """Record the sample layout of :func:`signals_table` at t; an output sample (``output``: the
        first step at or after a multiple of the output interval, the only ones the signals read) also
        records the scene and the extra columns."""
        mbs, model, ovt = self.model.mbs, self.model, self._ovt
        kernel = model.kernel
        rp = list(self.setup.vehicle.chassis.reference_point)
        R = np.asarray(
            mbs.GetObjectOutputBody(model.chassis, ovt.RotationMatrix, localPosition=[0, 0, 0])
        ).reshape(3, 3)
        p = np.asarray(mbs.GetObjectOutputBody(model.chassis, ovt.Position, localPosition=rp))
        v = np.asarray(mbs.GetObjectOutputBody(model.chassis, ovt.Velocity, localPosition=rp))
        a = np.asarray(mbs.GetObjectOutputBody(model.chassis, ovt.Acceleration, localPosition=rp))
        w = np.asarray(mbs.GetObjectOutputBody(model.chassis, ovt.AngularVelocity, localPosition=[0, 0, 0]))
        spr = []
        for s in ("right", "left"):
            ws = np.asarray(
                mbs.GetObjectOutputBody(
                    model.sides[s].rollers[0], ovt.AngularVelocity, localPosition=[0, 0, 0]
                )
            )
            spr.append(float((ws - w) @ R[:, 1]))
        side_idx = {s: i for i, s in enumerate(SIDES)}
        sink = [kernel.grouser_sinkage(side_idx[s], self._sensor) for s in ("left", "right")]
        self.rec.t.append(t)
        self.rec.rows.append(np.concatenate([p, v, a, w, R.ravel(), spr, sink, track_soil_truth(kernel)]))
        self.rec.output.append(output)
        if not output:
            return
        if self.record_scene:
            self.rec.scene.append(_scene_sample(mbs, model))
        if self.extra_sample is not None:
            self.extra_t.append(t)
            self.extra_rows.append(self.extra_sample(mbs, t))

    def _post_step(self, mbs_, t):
        st = self.state
        t_in = time.perf_counter()
        if t == st["t_commit"]:
            # a stepped solve calls the post-step function again at its start time: the step was
            # committed and sampled already
            return True
        st["t_commit"] = t
        self.model.kernel.commit(t)
        output = t >= st["next"] - 1e-9
        if output or t >= st["next_truth"] - 1e-9:
            self.sample(t, output)
            while st["next"] <= t + 1e-9:
                st["next"] += self.dt_out
            while st["next_truth"] <= t + 1e-9:
                self._n_next += 1
                st["next_truth"] = self._n_next * self.dt_sample
        now = time.perf_counter()
        if self.progress is not None and now - st["last_print"] > 2.0:
            st["last_print"] = now
            self.progress(t, self.t_end, now - self.wall0)
        st["t_post"] += time.perf_counter() - t_in
        return True

    def _fail(self, exc: Exception) -> SimulationError:
        t_fail = self.solver.it.currentTime
        return SimulationError(
            f"experiment {self.setup.experiment.name}: solver failed at t = {t_fail:.4f} s "
            f"({type(exc).__name__}: {exc})"
        )

    def solve_all(self) -> None:
        """Integrate from 0 to ``t_end`` in one ``SolveSystem`` (a batch run).

        Raises:
            SimulationError: the solver failed or stopped early; the message gives the time reached.
        """
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            ok = self.solver.SolveSystem(self.model.mbs, self.ss)
        except Exception as exc:  # Exudyn raises its own error family
            raise self._fail(exc) from None
        self.wall_solve += time.perf_counter() - t0
        self.cpu_solve += time.process_time() - c0
        self._check_reached(ok, self.t_end)

    def start(self) -> None:
        """Initialise the solver for stepping (:meth:`advance`); the model is at t = 0."""
        if self._started:
            raise ArgumentError("Integration.start: the solver is initialised already")
        try:
            self.solver.InitializeSolver(self.model.mbs, self.ss)
        except Exception as exc:
            raise self._fail(exc) from None
        self._started = True

    def advance(self, t_target: float) -> None:
        """Integrate on from the current time to ``t_target`` [s] (at most ``t_end``).

        Raises:
            SimulationError: the solver failed or stopped early; the model is then unusable.
        """
        if not self._started:
            raise ArgumentError("Integration.advance: call start() first")
        self.solver.it.endTime = t_target
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            ok = self.solver.SolveSteps(self.model.mbs, self.ss)
        except Exception as exc:
            raise self._fail(exc) from None
        finally:
            self.wall_solve += time.perf_counter() - t0
            self.cpu_solve += time.process_time() - c0
        self._check_reached(ok, t_target)

    @property
    def time(self) -> float:
        """The solver's current time [s]."""
        return float(self.solver.it.currentTime)

    def _check_reached(self, ok: bool, t_target: float) -> None:
        t_reached = float(self.solver.it.currentTime)
        if not ok or t_reached < t_target - 1e-6:
            why = self.solver.GetErrorString() if hasattr(self.solver, "GetErrorString") else "no convergence"
            raise SimulationError(
                f"experiment {self.setup.experiment.name}: solver stopped at t = {t_reached:.4f} s of "
                f"{t_target} s ({why})"
            )
        if not np.all(np.isfinite(self.rec.rows[-1])):
            raise SimulationError(
                f"experiment {self.setup.experiment.name}: non-finite state in the outputs at "
                f"t = {t_reached:.4f} s"
            )

    def samples(self, since: float = -math.inf, output: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The recorded samples with ``t >= since``: times (n,) [s] and rows (n, :data:`N_SAMPLE`).

        Args:
            since: the earliest time [s].
            output: only the output schedule's samples (what :func:`signals_table` reads, so the
                signals do not depend on the sensors' sample interval); False: every truth sample.
        """
        t = np.array(self.rec.t)
        k = int(np.searchsorted(t, since - 1e-9))
        rows = self.rec.rows[k:]
        if not output:
            return t[k:], np.array(rows)
        keep = np.array(self.rec.output[k:], bool)
        return t[k:][keep], np.array([r for r, o in zip(rows, keep, strict=True) if o])

    def truth(self, since: float = -math.inf):
        """Every truth sample with ``t >= since`` as :class:`bunker.sensors.TruthSamples`."""
        from bunker.sensors.truth import TruthSamples

        t, d = self.samples(since, output=False)
        return TruthSamples(t, d, self.dt_sample)

    def result(self, sin: SprocketInput, t_end: float | None = None) -> Result:
        """The :class:`Result` of the integration so far (to ``t_end``, default the horizon)."""
        model, setup = self.model, self.setup
        exp = setup.experiment
        kernel = model.kernel
        solver = self.solver
        t_end = self.t_end if t_end is None else t_end
        k_solve = {key: v - self._k0[key] for key, v in kernel_clock(kernel, model.connectors).items()}
        wall_solve = self.wall_solve
        t_out, data = self.samples()
        if not np.all(np.isfinite(data)):
            raise SimulationError(f"experiment {exp.name}: non-finite state in the outputs")
        signals = signals_table(t_out, data, sin, self.dt_out, t_end, geometry=self.geometry)
        mass = _total_mass(model)
        extent = terrain_extent_check(signals, setup.terrain.area, footprint_half_length(setup.vehicle))
        info = {
            "experiment": exp.name,
            "variant": setup.vehicle.variant,
            "terrain": setup.terrain.name,
            "solver": Path(setup.solver.source).stem,
            "input_source": sin.source,
            "input_description": sin.description,
            "stop_time_s": t_end,
            "output_interval_s": self.dt_out,
            "sample_interval_s": self.dt_sample,
            "wall_time_s": time.perf_counter() - self.wall0,
            "wall_time_solve_s": wall_solve,
            "cpu_time_solve_s": self.cpu_solve,
            "wall_time_build_s": self.t_build,
            "real_time_factor": wall_solve / t_end,
            "steps": int(solver.it.currentStepIndex),
            "newton_iterations": int(solver.it.newtonStepsCount),
            "jacobians": int(solver.it.newtonJacobiCount),
            "contact_force_calls": kernel.n_force,
            "contact_jacobian_calls": kernel.n_jac,
            "time_split_s": time_split(solver.timer, k_solve, self.state["t_post"], wall_solve),
            "total_mass_kg": mass,
            "terrain_area_margin_m": extent,
            "sinkage_sensor": sinkage_sensor_info(setup, self._sensor),
            "initial_state": model.start["initial_state"],
            "settled_start": model.start,
            "overrides": list(setup.overrides),
            "parameter_files": [str(p) for p in setup.files],
            "params": setup.params_info("full"),
            "versions": _versions(),
        }
        scene = _scene_arrays(self.samples()[0], self.rec.scene, model) if self.record_scene else None
        extra = None
        if self.extra_sample is not None:
            extra = pd.DataFrame(self.extra_rows)
            extra.insert(0, "t", self.extra_t)
        samples = self.truth()
        return Result(signals=signals, info=info, scene=scene, extra=extra, samples=samples)


def track_soil_truth(kernel) -> np.ndarray:
    """Total track-soil force per track (world) [N] and the mean sinkage of its loaded elements [m].

    From the contact kernel's last residual (the converged Newton iterate of the step, within the
    Newton tolerance): the translational generalized forces of one side's elements and rollers add up
    to the soil force on that track, because each roller-element contact acts on both bodies equal and
    opposite. The sinkage is the mean over an element's four terrain points of the committed sinkage,
    averaged over the elements with any point below the surface (0 when none is).

    Returns:
        (8,): left force x, y, z, right force x, y, z [N]; sinkage left, right [m].
    """
    from bunker.model.adapter import NC

    ne, nr = kernel.model.n_elements, kernel.model.n_rollers
    f = np.asarray(kernel.residual).reshape(-1, NC)
    dz = np.asarray(kernel.dZ_c)
    out = np.zeros(8)
    for side in ("left", "right"):
        s = SIDES.index(side)
        j = ("left", "right").index(side)
        if s >= kernel.model.n_sides:
            continue
        base = s * (ne + nr)
        out[3 * j : 3 * j + 3] = f[base : base + ne + nr, :3].sum(axis=0)
        z = np.maximum(dz[s * ne : (s + 1) * ne], 0.0)
        loaded = np.any(z > 0.0, axis=1)
        out[6 + j] = float(z[loaded].mean()) if np.any(loaded) else 0.0
    return out


TIME_SPLIT_KEYS = (
    "force_laws",
    "exudyn_residual",
    "jacobian",
    "factorisation",
    "python_overhead",
    "other",
)
"""Categories of ``info["time_split_s"]`` (see :func:`time_split`); they add up to the solve wall time."""


def kernel_clock(kernel, connectors=None) -> dict:
    """The call-time accumulators of the contact kernel (:class:`bunker.model.adapter.ContactKernel`)
    plus those of the connector kernel (:class:`bunker.model.connectors.ConnectorKernel`, when the
    model has one: ``solver.connectors: kernel``) [s]."""
    names = ("t_force", "t_force_call", "t_jac", "t_jac_call", "t_matrix")
    out = {k: getattr(kernel, k) for k in names}
    if connectors is not None:
        out = {k: v + getattr(connectors, k) for k, v in out.items()}
    return out


def time_split(timer, kernel: dict, t_post: float, wall_solve: float) -> dict:
    """Where the solver's wall time went [s] (the issue 5 categories).

    * ``force_laws``: the numba contact kernels (residual and Jacobian; numba's dispatch included) and,
      with ``solver.connectors: kernel``, the connector kernels;
    * ``exudyn_residual``: Exudyn's residual (ODE2/ODE1 right-hand sides, constraints, reaction forces;
      the pybind11 conversion of the contact callback's arguments included) without the contact callback;
    * ``jacobian``: Exudyn's system Jacobian (``totalJacobian``: bodies, joints, connectors, mass matrix,
      and assembling the contact block) without the contact Jacobian callback;
    * ``factorisation``: sparse LU factorisation and the Newton increment's back-substitution;
    * ``python_overhead``: the callbacks' Python side outside the kernels (array views, the
      MatrixContainer) and the post-step function (state commit, sampling, progress);
    * ``other``: the rest of the solve wall time (integration formulas, Newton and step control, the
      mass matrix in the residual, ...).

    Args:
        timer: ``solver.timer`` of the finished Exudyn solver.
        kernel: the contact kernel's accumulators over the solve (:func:`kernel_clock` differences) [s].
        t_post: wall time in the post-step function [s].
        wall_solve: wall time of ``SolveSystem`` [s].

    Exudyn's timers exist in its standard module only (the fast module, ``solver.exudyn_fast``, compiles
    them out): there ``exudyn_residual``, ``jacobian`` and ``factorisation`` are None and everything
    inside Exudyn is in ``other``.
    """
    k = kernel
    kernel_s = k["t_force"] + k["t_jac"]
    py_s = (k["t_force_call"] - k["t_force"]) + (k["t_jac_call"] - k["t_jac"]) + t_post
    have = timer.ODE2RHS > 0.0
    if have:
        res = timer.ODE2RHS + timer.ODE1RHS + timer.AERHS + timer.reactionForces - k["t_force_call"]
        jac = timer.totalJacobian - k["t_jac_call"]
        fac = timer.factorization + timer.newtonIncrement
        parts = {"exudyn_residual": max(res, 0.0), "jacobian": max(jac, 0.0), "factorisation": fac}
    else:
        parts = {"exudyn_residual": None, "jacobian": None, "factorisation": None}
    out = {"force_laws": kernel_s, **parts, "python_overhead": py_s}
    known = sum(v for v in out.values() if v is not None)
    out["other"] = max(wall_solve - known, 0.0)
    return out


def footprint_half_length(vehicle) -> float:
    """Largest horizontal distance from RP to the tracks in the initial layout [m].

    The track elements' ends (``track.layout_xz`` and one ``element_length`` either way along each
    element's ``layout_pitch``) against the reference point's chassis x: 0.529 m for the Bunker Pro,
    whose length is 1.064 m (paper Table A.2).
    """
    tr = vehicle.track
    x = tr.layout_xz[:, 0]
    along = tr.element_length * np.cos(tr.layout_pitch)
    ends = np.concatenate([x - along, x, x + along])
    return float(np.max(np.abs(ends - vehicle.chassis.reference_point[0])))


def terrain_extent_check(
    signals: pd.DataFrame, area: tuple[float, float, float, float], half_length: float
) -> float:
    """Smallest distance from the vehicle footprint (RP path +- half length) to the terrain area's edge [m].

    Negative when the vehicle left the soil area (docs/model.md §11: the Fig 21 area ends at x = 4 m).

    Args:
        signals: the run's signals (RP ``x``, ``y`` [m]).
        area: the terrain area (x0, x1, y0, y1) [m].
        half_length: the footprint's reach from RP [m] (:func:`footprint_half_length` of the vehicle).
    """
    x0, x1, y0, y1 = area
    x, y = signals["x"].to_numpy(), signals["y"].to_numpy()
    d = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y])
    return float(np.min(d) - half_length)


def _versions() -> dict:
    """Versions of the code that made a result (run.json ``versions``).

    ``bunker_commit`` / ``bunker_dirty``: the git commit and whether tracked files were modified, None
    outside a git checkout (:func:`bunker.version.provenance`).
    """
    import platform

    import exudyn
    import numba

    from bunker.version import provenance

    prov = provenance()
    return {
        "bunker": prov["version"],
        "bunker_commit": prov["commit"],
        "bunker_dirty": prov["dirty"],
        "python": platform.python_version(),
        "exudyn": exudyn.__version__,
        "exudyn_module": exudyn.exudynCPP.__name__ if hasattr(exudyn, "exudynCPP") else "",
        "numpy": np.__version__,
        "numba": numba.__version__,
        "pandas": pd.__version__,
    }


def _total_mass(model) -> float:
    from bunker.model.build import mass_properties

    return float(mass_properties(model)[0])


def signals_table(
    t: np.ndarray,
    d: np.ndarray,
    sin: SprocketInput,
    dt_out: float,
    t_end: float,
    *,
    geometry: TrackGeometry,
    t_start: float = 0.0,
) -> pd.DataFrame:
    """The ``signals.csv`` table on the exact output grid: :func:`signals_block` as a DataFrame."""
    block = signals_block(t, d, sin, dt_out, t_end, geometry=geometry, t_start=t_start)
    return pd.DataFrame(block, columns=list(SIGNAL_COLUMNS))


def signals_block(
    t: np.ndarray,
    d: np.ndarray,
    sin: SprocketInput,
    dt_out: float,
    t_end: float,
    *,
    geometry: TrackGeometry,
    t_start: float = 0.0,
) -> np.ndarray:
    """The ``signals.csv`` rows on the exact output grid, interpolated from the recorded samples.

    Both models record the same sample layout (:data:`N_SAMPLE` values; the reduced model's
    :data:`bunker.reduced.model.N_OUT` minus the time, plus its track-soil approximation).

    Args:
        t: sample times [s] (n,), any order, duplicates allowed (the first of equal times is kept).
        d: samples (n, 33): RP position (world) [m], RP velocity [m/s], RP acceleration [m/s^2],
            chassis angular velocity (world) [rad/s], the rotation matrix (world from chassis, row
            major), sprocket speeds relative to the chassis (right, left) [rad/s], grouser sinkage of
            the sensor element (left, right) [m], total track-soil force (world) of the left and the
            right track [N] (3 + 3), mean sinkage of each track's loaded elements (left, right) [m].
        sin: the run's sprocket input (its reference speeds become ``sprocket_ref_*``).
        dt_out: output interval [s]; t_end: the last output time [s].
        geometry: the vehicle's track geometry (the slip and ICR columns).
        t_start: the first output time [s] (a window of a stepped run; a multiple of ``dt_out``).

    Returns:
        (n, 41): the columns of :data:`bunker.columns.SIGNAL_COLUMNS`, in order. The ``imu_*`` columns
        are the noise-free integrating IMU at RP (:func:`bunker.sensors.imu_columns`): the mean specific
        force and angular rate over the output interval ending at each row, from the samples at its two
        ends (the RP acceleration of the samples is not used); the row at t = 0 is the vehicle at rest
        before it.
    """
    if t_start == 0.0:
        grid = np.round(np.arange(0.0, t_end + 0.5 * dt_out, dt_out), 10)
    else:
        grid = np.round(t_start + np.arange(0.0, t_end - t_start + 0.5 * dt_out, dt_out), 10)
    grid = grid[grid <= t_end + 1e-9]
    # unique, increasing sample times
    t, keep = np.unique(t, return_index=True)
    d = d[keep]
    dg = np.column_stack([np.interp(grid, t, d[:, j]) for j in range(d.shape[1])])
    Rs = d[:, 12:21].reshape(-1, 3, 3)
    # orientation: interpolate angles after unwrapping at the sample times
    yaw_s = np.unwrap(np.arctan2(Rs[:, 1, 0], Rs[:, 0, 0]))
    pitch_s = np.arcsin(np.clip(-Rs[:, 2, 0], -1, 1))
    roll_s = np.arctan2(Rs[:, 2, 1], Rs[:, 2, 2])
    yaw = np.interp(grid, t, yaw_s)
    pitch = np.interp(grid, t, pitch_s)
    roll = np.interp(grid, t, roll_s)
    # the IMU columns: the integrating IMU at RP, averaging over the output interval (docs/model.md §12.3)
    imu = imu_columns(TruthSamples(t, d, dt_out), grid, dt_out)
    ref_r, ref_l = sin.at(grid)
    return _signal_columns(grid, dg, (roll, pitch, yaw), imu, (ref_r, ref_l), geometry)


def signals_row_at_sample(
    t: np.ndarray, d: np.ndarray, ref: tuple[float, float], dt_out: float, *, geometry: TrackGeometry
) -> np.ndarray:
    """The signals row at the last sample (a stepped run's truth at the end of an interval).

    The values :func:`signals_block` gives at an output time that is a sample time, without the
    interpolation: the last sample's, its roll, pitch and yaw (yaw in (-pi, pi]: the caller unwraps),
    the IMU columns over the output interval before it from the samples at its ends.

    Args:
        t: sample times [s]: (2,) at the start and the end of the output interval (t[-1] on the output
            grid), or (1,) at t = 0 (the vehicle at rest before it).
        d: samples (len(t), 33) (:func:`signals_block`'s layout).
        ref: the sprocket speed references (right, left) at t[-1] [rad/s].
        dt_out: output interval [s]; geometry: the vehicle's track geometry.

    Returns:
        (41,): the row, in :data:`bunker.columns.SIGNAL_COLUMNS` order.
    """
    grid = np.round(t[-1:], 10)
    last = d[-1:]
    R = last[:, 12:21].reshape(-1, 3, 3)
    angles = (np.arctan2(R[:, 2, 1], R[:, 2, 2]), np.arcsin(np.clip(-R[:, 2, 0], -1, 1)))
    angles = (*angles, np.arctan2(R[:, 1, 0], R[:, 0, 0]))
    if t.shape[0] == 1:
        imu = imu_columns(TruthSamples(t, d, dt_out), grid, dt_out)
    else:  # the interval's ends are samples: their states as they are (no interpolation)
        ends = [
            TruthState(t[i : i + 1], d[i : i + 1, 0:3], d[i : i + 1, 3:6], d[i : i + 1, 9:12],
                       d[i : i + 1, 12:21].reshape(1, 3, 3), d[i : i + 1, 21:23])
            for i in (t.shape[0] - 2, t.shape[0] - 1)
        ]  # fmt: skip
        imu = imu_mean(ends[0], ends[1], dt_out)
    refs = (np.array([float(ref[0])]), np.array([float(ref[1])]))
    return _signal_columns(grid, last, angles, imu, refs, geometry)[0]


def _signal_columns(grid, dg, angles, imu, refs, geometry: TrackGeometry) -> np.ndarray:
    """The signals columns from the samples' values at the output times ``grid`` (n,) [s].

    Args:
        dg: (n, 33) the samples' values at the grid (:func:`signals_block`'s layout); angles: roll,
            pitch, yaw (n,) each [rad]; imu: (n, 6) the IMU columns; refs: sprocket speed references
            right, left (n,) each [rad/s]; geometry: the vehicle's track geometry.
    """
    p = np.ascontiguousarray(dg[:, 0:3])
    v = np.ascontiguousarray(dg[:, 3:6])
    w = np.ascontiguousarray(dg[:, 9:12])
    R = np.ascontiguousarray(dg[:, 12:21]).reshape(-1, 3, 3)
    roll, pitch, yaw = angles
    ref_r, ref_l = refs

    def col(j):
        return np.ascontiguousarray(dg[:, j])

    # body-frame quantities
    wb = np.einsum("nji,nj->ni", R, w)
    vf = np.einsum("nj,nj->n", v, R[:, :, 0])
    out = {
        "t": grid,
        "x": p[:, 0],
        "y": p[:, 1],
        "z": p[:, 2],
        "roll": roll,
        "pitch": pitch,
        "yaw": yaw,
        "vx": v[:, 0],
        "vy": v[:, 1],
        "speed": np.hypot(v[:, 0], v[:, 1]),
        "v_forward": vf,
        "yaw_rate": w[:, 2],
        "pitch_rate": wb[:, 1],
        "roll_rate": wb[:, 0],
        "imu_ax": imu[:, 0],
        "imu_ay": imu[:, 1],
        "imu_az": imu[:, 2],
        "imu_gx": imu[:, 3],
        "imu_gy": imu[:, 4],
        "imu_gz": imu[:, 5],
        "sprocket_ref_right": ref_r,
        "sprocket_ref_left": ref_l,
        "sprocket_right": col(21),
        "sprocket_left": col(22),
        "sinkage_grouser13_left": col(23),
        "sinkage_grouser13_right": col(24),
    }
    vb = np.einsum("nji,nj->ni", R, v)
    f_l = np.einsum("nji,nj->ni", R, np.ascontiguousarray(dg[:, 25:28]))
    f_r = np.einsum("nji,nj->ni", R, np.ascontiguousarray(dg[:, 28:31]))
    out.update(ground_truth(vb, wb[:, 2], col(22), col(21), geometry))
    for j, axis in enumerate("xyz"):
        out[f"track_force_left_{axis}"] = f_l[:, j]
        out[f"track_force_right_{axis}"] = f_r[:, j]
    out["sinkage_left"] = col(31)
    out["sinkage_right"] = col(32)
    # one float block (a dict of columns makes pandas consolidate 41 arrays: slower, same values)
    return np.column_stack([out[c] for c in SIGNAL_COLUMNS])


ICR_LIMIT = 100.0
"""Largest |ICR coordinate| reported [m]: straight driving puts the ICRs at infinity (MODEL.md §12)."""

YAW_RATE_EPS = 1e-6
"""Yaw rate below which the ICR coordinates are the limit :data:`ICR_LIMIT` (or 0 at rest) [rad/s]."""

SPEED_EPS = 1e-3
"""Speed below which slip ratio and side-slip angle are 0 (standing vehicle) [m/s]."""


def _icr(num: np.ndarray, wz: np.ndarray) -> np.ndarray:
    """num / wz clipped to +-ICR_LIMIT; where |wz| < YAW_RATE_EPS: sign(num) * ICR_LIMIT (0 if num = 0)."""
    small = np.abs(wz) < YAW_RATE_EPS
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(small, np.sign(num) * ICR_LIMIT, num / np.where(small, 1.0, wz))
    return np.clip(q, -ICR_LIMIT, ICR_LIMIT)


def ground_truth(
    vb: np.ndarray, wz: np.ndarray, spr_left: np.ndarray, spr_right: np.ndarray, geometry: TrackGeometry
) -> dict[str, np.ndarray]:
    """Slip ratios, side-slip angle and instantaneous centres of rotation (the estimators' truth).

    A chassis point at body (x, y) moves along body x at vx - wz y; a track's belt moves backwards
    relative to the chassis at its speed v_k = r_p w_k (pitch radius times sprocket speed), so its
    ground contact is at rest at y = (vx - v_k) / wz (the track's ICR), and the chassis point at
    (x, y) = (-vy / wz, vx / wz) is at rest (the chassis ICR); the ICR-based skid-steer models of
    tracked robots estimate these (x_ICR common to all three).

    Args:
        vb: RP velocity in the body frame (n, 3) [m/s]; wz: body-z angular velocity (n,) [rad/s].
        spr_left, spr_right: sprocket speeds relative to the chassis (n,) [rad/s], positive forward.
        geometry: pitch radius and the track centre lines' body y relative to RP.

    Returns:
        ``slip_left``, ``slip_right``: (v_k - v_g) / max(|v_k|, |v_g|), v_g = vx - wz y_k the ground
        speed of the track's centre line; positive when driving, negative when braking, 0 below
        :data:`SPEED_EPS`; ``sideslip``: atan2(vy, vx) [rad] (0 below SPEED_EPS); ``icr_x``,
        ``icr_y_left``, ``icr_y_right``, ``icr_y_vehicle`` [m], body frame from RP (see :func:`_icr`).
    """
    vx, vy = vb[:, 0], vb[:, 1]
    out = {}
    for side, spr, y in (("left", spr_left, geometry.track_y[0]), ("right", spr_right, geometry.track_y[1])):
        vk = geometry.pitch_radius * spr
        vg = vx - wz * y
        den = np.maximum(np.maximum(np.abs(vk), np.abs(vg)), SPEED_EPS)
        out[f"slip_{side}"] = np.where(np.maximum(np.abs(vk), np.abs(vg)) < SPEED_EPS, 0.0, (vk - vg) / den)
        out[f"icr_y_{side}"] = _icr(vx - vk, wz)
    moving = np.hypot(vx, vy) >= SPEED_EPS
    out["sideslip"] = np.where(moving, np.arctan2(vy, vx), 0.0)
    out["icr_x"] = _icr(-vy, wz)
    out["icr_y_vehicle"] = _icr(vx, wz)
    return out


def _scene_sample(mbs, model) -> np.ndarray:
    import exudyn as exu

    ref = mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference)
    return np.asarray(mbs.systemData.GetODE2Coordinates()) + np.asarray(ref)


def _scene_arrays(t: np.ndarray, samples: list, model) -> dict:
    """Poses of chassis, elements and rollers (position + quaternion xyzw) at the sample times."""
    mbs = model.mbs
    q = np.array(samples)

    def node_pose(node):
        i0 = mbs.GetNodeODE2Index(node)
        pos = q[:, i0 : i0 + 3]
        ep = q[:, i0 + 3 : i0 + 7]
        ep = ep / np.linalg.norm(ep, axis=1, keepdims=True)
        quat = np.concatenate([ep[:, 1:4], ep[:, 0:1]], axis=1)  # (e0, e1, e2, e3) -> xyzw
        return pos, quat

    cpos, cquat = node_pose(model.chassis_node)
    out = {"t": t, "chassis_pos": cpos, "chassis_quat_xyzw": cquat}
    for key in ("elements", "rollers"):
        out[f"{key}_pos"], out[f"{key}_quat_xyzw"] = {}, {}
    for s, hnd in model.sides.items():
        for key, nodes in (("elements", hnd.element_nodes), ("rollers", hnd.roller_nodes)):
            poses = [node_pose(n) for n in nodes]
            out[f"{key}_pos"][s] = np.stack([p for p, _ in poses], axis=1)
            out[f"{key}_quat_xyzw"][s] = np.stack([qq for _, qq in poses], axis=1)
    return out
