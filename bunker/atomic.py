"""The project's one atomic writer: a reader never sees a half-written file, a failure keeps the old one.

Two granularities:

* one file: :func:`atomic_write_text`, :func:`atomic_write_bytes`, and :func:`atomic_path` for writers
  that want a file name (matplotlib's ``savefig``, ``numpy.savez``, Rerun's ``save``): the content goes
  to a temporary file beside the target, which is renamed over the target once it is complete;
* an output set (the files of one run directory): :func:`atomic_dir` yields a temporary directory
  beside the target; the files written into it are moved into the target only when the block ends
  without an exception. Files of the target that the set does not contain are kept.

Either way a failure before the end (an exception, a full disk) leaves the old files as they were and
removes the temporary ones. Files are created with the permissions of an ordinary ``open``: ``0666``
less the process's umask (``0644`` with the usual umask ``022``), not the ``0600`` of
:func:`tempfile.mkstemp`; directories that are created get ``0777`` less the umask.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_dir", "atomic_path", "atomic_write_bytes", "atomic_write_text", "file_mode"]


def file_mode() -> int:
    """Permission bits of a new file under the current umask (``0o666 & ~umask``)."""
    # os.umask can only be read by setting it; set it straight back (a process-wide value)
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed to ``path`` when the block succeeds.

    The temporary name ends with the target's suffix (``.png``, ``.npz``), so writers that pick the
    format from the name (or append one) write to the yielded path itself. The parent directory is
    created if needed.

    Args:
        path: the target file.

    Yields:
        The temporary file's path (the file exists, empty).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (no newline translation); returns ``path``."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding=encoding, newline="") as fh:
        fh.write(text)
    return Path(path)


@contextlib.contextmanager
def atomic_dir(out_dir: str | Path) -> Iterator[Path]:
    """A temporary directory beside ``out_dir`` for a run's output set, moved into ``out_dir`` at the end.

    Write every file of the set into the yielded directory. When the block ends without an exception
    the files are moved into ``out_dir`` (created if needed; files of the same name replaced, other
    files kept); when it raises, nothing in ``out_dir`` changes and the temporary directory is removed.
    Sub-directories of the set are not supported (a run's outputs are flat).

    Args:
        out_dir: the target directory.

    Yields:
        The temporary directory (on the same file system as ``out_dir``, so the moves are renames).

    Raises:
        IsADirectoryError: the block wrote a sub-directory.
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".tmp", dir=out_dir.parent))
    try:
        yield tmp
        files = sorted(tmp.iterdir())
        subdirs = [f.name for f in files if f.is_dir()]
        if subdirs:
            raise IsADirectoryError(
                f"{out_dir}: an output set is flat; the writer made the directories {subdirs}"
            )
        mode = file_mode()
        for f in files:
            os.chmod(f, mode)
        out_dir.mkdir(exist_ok=True)
        for f in files:
            os.replace(f, out_dir / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
