"""Which reader a recording needs: :func:`detect_source` by extension, content and message types."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from bunker.data import rosbag
from bunker.data.recording import binary_content, printable
from bunker.data.vicon_csv import SECTIONS

FORMATS = ("rosbag1", "rosbag2_sqlite3", "rosbag2_mcap", "vicon_csv", "nmea", "imu_csv")
"""Formats :func:`detect_source` recognises."""

_NMEA_LINE = re.compile(r"\$[A-Z]{2}(GGA|RMC|GSA|GSV|VTG|GLL|GNS|GST|ZDA),")
_TIME_NAMES = {"t", "time", "timestamp", "stamp", "time_s"}


@dataclass(frozen=True)
class DetectedSource:
    """A recognised recording.

    Attributes:
        path: the path as given.
        format: one of :data:`FORMATS`.
        kinds: kinds of streams it provides (``pose``, ``pose2d``, ``imu``, ``gnss``, ``motors``, ``cmd``).
        topics: for bags, every topic and its message type; empty otherwise.
    """

    path: Path
    format: str
    kinds: tuple[str, ...]
    topics: dict[str, str] = field(default_factory=dict)


def _head(path: Path, n: int = 40) -> list[str]:
    with path.open(encoding="utf-8-sig", errors="replace") as fh:
        return [line for _, line in zip(range(n), fh, strict=False)]


def detect_source(path: Path | str) -> DetectedSource:
    """Recognise a recording by its extension and content.

    Bags (``.bag`` files, ROS 2 bag directories or their ``.db3``/``.mcap`` files) are opened to list
    their topics; their ``kinds`` come from the supported message types (:data:`rosbag.SUPPORTED_TYPES`).
    CSV files are Vicon exports when the first line is a section name (``Objects``, ``Trajectories``,
    ``Segments``), IMU logs when a time column is present. Text files (``.nmea``, ``.txt``, ``.log``,
    ``.gps``, ...) are NMEA logs when they contain NMEA sentences.

    Raises:
        FileNotFoundError: the path does not exist.
        ValueError: a binary (non-text) file other than a bag, or the format is not recognised (the
            message says what was expected and quotes printable text only).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"recording not found: {path}")
    if path.is_dir() or path.suffix in (".bag", ".db3", ".mcap"):
        _, fmt = rosbag.resolve_bag(path)
        topics = rosbag.bag_topics(path)
        kinds = tuple(
            sorted({rosbag.SUPPORTED_TYPES[m] for m in topics.values() if m in rosbag.SUPPORTED_TYPES})
        )
        return DetectedSource(path=path, format=fmt, kinds=kinds, topics=topics)
    binary = binary_content(path)
    if binary is not None:
        raise ValueError(
            f"{path}: not a text file ({binary}); expected a ROS bag (.bag, ROS 2 bag directory), a Vicon "
            "or IMU CSV (.csv) or an NMEA log"
        )
    head = _head(path)
    if not any(line.strip() for line in head):
        raise ValueError(f"{path}: empty file")
    if path.suffix.lower() == ".csv":
        first = head[0].split(",")[0].strip()
        if first in SECTIONS:
            return DetectedSource(path=path, format="vicon_csv", kinds=("pose",))
        names = {re.split(r"[\[\(]", c)[0].strip().lower() for c in head[0].split(",")}
        if names & _TIME_NAMES:
            return DetectedSource(path=path, format="imu_csv", kinds=("imu",))
        raise ValueError(
            f"{path}: CSV not recognised: first line {printable(head[0].strip())} is neither a Vicon section "
            f"{SECTIONS} nor a header with a time column {sorted(_TIME_NAMES)}"
        )
    if any(_NMEA_LINE.search(line) for line in head):
        return DetectedSource(path=path, format="nmea", kinds=("gnss",))
    raise ValueError(
        f"{path}: format not recognised; expected a ROS bag (.bag, ROS 2 bag directory), a Vicon or IMU "
        "CSV (.csv) or an NMEA log (lines with $..GGA/$..RMC sentences)"
    )
