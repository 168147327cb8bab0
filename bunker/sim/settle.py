"""Settled start: every experiment starts in static equilibrium on its terrain (docs/model.md §11.1).

The initial layout (docs/model.md §11) is not an equilibrium: released 1.5 mm above the ground with a
pre-stretched track, the vehicle drops, pitches and rocks for about a second (0.13 m/s at 0.1-0.2 s)
before it rests. With ``initial_state: settled`` (the experiments' default, ``params/experiments``) a
run first pre-rolls the same vehicle on the experiment's own terrain at its start pose with zero
sprocket input, then starts at t = 0 from the state reached:

* full model: ``solver.settle_time_s`` of the full model from the layout; every ODE2 coordinate and
  velocity, the algebraic and data coordinates (the connectors' turn counters) and the contact
  kernel's states (shear displacements, sinkage and deflection history, times shifted so that the
  pre-roll ends at t = 0) become the run's initial state (:func:`bunker.model.build.set_model_state`);
* reduced model: ``reduced.settled_start.time_s`` of the reduced model with its own, tighter Newton
  tolerances (with the run's tolerance the body at rest keeps a 2-step limit cycle), whose
  :class:`bunker.reduced.ReducedState` the run continues from.

The creep of the pre-roll (the chassis slides about 13 mm back on linoleum while it drops) is removed
by a rigid horizontal move: the start position x, y of RP and the yaw are the experiment's, height,
pitch and roll are the settled ones. What a settled start found (pre-roll time, sinkage of each
track, roller loads, chassis height and pitch, the residual velocity, the creep removed) is run.json's
``settled_start`` block.

Settled states are cached like the reduced mode's belt path: ``$BUNKER_CACHE_DIR`` (default
``~/.cache/bunker``) ``/settled/<model>_<key>.npz``, the key the SHA-256 of everything the state
depends on (:func:`cache_key`): the vehicle, terrain and solver parameter files (the reduced settings
and belt path for the reduced model), the overrides of those sections, the start pose, the pre-roll
settings, the package version and the source of the model code. Files are written atomically; a file
that cannot be read is recomputed with a warning.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bunker.atomic import atomic_path

if TYPE_CHECKING:
    from bunker.reduced.belt import BeltPath

CACHE_FORMAT = 1
"""Version of the cache files' layout (part of the key)."""

MODEL_CODE = {
    "full": ("model", "forces", "conventions.py", "sim/settle.py", "sim/run.py"),
    "reduced": ("reduced", "forces", "model/adapter.py", "conventions.py", "sim/settle.py"),
}
"""Package paths (files or directories of ``*.py``) whose source is part of each model's cache key."""

_CODE: dict[str, str] = {}
"""In-process memo of :func:`code_digest` per model."""

_MEMO: dict[tuple[str, str], tuple] = {}
"""In-process memo of settled states: (model, key) -> (state, info); a few entries."""


def cache_root() -> Path:
    """``$BUNKER_CACHE_DIR``, default ``~/.cache/bunker`` (the belt paths are in its ``reduced/``)."""
    return Path(os.environ.get("BUNKER_CACHE_DIR", Path.home() / ".cache" / "bunker"))


def cache_file(model: str, key: str) -> Path:
    """Where the settled state of ``model`` ("full" or "reduced") with cache key ``key`` is kept."""
    return cache_root() / "settled" / f"{model}_{key}.npz"


def code_digest(model: str) -> str:
    """SHA-256 of the source files of :data:`MODEL_CODE` ``[model]`` (a changed law changes the key)."""
    hit = _CODE.get(model)
    if hit is not None:
        return hit
    root = Path(__file__).resolve().parents[1]
    files: list[Path] = []
    for part in MODEL_CODE[model]:
        p = root / part
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    h = hashlib.sha256()
    for f in files:
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    _CODE[model] = h.hexdigest()
    return _CODE[model]


def cache_key(setup, model: str, extra: bytes = b"") -> str:
    """The cache key of a setup's settled start for ``model`` ("full" or "reduced").

    What it hashes: the setup's parameter files except the experiment file (vehicle, terrain, solver:
    names and contents; the reduced settings file for the reduced model), the overrides of every
    section but ``experiment``, the start pose (RP position [m], yaw [rad]), the package version,
    :data:`CACHE_FORMAT`, the model's source (:func:`code_digest`) and ``extra`` (the reduced model's
    belt path). The experiment's other settings (inputs, stop time, output interval) do not change the
    state at rest.
    """
    import bunker

    h = hashlib.sha256()
    files = [Path(f) for f in setup.files if "experiments" not in Path(f).parts]
    if model == "reduced":
        files.append(Path(setup.reduced.source))
    for f in sorted(files):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    over = [o for o in setup.overrides if not o.strip().startswith("experiment.")]
    exp = setup.experiment
    h.update(json.dumps(over).encode())
    h.update(np.asarray(exp.start_rp, float).tobytes())
    h.update(np.float64(exp.yaw).tobytes())
    h.update(f"{model}|{bunker.__version__}|{CACHE_FORMAT}|{code_digest(model)}".encode())
    h.update(extra)
    return h.hexdigest()[:16]


def _load_npz(file: Path, key: str) -> dict | None:
    """The arrays of a cache file whose stored key is ``key``; None when absent, stale or unreadable."""
    if not file.is_file():
        return None
    try:
        with np.load(file, allow_pickle=False) as d:
            arrays = {k: d[k] for k in d.files}
        if str(arrays.get("key")) != key:
            return None
        arrays["info"] = json.loads(str(arrays["info"]))
        return arrays
    except Exception as exc:  # a truncated or foreign file: recompute
        warnings.warn(
            f"settled start: cache file {file} unreadable ({type(exc).__name__}: {exc}); recomputing",
            stacklevel=3,
        )
        return None


def _save_npz(file: Path, key: str, arrays: dict[str, np.ndarray], info: dict) -> None:
    file.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(file) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, key=np.array(key), info=np.array(json.dumps(info)), **arrays)


def _memo(model: str, key: str, value=None):
    if value is None:
        return _MEMO.get((model, key))
    if len(_MEMO) >= 8:
        _MEMO.clear()
    _MEMO[(model, key)] = value
    return value


def _zero_input():
    from bunker.sim.inputs import SprocketInput

    z = np.zeros(1)
    return SprocketInput("commanded", "settled start: zero input", z, z, z)


def _layout_setup(setup, reduced=None):
    exp = dataclasses.replace(setup.experiment, initial_state="layout")
    if reduced is None:
        return dataclasses.replace(setup, experiment=exp)
    return dataclasses.replace(setup, experiment=exp, reduced=reduced)


def _yaw(R: np.ndarray) -> float:
    return float(math.atan2(R[1, 0], R[0, 0]))


def _residual_speeds(t: np.ndarray, d: np.ndarray, window: float) -> dict:
    """RP speed (3D) and chassis angular speed at the end, and their maxima over the last ``window`` s."""
    v = np.linalg.norm(d[:, 3:6], axis=1)
    w = np.linalg.norm(d[:, 9:12], axis=1)
    late = t >= t[-1] - window - 1e-9
    return {
        "speed_m_s": float(v[-1]),
        "angular_speed_rad_s": float(w[-1]),
        "window_s": window,
        "max_speed_m_s": float(v[late].max()),
        "max_angular_speed_rad_s": float(w[late].max()),
    }


def _track_sinkage(sinkage: np.ndarray, n: int) -> dict:
    """Mean sinkage of each track's loaded elements (any point below the surface) and the largest [m].

    Args:
        sinkage: committed soil sinkage of every point (2 n, 4), sides in :data:`bunker.spec.SIDES` order.
        n: elements per track.
    """
    from bunker.spec import SIDES

    out: dict = {"mean": {}, "max": {}}
    z = np.maximum(np.asarray(sinkage, float), 0.0)
    for k, side in enumerate(SIDES):
        zs = z[k * n : (k + 1) * n]
        loaded = np.any(zs > 0.0, axis=1)
        out["mean"][side] = float(zs[loaded].mean()) if np.any(loaded) else 0.0
        out["max"][side] = float(zs.max())
    return out


def _failed(setup, model: str, T: float, exc: Exception):
    from bunker.sim.run import SimulationError

    return SimulationError(
        f"experiment {setup.experiment.name}: the settled start's pre-roll ({model} model, {T} s at zero "
        f"input from the layout) failed: {exc}; `--set experiment.initial_state=layout` starts without it"
    )


# ---- full model ----------------------------------------------------------------------------------


def _pre_roll_full(setup):
    """Run the full model at zero input from the layout for ``solver.settle_time_s``, move the state
    back to the start pose. Returns (ModelState, info)."""
    from bunker.model.adapter import NC
    from bunker.model.build import model_state, moved_state
    from bunker.sim.run import Integration, SimulationError, prepare, track_soil_truth
    from bunker.spec import SIDES

    wall0 = time.perf_counter()
    T = float(setup.solver.settle_time)
    s = _layout_setup(setup)
    built, _sin, _drives, _t = prepare(s, None, "commanded", T, sprocket_input=_zero_input())
    integ = Integration(built, s, T)
    try:
        integ.solve_all()
    except SimulationError as exc:
        raise _failed(setup, "full", T, exc) from None
    t, d = integ.samples()
    mbs, ovt = built.mbs, integ._ovt
    rp = list(setup.vehicle.chassis.reference_point)
    p = np.asarray(mbs.GetObjectOutputBody(built.chassis, ovt.Position, localPosition=rp))
    R = np.asarray(mbs.GetObjectOutputBody(built.chassis, ovt.RotationMatrix, localPosition=[0, 0, 0]))
    R = R.reshape(3, 3)
    exp = setup.experiment
    start = np.asarray(exp.start_rp, float)
    dyaw = float(exp.yaw) - _yaw(R)
    shift = np.array([start[0] - p[0], start[1] - p[1], 0.0])
    state = moved_state(built, model_state(built), p, dyaw, shift)
    # the kernel's clock: the pre-roll ends at t = 0 of the run (committed time, rate-delay history)
    state.kernel["committed_time"] -= T
    state.kernel["history.time"] -= T
    kernel = built.kernel
    truth = track_soil_truth(kernel)
    f = np.asarray(kernel.residual).reshape(-1, NC)
    ne, nr = kernel.model.n_elements, kernel.model.n_rollers
    loads = {}
    for k, side in enumerate(SIDES):
        base = k * (ne + nr) + ne
        loads[side] = {
            r.name: float(np.linalg.norm(f[base + i, :3])) for i, r in enumerate(setup.vehicle.rollers)
        }
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    roll = float(math.atan2(R[2, 1], R[2, 2]))
    sink = _track_sinkage(kernel.dZ_c, ne)
    info = {
        "pre_roll_s": T,
        "sinkage_m": sink["mean"],
        "max_sinkage_m": sink["max"],
        "roller_loads_N": loads,
        "track_force_z_N": {"left": float(truth[2]), "right": float(truth[5])},
        "chassis_height_m": float(p[2]),
        "chassis_drop_m": float(start[2] - p[2]),
        "pitch_rad": pitch,
        "roll_rad": roll,
        "residual": _residual_speeds(t, d, 0.1),
        "creep_removed": {"x_m": float(-shift[0]), "y_m": float(-shift[1]), "yaw_rad": float(-dyaw)},
        "pre_roll_wall_time_s": time.perf_counter() - wall0,
    }
    return state, info


def full_settled_state(setup) -> tuple:
    """The settled state of a setup's full model (cached) and its summary.

    Returns:
        tuple: the :class:`bunker.model.build.ModelState` at the start pose and the info dict (the
        ``settled_start`` block of run.json without ``initial_state``).
    """
    from bunker.model.build import ModelState

    key = cache_key(setup, "full")
    hit = _memo("full", key)
    if hit is not None:
        return hit[0], {**hit[1], "cache": "memory"}
    file = cache_file("full", key)
    d = _load_npz(file, key)
    if d is not None:
        kern = {k[len("kernel.") :]: v for k, v in d.items() if k.startswith("kernel.")}
        state = ModelState(d["ode2"], d["ode2_t"], d["ode1"], d["ae"], d["data"], kern)
        _memo("full", key, (state, {**d["info"], "cache_file": str(file)}))
        return state, {**d["info"], "cache_file": str(file), "cache": "file"}
    state, info = _pre_roll_full(setup)
    arrays = {n: getattr(state, n) for n in ("ode2", "ode2_t", "ode1", "ae", "data")}
    arrays.update({f"kernel.{k}": v for k, v in state.kernel.items()})
    _save_npz(file, key, arrays, info)
    _memo("full", key, (state, {**info, "cache_file": str(file)}))
    return state, {**info, "cache_file": str(file), "cache": "computed"}


def apply_full(model, setup) -> dict:
    """Start an assembled full model of ``setup`` from its settled state; returns the info block.

    Raises:
        ValueError: the cached state does not fit the model (it is then recomputed once).
    """
    from bunker.model.build import set_model_state

    state, info = full_settled_state(setup)
    set_model_state(model, state)
    return {"initial_state": "settled", **info}


# ---- reduced model -------------------------------------------------------------------------------

_REDUCED_ARRAYS = ("r", "R", "nu", "belt", "motor_speed", "memory")


def _pre_roll_reduced(setup, belt_file):
    """Run the reduced model at zero input from its layout pose with the settled start's Newton
    tolerances, move the state back to the start pose. Returns (ReducedState, info)."""
    from bunker.conventions import rot_z
    from bunker.reduced import model as rm
    from bunker.reduced.run import run as run_reduced
    from bunker.sim.run import SimulationError

    wall0 = time.perf_counter()
    cfg = setup.reduced
    T = float(cfg.start_settle_time)
    tight = dataclasses.replace(
        cfg, tolerance_velocity=cfg.start_tolerance_velocity, tolerance_angular=cfg.start_tolerance_angular
    )
    try:
        res = run_reduced(
            _layout_setup(setup, tight),
            None,
            "commanded",
            T,
            belt_file=belt_file,
            sprocket_input=_zero_input(),
        )
    except SimulationError as exc:
        raise _failed(setup, "reduced", T, exc) from None
    st = res.state
    exp = setup.experiment
    sig = res.signals
    last = sig.iloc[-1]
    p = np.array([last.x, last.y, last.z])
    dyaw = float(exp.yaw) - _yaw(st.R)
    Rz = rot_z(dyaw)
    start = np.asarray(exp.start_rp, float)
    shift = np.array([start[0] - p[0], start[1] - p[1], 0.0])
    r = p + Rz @ (st.r - p) + shift
    R = Rz @ st.R
    nu = st.nu.copy()
    nu[:3] = Rz @ nu[:3]
    mem = st.memory.copy()
    mem[rm.MEM_R : rm.MEM_R + 3] = r
    mem[rm.MEM_ROT : rm.MEM_ROT + 9] = R.ravel()
    mem[rm.MEM_NU : rm.MEM_NU + 3] = nu[:3]
    mem[rm.MEM_NUPREV : rm.MEM_NUPREV + 3] = Rz @ mem[rm.MEM_NUPREV : rm.MEM_NUPREV + 3]
    state = dataclasses.replace(st, t=0.0, r=r, R=R, nu=nu, memory=mem, yaw=float(exp.yaw))
    rp_w = p + shift  # RP after the move [m]
    sink = _track_sinkage(st.contact[4], setup.vehicle.track.n)
    t = sig.t.to_numpy()
    v = np.hypot(np.hypot(sig.vx.to_numpy(), sig.vy.to_numpy()), np.gradient(sig.z.to_numpy(), t))
    w = np.linalg.norm(sig[["roll_rate", "pitch_rate", "yaw_rate"]].to_numpy(), axis=1)
    late = t >= t[-1] - 0.1 - 1e-9
    info = {
        "pre_roll_s": T,
        "newton_tolerance_velocity_m_s": cfg.start_tolerance_velocity,
        "newton_tolerance_angular_rad_s": cfg.start_tolerance_angular,
        "sinkage_m": sink["mean"],
        "max_sinkage_m": sink["max"],
        "track_force_z_N": {"left": float(last.track_force_left_z), "right": float(last.track_force_right_z)},
        "roller_loads_N": None,
        "chassis_height_m": float(rp_w[2]),
        "chassis_drop_m": float(start[2] - rp_w[2]),
        "pitch_rad": float(last.pitch),
        "roll_rad": float(last.roll),
        "residual": {
            "speed_m_s": float(v[-1]),
            "angular_speed_rad_s": float(w[-1]),
            "window_s": 0.1,
            "max_speed_m_s": float(v[late].max()),
            "max_angular_speed_rad_s": float(w[late].max()),
        },
        "creep_removed": {"x_m": float(-shift[0]), "y_m": float(-shift[1]), "yaw_rad": float(-dyaw)},
        "pre_roll_wall_time_s": time.perf_counter() - wall0,
    }
    return state, info


def reduced_settled_state(setup, path: BeltPath, belt_file: Path | None = None) -> tuple:
    """The settled start of a setup's reduced model on belt path ``path`` (cached) and its summary.

    Args:
        path: the run's :class:`bunker.reduced.belt.BeltPath` (part of the key).
        belt_file: passed to the pre-roll's run (where the belt path is read from).

    Returns:
        tuple: the :class:`bunker.reduced.ReducedState` at t = 0 at the start pose and the info dict.
    """
    from bunker.reduced.run import ReducedState, _setup_key

    extra = b"".join(np.asarray(a, float).tobytes() for a in (path.p, path.th, path.dz, path.R_rel))
    key = cache_key(setup, "reduced", extra)
    hit = _memo("reduced", key)
    if hit is not None:
        return hit[0], {**hit[1], "cache": "memory"}
    file = cache_file("reduced", key)
    d = _load_npz(file, key)
    if d is not None:
        try:
            state = ReducedState(
                t=0.0,
                **{k: np.array(d[k], float) for k in _REDUCED_ARRAYS},
                contact=tuple(np.array(d[f"contact{i}"], float) for i in range(6)),
                setup_key=_setup_key(setup),
                yaw=float(d["yaw"]),
            )
        except KeyError as exc:
            warnings.warn(f"settled start: cache file {file} lacks {exc}; recomputing", stacklevel=2)
        else:
            _memo("reduced", key, (state, {**d["info"], "cache_file": str(file)}))
            return state, {**d["info"], "cache_file": str(file), "cache": "file"}
    state, info = _pre_roll_reduced(setup, belt_file)
    arrays = {k: np.asarray(getattr(state, k), float) for k in _REDUCED_ARRAYS}
    arrays.update({f"contact{i}": a for i, a in enumerate(state.contact)})
    arrays["yaw"] = np.array(state.yaw)
    _save_npz(file, key, arrays, info)
    _memo("reduced", key, (state, {**info, "cache_file": str(file)}))
    return state, {**info, "cache_file": str(file), "cache": "computed"}
