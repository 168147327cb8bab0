"""The raw-data manifest (``raw_data/manifest.yaml``): what each input file is and its checksum.

Layout::

    version: 1
    files:
      - file: published/Fig_15_speeds.mat     # path relative to the manifest's directory
        sha256: d6798e2d...                   # 64 hex digits
        source: https://...                   # where the file comes from (URL or description)
        rate_hz: 50                           # nominal sample rate [Hz], null when not a time series
        clock: robot                          # which clock its time stamps use, null when none
        frame: "-"                            # frame of its vectors ("W", "B", "chassis_authors_y_up", "-")
        kind: sprocket_speeds                 # optional: what it is
        experiment: fig15                     # optional: the paper figure / experiment it belongs to
        description: ...                      # optional
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

from bunker.yamlio import YamlError, read_yaml

REQUIRED = ("file", "sha256", "source", "rate_hz", "clock", "frame")
OPTIONAL = ("kind", "experiment", "description")
_SHA = re.compile(r"^[0-9a-f]{64}$")


@dataclass(frozen=True)
class ManifestEntry:
    """One file of the manifest.

    Attributes:
        file: path relative to the manifest's directory.
        sha256: expected SHA-256 of the file (lower-case hex).
        source: where the file comes from (URL or description).
        rate_hz: nominal sample rate [Hz], None when not a time series.
        clock: clock of its time stamps, None when none.
        frame: frame of its vectors (a :mod:`bunker.columns` frame or a named frame), None when none.
        kind: what the file is (e.g. ``sprocket_speeds``, ``mesh``), or None.
        experiment: paper figure / experiment key, or None.
        description: free text, or None.
    """

    file: str
    sha256: str
    source: str
    rate_hz: float | None
    clock: str | None
    frame: str | None
    kind: str | None = None
    experiment: str | None = None
    description: str | None = None


def load_measurement_manifest(path: Path | str) -> tuple[ManifestEntry, ...]:
    """Read and validate a manifest.

    Raises:
        FileNotFoundError: the manifest does not exist.
        ValueError: invalid YAML, missing or unknown keys, a bad checksum or rate, or duplicate files;
            the message names the manifest, the entry and the key.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"manifest not found: {path}")
    try:
        doc = read_yaml(path)
    except YamlError as exc:
        raise ValueError(str(exc)) from None
    if not isinstance(doc, dict) or "files" not in doc:
        raise ValueError(f"{path}: expected a mapping with a 'files' list")
    unknown_top = sorted(set(doc) - {"version", "files", "description"})
    if unknown_top:
        raise ValueError(
            f"{path}: unknown top-level keys {unknown_top}; allowed: version, files, description"
        )
    if doc.get("version", 1) != 1:
        raise ValueError(f"{path}: version {doc.get('version')!r} not supported; expected 1")
    if not isinstance(doc["files"], list):
        raise ValueError(f"{path}: 'files' must be a list")
    entries = []
    seen = set()
    for i, e in enumerate(doc["files"]):
        where = f"{path}: files[{i}]"
        if not isinstance(e, dict):
            raise ValueError(f"{where}: expected a mapping, got {e!r}")
        missing = [k for k in REQUIRED if k not in e]
        if missing:
            raise ValueError(f"{where}: missing key(s) {missing}; required: {list(REQUIRED)}")
        unknown = sorted(set(e) - set(REQUIRED) - set(OPTIONAL))
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {list(REQUIRED + OPTIONAL)}")
        where = f"{path}: file {e['file']!r}"
        sha = str(e["sha256"]).lower()
        if not _SHA.match(sha):
            raise ValueError(f"{where}: sha256 {e['sha256']!r} is not 64 hex digits")
        rate = e["rate_hz"]
        if rate is not None and (isinstance(rate, bool) or not isinstance(rate, (int, float)) or rate <= 0):
            raise ValueError(f"{where}: rate_hz {rate!r} must be a positive number or null")
        if e["file"] in seen:
            raise ValueError(f"{where}: listed twice")
        seen.add(e["file"])

        def opt(k: str, e: dict = e) -> str | None:
            return None if e.get(k) is None else str(e[k])

        entries.append(
            ManifestEntry(
                file=str(e["file"]),
                sha256=sha,
                source=str(e["source"]),
                rate_hz=None if rate is None else float(rate),
                clock=opt("clock"),
                frame=opt("frame"),
                kind=opt("kind"),
                experiment=opt("experiment"),
                description=opt("description"),
            )
        )
    return tuple(entries)


def sha256_of(path: Path | str) -> str:
    """SHA-256 of a file (lower-case hex)."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def verify_manifest_entry(entry: ManifestEntry, root: Path | str) -> str:
    """Check one file against the manifest: ``ok``, ``missing`` or ``mismatch``.

    Args:
        entry: the manifest entry.
        root: directory the entry's ``file`` is relative to (the manifest's directory).
    """
    p = Path(root) / entry.file
    if not p.is_file():
        return "missing"
    return "ok" if sha256_of(p) == entry.sha256 else "mismatch"
