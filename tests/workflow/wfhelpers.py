"""Helpers of the workflow tests: running Snakemake in a scratch directory, a synthetic Vicon export."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import published_data

REPO = Path(__file__).resolve().parents[2]
SNAKEFILE = REPO / "Snakefile"


def published_dir() -> Path:
    """The published files' directory (``tests/published_data.py``), else the first place searched."""
    return published_data.published_dir() or published_data.candidate_dirs()[0]


def snakemake(workdir: Path, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """Run ``snakemake --snakefile <repo>/Snakefile --directory workdir ARGS`` and capture its output."""
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(SNAKEFILE),
        "--directory",
        str(workdir),
        *args,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=REPO)


def copy_repo_config(workdir: Path) -> Path:
    """Copy the repository's ``config/`` into ``workdir`` (its relative paths then resolve there)."""
    shutil.copytree(REPO / "config", workdir / "config")
    return workdir / "config" / "config.yaml"


def job_counts(output: str) -> dict[str, int]:
    """The ``Job stats`` table of a Snakemake run or dry run: rule -> number of jobs."""
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("Job stats:"))
    counts = {}
    for line in lines[start + 3 :]:
        parts = line.split()
        if len(parts) != 2 or not parts[1].isdigit():
            break
        counts[parts[0]] = int(parts[1])
    return counts


def write_vicon_csv(
    path: Path, duration: float = 3.0, rate: int = 100, start=(0.0, 0.0), yaw0: float = 0.0
) -> Path:
    """A one-object Vicon Tracker export (mm, deg, Euler XYZ): a slow left turn, V = 0.2 m/s, 0.2 rad/s.

    The object starts moving at once; a short occlusion (empty cells) at 1.0-1.05 s is bridged by the
    preprocessing.
    """
    t = np.arange(int(duration * rate)) / rate
    yaw = yaw0 + 0.2 * t
    x = start[0] + np.cumsum(0.2 * np.cos(yaw)) / rate
    y = start[1] + np.cumsum(0.2 * np.sin(yaw)) / rate
    lines = ["Objects", str(rate), ",,Global Angle Bunker:Bunker,,,,,", "Frame,Sub Frame,RX,RY,RZ,TX,TY,TZ"]
    lines.append(",,deg,deg,deg,mm,mm,mm")
    for k in range(t.size):
        if 1.0 < t[k] < 1.05:
            lines.append(f"{k + 1},0,,,,,,")
        else:
            cells = (0.0, 0.0, np.degrees(yaw[k]), 1000 * x[k], 1000 * y[k], 250.0)
            lines.append(f"{k + 1},0," + ",".join(f"{v:.6f}" for v in cells))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path
