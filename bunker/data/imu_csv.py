"""IMU logs as CSV with declared units, converted to SI once.

The first row names the columns. Units are **required** and declared in one of three ways (checked in
this order; declaring a column's unit twice with different values is an error):

1. in the header, as ``ax [g]`` or ``ax (g)``;
2. in a units row right below the header (every non-empty cell non-numeric), e.g. ``s,g,g,g,deg/s,...``;
3. in a sidecar YAML ``<stem>.units.yaml`` beside the file: ``units: {ax: g, gz: deg/s, t: s}`` and
   optionally ``frame: FLU`` or ``FRD`` and ``columns: {file column: project name}``.

Recognised columns (case-insensitive): time ``t``/``time``/``timestamp``/``stamp``; accelerations
``ax, ay, az`` (also ``acc_x``, ``accel_x``, ``imu_ax``...); angular rates ``gx, gy, gz`` (also
``gyro_x``, ``wx``, ``imu_gx``...); optional attitude ``roll, pitch, yaw``. Other columns are ignored.
Allowed units: time s, ms, us, ns; acceleration g (9.80665 m/s^2), m/s^2; rate deg/s, rad/s; angle deg,
rad. The authors' IMU logs acceleration in g and rates in deg/s.

Axes: ``FLU`` (x forward, y left, z up; REP-103, the project body frame) is the default; ``FRD`` (x forward,
y right, z down) is converted by negating y and z, and the attitude by negating pitch and yaw (Z-Y-X
angles of a NED-referenced FRD attitude expressed as a z-up FLU attitude). Output columns: imu_ax..imu_az
[m/s^2, specific force, +9.81 on imu_az at rest], imu_gx..imu_gz [rad/s], roll, pitch, yaw [rad, pitch
positive nose down]. Times larger than 1e8 s are taken as UNIX epoch (clock domain ``epoch``),
otherwise the file has its own relative clock.

An IMU mounted rotated from the body frame (``mount``, :class:`bunker.data.frames.ImuMount`; in
``bunker preprocess`` the options ``imu_mount_rpy_deg``, ``imu_mount_xyz_m`` and ``imu_accel_sign``) has
its columns turned into the body frame after the FLU/FRD conversion (:func:`bunker.data.frames.apply_mount`).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.conventions import G_N
from bunker.data.frames import ImuMount, mount_recording
from bunker.data.recording import CLOCK_EPOCH, Recording, binary_content, make_recording
from bunker.yamlio import YamlError, read_yaml

FRAMES = ("FLU", "FRD")

_ALIASES: dict[str, tuple[str, ...]] = {
    "t": ("t", "time", "timestamp", "stamp", "time_s"),
    "imu_ax": ("ax", "acc_x", "accel_x", "imu_ax", "accx", "a_x"),
    "imu_ay": ("ay", "acc_y", "accel_y", "imu_ay", "accy", "a_y"),
    "imu_az": ("az", "acc_z", "accel_z", "imu_az", "accz", "a_z"),
    "imu_gx": ("gx", "gyro_x", "wx", "imu_gx", "gyrx", "omega_x", "w_x"),
    "imu_gy": ("gy", "gyro_y", "wy", "imu_gy", "gyry", "omega_y", "w_y"),
    "imu_gz": ("gz", "gyro_z", "wz", "imu_gz", "gyrz", "omega_z", "w_z"),
    "roll": ("roll",),
    "pitch": ("pitch",),
    "yaw": ("yaw", "heading"),
}
_QUANTITY = {
    "t": "time",
    "imu_ax": "accel",
    "imu_ay": "accel",
    "imu_az": "accel",
    "imu_gx": "rate",
    "imu_gy": "rate",
    "imu_gz": "rate",
    "roll": "angle",
    "pitch": "angle",
    "yaw": "angle",
}
_UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "accel": {"g": G_N, "m/s^2": 1.0, "m/s2": 1.0, "m s-2": 1.0},
    "rate": {"deg/s": np.pi / 180.0, "dps": np.pi / 180.0, "rad/s": 1.0},
    "angle": {"deg": np.pi / 180.0, "rad": 1.0},
}
_LIKELY_ACCEL_UNITS = {"m/s^2": 1.0, "g": G_N, "mg": G_N * 1e-3}
"""Units an accelerometer column may really be in, for the hint of :func:`check_gravity` [m/s^2 per unit]."""

GRAVITY_TOLERANCE = 0.3
"""Allowed relative deviation of the at-rest specific-force magnitude from g [-]."""

REST_RATE = 0.05
"""Angular-rate magnitude below which an IMU sample counts as at rest [rad/s]."""

_HEADER_UNIT = re.compile(r"^\s*(?P<name>[^\[\(]+?)\s*[\[\(](?P<unit>[^\]\)]*)[\]\)]\s*$")


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def sidecar_path(path: Path) -> Path:
    """Path of the units sidecar of an IMU CSV: ``<stem>.units.yaml`` beside it."""
    return path.with_name(path.stem + ".units.yaml")


def check_gravity(out: pd.DataFrame, path: Path, units: dict[str, str]) -> float | None:
    """Check the at-rest specific-force magnitude against gravity, naming the likely unit error.

    At rest (|gyro| < :data:`REST_RATE` where rates are logged, else every sample) the median of
    ``|(imu_ax, imu_ay, imu_az)|`` must be within :data:`GRAVITY_TOLERANCE` of g; a ground vehicle's
    accelerations are small beside g, so a far-off magnitude means a wrong declared unit.

    Args:
        out: converted columns (SI), with imu_ax, imu_ay, imu_az for the check to apply.
        path: the CSV file (for messages).
        units: declared unit of each accelerometer column, by output name (for messages).

    Returns:
        The at-rest median magnitude [m/s^2], or None when the file has not all three accelerations.

    Raises:
        ValueError: the magnitude is off; the message names the file, the declared unit, the magnitude
            and the unit the values look like.
    """
    acc = ["imu_ax", "imu_ay", "imu_az"]
    if not all(c in out for c in acc) or out.empty:
        return None
    mag = np.linalg.norm(out[acc].to_numpy(float), axis=1)
    rates = [c for c in ("imu_gx", "imu_gy", "imu_gz") if c in out]
    rest = np.isfinite(mag)
    if len(rates) == 3:
        still = rest & (np.linalg.norm(out[rates].to_numpy(float), axis=1) < REST_RATE)
        if still.any():
            rest = still
    if not rest.any():
        return None
    m = float(np.median(mag[rest]))
    if abs(m / G_N - 1.0) <= GRAVITY_TOLERANCE:
        return m
    declared = sorted(set(units.values()))
    raw = m / _UNITS["accel"][declared[0]] if len(declared) == 1 else None
    hint = ""
    if raw is not None:
        fits = [u for u, f in _LIKELY_ACCEL_UNITS.items() if abs(raw * f / G_N - 1.0) <= GRAVITY_TOLERANCE]
        if fits:
            hint = f"; the values look like {fits[0]}, not {declared[0]}: fix the declared unit"
        else:
            hint = f"; the values are {m / G_N:.3g} g with the declared unit, no usual unit fits"
    raise ValueError(
        f"{path}: accelerations ax, ay, az (declared unit {', '.join(declared)}): median "
        f"specific-force magnitude at rest {m:.4g} m/s^2, expected gravity {G_N:.4g} m/s^2 "
        f"(+-{GRAVITY_TOLERANCE:.0%}){hint}"
    )


def read_imu_csv(
    path: Path | str, *, frame: str | None = None, repair_time: bool = False, mount: ImuMount | None = None
) -> Recording:
    """Read an IMU CSV log and convert it to SI units and the FLU body frame.

    The time column must be strictly increasing (a clock jumping back is an error naming the line;
    ``repair_time`` sorts instead and reports it, see :func:`bunker.data.recording.check_time_order`),
    and the at-rest specific force must be about 1 g (:func:`check_gravity`).

    Args:
        path: the CSV file.
        frame: axes of the log, ``FLU`` or ``FRD``; None takes the sidecar's ``frame`` or FLU.
        repair_time: sort a non-monotonic time column and drop repeated times instead of raising.
        mount: the IMU frame in the body frame; None: the log's axes are the body axes. The rotation and
            the accelerometer sign are applied here; the lever arm (``mount.xyz_m``) needs the angular
            acceleration and is removed by ``preprocess`` on its time base.

    Returns:
        Columns t [s] and those of imu_ax..imu_gz, roll, pitch, yaw present in the file.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: no time column, a recognised column without a declared unit, a unit not allowed for
            its quantity, conflicting declarations, a non-numeric value, an unknown frame, a time column
            that is not strictly increasing or an at-rest acceleration far from 1 g; the message names
            the file, column (or line) and value.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"IMU CSV not found: {path}")
    binary = binary_content(path)
    if binary is not None:
        raise ValueError(f"{path}: not a text CSV file ({binary})")
    raw = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    if raw.empty and len(raw.columns) == 0:
        raise ValueError(f"{path}: empty file")

    side = sidecar_path(path)
    side_units: dict[str, str] = {}
    side_cols: dict[str, str] = {}
    side_frame = None
    if side.exists():
        try:
            doc = read_yaml(side) or {}
        except YamlError as exc:
            raise ValueError(str(exc)) from None
        unknown = set(doc) - {"units", "frame", "columns"}
        if unknown:
            raise ValueError(f"{side}: unknown keys {sorted(unknown)}; allowed: units, frame, columns")
        side_units = {str(k).strip().lower(): str(v).strip() for k, v in (doc.get("units") or {}).items()}
        side_cols = {str(k).strip().lower(): str(v).strip() for k, v in (doc.get("columns") or {}).items()}
        side_frame = doc.get("frame")
    if frame is not None and side_frame is not None and frame != side_frame:
        raise ValueError(f"{side}: frame {side_frame!r} conflicts with the requested frame {frame!r}")
    frame = frame or side_frame or "FLU"
    if frame not in FRAMES:
        raise ValueError(f"{path}: frame {frame!r} not allowed; allowed: {FRAMES}")

    names: list[str] = []
    header_units: list[str | None] = []
    for col in raw.columns:
        m = _HEADER_UNIT.match(str(col))
        names.append((m["name"] if m else str(col)).strip().lower())
        header_units.append(m["unit"].strip() if m else None)

    row_units: list[str | None] = [None] * len(names)
    data = raw
    if len(raw) and all(not _is_number(v) for v in raw.iloc[0] if v.strip()):
        row_units = [v.strip() or None for v in raw.iloc[0]]
        data = raw.iloc[1:]

    mapping: dict[str, int] = {}
    for i, name in enumerate(names):
        target = side_cols.get(name)
        if target is None:
            target = next((k for k, al in _ALIASES.items() if name in al), None)
        if target is None:
            continue
        if target not in _QUANTITY:
            raise ValueError(f"{side}: column {name!r} mapped to {target!r}; allowed: {sorted(_QUANTITY)}")
        if target in mapping:
            raise ValueError(f"{path}: columns {names[mapping[target]]!r} and {name!r} both give {target}")
        mapping[target] = i
    if "t" not in mapping:
        raise ValueError(f"{path}: no time column (one of {_ALIASES['t']}); columns: {names}")
    if len(mapping) == 1:
        raise ValueError(f"{path}: no IMU column (ax.., gx.., roll/pitch/yaw) among {names}")

    out = pd.DataFrame()
    acc_units: dict[str, str] = {}
    for target, i in mapping.items():
        name = names[i]
        declared = {u for u in (header_units[i], row_units[i], side_units.get(name)) if u}
        if not declared:
            raise ValueError(
                f"{path}: no unit declared for column {name!r}; declare it in the header ('{name} [unit]'), "
                f"in a units row below the header, or in {side.name} (units: {{{name}: ...}})"
            )
        if len(declared) > 1:
            raise ValueError(f"{path}: column {name!r} has conflicting units {sorted(declared)}")
        unit = declared.pop()
        allowed = _UNITS[_QUANTITY[target]]
        if unit not in allowed:
            raise ValueError(
                f"{path}: unit {unit!r} of column {name!r} not allowed for {_QUANTITY[target]}; "
                f"allowed: {list(allowed)}"
            )
        values = pd.to_numeric(data.iloc[:, i].replace("", np.nan), errors="coerce")
        bad = values.isna() & (data.iloc[:, i].str.strip() != "")
        if bad.any():
            row = int(np.nonzero(bad.to_numpy())[0][0])
            raise ValueError(
                f"{path}: column {name!r}: value {data.iloc[row, i]!r} is not a number (data row {row + 1})"
            )
        out[target] = values.to_numpy(dtype=float) * allowed[unit]
        if _QUANTITY[target] == "accel":
            acc_units[target] = unit

    if frame == "FRD":
        for c in ("imu_ay", "imu_az", "imu_gy", "imu_gz", "pitch", "yaw"):
            if c in out:
                out[c] = -out[c]
    if out["t"].isna().any():
        raise ValueError(f"{path}: empty time cells in column {names[mapping['t']]!r}")
    check_gravity(out, path, acc_units)
    t0 = float(out["t"].iloc[0]) if len(out) else 0.0
    epoch = t0 > 1e8
    cols = ["t"] + [c for c in _ALIASES if c != "t" and c in out]
    rec = make_recording(
        out[cols],
        path=path,
        format="imu_csv",
        kind="imu",
        stream=path.name,
        clock="csv_time",
        clock_domain=CLOCK_EPOCH if epoch else f"relative:{path}",
        notes=[f"axes {frame}" + (" converted to FLU" if frame == "FRD" else ""), "units converted to SI"],
        time_column=names[mapping["t"]],
        lines=data.index.to_numpy() + 2,
        repair_time=repair_time,
    )
    return rec if mount is None else mount_recording(rec, mount)
