"""Vicon Tracker / Nexus CSV exports of rigid objects.

Layout of one section (the first section of the file is read; it ends at a blank line)::

    Objects                                   <- section line ("Objects", "Trajectories" or "Segments")
    100                                       <- frame rate [Hz]
    ,,Global Angle Bunker:Bunker,,,,,         <- object-name line: a name above each object's first column
    Frame,Sub Frame,RX,RY,RZ,TX,TY,TZ         <- column names
    ,,deg,deg,deg,mm,mm,mm                    <- units: angles deg or rad, positions mm or m
    1,0,0.1,0.2,17.2,1000.0,-2000.0,200.0
    2,0,,,,,,                                 <- empty cells: object occluded in that frame

``t = (Frame - first Frame) / rate`` [s] (clock ``vicon_frames``, its own relative clock domain).
TX, TY, TZ are the object origin in the Vicon world frame (z up). RX, RY, RZ are the object's global
orientation, either as Euler angles ``R = R_x(RX) R_y(RY) R_z(RZ)`` (``rotation="euler_xyz"``, default)
or as a helical (rotation-vector) angle ``RX, RY, RZ = angle * axis`` (``rotation="helical"``), as chosen
in the export settings. Output: x, y, z [m], roll, pitch, yaw [rad] (Z-Y-X, body frame = object frame,
assumed FLU; yaw unwrapped).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from bunker.data.recording import Recording, make_recording, rotation_to_ypr

SECTIONS = ("Objects", "Trajectories", "Segments")
ROTATIONS = ("euler_xyz", "helical")
_ANGLE_UNITS = {"deg": np.pi / 180.0, "rad": 1.0}
_LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}
_FIELDS = ("RX", "RY", "RZ", "TX", "TY", "TZ")


def _clean_name(cell: str) -> str:
    name = cell.strip()
    if name.startswith("Global Angle "):
        name = name[len("Global Angle ") :]
    return name


def _matches(name: str, wanted: str) -> bool:
    parts = {name, *name.split(":")}
    return wanted in parts


def read_vicon_csv(
    path: Path | str, object_name: str | None = None, rotation: str = "euler_xyz"
) -> Recording:
    """Read one object of a Vicon CSV export.

    Args:
        path: the CSV file.
        object_name: object to read, matched against the full name (``Bunker:Bunker``), the subject or
            the segment part; None reads the only object (error when there are several).
        rotation: meaning of RX, RY, RZ: ``euler_xyz`` or ``helical`` (see the module docstring).

    Returns:
        Columns t [s], x, y, z [m], roll, pitch, yaw [rad]; occluded frames appear as gaps.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: malformed header (the message names the line and what was expected), unknown units,
            unknown ``rotation``, several objects and none chosen, or no valid frame.
        KeyError: ``object_name`` is not in the file (the message lists the objects present).
    """
    path = Path(path)
    if rotation not in ROTATIONS:
        raise ValueError(f"rotation must be one of {ROTATIONS}, got {rotation!r}")
    if not path.is_file():
        raise FileNotFoundError(f"Vicon CSV not found: {path}")
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 5:
        raise ValueError(
            f"{path}: too short for a Vicon CSV export ({len(rows)} lines, need a 5-line header)"
        )
    section = rows[0][0].strip() if rows[0] else ""
    if section not in SECTIONS:
        raise ValueError(f"{path}: line 1: expected a section name {SECTIONS}, got {section!r}")
    try:
        rate = float(rows[1][0])
    except (IndexError, ValueError):
        raise ValueError(f"{path}: line 2: expected the frame rate [Hz], got {rows[1]!r}") from None
    if not rate > 0:
        raise ValueError(f"{path}: line 2: frame rate must be positive, got {rate}")
    names_row, cols, units = rows[2], [c.strip() for c in rows[3]], [u.strip() for u in rows[4]]
    if len(cols) < 2 or cols[0] != "Frame" or cols[1] != "Sub Frame":
        raise ValueError(f"{path}: line 4: expected column names starting 'Frame,Sub Frame', got {cols[:2]}")

    objects: dict[str, int] = {}
    for i in range(2, len(cols) - 5):
        if tuple(cols[i : i + 6]) == _FIELDS:
            name = _clean_name(names_row[i]) if i < len(names_row) else ""
            objects[name or f"object{len(objects) + 1}"] = i
    if not objects:
        if {"X", "Y", "Z"} & set(cols):
            raise ValueError(
                f"{path}: section {section!r} holds marker trajectories (X, Y, Z) only; export the object's "
                f"pose (columns {', '.join(_FIELDS)})"
            )
        raise ValueError(f"{path}: line 4: no object with columns {', '.join(_FIELDS)} (got {cols})")
    if object_name is None:
        if len(objects) > 1:
            raise ValueError(f"{path}: several objects {list(objects)}; choose one with object_name")
        name, start = next(iter(objects.items()))
    else:
        found = [(n, i) for n, i in objects.items() if _matches(n, object_name)]
        if not found:
            raise KeyError(f"{path}: object {object_name!r} not found; objects present: {list(objects)}")
        name, start = found[0]

    scale = []
    for k, field in enumerate(_FIELDS):
        u = units[start + k] if start + k < len(units) else ""
        table = _ANGLE_UNITS if field.startswith("R") else _LENGTH_UNITS
        if u not in table:
            raise ValueError(
                f"{path}: line 5: unit {u!r} of column {field} of object {name!r} not allowed; "
                f"allowed: {list(table)}"
            )
        scale.append(table[u])

    data_rows = []
    for lineno, row in enumerate(rows[5:], start=6):
        if not row or all(not c.strip() for c in row):
            break
        try:
            frame = float(row[0])
            vals = [float(c) if c.strip() else np.nan for c in row[start : start + 6]]
        except ValueError:
            raise ValueError(
                f"{path}: line {lineno}: not a number in {row[:2] + row[start : start + 6]}"
            ) from None
        vals += [np.nan] * (6 - len(vals))
        data_rows.append([frame, *vals])
    if not data_rows:
        raise ValueError(f"{path}: no data rows after the header")
    a = np.asarray(data_rows, dtype=float)
    a[:, 1:] *= np.asarray(scale)
    t = (a[:, 0] - a[0, 0]) / rate
    ok = np.isfinite(a[:, 1:]).all(axis=1)
    ypr = np.full((len(a), 3), np.nan)
    if ok.any():
        r = a[ok, 1:4]
        rot = Rotation.from_euler("XYZ", r) if rotation == "euler_xyz" else Rotation.from_rotvec(r)
        ypr[ok] = rotation_to_ypr(rot)
    pos = np.where(ok[:, None], a[:, 4:7], np.nan)
    df = pd.DataFrame(
        {
            "t": t,
            "x": pos[:, 0],
            "y": pos[:, 1],
            "z": pos[:, 2],
            "roll": ypr[:, 2],
            "pitch": ypr[:, 1],
            "yaw": ypr[:, 0],
        }
    )
    n_occluded = int((~ok).sum())
    return make_recording(
        df,
        path=path,
        format="vicon_csv",
        kind="pose",
        stream=name,
        clock="vicon_frames",
        clock_domain=f"relative:{path}",
        notes=[
            f"section {section!r}, {rate:g} Hz, rotation {rotation}",
            f"{n_occluded} occluded frames (empty cells)",
        ],
    )
