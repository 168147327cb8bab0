"""The synthetic twin: a "measurement" made by the model itself at moved parameters (docs/calibration.md).

No measured data of the robot is public, so the calibration is proven on a twin: the model (full or
reduced) runs an experiment with some parameters moved away from their defaults (e.g. the sandy loam's
``kphi`` x 0.6 and ``K`` x 1.8, the roller friction x 1.3), the project's sensor models read the run
(:mod:`bunker.sensors`: IMU white noise, bias random walk; RTK GNSS fixes at 5 Hz, 7 mm + 1 ppm;
sprocket encoders; motion capture when asked for), and the readings are written as a recording in a
real format, a ROS 2 bag (:func:`bunker.data.bag_out.write_run_bag`, the writer of ``bunker simulate
--bag``). Beside it a ``preprocess.yaml`` says how to read it as one reads a field recording, and
``twin.json`` keeps the truth (the moved values). A calibration from the defaults must then find the
moved values again from the recording alone.

Layout of a twin directory (``make_twin(..., out_dir=D)``), the layout of the pipeline's
``data.measured_dir`` (:func:`bunker.steps.config.measured_spec`), so ``D`` is a measured-data directory
as it stands::

    D/<experiment>/<experiment>_twin/  the ROS 2 bag (the recording; MCAP or sqlite3 storage)
    D/<experiment>/preprocess.yaml     the preprocessing options (bunker.data.preprocess)
    D/<experiment>/twin.json           the truth: the moved parameters, seed, model, sensors
    D/truth/<experiment>/              the noise-free run at the moved values (signals.csv, run.json)

The recording holds only what instruments on a robot record: the bag's sensor topics (``/imu/data``,
``/fix``, ``/bunker_status``, and ``/vicon/pose`` with ``sensors`` including ``mocap``); the ground
truth, ``/tf`` and the commands the bag writer adds are left out by ``preprocess.yaml``'s
``bag_topics``. The options are those a user with an outdoor recording would write: the GNSS's ENU
origin is the field's origin (the RTK base surveyed in the field frame,
``params/sensors/gnss.yaml``), the time origin is put where the sprocket encoders' motion onset
matches the onset of the experiment's sprocket input (``sim_onset_time``), and the motor rpm of
``/bunker_status`` is read with the encoders' gear ratio (1 when ``params/`` knows none).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from bunker.errors import ArgumentError

__all__ = [
    "DEFAULT_SENSORS",
    "MEANINGFUL_FLOOR",
    "TWIN_FILE",
    "MovedParameter",
    "held_out_improvement",
    "make_twin",
    "parse_move",
    "read_twin",
    "resolve_moves",
    "twin_bag_name",
]

TWIN_FILE = "twin.json"
"""Name of the truth file of a twin experiment directory."""

DEFAULT_SENSORS = ("imu", "gnss", "encoders")
"""The instruments of an outdoor recording (the paper's Figs 18/20: IMU and RTK GNSS; the status
message's sprocket speeds)."""

_SENSOR_TOPICS = {"imu": "/imu/data", "gnss": "/fix", "mocap": "/vicon/pose", "encoders": "/bunker_status"}

_FACTOR = re.compile(r"^\s*[x*]\s*(?P<f>[-+0-9.eE]+)\s*$")


@dataclass(frozen=True)
class MovedParameter:
    """One parameter of a twin moved away from its default.

    Attributes:
        path: the parameter path (``terrain.soils.sandy_loam.kphi``, the ``--set`` syntax).
        default: its value in the experiment's setup (with the other overrides), in the file's unit.
        value: the twin's value (the truth a calibration should find).
        factor: ``value / default`` when the move was given as a factor (``x0.6``), else None.
    """

    path: str
    default: float
    value: float
    factor: float | None

    @property
    def override(self) -> str:
        """The ``path=value`` override that sets it."""
        return f"{self.path}={self.value!r}"


def parse_move(text: str) -> tuple[str, float | str]:
    """``PATH=VALUE`` or ``PATH=xFACTOR`` (``*FACTOR`` too) of the command line -> (path, move).

    Returns:
        The path and either the value (a float) or the factor as the string ``"x<factor>"``.

    Raises:
        ArgumentError: no ``=``, an empty path, or a value that is neither a number nor ``x<number>``.
    """
    path, sep, rhs = str(text).partition("=")
    path = path.strip()
    if not sep or not path:
        raise ArgumentError(
            f"--move {text!r}: give PATH=VALUE or PATH=xFACTOR (e.g. terrain.soils.sandy_loam.kphi=x0.6)"
        )
    m = _FACTOR.match(rhs)
    if m:
        return path, f"x{_number(m.group('f'), text)!r}"
    return path, _number(rhs, text)


def _number(s: str, where: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise ArgumentError(
            f"--move {where!r}: {s.strip()!r} is not a number (PATH=VALUE or PATH=xFACTOR)"
        ) from None
    if not math.isfinite(v):
        raise ArgumentError(f"--move {where!r}: {s.strip()!r} is not a finite number")
    return v


def resolve_moves(
    experiment: str,
    moved: Mapping[str, float | str],
    variant: str | None = None,
    overrides: Sequence[str] = (),
) -> list[MovedParameter]:
    """The moved parameters of a twin with their defaults and values.

    Args:
        experiment: the experiment name.
        moved: path -> value (a number, the parameter's unit) or factor (``"x0.6"``: 0.6 x the default).
        variant: the vehicle variant (None: the experiment's).
        overrides: other ``section.key=value`` overrides the twin runs with (applied before the moves).

    Returns:
        One :class:`MovedParameter` per path, in the order given.

    Raises:
        ArgumentError: no parameter moved, a move that is neither a number nor ``x<number>``, a
            parameter that is not a number.
        SpecError: an unknown path (the spec's message names the file and the valid keys).
    """
    from bunker.spec import parameter_value

    if not moved:
        raise ArgumentError("make_twin: no parameter moved (give at least one path -> value or factor)")
    out = []
    for path, move in moved.items():
        default = parameter_value(experiment, path, variant, list(overrides))
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise ArgumentError(
                f"make_twin: parameter {path} is {default!r}, not a number; only numbers move"
            )
        if isinstance(move, str):
            m = _FACTOR.match(move)
            if not m:
                raise ArgumentError(f"make_twin: move of {path} {move!r}: give a number or 'x<factor>'")
            factor = _number(m.group("f"), f"{path}={move}")
            out.append(MovedParameter(path, float(default), float(default) * factor, factor))
        elif isinstance(move, bool) or not isinstance(move, (int, float)) or not math.isfinite(move):
            raise ArgumentError(f"make_twin: move of {path} {move!r}: give a finite number or 'x<factor>'")
        else:
            out.append(MovedParameter(path, float(default), float(move), None))
    return out


def twin_bag_name(experiment: str) -> str:
    """The recording's (bag directory's) name in a twin experiment directory."""
    return f"{experiment}_twin"


def make_twin(
    experiment: str,
    moved: Mapping[str, float | str],
    *,
    out_dir: str | Path,
    model: str = "full",
    seed: int = 0,
    noise: bool = True,
    stop_time: float | None = None,
    variant: str | None = None,
    overrides: Sequence[str] = (),
    data_dir: str | Path | None = None,
    input_source: str = "auto",
    sensors: Sequence[str] = DEFAULT_SENSORS,
    storage: str = "mcap",
    log: IO[str] | None = None,
) -> dict[str, Any]:
    """Make the synthetic twin of one experiment: a recording of the model at moved parameters.

    The run (:func:`bunker.steps.simulate.simulate_experiment`) writes ``out_dir/truth/<experiment>/``
    and the bag; the experiment's twin directory ``out_dir/<experiment>/`` (bag, ``preprocess.yaml``,
    ``twin.json``) is written as one set (:func:`bunker.atomic.atomic_dir`): a failure leaves an earlier
    twin as it was.

    Args:
        experiment: the experiment (``params/experiments/<name>.yaml``).
        moved: path -> value or factor (:func:`resolve_moves`), e.g.
            ``{"terrain.soils.sandy_loam.kphi": "x0.6", "vehicle.roller_contact.friction.mu_k": 0.39}``.
        out_dir: the twin directory (a measured-data directory: the module docstring).
        model: ``full`` or ``reduced``: the model that makes the "measurement".
        seed: seed of the sensor noise streams (:class:`bunker.sensors.SensorSuite`).
        noise: sensor noise on (False: ideal sensors).
        stop_time: simulated time [s] (None: the experiment's).
        variant: vehicle variant (None: the experiment's).
        overrides: further ``section.key=value`` overrides of the run (before the moves; e.g. the solver
            settings of a cheaper twin). Sensor settings (``sensors.*``) change the instruments.
        data_dir: the published recordings (the experiment's recorded sprocket input; None: commanded).
        input_source: ``auto``, ``recorded`` or ``commanded``.
        sensors: the instruments the recording keeps, of ``imu``, ``gnss``, ``encoders``, ``mocap``
            (the encoders are needed for the onset alignment).
        storage: the bag's storage, ``mcap`` or ``sqlite3``.
        log: stream for the run's progress (None: silent).

    Returns:
        The content of ``twin.json``: ``experiment``, ``variant``, ``model``, ``seed``, ``noise``,
        ``stop_time_s``, ``input``, ``moved`` (path, default, value, factor each), ``overrides`` (the
        run's, moves last), ``sensors``, ``recording`` (the bag's name), ``preprocess`` (the options
        written), ``truth_dir`` and ``bunker`` (provenance).

    Raises:
        ArgumentError: bad moves, an unknown sensor, no encoders, a bad model name.
        SpecError: an unknown parameter path or a value out of its range.
        BunkerError: the run failed (nothing of the twin directory is written then).
    """
    from bunker.atomic import atomic_write_text
    from bunker.steps.simulate import simulate_experiment
    from bunker.version import provenance

    if model not in ("full", "reduced"):
        raise ArgumentError(f"make_twin: model {model!r} unknown; valid: full, reduced")
    bad = [s for s in sensors if s not in _SENSOR_TOPICS]
    if bad:
        raise ArgumentError(f"make_twin: sensors {bad} unknown; valid: {', '.join(_SENSOR_TOPICS)}")
    if "encoders" not in sensors:
        raise ArgumentError(
            "make_twin: sensors must include encoders (the time origin is their motion onset)"
        )
    moves = resolve_moves(experiment, moved, variant, overrides)
    run_overrides = [*overrides, *(m.override for m in moves)]
    out_dir = Path(out_dir)
    truth_dir = out_dir / "truth" / experiment
    exp_dir = out_dir / experiment
    bag_name = twin_bag_name(experiment)
    with _directory_swap(exp_dir) as tmp:
        info = simulate_experiment(
            experiment,
            variant,
            truth_dir,
            model=model,
            data_dir=data_dir,
            input_source=input_source,
            stop_time=stop_time,
            overrides=run_overrides,
            log=log,
            summary=False,
            bag=tmp / bag_name,
            bag_storage=storage,
            noise=noise,
            seed=seed,
            warn=log,
        )
        options = _preprocess_options(experiment, variant, run_overrides, truth_dir, sensors)
        atomic_write_text(tmp / "preprocess.yaml", _options_yaml(options, experiment, moves))
        doc = {
            "format": "bunker-twin/1",
            "experiment": experiment,
            "variant": info["variant"],
            "model": model,
            "seed": int(seed),
            "noise": bool(noise),
            "stop_time_s": float(info["stop_time_s"]),
            "input": {"source": info["input_source"], "description": info["input_description"]},
            "moved": [asdict(m) for m in moves],
            "overrides": run_overrides,
            "sensors": list(sensors),
            "recording": bag_name,
            "preprocess": options,
            "truth_dir": str(truth_dir),
            "bunker": provenance(),
        }
        atomic_write_text(tmp / TWIN_FILE, json.dumps(doc, indent=2) + "\n")
    return doc


@contextlib.contextmanager
def _directory_swap(target: Path) -> Iterator[Path]:
    """A temporary directory beside ``target`` that replaces it as a whole when the block succeeds.

    The twin's experiment directory holds a bag directory, which :func:`bunker.atomic.atomic_dir`
    (flat output sets) does not take: the new directory is written beside the old one and the two are
    swapped by two renames (the old one is removed after). A failure in the block removes the new one
    and leaves the old one as it was.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(f"{target}: a file is in the place of the twin's directory")
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    try:
        yield tmp
        old = None
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
            os.replace(target, old / target.name)
        try:
            os.replace(tmp, target)
        except OSError:
            if old is not None:
                os.replace(old / target.name, target)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _preprocess_options(
    experiment: str, variant: str | None, overrides: Sequence[str], truth_dir: Path, sensors: Sequence[str]
) -> dict[str, Any]:
    """The options of :func:`bunker.data.preprocess.preprocess` for the twin's bag (module docstring)."""
    import pandas as pd

    from bunker.data.preprocess import DEFAULT_ONSET_THRESHOLDS, PreprocessOptions
    from bunker.data.sync import find_onset
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, list(overrides))
    gnss = setup.sensors.gnss
    enc = setup.sensors.encoders
    sig = pd.read_csv(truth_dir / "signals.csv")
    # the sprocket speeds the encoders measure, of the run: the motor's response to the input (its speed
    # filter), which the soil changes only through the load on that filter
    ref = np.fmax(np.abs(sig["sprocket_right"].to_numpy(float)), np.abs(sig["sprocket_left"].to_numpy(float)))
    defaults = PreprocessOptions()
    threshold = DEFAULT_ONSET_THRESHOLDS["sprocket"]
    try:
        onset = find_onset(
            sig["t"].to_numpy(float), ref, threshold, min_duration=defaults.onset_min_duration_s
        )
    except ValueError as exc:
        raise ArgumentError(
            f"make_twin {experiment}: the sprocket speeds have no motion onset up to "
            f"{float(sig['t'].iloc[-1]):g} s, so the recording's time origin cannot be aligned ({exc}); "
            "simulate longer"
        ) from None
    return {
        "bag_topics": [_SENSOR_TOPICS[s] for s in _SENSOR_TOPICS if s in sensors],
        "gear_ratio": float(enc.motor_gear_ratio) if enc.motor_gear_ratio else 1.0,
        "gnss_origin": [float(gnss.origin_lat_deg), float(gnss.origin_lon_deg), float(gnss.origin_alt_m)],
        "sim_onset_time": round(float(onset), 6),
        "onset_signal": "sprocket",
    }


def _options_yaml(options: Mapping[str, Any], experiment: str, moves: Sequence[MovedParameter]) -> str:
    """``preprocess.yaml`` of a twin: the options, with a header saying what made the recording."""
    head = [
        f"# Preprocessing of the synthetic twin of {experiment} (bunker.calibrate.twin, truth: {TWIN_FILE}):",
        "# the sensor topics only, GNSS ENU about the field origin (params/sensors/gnss.yaml), t = 0 where",
        "# the encoders' motion onset matches the onset of the experiment's sprocket input.",
    ]
    body = [f"{k}: {json.dumps(v)}" for k, v in options.items()]
    return "\n".join(head + body) + "\n"


def read_twin(path: str | Path) -> dict[str, Any]:
    """The ``twin.json`` of a twin experiment directory (or the file itself).

    Raises:
        ArgumentError: no such file, or not a twin file (naming the path).
    """
    p = Path(path)
    f = p / TWIN_FILE if p.is_dir() else p
    if not f.is_file():
        raise ArgumentError(f"{f}: no twin file (bunker twin writes <out>/<experiment>/{TWIN_FILE})")
    try:
        doc = json.loads(f.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise ArgumentError(f"{f}: not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != "bunker-twin/1":
        raise ArgumentError(f"{f}: not a twin file (format bunker-twin/1)")
    return doc


MEANINGFUL_FLOOR = 0.1
"""A signal is meaningful for an experiment when its noise floor (the TIC of the twin's noise-free run
against the measurement) is below this. fig18 turns on the spot at ~0.02 m/s: its ``vx``, ``vy`` and
``speed`` are the GNSS noise (floor 0.4-0.6 on 15 s) and only its yaw rate (floor ~0.003) tells."""


def held_out_improvement(
    before: Mapping[str, float],
    after: Mapping[str, float],
    floor: Mapping[str, float],
    limit: float = MEANINGFUL_FLOOR,
) -> dict[str, Any]:
    """Whether fitted values improve an experiment the fit did not see (docs/calibration.md).

    Improved means: the sum of TIC^2 over the experiment's meaningful signals (noise floor below
    ``limit``) is lower with the fitted values than with the defaults. The other signals are reported
    but do not count: their TIC measures the sensor noise, not the model.

    Args:
        before: signal -> TIC at the defaults.
        after: signal -> TIC at the fitted values.
        floor: signal -> the noise floor (TIC of the noise-free truth against the measurement).
        limit: the noise floor below which a signal is meaningful [-].

    Returns:
        ``meaningful`` (signals, in ``before``'s order), ``sum_tic2_before``, ``sum_tic2_after`` and
        ``improved`` (False when no signal is meaningful).

    Raises:
        ArgumentError: a signal of ``before`` without a TIC after or a floor.
    """
    missing = [c for c in before if c not in after or c not in floor]
    if missing:
        raise ArgumentError(f"held-out improvement: no TIC after or no noise floor for {missing}")
    meaningful = [c for c in before if float(floor[c]) < limit]
    b = float(sum(float(before[c]) ** 2 for c in meaningful))
    a = float(sum(float(after[c]) ** 2 for c in meaningful))
    return {
        "meaningful": meaningful,
        "sum_tic2_before": b,
        "sum_tic2_after": a,
        "improved": bool(meaningful) and a < b,
    }
