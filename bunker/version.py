"""The package version and, in a git checkout, the commit the code is at: what a result was made with.

The version has one home, ``bunker.__version__`` (``pyproject.toml`` reads it from there, so the installed
distribution's metadata, :func:`importlib.metadata.version`, says the same). The commit is known only
when the package runs from a git checkout (``.git`` beside the ``bunker/`` directory: a clone, a worktree
or an editable install); an installed wheel has none, and that is not an error.
"""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path

from bunker import __version__

__all__ = ["__version__", "git_state", "provenance", "version_string"]

_GIT_TIMEOUT_S = 10.0


def git_state(root: Path) -> tuple[str | None, bool | None]:
    """The commit a git checkout is at and whether tracked files differ from it.

    Args:
        root: the checkout's top directory (the one holding ``.git``, a directory or, in a worktree,
            a file).

    Returns:
        ``(commit, dirty)``: the full SHA-1 of ``HEAD`` and True when a tracked file is modified, staged
        or deleted (untracked files do not count); ``(None, None)`` when ``root`` is not a checkout, git
        is not installed or fails.
    """
    root = Path(root)
    if not (root / ".git").exists():
        return None, None

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(
                ["git", "-C", str(root), *args],
                capture_output=True,
                text=True,
                timeout=_GIT_TIMEOUT_S,
                check=False,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout if out.returncode == 0 else None

    head = git("rev-parse", "--verify", "HEAD")
    if head is None:
        return None, None
    status = git("status", "--porcelain", "--untracked-files=no")
    return head.strip(), None if status is None else bool(status.strip())


@functools.lru_cache(maxsize=1)
def provenance() -> dict:
    """The code that is running: ``{"version", "commit", "dirty"}`` (JSON-ready).

    ``commit`` (full SHA-1) and ``dirty`` (tracked files modified) are None outside a git checkout.
    Computed once per process (a run in a loop, e.g. the reduced model in a controller, pays for the
    ``git`` calls once); a tree edited while the process runs keeps the state of the first call.
    """
    commit, dirty = git_state(Path(__file__).resolve().parents[1])
    return {"version": __version__, "commit": commit, "dirty": dirty}


def version_string() -> str:
    """``bunker 0.1.0`` or, in a checkout, ``bunker 0.1.0 (git 1a2b3c4d5e6f, dirty)``: for ``--version``."""
    p = provenance()
    if p["commit"] is None:
        return f"bunker {p['version']}"
    return f"bunker {p['version']} (git {p['commit'][:12]}{', dirty' if p['dirty'] else ''})"
