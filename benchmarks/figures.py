"""The project's speed figures, each with the conditions it was measured under, in one place.

``benchmarks/figures.json`` holds every speed figure the documentation quotes: per figure, every
measurement with its value, date, commit, the command that measured it, the cores and the machine's
load. The tables in ``README.md`` (Performance) and ``benchmarks/README.md`` (Speed figures) are
generated from it between ``<!-- speed-figures:begin -->`` and ``<!-- speed-figures:end -->``; a test
(``tests/test_bench_figures.py``) checks that they are up to date.

Usage:
    python benchmarks/figures.py show                      # the table, as markdown
    python benchmarks/figures.py render [--check]          # rewrite (or check) the two tables
    python benchmarks/figures.py measure FIGURE [-- ARGS]  # run FIGURE's benchmark and record it

``measure`` runs the figure's benchmark (``python benchmarks/<script> <args> --json OUT``; ``ARGS``
replace the default arguments), samples the load average every 2 s while it runs, and records the
value with the date, the commit (``+dirty`` when the tree has changes), the command, the cores and the
mean and peak 1-minute load average, first in the figure's list, then renders the tables. Figures:
``full_rtf``, ``reduced_speed``, ``reduced_loop``, ``reproduction``, ``plant_follower``, ``calibrate``.
Timings on a shared machine scatter: compare figures measured under the same load, and say so when
quoting one.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
from datetime import UTC, datetime
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIGURES = HERE / "figures.json"
VIEWS = (ROOT / "README.md", HERE / "README.md")
BEGIN, END = "<!-- speed-figures:begin -->", "<!-- speed-figures:end -->"
FIELDS = ("value", "date", "commit", "command", "cores", "load", "source")
"""Keys every measurement has (``load`` and ``source`` are text; ``commit`` may be a description)."""


def load(path: Path = FIGURES) -> dict:
    """``figures.json``: ``{"figures": {name: {"title", "script", "args", "measurements": [...]}}}``."""
    doc = json.loads(path.read_text())
    for name, fig in doc["figures"].items():
        for i, m in enumerate(fig["measurements"]):
            missing = [k for k in FIELDS if not m.get(k)]
            if missing:
                raise ValueError(f"{path}: figures.{name}.measurements[{i}] lacks {', '.join(missing)}")
    return doc


def table(doc: dict) -> str:
    """The markdown table of every figure and measurement, newest measurement first."""
    lines = [
        "| figure | value | conditions (cores, load) | measured (date, commit) | command |",
        "|---|---|---|---|---|",
    ]
    for fig in doc["figures"].values():
        for k, m in enumerate(fig["measurements"]):
            title = f"**{fig['title']}**" if k == 0 else ""
            cmd = f"`{m['command']}`" if m["command"].startswith(("python", "nice")) else m["command"]
            note = f"; {m['notes']}" if m.get("notes") else ""
            lines.append(
                f"| {title} | {m['value']} | {m['cores']} cores, {m['load']}{note} "
                f"| {m['date']}, {m['commit']} ({m['source']}) | {cmd} |"
            )
    return "\n".join(lines)


def block(doc: dict) -> str:
    """The text between the markers: a pointer to the data file and the table."""
    return (
        f"{BEGIN}\n"
        "Generated from `benchmarks/figures.json` by `python benchmarks/figures.py render`; "
        "`python benchmarks/figures.py measure FIGURE` measures and records a figure.\n\n"
        f"{table(doc)}\n{END}"
    )


def render(doc: dict, views: tuple[Path, ...] = VIEWS, check: bool = False) -> list[Path]:
    """Rewrite the block between the markers of each view; with ``check``, only list the stale ones.

    Raises:
        ValueError: a view without exactly one pair of markers.
    """
    stale = []
    for path in views:
        text = path.read_text()
        if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
            raise ValueError(f"{path}: needs one {BEGIN} ... {END} block")
        new = text[: text.index(BEGIN)] + block(doc) + text[text.index(END) + len(END) :]
        if new != text:
            stale.append(path)
            if not check:
                path.write_text(new)
    return stale


# ------------------------------------------------------------------------------------------ measuring


def _range(values: list[float], fmt: str) -> str:
    lo, hi = min(values), max(values)
    return format(lo, fmt) if lo == hi else f"{format(lo, fmt)}-{format(hi, fmt)}"


def _full_rtf(report: list[dict]) -> str:
    each = ", ".join(f"{r['experiment']} {r['real_time_factor']:.2f}" for r in report)
    mem = max(r["peak_rss_MB"] for r in report)
    return f"RTF {_range([r['real_time_factor'] for r in report], '.2f')} ({each}), {mem:.0f} MB"


def _reduced_speed(report: list[dict]) -> str:
    x = [r["times_faster_than_real_time"] for r in report]
    each = ", ".join(f"{r['experiment']} {r['times_faster_than_real_time']:.0f}" for r in report)
    return f"{_range(x, '.0f')}x real time ({each})"


def _reduced_loop(report: list[dict]) -> str:
    x = [r["loop_times_faster_than_real_time"] for r in report]
    each = ", ".join(
        f"{r['experiment']} {r['horizon_s']:g} s plan {r['wall_per_call_ms']['mean']:.1f} ms per call"
        for r in report
    )
    return f"{_range(x, '.0f')}x real time in the loop ({each})"


def _plant_follower(report: dict) -> str:
    f = report["follower"]
    return (
        f"{f['x_real_time_end_to_end_cpu']:.1f}x real time end to end (CPU), loop alone "
        f"{f['x_real_time_loop_cpu']:.1f}x ({f['ms_per_step_loop_cpu']:.2f} ms per "
        f"{f['control_period_s']:g} s step; {f['duration_s']:g} s simulated)"
    )


def _calibrate(report: dict) -> str:
    worst = max(abs(v) for v in report["relative_error"].values())
    cpu = report["cpu_time_parent_s"] + report["cpu_time_workers_s"]
    return (
        f"{report['wall_time_s']:.0f} s wall, CPU {cpu:.0f} s ({report['evaluations']} evaluations, "
        f"{report['workers']} workers; {report['status']}, values within {worst:.1e})"
    )


def _reproduction(summary: dict) -> str:
    jobs = sum(r["jobs"] for r in summary["rules"].values())
    return f"{summary['wall_s'] / 60:.1f} min ({summary['wall_s']:.0f} s, {jobs} jobs)"


EXTRACT = {
    "full_rtf": _full_rtf,
    "reduced_speed": _reduced_speed,
    "reduced_loop": _reduced_loop,
    "reproduction": _reproduction,
    "plant_follower": _plant_follower,
    "calibrate": _calibrate,
}
"""How each figure's value is read from its benchmark's ``--json`` output."""


def _commit() -> str:
    git = ["git", "-C", str(ROOT)]
    head = subprocess.run(
        [*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    dirty = subprocess.run(
        [*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True
    )
    return head + ("+dirty" if dirty.stdout.strip() else "")


def measure(name: str, args: list[str] | None, path: Path = FIGURES) -> dict:
    """Run figure ``name``'s benchmark, record the measurement first in its list, render the tables.

    Returns:
        The measurement recorded.
    """
    doc = load(path)
    if name not in doc["figures"]:
        raise SystemExit(f"unknown figure {name!r}; valid: {', '.join(doc['figures'])}")
    fig = doc["figures"][name]
    bench_args = fig["args"] if args is None else args
    script = HERE / fig["script"]
    shown = script.relative_to(ROOT) if script.is_relative_to(ROOT) else script
    samples: list[float] = []
    done = threading.Event()

    def sample() -> None:
        while not done.wait(2.0):
            samples.append(os.getloadavg()[0])

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        cmd = [sys.executable, str(script), *bench_args, "--json", str(out)]
        samples.append(os.getloadavg()[0])
        thread = threading.Thread(target=sample, daemon=True)
        thread.start()
        try:
            subprocess.run(cmd, check=True, cwd=ROOT)
        finally:
            done.set()
            thread.join()
        result = json.loads(out.read_text())
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    m = {
        "value": EXTRACT[name](result),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": _commit(),
        "command": " ".join(["python", str(shown), *bench_args]),
        "cores": cores,
        "load": (
            f"load average (1 min) {sum(samples) / len(samples):.1f} mean, {max(samples):.1f} peak "
            "during the run (its own processes included)"
        ),
        "source": "figures.py measure",
    }
    fig["measurements"].insert(0, m)
    path.write_text(json.dumps(doc, indent=2, ensure_ascii=False) + "\n")
    if path == FIGURES:
        render(doc)
    return m


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("show", help="print the table")
    r = sub.add_parser("render", help="rewrite the tables of README.md and benchmarks/README.md")
    r.add_argument("--check", action="store_true", help="only check; exit 1 when a table is out of date")
    m = sub.add_parser("measure", help="run a figure's benchmark and record it")
    m.add_argument("figure")
    m.add_argument(
        "args", nargs=argparse.REMAINDER, help="-- then the benchmark's arguments (default: the figure's)"
    )
    a = ap.parse_args(argv)
    if a.command == "show":
        print(table(load()))
    elif a.command == "render":
        stale = render(load(), check=a.check)
        for p in stale:
            print(f"{p}: {'out of date' if a.check else 'rewritten'}")
        return 1 if a.check and stale else 0
    else:
        rest = a.args[1:] if a.args[:1] == ["--"] else a.args
        print(json.dumps(measure(a.figure, rest or None), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
