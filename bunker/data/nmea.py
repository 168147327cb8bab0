"""NMEA 0183 logs of an RTK GNSS rover (GGA positions, RMC speed/course/date) -> local ENU.

* Each line holds at most one sentence, from its ``$`` to the end (anything before the ``$``, such as
  a logger's time stamp, is ignored); empty lines and lines starting with ``#`` are skipped. The
  checksum (``*hh``) is **required and verified**.
* A line with a missing or wrong checksum, or that pynmea2 cannot parse, is **rejected and counted**
  (first line numbers and reasons in ``info.notes``); with ``strict=True`` it raises ValueError naming
  the file and line instead. A file without any valid GGA sentence is always an error.
  ``info.n_rejected`` = rejected lines + fixes dropped for their quality.
* GGA fix quality: 4 (RTK fixed) is kept, 5 (RTK float) is kept and flagged (``rtk_float``), 0 (no
  fix) is dropped; other qualities (1 GPS, 2 DGPS, 3 PPS, 6 dead reckoning, ...) are dropped unless listed
  in ``accept_quality``. Dropped fixes appear as gaps (GPS dropouts).
* Accuracy (:mod:`bunker.data.gnss_quality`): each kept fix gets ``gnss_fix_type`` (from the quality),
  ``hdop`` (GGA field 8) and ``gnss_sigma_h_m``: from a GST sentence of the same time stamp
  (``sqrt((sigma_lat^2 + sigma_lon^2) / 2)``) when there is one, else HDOP x the fix type's
  :data:`bunker.data.gnss_quality.EPE_M`.
* Ellipsoidal height = GGA altitude (above mean sea level) + geoid separation; positions become a local
  ENU frame (x east, y north, z up) with :func:`pymap3d.geodetic2enu`, origin the first kept fix or
  ``origin``.
* Time: GGA UTC time of day; with the date of the RMC sentences it becomes UNIX epoch seconds (clock
  ``gps_utc``, domain ``epoch``), otherwise seconds of the first day (clock ``gps_time_of_day``, a
  relative domain). Midnight roll-overs are handled. RMC speed over ground [kn -> m/s] and course
  [deg from north, clockwise -> ENU yaw] are joined to GGA fixes of the same time stamp.
"""

from __future__ import annotations

import datetime as dt
import math
import re
from functools import reduce
from operator import xor
from pathlib import Path

import numpy as np
import pandas as pd
import pymap3d
import pynmea2

from bunker.data.gnss_quality import fix_sigma, gga_fix_type, quality_columns
from bunker.data.recording import CLOCK_EPOCH, Recording, make_recording, printable

KNOT = 1852.0 / 3600.0
"""One knot [m/s]."""

_SENTENCE = re.compile(r"^\$(?P<body>[^*$]*)\*(?P<cs>[0-9A-Fa-f]{2})\s*$")


def nmea_checksum(body: str) -> int:
    """XOR of the characters between ``$`` and ``*`` of a sentence."""
    return reduce(xor, (ord(c) for c in body), 0)


def _sod(t: dt.time) -> float:
    return t.hour * 3600.0 + t.minute * 60.0 + t.second + t.microsecond * 1e-6


def _float(s: object) -> float:
    try:
        return float(s)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def _gga_fields(msg: pynmea2.types.talker.GGA) -> tuple[float, int, float, float, float, float, float]:
    """(time of day [s], quality, latitude [deg], longitude [deg], altitude [m], geoid separation [m],
    HDOP [-])."""
    ts = msg.timestamp
    if not isinstance(ts, dt.time):
        raise ValueError(f"GGA time field {msg.data[0]!r} is not hhmmss.ss")
    try:
        q = int(msg.gps_qual or 0)
    except (TypeError, ValueError):
        raise ValueError(f"GGA fix quality {msg.data[5]!r} is not an integer") from None
    if q == 0:
        return _sod(ts), 0, math.nan, math.nan, math.nan, math.nan, math.nan
    try:
        lat, lon = float(msg.latitude), float(msg.longitude)
    except (TypeError, ValueError):
        raise ValueError(f"GGA position fields {msg.data[1:5]} are not valid") from None
    return _sod(ts), q, lat, lon, _float(msg.altitude), _float(msg.geo_sep), _float(msg.horizontal_dil)


def read_nmea(
    path: Path | str,
    *,
    origin: tuple[float, float, float] | None = None,
    accept_quality: tuple[int, ...] = (4, 5),
    strict: bool = False,
    repair_time: bool = False,
) -> Recording:
    """Read GGA fixes (and RMC speed/course/date) of an NMEA log.

    Args:
        path: text file with one NMEA sentence per line.
        origin: ENU origin (latitude [deg], longitude [deg], ellipsoidal height [m]); None uses the
            first kept fix.
        accept_quality: GGA fix qualities to keep; 0 (no fix) is never kept [-].
        strict: raise on the first rejected line instead of counting it.
        repair_time: sort fixes whose times go back or repeat (other than at midnight) and drop the
            repeats instead of raising (reported in ``info.time_repair``).

    Returns:
        Columns t [s], x, y, z [m, ENU], fix_quality [-], rtk_float [bool], speed_over_ground [m/s] and
        course_yaw [rad] where an RMC sentence has the same time stamp, hdop [-], gnss_fix_type,
        gnss_sigma_h_m [m], gnss_sigma_source (:mod:`bunker.data.gnss_quality`).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: a rejected line with ``strict=True`` (naming file, line and reason), a file without
            any valid GGA sentence, no fix of an accepted quality (with the counts per quality), or fix
            times that go back (naming the line).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"NMEA log not found: {path}")
    if 0 in accept_quality:
        raise ValueError(f"accept_quality must not contain 0 (no fix), got {accept_quality}")
    gga: list[tuple[float, float, float, float, int, bool, float]] = []
    gst: dict[float, float] = {}
    gga_lines: list[int] = []
    rmc: dict[float, tuple[float, float]] = {}
    dates: list[tuple[float, dt.date]] = []
    rejected: list[tuple[int, str]] = []
    dropped: dict[int, int] = {}
    no_geoid = 0
    with path.open(encoding="ascii", errors="replace") as fh:
        for lineno, raw in enumerate(fh, start=1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            i = line.find("$")
            reason = None
            msg = None
            m = _SENTENCE.match(line[i:]) if i >= 0 else None
            if m is None:
                reason = "no '$...*hh' sentence with checksum"
            elif nmea_checksum(m["body"]) != int(m["cs"], 16):
                reason = (
                    f"checksum mismatch (computed {nmea_checksum(m['body']):02X}, given {m['cs'].upper()})"
                )
            else:
                try:
                    msg = pynmea2.parse(line[i:], check=False)
                except (pynmea2.ParseError, ValueError, TypeError) as exc:
                    reason = f"unparseable ({exc})"
            if reason is not None:
                if strict:
                    raise ValueError(
                        f"{path}: line {lineno}: rejected NMEA sentence: {reason}: {printable(line)}"
                    )
                rejected.append((lineno, reason))
                continue
            if isinstance(msg, pynmea2.types.talker.GGA):
                try:
                    sod, q, lat, lon, alt, sep, hdop = _gga_fields(msg)
                except ValueError as exc:
                    if strict:
                        raise ValueError(f"{path}: line {lineno}: rejected GGA sentence: {exc}") from None
                    rejected.append((lineno, str(exc)))
                    continue
                if q not in accept_quality:
                    dropped[q] = dropped.get(q, 0) + 1
                    continue
                if math.isnan(lat) or math.isnan(lon) or math.isnan(alt):
                    rejected.append((lineno, "GGA with a fix but without latitude, longitude or altitude"))
                    continue
                if math.isnan(sep):
                    no_geoid += 1
                    sep = 0.0
                gga.append((sod, lat, lon, alt + sep, q, q == 5, hdop))
                gga_lines.append(lineno)
            elif isinstance(msg, pynmea2.types.talker.GST):
                ts = getattr(msg, "timestamp", None)
                s_lat, s_lon = _float(msg.std_dev_latitude), _float(msg.std_dev_longitude)
                if isinstance(ts, dt.time) and s_lat > 0 and s_lon > 0:
                    gst[_sod(ts)] = math.sqrt(0.5 * (s_lat**2 + s_lon**2))
            elif isinstance(msg, pynmea2.types.talker.RMC):
                ts, date = getattr(msg, "timestamp", None), getattr(msg, "datestamp", None)
                if not isinstance(ts, dt.time):
                    continue
                if isinstance(date, dt.date):
                    dates.append((_sod(ts), date))
                if msg.status == "A":
                    course = _float(msg.true_course)
                    rmc[_sod(ts)] = (_float(msg.spd_over_grnd) * KNOT, math.pi / 2 - math.radians(course))

    if not gga and dropped:
        counts = ", ".join(f"{n} of quality {q}" for q, n in sorted(dropped.items()))
        other = (
            f"; besides, {len(rejected)} lines rejected (first: line {rejected[0][0]})" if rejected else ""
        )
        raise ValueError(
            f"{path}: no GGA fix of accepted quality {accept_quality} (option nmea_accept_quality): every "
            f"fix was rejected for its fix quality ({counts}; 0 = no fix){other}"
        )
    if rejected and not gga:
        raise ValueError(
            f"{path}: no valid GGA sentence ({len(rejected)} rejected lines, first: line {rejected[0][0]}: "
            f"{rejected[0][1]})"
        )
    if not gga:
        raise ValueError(f"{path}: no valid GGA sentence")

    a = np.asarray(gga, dtype=float)
    sod = a[:, 0]
    day = np.concatenate([[0.0], np.cumsum(np.diff(sod) < -43200.0)]) * 86400.0
    t_day = sod + day
    notes = []
    if dates:
        # the first RMC date is that of its own time of day; move it to the day of the first GGA
        d0_sod, d0 = dates[0]
        shift = -86400.0 if d0_sod < sod[0] - 43200.0 else (86400.0 if d0_sod > sod[0] + 43200.0 else 0.0)
        midnight = dt.datetime.combine(d0, dt.time(0), tzinfo=dt.UTC).timestamp()
        t = midnight + shift + t_day
        clock, domain = "gps_utc", CLOCK_EPOCH
    else:
        t = t_day
        clock, domain = "gps_time_of_day", f"relative:{path}"
        notes.append("no RMC date: t is seconds of the UTC day of the first fix")
    lat0, lon0, h0 = origin if origin is not None else (a[0, 1], a[0, 2], a[0, 3])
    e, n, u = pymap3d.geodetic2enu(a[:, 1], a[:, 2], a[:, 3], lat0, lon0, h0)
    sog = np.array([rmc.get(s, (math.nan, math.nan))[0] for s in sod])
    cog = np.array([rmc.get(s, (math.nan, math.nan))[1] for s in sod])
    kinds = [gga_fix_type(q) for q in a[:, 4].astype(int)]
    sigma, source = fix_sigma(kinds, gst=np.array([gst.get(s, math.nan) for s in sod]), hdop=a[:, 6])
    df = pd.DataFrame(
        {
            "t": t,
            "x": np.asarray(e, float),
            "y": np.asarray(n, float),
            "z": np.asarray(u, float),
            "fix_quality": a[:, 4].astype(int),
            "rtk_float": a[:, 5].astype(bool),
            "speed_over_ground": sog,
            "course_yaw": cog,
            "hdop": a[:, 6],
            **quality_columns(kinds, sigma, source),
        }
    )
    notes.append(f"ENU origin lat={lat0:.9f} deg, lon={lon0:.9f} deg, h={h0:.3f} m (WGS84 ellipsoidal)")
    notes.append(f"{int(a[:, 5].sum())} RTK-float fixes (quality 5) flagged")
    if dropped:
        notes.append(f"dropped fixes by quality: {dict(sorted(dropped.items()))}")
    if no_geoid:
        notes.append(f"{no_geoid} GGA without geoid separation: height = altitude")
    if rejected:
        first = ", ".join(f"line {ln}: {r}" for ln, r in rejected[:5])
        notes.append(f"{len(rejected)} rejected lines ({first}{', ...' if len(rejected) > 5 else ''})")
    return make_recording(
        df,
        path=path,
        format="nmea",
        kind="gnss",
        stream="GGA",
        clock=clock,
        clock_domain=domain,
        n_rejected=len(rejected) + sum(dropped.values()),
        notes=notes,
        time_column="GGA time",
        lines=np.asarray(gga_lines),
        repair_time=repair_time,
    )
