"""Vicon Tracker / Nexus CSV exports of rigid objects.

Layout of one section (the first section of the file is read; it ends at a blank line)::

    Objects                                   <- section line ("Objects", "Trajectories" or "Segments")
    100                                       <- frame rate [Hz]
    ,,Global Angle Bunker:Bunker,,,,,         <- object-name line: a name above each object's first column
    Frame,Sub Frame,RX,RY,RZ,TX,TY,TZ         <- column names
    ,,deg,deg,deg,mm,mm,mm                    <- units: angles deg or rad, positions mm or m
    1,0,0.1,0.2,17.2,1000.0,-2000.0,200.0
    2,0,,,,,,                                 <- empty cells: object occluded in that frame
    3,0,0,0,0,0,0,0                           <- zeros: occluded too (Vicon's export of a lost object)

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

from bunker.data.recording import Recording, binary_content, make_recording, rotation_to_ypr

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


MAX_SPEED = 10.0
"""Physical bound on the tracked object's speed [m/s] (the Bunker Pro drives at most 1.5 m/s): a pose
the track cannot reach at this speed (plus :data:`JUMP_MARGIN`) is an occlusion."""

JUMP_MARGIN = 0.05
"""Position noise allowed on top of the speed bound [m]."""


def _runs(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """(first, last) times of the runs of True in ``mask``."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return [
        (float(t[a]), float(t[b - 1]))
        for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True)
    ]


def _spans(runs: list[tuple[float, float]], n: int = 5) -> str:
    text = ", ".join(f"{a:.3f}..{b:.3f} s" for a, b in runs[:n])
    return text + (f", ... ({len(runs)} runs)" if len(runs) > n else "")


def _jumps(t: np.ndarray, pos: np.ndarray, ok: np.ndarray, max_speed: float) -> np.ndarray:
    """Frames whose position cannot be reached from the trusted track at ``max_speed`` [m/s].

    The valid frames are cut into segments wherever consecutive frames move faster than the bound; the
    longest segment is trusted, and each other segment is kept when its near end is reachable from the
    last kept frame (walking forward, then backward from the trusted segment), else it is rejected.
    """
    bad = np.zeros(len(t), dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size < 2:
        return bad

    def reachable(a: int, b: int) -> bool:
        dist = float(np.linalg.norm(pos[a] - pos[b]))
        return dist <= max_speed * abs(float(t[a] - t[b])) + JUMP_MARGIN

    step = np.linalg.norm(np.diff(pos[idx], axis=0), axis=1)
    cuts = np.flatnonzero(step > max_speed * np.diff(t[idx]) + JUMP_MARGIN) + 1
    segments = np.split(idx, cuts)
    main = max(range(len(segments)), key=lambda k: len(segments[k]))
    last = segments[main][-1]
    for seg in segments[main + 1 :]:
        if reachable(last, seg[0]):
            last = seg[-1]
        else:
            bad[seg] = True
    first = segments[main][0]
    for seg in reversed(segments[:main]):
        if reachable(seg[-1], first):
            first = seg[0]
        else:
            bad[seg] = True
    return bad


def read_vicon_csv(
    path: Path | str,
    object_name: str | None = None,
    rotation: str = "euler_xyz",
    *,
    max_speed: float = MAX_SPEED,
    repair_time: bool = False,
) -> Recording:
    """Read one object of a Vicon CSV export.

    Occlusions: frames with empty cells, frames whose position is exactly (0, 0, 0) (Vicon exports
    occlusions so) and frames the track cannot reach at ``max_speed`` (a jump away and back, a wrong
    first frame; see :func:`_jumps`) are occluded: they become gaps, and their counts and time spans are in
    ``info.notes``. Frame numbers must increase (a repeated or renumbered frame is an error naming the
    line; ``repair_time`` sorts and drops repeats instead, reported in ``info.time_repair``).

    Args:
        path: the CSV file.
        object_name: object to read, matched against the full name (``Bunker:Bunker``), the subject or
            the segment part; None reads the only object (error when there are several). The preprocess
            option for it is ``vicon_object``.
        rotation: meaning of RX, RY, RZ: ``euler_xyz`` or ``helical`` (see the module docstring).
        max_speed: physical bound on the object's speed [m/s].
        repair_time: sort rows with repeated or decreasing frame numbers instead of raising.

    Returns:
        Columns t [s], x, y, z [m], roll, pitch, yaw [rad]; occluded frames appear as gaps.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: malformed header (the message names the line and what was expected), unknown units,
            unknown ``rotation``, several objects and none chosen, frame numbers not increasing, or no
            valid frame.
        KeyError: ``object_name`` is not in the file (the message lists the objects present).
    """
    path = Path(path)
    if rotation not in ROTATIONS:
        raise ValueError(f"rotation must be one of {ROTATIONS}, got {rotation!r}")
    if not max_speed > 0:
        raise ValueError(f"max_speed must be positive [m/s], got {max_speed!r}")
    if not path.is_file():
        raise FileNotFoundError(f"Vicon CSV not found: {path}")
    binary = binary_content(path)
    if binary is not None:
        raise ValueError(f"{path}: not a text CSV file ({binary})")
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
            raise ValueError(
                f"{path}: several objects {list(objects)}; choose one with the preprocess option "
                "vicon_object (read_vicon_csv(..., object_name=...))"
            )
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
    line_numbers = []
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
        line_numbers.append(lineno)
    if not data_rows:
        raise ValueError(f"{path}: no data rows after the header")
    a = np.asarray(data_rows, dtype=float)
    a[:, 1:] *= np.asarray(scale)
    t = (a[:, 0] - a[0, 0]) / rate
    empty = ~np.isfinite(a[:, 1:]).all(axis=1)
    zero = ~empty & np.all(a[:, 4:7] == 0.0, axis=1)
    jump = _jumps(t, a[:, 4:7], ~empty & ~zero, max_speed)
    ok = ~empty & ~zero & ~jump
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
    notes = [
        f"section {section!r}, {rate:g} Hz, rotation {rotation}",
        f"{int(empty.sum())} occluded frames (empty cells)",
    ]
    if zero.any():
        notes.append(
            f"{int(zero.sum())} frames with position exactly (0, 0, 0) taken as occlusions (Vicon's export "
            f"of a lost object): t = {_spans(_runs(t, zero))}"
        )
    if jump.any():
        notes.append(
            f"{int(jump.sum())} frames out of reach of the track at {max_speed:g} m/s taken as "
            f"occlusions: t = {_spans(_runs(t, jump))}"
        )
    return make_recording(
        df,
        path=path,
        format="vicon_csv",
        kind="pose",
        stream=name,
        clock="vicon_frames",
        clock_domain=f"relative:{path}",
        notes=notes,
        time_column="Frame",
        lines=np.asarray(line_numbers),
        repair_time=repair_time,
    )
