"""Run an experiment with the rigid-track body model (:mod:`bunker.reduced.model`) -> :class:`Result`.

Same inputs (recorded or commanded sprocket speeds through the same 50 Hz filter), same initial pose,
same terrain and soil parameters and the same ``signals.csv`` columns as the full model
(:func:`bunker.sim.run.run`), so every downstream tool (metrics, figures, Rerun) takes either.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker.conventions import GRAVITY_W
from bunker.forces import track_element as te
from bunker.reduced import model as rm
from bunker.sensors.truth import TruthSamples
from bunker.sim.inputs import SprocketInput, filter_drive, select_input
from bunker.sim.run import (
    Result,
    SimulationError,
    _versions,
    footprint_half_length,
    signals_table,
    sinkage_element,
    stop_time_of,
    terrain_extent_check,
    track_geometry,
    truth_sample_interval,
)
from bunker.spec import Setup, SpecError


@dataclass(frozen=True)
class ReducedState:
    """Where a reduced run ended (``result.state``), to continue from it (receding-horizon control).

    Attributes:
        t: simulated time [s].
        r: centre-of-mass position (world) [m] (3,); R: body rotation (world from chassis axes) (3, 3).
        nu: centre-of-mass velocity (world) [m/s] and body-frame angular velocity [rad/s] (6,).
        belt: belt coordinate per side (:data:`bunker.spec.SIDES` order) [m] (2,).
        motor_speed: filtered motor speed per side (SIDES order) [rad/s] (2,), the input filter's state.
        contact: the elements' committed contact states (shear x, z, velocities x, z, sinkage, rubber
            deflection), six (2 n, 4) arrays.
        memory: the integrator's memory (:data:`bunker.reduced.model.N_MEM` values: last step,
            previous velocities, iteration matrix), so a continued run steps on as one run would.
        setup_key: the experiment, variant and overrides the state belongs to.
        yaw: the last ``yaw`` signal [rad], unwrapped: a continued run's yaw goes on from it (no 2 pi
            jumps between calls).
    """

    t: float
    r: np.ndarray
    R: np.ndarray
    nu: np.ndarray
    belt: np.ndarray
    motor_speed: np.ndarray
    contact: tuple
    memory: np.ndarray
    setup_key: tuple
    yaw: float = 0.0


_CONSTS: dict = {}
"""In-process memo of :func:`_model_consts` (a controller calls ``run`` with the same setup again and
again): the last few (vehicle, terrain, belt path) -> (lumped vehicle, constant arrays); the value keeps
the spec objects alive, so their ids are not reused while the entry exists."""


def _model_consts(setup: Setup, path) -> tuple:
    """The lumped vehicle and the compiled core's constant arrays for this setup and belt path."""
    key = (id(setup.vehicle), id(setup.terrain), path.source, path.p.tobytes(), path.th.tobytes())
    hit = _CONSTS.get(key)
    if hit is not None and hit[0] is setup.vehicle and hit[1] is setup.terrain:
        return hit[2], hit[3]
    rv = rm.lumped_vehicle(setup.vehicle, path)
    P = _consts(setup, rv)
    if len(_CONSTS) >= 8:
        _CONSTS.clear()
    _CONSTS[key] = (setup.vehicle, setup.terrain, rv, P)
    return rv, P


def _setup_key(setup: Setup) -> tuple:
    return (setup.vehicle.variant, setup.terrain.name, tuple(setup.overrides), setup.vehicle.track.n)


def _check_state(state: ReducedState, setup: Setup) -> None:
    if not isinstance(state, ReducedState):
        raise TypeError(
            f"initial_state must be a ReducedState (a result's .state), got {type(state).__name__}"
        )
    if state.setup_key != _setup_key(setup):
        raise ValueError(
            f"initial_state belongs to another setup {state.setup_key}, this run is {_setup_key(setup)} "
            "(variant, terrain, overrides, elements per track)"
        )
    ne = setup.vehicle.track.n
    shapes = {"r": (3,), "R": (3, 3), "nu": (6,), "belt": (2,), "motor_speed": (2,), "memory": (rm.N_MEM,)}
    for name, shape in shapes.items():
        a = np.asarray(getattr(state, name), float)
        if a.shape != shape or not np.all(np.isfinite(a)):
            raise ValueError(f"initial_state.{name}: expected finite values of shape {shape}, got {a!r}")
    if len(state.contact) != 6 or any(np.shape(a) != (2 * ne, 4) for a in state.contact):
        raise ValueError(f"initial_state.contact: expected six ({2 * ne}, 4) arrays")
    if not all(np.all(np.isfinite(a)) for a in state.contact):
        raise ValueError("initial_state.contact: non-finite values")
    if not math.isfinite(state.yaw):
        raise ValueError(f"initial_state.yaw: expected a finite angle, got {state.yaw!r}")


def _consts(setup: Setup, rv: rm.ReducedVehicle) -> rm.BeltModel:
    """Constants of the compiled core (:data:`bunker.reduced.model.BeltModel`): the belt path and the
    same contact constants the full model's kernel uses (:func:`bunker.model.adapter.kernel_model`)."""
    return rm.BeltModel(
        com=np.ascontiguousarray(rv.com),
        slot_p=np.ascontiguousarray(rv.slot_p),
        slot_d=np.ascontiguousarray(rv.slot_d),
        slot_th=np.ascontiguousarray(rv.slot_th),
        slot_dth=np.ascontiguousarray(rv.slot_dth),
        element_length=float(setup.vehicle.track.element_length),
        track=te.track_contact(setup.vehicle, setup.terrain),
        law=te.law_consts(setup.vehicle),
    )


def run(
    setup: Setup,
    data_dir: Path | None = None,
    input_source: str = "auto",
    stop_time: float | None = None,
    belt_file: Path | None = None,
    sprocket_input: SprocketInput | None = None,
    initial_state: ReducedState | None = None,
    record_scene: bool = False,
    allow_short_input: bool = False,
) -> Result:
    """Simulate an experiment with the reduced model (settings: ``setup.reduced``).

    Args:
        stop_time: simulated duration [s] (from t = 0, or from ``initial_state.t``).
        belt_file: where the settled belt path is read from / written to (default: the user cache,
            see :mod:`bunker.reduced.belt`); ignored for ``belt_path: layout``.
        sprocket_input: reference sprocket speeds to use instead of the experiment's (e.g. a
            controller's plan); the experiment still sets the start pose, terrain and output interval.
            Its times count from the start of this run.
        initial_state: continue from where an earlier run of the same setup ended (its
            ``result.state``) instead of the experiment's start at rest (its settled start,
            :mod:`bunker.sim.settle`, or with ``initial_state: layout`` the layout pose): pose,
            velocities, belt positions, the input filter, the contact states and the integrator's
            memory. The signals' ``t`` then continues from ``initial_state.t`` (their first row is that
            state again).

        record_scene: also return the poses for the 3D scene (``result.scene``, the full model's
            layout, :mod:`bunker.viz.from_result`): the chassis, every element on its belt path and the
            rollers at their unloaded positions in the chassis, turning with the belt (the reduced
            model has no suspension travel).
        allow_short_input: hold a recorded input that ends before the stop time at its last value
            (said in run.json's ``input_description``) instead of raising :class:`InputError`.

    The result's ``state`` (:class:`ReducedState`) is where the run ended.

    Raises:
        DataError: the recorded input is a published file that fails its checksum (before the solve).
        SimulationError: Newton did not converge or the state became non-finite; the message gives the
            simulated time reached.
    """
    wall0 = time.perf_counter()
    exp = setup.experiment
    cfg = setup.reduced
    if cfg is None:
        import dataclasses

        from bunker.spec import load_reduced

        setup = dataclasses.replace(setup, reduced=load_reduced())
        cfg = setup.reduced
    if initial_state is not None:
        _check_state(initial_state, setup)
    t_end = stop_time_of(setup, stop_time)
    from bunker.limits import check_stop_time

    check_stop_time(t_end)  # the grids below grow with t_end: bounded before they are allocated
    if sprocket_input is None:  # a published recording must match the manifest's checksum
        from bunker.published import recorded_input_path, verify_published

        rec = recorded_input_path(exp, data_dir, input_source)
        if rec is not None:
            verify_published(rec)
    sensor = sinkage_element(setup)
    h = cfg.step_size
    hmin, nlev, stride, rec_stride = _tick_grid(setup)
    dt_out = exp.output_interval
    nticks = int(math.ceil(t_end / hmin - 1e-9))
    from bunker.reduced.belt import belt_path

    t_b = time.perf_counter()
    path = belt_path(setup, belt_file)
    t_belt = time.perf_counter() - t_b
    rv, P = _model_consts(setup, path)
    sin = (
        sprocket_input
        if sprocket_input is not None
        else select_input(exp, data_dir, input_source, t_end=t_end, allow_short_input=allow_short_input)
    )
    tk = np.arange(nticks + 1) * hmin
    st0, start_info = start_state(setup, path, initial_state, belt_file)
    belt0 = np.zeros(2) if st0 is None else np.asarray(st0.belt, float)
    w0 = None if st0 is None else np.asarray(st0.motor_speed, float)
    s_belt, u_belt, spr, motor_end = belt_drive(setup, rv, sin, tk, t_end + 0.1, belt0, w0)
    ne = setup.vehicle.track.n
    r0, R0, nu0, st_c, mem, t_start = _start_arrays(setup, path, rv, st0)
    trial = te.point_states(2 * ne)
    committed = te.PointStates(*st_c, np.zeros((2 * ne, 4)))
    out = np.zeros((nticks // rec_stride + 2, rm.N_OUT))
    stats = np.zeros(rm.N_STATS, np.int64)
    settings = newton_settings(cfg)
    body = rm.Body(float(rv.mass), np.ascontiguousarray(rv.inertia), np.asarray(GRAVITY_W, float))
    drive = rm.Drive(s_belt, u_belt, spr)
    recording = rm.Recording(np.asarray(setup.vehicle.chassis.reference_point, float), sensor)
    start = (r0, np.ascontiguousarray(R0), nu0, body, drive, P, committed, trial, rm.scratch(), recording)
    # load (or compile) the numba core outside the timed solve: a zero-step run of the same types
    t_c = time.perf_counter()
    rm.integrate(
        rm.Grid(hmin, nlev, 0, stride), *start, settings, np.zeros((2, rm.N_OUT)), np.zeros_like(stats),
        mem.copy(),
    )  # fmt: skip
    t_compile = time.perf_counter() - t_c
    t_build = time.perf_counter() - wall0 - t_compile - t_belt
    t0 = time.perf_counter()
    nsamp = rm.integrate(rm.Grid(hmin, nlev, nticks, rec_stride), *start, settings, out, stats, mem)
    wall_solve = time.perf_counter() - t0
    if stats[3] >= 0:
        raise SimulationError(
            f"experiment {exp.name} (reduced model): Newton did not converge at t = {stats[3] * hmin:.4f} s "
            f"(smallest step {hmin} s, {cfg.max_iterations} iterations; {cfg.source})"
        )
    data = out[:nsamp]
    on_grid = np.round(data[:, 0] / hmin).astype(np.int64) % stride == 0  # the output grid's rows
    if not np.all(np.isfinite(data)):
        raise SimulationError(f"experiment {exp.name} (reduced model): non-finite state in the outputs")
    geometry = track_geometry(setup.vehicle, rv.pitch_radius)
    rows = np.concatenate([data[:, 1:], track_soil_approximation(data[:, 1:], setup.vehicle, rv)], axis=1)
    # the signals read the output grid's samples only (they do not depend on the sensors' sample interval)
    signals = signals_table(data[on_grid, 0], rows[on_grid], sin, dt_out, t_end, geometry=geometry)
    samples = TruthSamples(np.round(data[:, 0] + t_start, 12), rows, rec_stride * hmin)
    if st0 is not None:
        signals["t"] = np.round(signals["t"].to_numpy() + t_start, 10)
        # continue the unwrapped yaw of the run this one continues
        turns = np.round((float(st0.yaw) - float(signals["yaw"].iloc[0])) / (2 * np.pi))
        signals["yaw"] = signals["yaw"].to_numpy() + 2 * np.pi * turns
    state = ReducedState(
        t=t_start + nticks * hmin,
        r=mem[rm.MEM_R : rm.MEM_R + 3].copy(),
        R=mem[rm.MEM_ROT : rm.MEM_ROT + 9].reshape(3, 3).copy(),
        nu=mem[rm.MEM_NU : rm.MEM_NU + 6].copy(),
        belt=s_belt[:, nticks].copy(),
        motor_speed=motor_end,
        contact=tuple(a.copy() for a in committed[:6]),
        memory=mem.copy(),
        setup_key=_setup_key(setup),
        yaw=float(signals["yaw"].iloc[-1]),
    )
    extent = terrain_extent_check(signals, setup.terrain.area, footprint_half_length(setup.vehicle))
    info = {
        "experiment": exp.name,
        "model": "reduced",
        "variant": setup.vehicle.variant,
        "terrain": setup.terrain.name,
        "solver": f"reduced/{Path(cfg.source).stem}",
        "input_source": sin.source,
        "input_description": sin.description,
        "stop_time_s": t_end,
        "start_time_s": t_start,
        "output_interval_s": dt_out,
        "sample_interval_s": rec_stride * hmin,
        "step_size_s": h,
        "min_step_size_s": hmin,
        "wall_time_s": time.perf_counter() - wall0,
        "wall_time_solve_s": wall_solve,
        "wall_time_build_s": t_build,
        "wall_time_compile_s": t_compile,
        "wall_time_belt_path_s": t_belt,
        "belt_path": path.source,
        "real_time_factor": wall_solve / t_end,
        "steps": int(stats[7]),
        "mean_step_size_s": t_end / max(int(stats[7]), 1),
        "newton_iterations": int(stats[2]),
        "residual_evaluations": int(stats[0]),
        "jacobians": int(stats[1]),
        "retried_steps": int(stats[4]),
        "halved_after_newton_failure": int(stats[5]),
        "rejected_steps": int(stats[6]),
        "doubled_steps": int(stats[8]),
        "halved_after_slow_newton": int(stats[9]),
        "total_mass_kg": rv.mass,
        "terrain_area_margin_m": extent,
        "initial_state": start_info["initial_state"],
        "settled_start": start_info,
        "overrides": list(setup.overrides),
        "parameter_files": sorted({*(str(p) for p in setup.files), str(cfg.source)}),
        "params": setup.params_info("reduced"),
        "versions": _versions(),
    }
    scene = None
    if record_scene:
        scene = _scene(setup, rv, data[on_grid], s_belt, stride, t_start)
    return Result(signals=signals, info=info, state=state, scene=scene, samples=samples)


def _tick_grid(setup: Setup) -> tuple[float, int, int, int]:
    """The compiled core's time grid of a setup (``setup.reduced`` set).

    Returns:
        (hmin, levels, stride, rec_stride): the smallest step [s] (the tick), the step levels (largest
        step hmin 2^levels), the output interval and the truth's sample interval in ticks.

    Raises:
        SpecError: the smallest step below the terrain law's rate delay, or a largest step that does not
            divide the output interval.
    """
    cfg = setup.reduced
    exp = setup.experiment
    h = cfg.step_size
    hmin = cfg.min_step_size
    delay = setup.vehicle.terrain_contact.rate_delay
    if hmin < delay * (1 - 1e-12):
        raise SpecError(
            f"{cfg.source}: min_step_size_s = {hmin} is below the rate delay {delay} s of the terrain law "
            "(the reduced model takes the delayed values from the previous step)"
        )
    nlev = int(round(math.log2(h / hmin)))
    dt_out = exp.output_interval
    stride_h = max(1, int(round(dt_out / h)))
    if abs(stride_h * h - dt_out) > 1e-9 * dt_out:
        raise SpecError(
            f"{cfg.source}: step_size_s = {h} must divide the output interval {dt_out} s of {exp.name}"
        )
    stride = stride_h * 2**nlev  # in ticks of hmin
    sub = _samples_per_output(stride, dt_out, truth_sample_interval(setup))
    rec_stride = stride // sub  # the truth is recorded every rec_stride ticks reached by a step
    return hmin, nlev, stride, rec_stride


def newton_settings(cfg) -> rm.Settings:
    """The compiled core's Newton and step-size settings from ``setup.reduced``."""
    return rm.Settings(
        max_iterations=int(cfg.max_iterations),
        iterations_before_refresh=int(cfg.iterations_before_refresh),
        broyden=bool(cfg.broyden),
        tolerance_velocity=float(cfg.tolerance_velocity),
        tolerance_angular=float(cfg.tolerance_angular),
        fd_velocity=float(cfg.fd_velocity),
        fd_angular=float(cfg.fd_angular),
        error_velocity=float(cfg.error_velocity),
        error_angular=float(cfg.error_angular),
    )


def start_state(setup: Setup, path, initial_state: ReducedState | None, belt_file: Path | None) -> tuple:
    """Where a run starts: ``initial_state``, else the settled start or None (the layout pose).

    Returns:
        (state, start_info): the :class:`ReducedState` continued from (None: the layout pose, at rest)
        and run.json's ``settled_start`` block (``initial_state``: layout or settled, and the cache).
    """
    start_info = {"initial_state": "layout"}
    st0 = initial_state
    if st0 is None and setup.experiment.initial_state == "settled":
        # the settled start (bunker.sim.settle): a pre-roll at rest, continued from at t = 0
        from bunker.sim.settle import reduced_settled_state

        st0, start_info = reduced_settled_state(setup, path, belt_file)
        start_info = {"initial_state": "settled", **start_info}
    return st0, start_info


def belt_drive(setup: Setup, rv, sin: SprocketInput, tk: np.ndarray, t_filter: float, belt0, w0) -> tuple:
    """The belt drive at the ticks ``tk`` [s]: the 50 Hz motor filter of the reference ``sin``.

    Args:
        sin: reference sprocket speeds [rad/s], times from the start of the interval [s].
        tk: tick times from the start [s] (n,); t_filter: the filter's table end [s] (>= tk[-1]; its
            values do not depend on it).
        belt0: belt coordinate per side at the start (SIDES order) [m] (2,).
        w0: filtered motor speed per side at the start (SIDES order) [rad/s] (2,), or None: at rest at
            the reference's first value.

    Returns:
        (belt position [m], belt speed [m/s], sprocket speeds right/left [rad/s], each (2, n); motor
        speed per side at tk[-1] [rad/s] (2,)).
    """
    wc = setup.vehicle.drive.filter_omega
    n = tk.shape[0]
    belt = rv.belt_sign * rv.sprocket_radius * rv.drive_ratio
    s_belt = np.zeros((2, n))
    u_belt = np.zeros((2, n))
    spr = np.zeros((2, n))
    motor_end = np.zeros(2)
    for i, side in enumerate(("left", "right")):  # bunker.spec.SIDES order
        w0_i = None if w0 is None else float(w0[i])
        d = filter_drive(sin.t, getattr(sin, side), wc, t_filter, w0=w0_i)
        s_belt[i] = belt * np.interp(tk, d.t, d.angle) + float(belt0[i])
        u_belt[i] = belt * np.interp(tk, d.t, d.speed)
        spr[1 - i] = rv.drive_ratio * np.interp(tk, d.t, d.speed)  # outputs: right, left
        motor_end[i] = float(np.interp(tk[-1], d.t, d.speed))
    return s_belt, u_belt, spr, motor_end


def _start_arrays(setup: Setup, path, rv, st0: ReducedState | None) -> tuple:
    """(r0, R0, nu0, contact states, integrator memory, t_start) of a start (None: the layout pose)."""
    ne = setup.vehicle.track.n
    mem = np.zeros(rm.N_MEM)
    if st0 is None:
        from bunker.model.build import initial_chassis_pose  # imports Exudyn: only for the layout pose

        exp = setup.experiment
        origin, R0 = initial_chassis_pose(setup.vehicle, exp.start_rp, exp.yaw)
        # start from the pose in which the belt path is loaded (the full model's rest pose for "settled")
        origin = origin + np.array([0.0, 0.0, path.dz])
        R0 = R0 @ path.R_rel
        r0 = origin + R0 @ rv.com
        nu0 = np.zeros(6)
        st_c = tuple(np.zeros((2 * ne, 4)) for _ in range(6))
        t_start = 0.0
    else:
        r0 = np.array(st0.r, float)
        R0 = np.array(st0.R, float)
        nu0 = np.array(st0.nu, float)
        st_c = tuple(np.array(a, float) for a in st0.contact)
        mem[:] = st0.memory
        t_start = float(st0.t)
    return r0, R0, nu0, st_c, mem, t_start


def _samples_per_output(stride: int, dt_out: float, interval: float) -> int:
    """Truth samples per output interval: the smallest divisor of ``stride`` (output interval in ticks)
    that makes the sample interval no longer than ``interval`` [s] (all of them: every tick)."""
    want = max(1, int(math.ceil(dt_out / interval - 1e-9)))
    for n in range(want, stride + 1):
        if stride % n == 0:
            return n
    return stride


def track_soil_approximation(d: np.ndarray, vehicle, rv: rm.ReducedVehicle) -> np.ndarray:
    """Track-soil forces and sinkage of the reduced model's samples, as the signals' last 8 values.

    The compiled core does not output its contact forces (:mod:`bunker.reduced.model`), so they are
    rebuilt from the rigid body's motion, where soil and gravity are the only external forces: the
    total soil force is m (a - g) (with RP's acceleration for the centre of mass's, which differ by
    the rotation terms only). It is split between the tracks equally along body x and y (an
    approximation: in a turn the tracks' x forces differ), and along body z by the quasi-static roll
    balance about the centre of mass with the forces at the track centre lines on the ground. The
    sinkage of each track is the sensor element's grouser sinkage (the only sinkage the core
    outputs), not the mean over the loaded elements as in the full model.

    Args:
        d: samples (n, 25) in the layout of :func:`bunker.sim.run.signals_table` (without the time).
        vehicle: the vehicle spec; rv: its lumped reduced vehicle.

    Returns:
        (n, 8): left force x, y, z, right force x, y, z (world) [N]; sinkage left, right [m].
    """
    R = d[:, 12:21].reshape(-1, 3, 3)
    F = rv.mass * (d[:, 6:9] - np.asarray(GRAVITY_W, float))
    Fb = np.einsum("nji,nj->ni", R, F)
    tr = vehicle.track
    y_l = vehicle.side_offset("left") - rv.com[1]
    y_r = vehicle.side_offset("right") - rv.com[1]
    h = rv.com[2] - (float(np.min(tr.layout_xz[:, 1])) - 0.5 * tr.thickness)
    fz_l = (-h * Fb[:, 1] - y_r * Fb[:, 2]) / (y_l - y_r)
    left_b = np.stack([0.5 * Fb[:, 0], 0.5 * Fb[:, 1], fz_l], 1)
    right_b = Fb - left_b
    left_w = np.einsum("nij,nj->ni", R, left_b)
    right_w = np.einsum("nij,nj->ni", R, right_b)
    return np.concatenate([left_w, right_w, d[:, 23:25]], axis=1)


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat().reshape(*R.shape[:-2], 4)


def _scene(setup: Setup, rv: rm.ReducedVehicle, data: np.ndarray, s_belt, stride, t_start) -> dict:
    """Scene arrays (see :func:`run`) at the recorded samples (rows of ``data``, one per output tick)."""
    from bunker.conventions import rot_y
    from bunker.spec import SIDES

    vehicle = setup.vehicle
    n_t = data.shape[0]
    R = data[:, 13:22].reshape(n_t, 3, 3)
    rp_c = np.asarray(vehicle.chassis.reference_point, float)
    org = data[:, 1:4] - np.einsum("nij,j->ni", R, rp_c)  # chassis frame origin (world)
    ticks = np.arange(n_t) * stride
    le = vehicle.track.element_length
    ne = vehicle.track.n

    scene = {
        "t": data[:, 0] + t_start,
        "chassis_pos": org,
        "chassis_quat_xyzw": _quat_xyzw(R),
        "elements_pos": {},
        "elements_quat_xyzw": {},
        "rollers_pos": {},
        "rollers_quat_xyzw": {},
    }
    centers = np.array([r.center for r in vehicle.rollers], float)  # (x, z) in C
    radii = np.array([r.radius for r in vehicle.rollers], float)
    for i, side in enumerate(SIDES):
        sig = np.arange(ne)[None, :] + (s_belt[i, ticks] / le)[:, None]  # (T, n) slots
        fl = np.floor(sig)
        f = sig - fl
        k = fl.astype(np.int64) % ne
        pc = rv.slot_p[i][k] + f[..., None] * rv.slot_d[i][k]  # (T, n, 3) in C
        th = rv.slot_th[i][k] + f * rv.slot_dth[i][k]
        scene["elements_pos"][side] = org[:, None, :] + np.einsum("tij,tnj->tni", R, pc)
        scene["elements_quat_xyzw"][side] = _quat_xyzw(np.einsum("tij,tnjk->tnik", R, rot_y(th)))
        off = vehicle.side_offset(side)
        cc = np.stack([centers[:, 0], np.full(len(centers), off), centers[:, 1]], axis=1)  # (R, 3)
        scene["rollers_pos"][side] = org[:, None, :] + np.einsum("tij,rj->tri", R, cc)
        spin = s_belt[i, ticks][:, None] / (rv.belt_sign * radii[None, :])  # rolling with the belt
        scene["rollers_quat_xyzw"][side] = _quat_xyzw(np.einsum("tij,trjk->trik", R, rot_y(spin)))
    return scene
