"""The authors' published files (sprocket speeds, chassis mesh): where they are, fetching, checksums.

The files are never committed. They are found in a data directory chosen, in this order, by an explicit
argument, ``$BUNKER_DATA_DIR``, or by default ``raw_data/published`` of the repository in a source
checkout and ``$XDG_DATA_HOME/bunker/published`` (``~/.local/share/bunker/published``) for an installed
package; ``bunker fetch-data`` downloads them from the authors' repository into such a directory and
verifies the SHA-256 checksums recorded in ``raw_data/manifest.yaml`` (package data: ``bunker/raw_data``
of an installed package, the repository's ``raw_data/`` in a checkout).

The checksums are also checked on use: :func:`input_files` (called by the runners before a solve)
refuses a published file whose SHA-256 differs from the manifest's, and lists the path and SHA-256 of
every input file of a run for its ``run.json``. A file that the manifest does not list (a recording
of the user's own, under another name) is hashed and recorded, not checked.
"""

from __future__ import annotations

import functools
import os
import urllib.request
from importlib import resources
from pathlib import Path

from bunker.atomic import atomic_dir
from bunker.errors import DataError

REPO_ROOT = Path(__file__).resolve().parents[1]
"""The directory above the package: the repository in a source checkout, ``site-packages`` when installed."""


def _checkout_root() -> Path | None:
    """The repository root when running from a source checkout (it has ``raw_data/manifest.yaml``)."""
    return REPO_ROOT if (REPO_ROOT / "raw_data" / "manifest.yaml").is_file() else None


def packaged_manifest() -> Path:
    """The data manifest: ``bunker/raw_data/manifest.yaml`` when installed, else the checkout's.

    When neither exists the installed location is returned, so that reading it names that file.
    """
    pkg = Path(str(resources.files("bunker")))
    installed = pkg / "raw_data" / "manifest.yaml"
    root = _checkout_root()
    if installed.is_file() or root is None:
        return installed
    return root / "raw_data" / "manifest.yaml"


MANIFEST = packaged_manifest()


def default_data_dir() -> Path:
    """``$BUNKER_DATA_DIR``, else ``<repo>/raw_data/published`` in a checkout, else the user data directory.

    The user data directory is ``$XDG_DATA_HOME/bunker/published`` (default
    ``~/.local/share/bunker/published``).
    """
    env = os.environ.get("BUNKER_DATA_DIR")
    if env:
        return Path(env)
    root = _checkout_root()
    if root is not None:
        return root / "raw_data" / "published"
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "bunker" / "published"


def published_entries(manifest: Path = MANIFEST):
    """Manifest entries of the published files (those under ``published/``)."""
    from bunker.manifest import load_measurement_manifest

    return [e for e in load_measurement_manifest(manifest) if e.file.startswith("published/")]


def verify_file(path: Path, sha256: str) -> None:
    """Raise :class:`DataError` (a ``ValueError``) naming the file if its SHA-256 differs from ``sha256``."""
    from bunker.manifest import sha256_of

    got = sha256_of(path)
    if got != sha256:
        raise DataError(f"{path}: SHA-256 {got} does not match the recorded {sha256} (corrupt or wrong file)")


def published_checksums(manifest: Path = MANIFEST) -> dict[str, str]:
    """File name -> SHA-256 of every published file of the manifest.

    Read once per version of the manifest file (its path, size and modification time): parsing the
    YAML takes tens of milliseconds, and every run asks.
    """
    st = Path(manifest).stat()
    return dict(_checksums(str(manifest), st.st_size, st.st_mtime_ns))


@functools.lru_cache(maxsize=8)
def _checksums(manifest: str, size: int, mtime_ns: int) -> tuple[tuple[str, str], ...]:
    """:func:`published_checksums` of one version of the manifest (``size`` and ``mtime_ns`` key it)."""
    return tuple((Path(e.file).name, e.sha256) for e in published_entries(Path(manifest)))


def verify_published(path: Path, manifest: Path = MANIFEST) -> dict[str, str]:
    """Hash an input file and check it against the manifest when the manifest lists its name.

    Args:
        path: the file (e.g. ``<data dir>/Fig_20_speeds.mat``).
        manifest: the data manifest.

    Returns:
        ``{"path", "sha256", "checked"}`` with ``checked`` ``"manifest"`` (it matched) or ``"not in the
        manifest"``.

    Raises:
        DataError: the name is a published file's and the SHA-256 differs; the message names the file,
            both checksums, the manifest and what to do.
    """
    from bunker.manifest import sha256_of

    path = Path(path)
    got = sha256_of(path)
    want = published_checksums(manifest).get(path.name)
    if want is not None and got != want:
        raise DataError(
            f"{path}: SHA-256 {got} does not match {want} recorded for published/{path.name} in {manifest} "
            f"(a corrupt, truncated or edited copy); get a good copy with `bunker fetch-data --dest "
            f"{path.parent}`, or give a recording of your own another name (experiment.inputs.recorded.file)"
        )
    return {"path": str(path), "sha256": got, "checked": "manifest" if want else "not in the manifest"}


def recorded_input_path(experiment, data_dir: Path | None, input_source: str = "auto") -> Path | None:
    """The recorded input file a run would read (as :func:`bunker.sim.inputs.select_input`), or None.

    Args:
        experiment: a :class:`bunker.spec.ExperimentSpec`.
        data_dir: the data directory (None: none).
        input_source: ``auto``, ``recorded`` or ``commanded``.
    """
    if input_source == "commanded" or experiment.recorded_file is None or data_dir is None:
        return None
    path = Path(data_dir) / experiment.recorded_file
    return path if path.is_file() else None


def input_files(
    setup, data_dir: Path | None, input_source: str = "auto", *, recorded: bool = True
) -> list[dict[str, str]]:
    """The input files of a run with their SHA-256, the published ones checked against the manifest.

    Args:
        setup: the run's :class:`bunker.spec.Setup` (its parameter files are listed).
        data_dir: the data directory of the run.
        input_source: ``auto``, ``recorded`` or ``commanded``.
        recorded: include the recorded input (False when the run is given its input directly).

    Returns:
        One ``{"role", "path", "sha256", "checked"}`` per file: the recorded input (role ``recorded
        input``) and every parameter file (role ``parameters``; ``checked`` ``"-"``).

    Raises:
        DataError: the recorded input is a published file that fails its checksum.
    """
    from bunker.manifest import sha256_of

    out = []
    path = recorded_input_path(setup.experiment, data_dir, input_source) if recorded else None
    if path is not None:
        out.append({"role": "recorded input", **verify_published(path)})
    for f in setup.files:
        out.append({"role": "parameters", "path": str(f), "sha256": sha256_of(f), "checked": "-"})
    return out


def fetch(
    dest: Path, manifest: Path = MANIFEST, source_dir: Path | None = None, timeout: float = 60.0
) -> list[Path]:
    """Copy (from ``source_dir``) or download the published files into ``dest`` and verify them.

    Existing files with the right checksum are kept. The missing or bad files are written into a
    temporary directory beside ``dest`` and verified there; they are moved into ``dest`` together
    (:func:`bunker.atomic.atomic_dir`) only when every file is good, so a failed fetch leaves ``dest``
    as it was (not created when it did not exist) and nothing half-written.

    Returns:
        The paths of the verified files.

    Raises:
        DataError: a copied or downloaded file fails its checksum (naming where it came from).
        OSError: a source file is missing or a download failed.
    """
    dest = Path(dest)
    entries = published_entries(manifest)
    todo = []
    for e in entries:
        target = dest / Path(e.file).name
        if target.is_file():
            try:
                verify_file(target, e.sha256)
                continue
            except ValueError:
                pass
        todo.append(e)
    if todo:
        with atomic_dir(dest) as tmp:
            for e in todo:
                _fetch_one(e, tmp / Path(e.file).name, source_dir, timeout)
    return [dest / Path(e.file).name for e in entries]


def _fetch_one(entry, tmp: Path, source_dir: Path | None, timeout: float) -> None:
    """Copy or download one published file to ``tmp`` and verify it (errors name its origin)."""
    name = Path(entry.file).name
    if source_dir is not None:
        src = Path(source_dir) / name
        if not src.is_file():
            raise FileNotFoundError(f"{src}: published file not found in the source directory")
        tmp.write_bytes(src.read_bytes())
    else:
        try:
            with urllib.request.urlopen(entry.source, timeout=timeout) as r:  # noqa: S310 (https URL from the manifest)
                tmp.write_bytes(r.read())
        except OSError as exc:
            raise OSError(
                f"{entry.source}: download failed ({exc}); set --source-dir to copy a local mirror"
            ) from None
    origin = Path(source_dir) / name if source_dir is not None else entry.source
    try:
        verify_file(tmp, entry.sha256)
    except ValueError as exc:
        raise DataError(f"{origin}: {str(exc).split(': ', 1)[1]}") from None
