"""The project's one atomic writer: a reader never sees a half-written file, a failure keeps the old ones.

Two granularities:

* one file: :func:`atomic_write_text`, :func:`atomic_write_bytes`, and :func:`atomic_path` for writers
  that want a file name (matplotlib's ``savefig``, ``numpy.savez``, Rerun's ``save``): the content goes
  to a temporary file beside the target, which is renamed over the target once it is complete;
* an output set, the files of one run or one step: :func:`atomic_dir` (a run directory: a temporary
  directory beside it is written, then its files replace the target's) and :func:`atomic_files` (files
  anywhere, each with a temporary file beside it). The set is committed as a whole: every old file of
  the set is kept aside (a hard link, or a copy where links are refused) before the first new file is
  renamed into place, and when any rename fails (a file that cannot be replaced, a full disk) the files
  already replaced are put back, so the output set is either all new or all old. Files of a run
  directory that the set does not contain are kept, except the names the run *owns* (``owns=``): those
  the run did not write are removed with the commit (a ``scene.npz`` of an earlier run with ``--scene``
  does not stay beside the results of a run without it).

A failure before the commit (an exception in the block, Ctrl-C) leaves the old files as they were and
removes the temporary ones; directories the writer created for nothing are removed again. Files are
created with the permissions of an ordinary ``open``: ``0666`` less the process's umask (``0644`` with
the usual umask ``022``), not the ``0600`` of :func:`tempfile.mkstemp`; directories that are created
get ``0777`` less the umask. Errors name the target paths, never the temporary ones.
:func:`check_output_dir` finds the usual output-path problems (a file where the directory should be,
a directory without write permission) before a run starts.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

__all__ = [
    "atomic_dir",
    "atomic_files",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_dir",
    "file_mode",
]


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


def _missing_parents(path: Path) -> list[Path]:
    """The ancestors of ``path`` (itself excluded) that do not exist yet, outermost first."""
    missing = []
    for parent in path.parents:
        if parent.exists():
            break
        missing.append(parent)
    return missing[::-1]


def _remove_if_empty(dirs: Iterable[Path]) -> None:
    """Remove the directories a failed writer created (innermost first), as long as they are empty."""
    for d in sorted(dirs, key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):
            d.rmdir()


def _user_error(exc: OSError, names: dict[Path, Path]) -> OSError:
    """``exc`` with the temporary paths in its file names replaced by their targets' (same type, errno).

    Args:
        exc: the error of a writer.
        names: temporary path (a file or a directory) -> the target it stands for.
    """

    def user(name: object) -> object:
        if isinstance(name, str | os.PathLike):
            p = Path(name)
            for tmp, target in names.items():
                if p == tmp or tmp in p.parents:
                    return str(target / p.relative_to(tmp)) if p != tmp else str(target)
        return name

    filename, filename2 = user(exc.filename), user(exc.filename2)
    if filename == exc.filename and filename2 == exc.filename2:
        return exc
    return type(exc)(exc.errno, exc.strerror, filename, None, filename2)


def _error(kind: type[OSError], err: int | None, message: str) -> OSError:
    """An ``OSError`` of type ``kind`` whose text is ``message`` (path first), with errno ``err``."""
    exc = kind(message)
    exc.errno = err
    return exc


def check_output_dir(out_dir: str | Path, names: Iterable[str] = (), what: str = "output directory") -> Path:
    """Check before a run that its output set can be written to ``out_dir``; returns ``out_dir``.

    Catches what would otherwise fail only after the solve: ``out_dir`` (or a directory above it) is a
    file, the nearest existing directory is not writable (the temporary directory is made beside
    ``out_dir``, the files are moved into it), or one of ``names`` in ``out_dir`` is a directory.
    Nothing is created.

    Args:
        out_dir: the output directory (it need not exist).
        names: the files the run will write into it.
        what: how the messages name ``out_dir`` (e.g. ``--out``).

    Raises:
        NotADirectoryError: ``out_dir`` or a directory above it is a file.
        PermissionError: no permission to create or write the files.
        IsADirectoryError: an output file's name is taken by a directory.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise _error(NotADirectoryError, errno.ENOTDIR, f"{what} {out_dir} is a file, not a directory")
    for parent in out_dir.parents:
        if parent.exists():
            if not parent.is_dir():
                raise _error(
                    NotADirectoryError,
                    errno.ENOTDIR,
                    f"{what} {out_dir} cannot be created: {parent} is a file",
                )
            break
    writable = [out_dir, out_dir.parent] if out_dir.is_dir() else [parent]
    for d in writable:
        if d.exists() and not os.access(d, os.W_OK | os.X_OK):
            raise _error(
                PermissionError,
                errno.EACCES,
                f"{what} {out_dir} cannot be written: no write permission in {d}",
            )
    for n in names:
        if (out_dir / n).is_dir():
            raise _error(
                IsADirectoryError,
                errno.EISDIR,
                f"{what} {out_dir}: a directory is in the way of the output file {n}",
            )
    return out_dir


def _keep_aside(target: Path, backup: Path) -> None:
    """Keep the old ``target`` at ``backup``: a hard link, or a copy where links are refused."""
    try:
        os.link(target, backup, follow_symlinks=False)
    except OSError:
        shutil.copy2(target, backup, follow_symlinks=False)


def _commit(
    moves: Sequence[tuple[Path, Path]], removals: Sequence[Path], aside: Callable[[Path], Path]
) -> None:
    """Rename every ``(new, target)`` and remove every ``removals`` path as one change, or none of it.

    Each old target is first kept at ``aside(target)`` (a path on the target's file system); if a
    rename or a removal then fails, the targets already changed get their old file back (or are
    removed when they had none) and the error is raised naming the target.
    """
    targets = [t for _, t in moves] + list(removals)
    for t in targets:
        if t.is_dir() and not t.is_symlink():
            raise _error(IsADirectoryError, errno.EISDIR, f"{t}: a directory is in the way of an output file")
    backups: dict[Path, Path] = {}
    for t in targets:
        if t.exists() or t.is_symlink():
            backups[t] = aside(t)
            try:
                _keep_aside(t, backups[t])
            except OSError as exc:
                raise _error(
                    type(exc),
                    exc.errno,
                    f"{t}: cannot keep the old file for a rollback ({exc.strerror or exc})",
                ) from None
    done: list[Path] = []
    try:
        for new, t in moves:
            try:
                os.replace(new, t)
            except OSError as exc:
                raise _error(
                    type(exc),
                    exc.errno,
                    f"{t}: cannot be replaced ({exc.strerror or exc}); the earlier outputs are kept",
                ) from None
            done.append(t)
        for t in removals:
            try:
                t.unlink()
            except OSError as exc:
                raise _error(
                    type(exc),
                    exc.errno,
                    f"{t}: cannot be removed ({exc.strerror or exc}); the earlier outputs are kept",
                ) from None
            done.append(t)
    except BaseException:
        for t in reversed(done):
            with contextlib.suppress(OSError):
                if t in backups:
                    os.replace(backups[t], t)
                else:
                    t.unlink()
        raise


@contextlib.contextmanager
def atomic_dir(out_dir: str | Path, owns: Iterable[str] = ()) -> Iterator[Path]:
    """A temporary directory beside ``out_dir`` for a run's output set, committed into ``out_dir`` at the end.

    Write every file of the set into the yielded directory. When the block ends without an exception
    the files replace those of the same name in ``out_dir`` (created if needed) as one change (see the
    module docstring); files of ``out_dir`` outside the set are kept, except the names in ``owns`` that
    the block did not write, which are removed. When the block or the commit fails, nothing in
    ``out_dir`` changes and the temporary directory is removed.

    Sub-directories of the set are not supported (a run's outputs are flat).

    Args:
        out_dir: the target directory.
        owns: file names that belong to this kind of output set (e.g. ``signals.csv``, ``run.json``,
            ``scene.npz``): a name the block did not write is removed from ``out_dir``.

    Yields:
        The temporary directory (on the same file system as ``out_dir``, so the moves are renames).

    Raises:
        IsADirectoryError: the block wrote a sub-directory, or a directory is in the way of a file.
        OSError: the commit failed (naming the file in ``out_dir``); the old set is intact.
    """
    out_dir = Path(out_dir)
    created = _missing_parents(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".tmp", dir=out_dir.parent))
    ok = False
    try:
        try:
            yield tmp
        except OSError as exc:
            raise _user_error(exc, {tmp: out_dir}) from exc
        files = sorted(tmp.iterdir())
        subdirs = [f.name for f in files if f.is_dir()]
        if subdirs:
            raise IsADirectoryError(
                f"{out_dir}: an output set is flat; the writer made the directories {subdirs}"
            )
        mode = file_mode()
        for f in files:
            os.chmod(f, mode)
        written = {f.name for f in files}
        stale = [out_dir / n for n in sorted(set(owns) - written) if (out_dir / n).exists()]
        made_out = not out_dir.exists()
        out_dir.mkdir(exist_ok=True)
        aside = tmp / ".old"  # the files are already listed: the old ones go beside the new ones
        aside.mkdir()
        try:
            _commit([(f, out_dir / f.name) for f in files], stale, lambda t: aside / t.name)
        except BaseException:
            if made_out:
                _remove_if_empty([out_dir])
            raise
        ok = True
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if not ok:
            _remove_if_empty(created)


@contextlib.contextmanager
def atomic_files(*paths: str | Path) -> Iterator[list[Path]]:
    """Temporary paths beside ``paths`` (in the same order), committed as one change at the end.

    For a step whose outputs are several files, not one run directory (a table and its figure, the
    four summary tables). Each temporary name ends with its target's suffix, as in
    :func:`atomic_path`; parent directories are created as needed. When the block ends without an
    exception every target is replaced as one change (see the module docstring); when the block or
    the commit fails, no target changes.

    Yields:
        The temporary paths (the files exist, empty).

    Raises:
        ArgumentError: the same path given twice.
        OSError: the commit failed (naming the target); the old files are intact.
    """
    targets = [Path(p) for p in paths]
    if len({p.resolve() for p in targets}) != len(targets):
        from bunker.errors import ArgumentError

        raise ArgumentError(f"atomic_files: a path is given twice in {[str(p) for p in targets]}")
    created = sorted({d for p in targets for d in [*_missing_parents(p)]})
    temps: list[Path] = []
    asides: dict[Path, Path] = {}
    ok = False
    try:
        for p in targets:
            p.parent.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".tmp{p.suffix}", dir=p.parent)
            os.close(fd)
            temps.append(Path(name))
        try:
            yield list(temps)
        except OSError as exc:
            raise _user_error(exc, dict(zip(temps, targets, strict=True))) from exc
        mode = file_mode()
        for t in temps:
            os.chmod(t, mode)

        def aside(target: Path) -> Path:  # one directory per target directory: links stay on its device
            if target.parent not in asides:
                asides[target.parent] = Path(
                    tempfile.mkdtemp(prefix=".old.", suffix=".tmp", dir=target.parent)
                )
            return asides[target.parent] / target.name

        _commit(list(zip(temps, targets, strict=True)), [], aside)
        ok = True
    finally:
        for t in temps:
            t.unlink(missing_ok=True)
        for a in asides.values():
            shutil.rmtree(a, ignore_errors=True)
        if not ok:
            _remove_if_empty(created)
