"""Where the tests find the authors' published files: one helper for every test and benchmark.

Looked for, in this order, in ``$BUNKER_DATA_DIR``, ``<repo>/raw_data/published`` (where the README's
``bunker fetch-data`` puts them) and ``<repo>/../shared/raw_data/published`` (a shared checkout beside
the repository); the first directory holding the wanted file wins.
"""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MARKER = "Fig_15_speeds.mat"
"""A file every complete copy of the published data holds."""


def candidate_dirs(repo: Path | None = None, env: str | None = None) -> list[Path]:
    """The directories searched, in order.

    Args:
        repo: the repository root; None: :data:`REPO` (read at call time).
        env: value of ``$BUNKER_DATA_DIR``; None reads the environment (an empty value counts as unset).
    """
    repo = REPO if repo is None else Path(repo)
    env = os.environ.get("BUNKER_DATA_DIR") if env is None else env
    dirs = [Path(env)] if env else []
    return dirs + [repo / "raw_data" / "published", repo.parent / "shared" / "raw_data" / "published"]


def published_dir(name: str = MARKER, repo: Path | None = None, env: str | None = None) -> Path | None:
    """The first candidate directory holding ``name``, or None.

    Args:
        name: file to look for (default :data:`MARKER`; ``chassis.stl``, ``SHA256SUMS``, ...).
        repo: the repository root; None: :data:`REPO`.
        env: value of ``$BUNKER_DATA_DIR``; None reads the environment.
    """
    return next((d for d in candidate_dirs(repo, env) if (d / name).is_file()), None)


def describe(repo: Path | None = None, env: str | None = None) -> str:
    """The searched directories, for skip messages."""
    return ", ".join(str(d) for d in candidate_dirs(repo, env))
