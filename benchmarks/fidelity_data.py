"""The benchmark tables the report's fidelity section shows: ``benchmarks/fidelity.json`` (issue 14).

The report (``workflow/rules/fidelity.smk``, :mod:`bunker.steps.fidelity`) cannot rerun 120-element or
h = 0.5 ms runs cheaply, so the measured tables are kept in one committed file, one section per table,
each with the command, the commit, the date and the conditions it was measured in. ``spectra.py``
writes its sections itself (``analyse --fidelity FILE``: ``h_convergence``; ``transient --fidelity
FILE``: ``climb``). The ``element_count`` and ``pivot_drift`` sections were transcribed with
:func:`record` from the tables ``element_count.py`` and ``pivot_drift.py`` print (their ``conditions``
say so); those scripts have no ``--fidelity`` option yet.
A section is a table: ``columns`` (names) and ``rows`` (lists of cells, numbers or strings), plus
``title`` and ``note``.
"""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
from pathlib import Path

DEFAULT_FILE = Path(__file__).resolve().parent / "fidelity.json"
"""The committed file (``benchmarks/fidelity.json``)."""

SECTIONS = ("element_count", "pivot_drift", "h_convergence", "climb")
"""The sections the report shows, in its order."""


def commit() -> str:
    """The checkout's commit (with ``+dirty`` when tracked files other than this file and the figures
    have changes), or ``unknown``."""
    repo = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        cmd = ["git", "-C", str(repo), *args]
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()

    try:
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    changed = [line for line in dirty.splitlines() if not line.endswith(("fidelity.json", ".png"))]
    return head + ("+dirty" if changed else "")


def _command() -> str:
    """The benchmark's command line as run from the repository (without the ``--conditions`` text)."""
    argv = list(sys.argv[1:])
    if "--conditions" in argv:
        i = argv.index("--conditions")
        del argv[i : i + 2]
    argv = [a for a in argv if not a.startswith("--conditions=")]
    script = f"benchmarks/{Path(sys.argv[0]).name}" if sys.argv and sys.argv[0] else "?"
    return " ".join(["python", script, *argv])


def record(
    section: str,
    title: str,
    columns: list[str],
    rows: list[list],
    conditions: str,
    note: str = "",
    path: Path | None = None,
) -> Path:
    """Write one table into the fidelity file (other sections are kept).

    Args:
        section: one of :data:`SECTIONS`.
        title: the table's heading in the report.
        columns: column names.
        rows: the rows, each a list of ``len(columns)`` cells (numbers or strings).
        conditions: how the numbers were measured (machine, load, what the runs were).
        note: what to read from the table (shown under it).
        path: the file (None: :data:`DEFAULT_FILE`).

    Returns:
        The file written.

    Raises:
        SystemExit: an unknown section or a row of the wrong length.
    """
    from bunker.atomic import atomic_write_text

    path = DEFAULT_FILE if path is None else Path(path)
    if section not in SECTIONS:
        raise SystemExit(f"fidelity section {section!r} unknown; valid: {', '.join(SECTIONS)}")
    for r in rows:
        if len(r) != len(columns):
            raise SystemExit(
                f"fidelity section {section}: row {r!r} has not {len(columns)} cells ({columns})"
            )
    data = json.loads(path.read_text()) if path.is_file() else {}
    data[section] = {
        "title": title,
        "columns": list(columns),
        "rows": [list(r) for r in rows],
        "note": note,
        "command": _command(),
        "commit": commit(),
        "date": datetime.date.today().isoformat(),
        "conditions": conditions,
    }
    ordered = {k: data[k] for k in SECTIONS if k in data}
    atomic_write_text(path, json.dumps(ordered, indent=1) + "\n")
    return path
