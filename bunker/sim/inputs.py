"""Sprocket-speed inputs: recorded tables, commanded (V, omega) profiles and the motor filter.

Sign convention: speeds are sprocket rotation rates about the chassis +y (left) axis in rad/s,
positive = forward travel. The published ``.mat`` files already use this sign (the authors negate
them only because their joint axis points to the right, docs/model.md §10.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from bunker.errors import BunkerError
from bunker.spec import ExperimentSpec


class InputError(BunkerError, ValueError):
    """An input file or profile is missing, malformed or contains invalid values."""


@dataclass(frozen=True)
class SprocketInput:
    """Reference sprocket speeds as piecewise-linear tables (rad/s, positive forward).

    Attributes:
        source: "recorded" or "commanded".
        description: where it came from (file or profile).
        t: (n,) breakpoint times [s], non-decreasing (equal times encode steps).
        right, left: (n,) reference speeds [rad/s].
    """

    source: str
    description: str
    t: np.ndarray
    right: np.ndarray
    left: np.ndarray

    def at(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Reference speeds (right, left) at time(s) t [s], linear interpolation, held at the ends."""
        return _interp(t, self.t, self.right), _interp(t, self.t, self.left)


def _interp(t, tp: np.ndarray, vp: np.ndarray):
    """Linear interpolation that honours steps (equal consecutive times: right-continuous)."""
    t_arr = np.asarray(t, float)
    idx = np.searchsorted(tp, t_arr, side="right")
    idx = np.clip(idx, 1, len(tp) - 1) if len(tp) > 1 else np.zeros_like(idx)
    if len(tp) == 1:
        return np.full_like(t_arr, vp[0]) if t_arr.ndim else float(vp[0])
    t0, t1 = tp[idx - 1], tp[idx]
    v0, v1 = vp[idx - 1], vp[idx]
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(t1 > t0, (t_arr - t0) / np.where(t1 > t0, t1 - t0, 1.0), 1.0)
    w = np.clip(w, 0.0, 1.0)
    out = v0 + w * (v1 - v0)
    out = np.where(t_arr <= tp[0], vp[0], out)
    out = np.where(t_arr >= tp[-1], vp[-1], out)
    return out if t_arr.ndim else float(out)


def read_recorded_speeds(path: Path) -> SprocketInput:
    """Read a published ``Fig_XX_speeds.mat`` (variables t, speed0 = right, speed1 = left; rad/s).

    Raises:
        FileNotFoundError: the file does not exist.
        InputError: unreadable file, missing variable, length mismatch, non-finite or non-monotone values,
            naming the file and the variable.
    """
    import scipy.io

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: recorded sprocket-speed file not found")
    try:
        mat = scipy.io.loadmat(path)
    except Exception as exc:  # scipy raises several types for corrupt files
        raise InputError(f"{path}: not a readable MATLAB file ({type(exc).__name__}: {exc})") from None
    arrays = {}
    for var in ("t", "speed0", "speed1"):
        if var not in mat:
            have = ", ".join(k for k in mat if not k.startswith("__"))
            raise InputError(f"{path}: variable {var!r} missing (variables present: {have})")
        a = np.asarray(mat[var], dtype=float).ravel()
        if a.size < 2:
            raise InputError(f"{path}: variable {var!r} has {a.size} samples, need at least 2")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(
                f"{path}: variable {var!r} has non-finite value {float(a[bad[0]])!r} at index {bad[0]}"
            )
        arrays[var] = a
    n = {k: v.size for k, v in arrays.items()}
    if len(set(n.values())) != 1:
        raise InputError(f"{path}: variables t, speed0, speed1 differ in length: {n}")
    t = arrays["t"]
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise InputError(f"{path}: variable 't' is not increasing at index {i + 1} ({t[i]} -> {t[i + 1]})")
    if np.max(np.abs(arrays["speed0"])) > 100 or np.max(np.abs(arrays["speed1"])) > 100:
        raise InputError(f"{path}: speeds above 100 rad/s; expected sprocket speeds in rad/s (wrong unit?)")
    return SprocketInput("recorded", str(path.name), t, arrays["speed0"], arrays["speed1"])


def commanded_speeds(exp: ExperimentSpec) -> SprocketInput:
    """Sprocket speeds from the experiment's commanded profile (firmware mapping for V, omega).

    omega_R,L = (V +- omega B_k/2) / r_k with r_k, B_k from params/firmware.yaml.
    """
    cm = exp.commanded
    if cm.sprocket_right is not None:
        t = np.union1d(cm.sprocket_right[:, 0], cm.sprocket_left[:, 0])
        t = _with_steps(t, cm.sprocket_right, cm.sprocket_left)
        right = _eval_bp(t, cm.sprocket_right)
        left = _eval_bp(t, cm.sprocket_left)
        return SprocketInput("commanded", "sprocket-speed profile", t[:, 0], right, left)
    t = _with_steps(np.union1d(cm.V[:, 0], cm.omega[:, 0]), cm.V, cm.omega)
    V = _eval_bp(t, cm.V)
    w = _eval_bp(t, cm.omega)
    r, B = cm.wheel_radius, cm.track_base
    return SprocketInput(
        "commanded",
        f"(V, omega) profile, firmware r = {r} m, B = {B} m",
        t[:, 0],
        (V + w * B / 2) / r,
        (V - w * B / 2) / r,
    )


def _with_steps(times: np.ndarray, *bps: np.ndarray) -> np.ndarray:
    """Breakpoint grid as (t, side) pairs: side 0 = left limit, 1 = right limit (for steps)."""
    rows = []
    for t in times:
        rows.append((t, 0.0))
        if any(np.sum(bp[:, 0] == t) > 1 for bp in bps):
            rows.append((t, 1.0))
    return np.array(rows)


def _eval_bp(tg: np.ndarray, bp: np.ndarray) -> np.ndarray:
    out = np.empty(len(tg))
    for i, (t, side) in enumerate(tg):
        same = np.flatnonzero(bp[:, 0] == t)
        if same.size:
            out[i] = bp[same[-1] if side else same[0], 1]
        else:
            out[i] = _interp(t, bp[:, 0], bp[:, 1])
    return out


MAX_RECORDED_STEP = 0.5
"""Largest plausible median sample interval of a recorded sprocket-speed table [s] (the published ones
are sampled at 50 Hz; a median step above this means a time axis in ms, us, ...)."""


def check_recorded_coverage(
    sin: SprocketInput, t_end: float, *, allow_short_input: bool = False, where: str | None = None
) -> SprocketInput:
    """Check that a recorded input covers the simulated window [0, t_end] and has a plausible time axis.

    The recording must start at t <= one sample interval and end at t >= t_end - one sample interval
    (the tolerance is the table's median sample interval, 20 ms for the published 50 Hz files). With
    ``allow_short_input`` a recording that ends early is accepted and held at its last value; the
    returned input's description says so. A start after t = 0 and a time axis in the wrong unit are
    errors either way.

    Args:
        sin: a recorded input (from :func:`read_recorded_speeds`).
        t_end: end of the simulated window [s].
        allow_short_input: hold the last recorded value after the recording's end instead of raising.
        where: the file as named in error messages; None: ``sin.description``.

    Returns:
        ``sin`` with the covered span (and any hold) stated in its description.

    Raises:
        InputError: implausible time axis (median sample interval above :data:`MAX_RECORDED_STEP`, a
            start after the first sample interval) or, without ``allow_short_input``, an end before
            ``t_end``; the message names the file and the covered span.
    """
    t = sin.t
    where = where or sin.description
    step = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    span = f"recording covers t = {t[0]:.6g} .. {t[-1]:.6g} s ({t.size} samples, median step {step:.6g} s)"
    if step > MAX_RECORDED_STEP:
        raise InputError(
            f"{where}: variable 't': {span}; a median step above {MAX_RECORDED_STEP} s is "
            f"implausible for a sprocket-speed recording: is the time axis in ms (or another unit than s)?"
        )
    if t[0] > step:
        raise InputError(
            f"{where}: variable 't': {span}, but the simulation starts at t = 0 s; the time axis "
            f"is offset by {t[0]:.6g} s (it must start at 0 s, the simulation's time origin)"
        )
    desc = f"{sin.description}, t = {t[0]:.6g} .. {t[-1]:.6g} s ({t.size} samples)"
    if t[-1] < t_end - step:
        if not allow_short_input:
            raise InputError(
                f"{where}: {span}, shorter than the simulated window 0 .. {t_end:.6g} s; "
                f"shorten the run (stop time <= {t[-1]:.6g} s) or allow holding the last value "
                f"(allow_short_input=True; on the command line --allow-short-input)"
            )
        desc += f", held at its last value from {t[-1]:.6g} s to the stop time {t_end:.6g} s"
    return SprocketInput(sin.source, desc, sin.t, sin.right, sin.left)


def select_input(
    exp: ExperimentSpec,
    data_dir: Path | None,
    source: str = "auto",
    *,
    t_end: float | None = None,
    allow_short_input: bool = False,
) -> SprocketInput:
    """The experiment's input: recorded if its file is in ``data_dir`` (or forced), else commanded.

    A recorded input must cover the simulated window (see :func:`check_recorded_coverage`).

    Args:
        exp: experiment spec.
        data_dir: directory of the published files (None: no recordings available).
        source: "auto" (recorded when available), "recorded" (error if missing) or "commanded".
        t_end: end of the simulated window [s]; None: the experiment's stop time.
        allow_short_input: accept a recording that ends before ``t_end`` and hold its last value.

    Raises:
        InputError: unknown ``source``, no recorded file where one is required, a malformed recording or
            one that does not cover [0, t_end] (naming the file and the covered span).
        FileNotFoundError: ``source="recorded"`` and the file is missing.
    """
    if source not in ("auto", "recorded", "commanded"):
        raise InputError(f"input source {source!r} unknown; valid: auto, recorded, commanded")
    if source == "commanded" or exp.recorded_file is None:
        if source == "recorded":
            raise InputError(f"experiment {exp.name!r} has no recorded input file ({exp.source})")
        return commanded_speeds(exp)
    path = Path(data_dir) / exp.recorded_file if data_dir is not None else None
    if path is None or not path.is_file():
        if source == "recorded":
            raise FileNotFoundError(
                f"{path}: recorded input of {exp.name!r} not found (data directory {data_dir})"
            )
        return commanded_speeds(exp)
    window = float(exp.stop_time if t_end is None else t_end)
    sin = read_recorded_speeds(path)
    return check_recorded_coverage(sin, window, allow_short_input=allow_short_input, where=str(path))


@dataclass(frozen=True)
class FilteredDrive:
    """Motor speed w(t) after the first-order filter and its angle phi(t) on a fine grid.

    dw/dt = (w_ref - w) omega_c, w(0) = w_ref(0), phi(0) = 0 (MSL Speed, exact = false; docs/model.md §4.6).
    """

    t: np.ndarray
    speed: np.ndarray
    angle: np.ndarray

    def speed_at(self, t: float) -> float:
        return float(np.interp(t, self.t, self.speed))

    def angle_at(self, t: float) -> float:
        return float(np.interp(t, self.t, self.angle))


def filter_drive(
    t_bp: np.ndarray,
    w_bp: np.ndarray,
    omega_c: float,
    t_end: float,
    dt: float = 1e-4,
    w0: float | None = None,
) -> FilteredDrive:
    """Exact first-order filter response to a piecewise-linear reference, sampled every dt [s].

    The filter starts at the reference's first value, or at ``w0`` (a run continued from a state).
    """
    if not (omega_c > 0 and math.isfinite(omega_c)):
        raise InputError(f"filter cut-off must be positive, got {omega_c}")
    n = int(math.ceil(t_end / dt)) + 2
    t = np.arange(n) * dt
    u = _interp(t, t_bp, w_bp)
    w = _filter_response(u, omega_c, dt, math.exp(-omega_c * dt), u[0] if w0 is None else float(w0))
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * dt)])
    return FilteredDrive(t, w, phi)


@njit(cache=True)
def _filter_response(u, omega_c, dt, e, w0):
    """w[k + 1] from w[k] over [t_k, t_k+1] with u linear in between (exact), w[0] = w0."""
    n = u.shape[0]
    w = np.empty(n)
    w[0] = w0
    for k in range(n - 1):
        a = (u[k + 1] - u[k]) / dt
        w[k + 1] = u[k + 1] - a / omega_c + (w[k] - u[k] + a / omega_c) * e
    return w
