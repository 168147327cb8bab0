"""What every reader returns: a tidy table plus a description of what was read.

A :class:`Recording` is one stream of one source file (one bag topic, one Vicon object, the GGA
fixes of an NMEA log, an IMU CSV). Its ``table`` has a time column ``t`` [s] on the **source clock**
named in ``info.clock`` (bag receive time, header stamps, Vicon frame counter, GPS UTC, CSV time);
:mod:`bunker.data.preprocess` moves all streams onto one clock and sets ``t = 0``. The other columns
use the names, SI units and frames of :mod:`bunker.columns` (world z up, body FLU, pitch positive nose
down), plus a few documented source-specific extras listed in :data:`EXTRA_COLUMNS` that never reach
``measured.csv``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

EXTRA_COLUMNS: dict[str, str] = {
    "fix_quality": "GGA fix quality (4 = RTK fixed, 5 = RTK float) or NavSatFix status.status [-]",
    "rtk_float": "True where the GNSS fix is RTK float (GGA quality 5) [-]",
    "speed_over_ground": "RMC speed over ground of the antenna [m/s]",
    "course_yaw": "RMC course over ground as an ENU yaw (CCW from east) [rad]",
    "cmd_v": "commanded linear velocity, Twist linear.x on cmd_vel [m/s]",
    "cmd_omega": "commanded angular velocity, Twist angular.z on cmd_vel [rad/s]",
    "odom_v": "robot-reported linear velocity (BunkerStatus.linear_velocity) [m/s]",
    "odom_omega": "robot-reported angular velocity (BunkerStatus.angular_velocity) [rad/s]",
    "hdop": "GGA horizontal dilution of precision [-]",
    "gnss_fix_type": "GNSS fix type, one of bunker.data.gnss_quality.FIX_TYPES [-]",
    "gnss_sigma_h_m": "GNSS horizontal standard deviation per axis (bunker.data.gnss_quality) [m]",
    "gnss_sigma_source": "where gnss_sigma_h_m came from: covariance, gst, hdop or fix_type [-]",
}
"""Source-specific columns a reader may add beside the project columns (not written to measured.csv)."""

ANGLE_COLUMNS: frozenset[str] = frozenset({"roll", "pitch", "yaw", "course_yaw"})
"""Columns holding angles [rad]; they are unwrapped before any interpolation."""

CLOCK_EPOCH = "epoch"
"""Clock domain of absolute UNIX time [s] (bag clocks, GNSS UTC with date, epoch-stamped CSVs)."""


@dataclass(frozen=True)
class Gap:
    """An interval without valid samples in a source.

    Attributes:
        start: time of the last valid sample before the gap [s, source clock].
        end: time of the first valid sample after the gap [s, source clock].
    """

    start: float
    end: float

    @property
    def duration(self) -> float:
        """Length of the gap [s]."""
        return self.end - self.start


@dataclass(frozen=True)
class SourceInfo:
    """Description of one read stream.

    Attributes:
        path: file or bag directory that was read.
        format: ``rosbag1``, ``rosbag2_sqlite3``, ``rosbag2_mcap``, ``vicon_csv``, ``nmea`` or ``imu_csv``.
        kind: what the stream measures: ``pose`` (full 3-D pose), ``pose2d``, ``imu``, ``gnss``,
            ``motors`` (sprocket speeds) or ``cmd`` (commanded velocities).
        stream: topic name, Vicon object name, ``GGA`` or the CSV file name.
        msgtype: ROS message type for bag topics, else None.
        clock: what ``t`` is: ``bag_receive``, ``header_stamp``, ``vicon_frames``, ``gps_utc``,
            ``gps_time_of_day`` or ``csv_time``.
        clock_domain: sources with equal domains share a clock; :data:`CLOCK_EPOCH` or
            ``relative:<path>`` for clocks with an arbitrary origin.
        n_samples: number of rows of the table (valid samples; occluded rows count as gaps).
        n_rejected: number of input records that were rejected (bad checksum, no fix, ...).
        rate_hz: nominal sample rate, 1 / median sample spacing [Hz]; None for fewer than 2 samples.
        t_start: first sample time [s, source clock].
        t_end: last sample time [s, source clock].
        gaps: intervals longer than twice the nominal spacing without valid samples.
        notes: human-readable remarks (conventions applied, dropped records, ...).
        time_repair: None, or what the opt-in repair of a non-monotonic time column did (see
            :func:`check_time_order`): counts of backward jumps, repeated times and dropped rows, and
            the first jumps (source line or sample, times before and after [s, source clock]).
    """

    path: str
    format: str
    kind: str
    stream: str
    msgtype: str | None
    clock: str
    clock_domain: str
    n_samples: int
    n_rejected: int
    rate_hz: float | None
    t_start: float
    t_end: float
    gaps: tuple[Gap, ...] = ()
    notes: tuple[str, ...] = ()
    time_repair: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable description (times in s on the source clock)."""
        return {
            "path": self.path,
            "format": self.format,
            "kind": self.kind,
            "stream": self.stream,
            "msgtype": self.msgtype,
            "clock": self.clock,
            "clock_domain": self.clock_domain,
            "n_samples": self.n_samples,
            "n_rejected": self.n_rejected,
            "rate_hz": self.rate_hz,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "gaps": [{"start": g.start, "end": g.end, "duration": g.duration} for g in self.gaps],
            "notes": list(self.notes),
            "time_repair": self.time_repair,
        }


@dataclass(frozen=True, eq=False)
class Recording:
    """One stream of one source: a tidy table and its description (compared by identity).

    Attributes:
        table: column ``t`` [s, source clock] (strictly increasing) and project/extra columns in SI units.
        info: what was read, rates, gaps and clock.
    """

    table: pd.DataFrame
    info: SourceInfo

    @property
    def columns(self) -> tuple[str, ...]:
        """Data columns of the table (all but ``t``)."""
        return tuple(c for c in self.table.columns if c != "t")


def printable(text: str, limit: int = 80) -> str:
    """``text`` cut to ``limit`` characters with everything but printable ASCII shown as ``?``, quoted.

    For quoting file content in messages: a binary file must not write raw bytes to a terminal.
    """
    cut = text[:limit]
    clean = "".join(c if " " <= c <= "~" else "?" for c in cut)
    return repr(clean) + (" ..." if len(text) > limit else "")


def binary_content(path: Path | str, n: int = 4096) -> str | None:
    """Why the first ``n`` bytes of a file are not text (NUL bytes, not UTF-8, control bytes), or None.

    Raises:
        OSError: the file cannot be read.
    """
    with Path(path).open("rb") as fh:
        head = fh.read(n)
    nul = head.find(b"\x00")
    if nul >= 0:
        return f"NUL byte at offset {nul}"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError as exc:
        if exc.start < len(head) - 3:  # a multi-byte character cut at the end of the sample is fine
            return f"byte 0x{head[exc.start]:02x} at offset {exc.start} is not UTF-8 text"
        text = head[: exc.start].decode("utf-8")
    control = sum(1 for c in text if c < " " and c not in "\t\r\n\f")
    if text and control > 0.01 * len(text):
        return f"{control} control characters in the first {len(text)} characters"
    return None


def nominal_rate(t: np.ndarray) -> float | None:
    """Nominal sample rate 1 / median(diff(t)) [Hz]; None with fewer than two samples."""
    if t.size < 2:
        return None
    dt = float(np.median(np.diff(t)))
    return 1.0 / dt if dt > 0 else None


def find_gaps(t: np.ndarray, valid: np.ndarray | None = None, factor: float = 2.0) -> tuple[Gap, ...]:
    """Intervals without valid samples longer than ``factor`` times the nominal spacing.

    Args:
        t: sample times [s], increasing.
        valid: boolean mask of valid samples (default: all valid).
        factor: a spacing between consecutive valid samples larger than ``factor * median spacing``
            (median over all samples, valid or not) is a gap [-].

    Returns:
        The gaps, each from the last valid sample before to the first valid sample after.
    """
    t = np.asarray(t, dtype=float)
    if valid is None:
        valid = np.ones(t.shape, dtype=bool)
    if t.size < 2:
        return ()
    nominal = float(np.median(np.diff(t)))
    tv = t[valid]
    if tv.size < 2:
        return ()
    d = np.diff(tv)
    idx = np.nonzero(d > factor * nominal)[0]
    return tuple(Gap(float(tv[i]), float(tv[i + 1])) for i in idx)


MAX_REPORTED_JUMPS = 10
"""How many backward jumps / repeated times a time-order error or repair report lists."""


def check_time_order(
    t: np.ndarray,
    *,
    path: Path | str,
    stream: str,
    time_column: str = "t",
    lines: np.ndarray | None = None,
    repair: bool = False,
) -> tuple[np.ndarray, dict[str, Any] | None]:
    """Check that a time column is strictly increasing; optionally repair it by sorting.

    A recording whose clock jumps back or repeats a time is an error by default: sorting it would
    silently shift everything after the jump and drop the overlapping samples. With ``repair`` the rows
    are sorted by time (stable) and repeated times keep their first row, and the repair is reported.

    Args:
        t: sample times in file order [s, source clock].
        path: the source file (for messages).
        stream: the stream name (for messages).
        time_column: the file's column the times come from (for messages).
        lines: source line number of each sample (for messages), or None to name sample indices.
        repair: sort and de-duplicate instead of raising.

    Returns:
        (row order to apply, report): the indices of the rows to keep in their new order, and None when
        the times were already increasing, else a dict with ``backward_jumps``, ``repeated_times``,
        ``rows_dropped``, ``first`` (up to :data:`MAX_REPORTED_JUMPS` of ``{"at", "t_before",
        "t_after"}``; times in s on the source clock), ``method`` and ``times``.

    Raises:
        ValueError: the times are not strictly increasing and ``repair`` is False; the message names the
            file, stream, column, the first offending line (or sample), the times and the counts.
    """
    t = np.asarray(t, dtype=float)
    d = np.diff(t)
    bad = np.flatnonzero(~(d > 0))
    if bad.size == 0:
        return np.arange(t.size), None
    n_back, n_rep = int(np.sum(d < 0)), int(np.sum(d == 0))

    def at(i: int) -> str:
        return f"line {int(lines[i])}" if lines is not None else f"sample {i}"

    first = [{"at": at(i + 1), "t_before": float(t[i]), "t_after": float(t[i + 1])} for i in bad]
    if not repair:
        i = int(bad[0])
        raise ValueError(
            f"{path}: stream {stream!r}: time column {time_column!r} is not strictly increasing: "
            f"{n_back} backward jump(s), {n_rep} repeated time(s); first at {at(i + 1)} "
            f"({t[i]:.6f} s -> {t[i + 1]:.6f} s). Fix the file, or set the preprocess option repair_time "
            "to sort the rows and drop repeated times (reported in preprocess.json)"
        )
    order = np.argsort(t, kind="stable")
    ts = t[order]
    keep = np.concatenate([[True], np.diff(ts) > 0])
    report = {
        "backward_jumps": n_back,
        "repeated_times": n_rep,
        "rows_dropped": int((~keep).sum()),
        "first": first[:MAX_REPORTED_JUMPS],
        "method": "rows sorted by time (stable), repeated times keep their first row",
        "times": "s on the source clock",
    }
    return order[keep], report


def make_recording(
    table: pd.DataFrame,
    *,
    path: Path | str,
    format: str,
    kind: str,
    stream: str,
    clock: str,
    clock_domain: str,
    msgtype: str | None = None,
    n_rejected: int = 0,
    notes: tuple[str, ...] | list[str] = (),
    time_column: str = "t",
    lines: np.ndarray | None = None,
    repair_time: bool = False,
) -> Recording:
    """Check the time order, drop invalid rows, unwrap angles and describe the result.

    Rows whose data columns are all NaN (e.g. occluded Vicon frames) are dropped here; the time they
    covered appears as a gap in ``info.gaps``. Times must be strictly increasing in file order
    (:func:`check_time_order`; ``time_column``, ``lines`` and ``repair_time`` are passed to it).

    Raises:
        ValueError: when no valid sample remains or the times are not strictly increasing (without
            ``repair_time``), naming the file and stream.
    """
    order, repair = check_time_order(
        table["t"].to_numpy(dtype=float),
        path=path,
        stream=stream,
        time_column=time_column,
        lines=lines,
        repair=repair_time,
    )
    table = table.iloc[order].reset_index(drop=True)
    if repair is not None:
        notes = [
            *notes,
            f"time not increasing: {repair['backward_jumps']} backward jump(s), {repair['repeated_times']} "
            f"repeated time(s); rows sorted by time, {repair['rows_dropped']} rows dropped (repair_time)",
        ]
    data_cols = [c for c in table.columns if c != "t"]
    t_all = table["t"].to_numpy(dtype=float)
    valid = table[data_cols].notna().any(axis=1).to_numpy() if data_cols else np.ones(len(table), bool)
    gaps = find_gaps(t_all, valid)
    rate = nominal_rate(t_all)
    table = table.loc[valid].reset_index(drop=True)
    if table.empty:
        raise ValueError(f"{path}: stream {stream!r} has no valid samples")
    for c in data_cols:
        if c in ANGLE_COLUMNS:
            table[c] = unwrap_nan(table[c].to_numpy(dtype=float))
    t = table["t"].to_numpy(dtype=float)
    info = SourceInfo(
        path=str(path),
        format=format,
        kind=kind,
        stream=stream,
        msgtype=msgtype,
        clock=clock,
        clock_domain=clock_domain,
        n_samples=len(table),
        n_rejected=int(n_rejected),
        rate_hz=rate,
        t_start=float(t[0]),
        t_end=float(t[-1]),
        gaps=gaps,
        notes=tuple(notes),
        time_repair=repair,
    )
    return Recording(table=table, info=info)


def unwrap_nan(a: np.ndarray) -> np.ndarray:
    """``numpy.unwrap`` of an angle series [rad] that skips NaN samples (they stay NaN)."""
    a = np.asarray(a, dtype=float).copy()
    m = np.isfinite(a)
    if m.sum() > 1:
        a[m] = np.unwrap(a[m])
    return a


def quat_to_ypr(qx: np.ndarray, qy: np.ndarray, qz: np.ndarray, qw: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles of unit quaternions, columns (yaw, pitch, roll) [rad].

    ``R = R_z(yaw) R_y(pitch) R_x(roll)`` as in :func:`bunker.conventions.yaw_pitch_roll`; in the FLU
    body / z-up world convention pitch is positive nose down. Zero-norm quaternions give NaN.
    """
    q = np.column_stack([qx, qy, qz, qw]).astype(float)
    norm = np.linalg.norm(q, axis=1)
    out = np.full((q.shape[0], 3), np.nan)
    ok = norm > 1e-9
    if ok.any():
        out[ok] = Rotation.from_quat(q[ok] / norm[ok, None]).as_euler("ZYX")
    return out


def rotation_to_ypr(rot: Rotation) -> np.ndarray:
    """Z-Y-X Euler angles of rotations, columns (yaw, pitch, roll) [rad] (see :func:`quat_to_ypr`)."""
    return rot.as_euler("ZYX")
