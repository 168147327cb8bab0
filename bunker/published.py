"""The authors' published files (sprocket speeds, chassis mesh): where they are, fetching, checksums.

The files are never committed. They are found in a data directory chosen, in this order, by an explicit
argument, ``$BUNKER_DATA_DIR``, or by default ``raw_data/published`` of the repository in a source
checkout and ``$XDG_DATA_HOME/bunker/published`` (``~/.local/share/bunker/published``) for an installed
package; ``bunker fetch-data`` downloads them from the authors' repository into such a directory and
verifies the SHA-256 checksums recorded in ``raw_data/manifest.yaml`` (package data: ``bunker/raw_data``
of an installed package, the repository's ``raw_data/`` in a checkout).
"""

from __future__ import annotations

import os
import urllib.request
from importlib import resources
from pathlib import Path

from bunker.atomic import atomic_path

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
    from bunker.data.manifest import load_measurement_manifest

    return [e for e in load_measurement_manifest(manifest) if e.file.startswith("published/")]


def verify_file(path: Path, sha256: str) -> None:
    """Raise ValueError naming the file if its SHA-256 differs from the recorded one."""
    from bunker.data.manifest import sha256_of

    got = sha256_of(path)
    if got != sha256:
        raise ValueError(
            f"{path}: SHA-256 {got} does not match the recorded {sha256} (corrupt or wrong file)"
        )


def fetch(
    dest: Path, manifest: Path = MANIFEST, source_dir: Path | None = None, timeout: float = 60.0
) -> list[Path]:
    """Copy (from ``source_dir``) or download the published files into ``dest`` and verify them.

    Existing files with the right checksum are kept. Each file is written to a temporary name and
    renamed only after its checksum matched, so a failed download leaves nothing behind.

    Returns:
        The paths of the verified files.
    """
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    out = []
    for e in published_entries(manifest):
        name = Path(e.file).name
        target = dest / name
        if target.is_file():
            try:
                verify_file(target, e.sha256)
                out.append(target)
                continue
            except ValueError:
                pass
        with atomic_path(target) as tmp:
            if source_dir is not None:
                src = Path(source_dir) / name
                if not src.is_file():
                    raise FileNotFoundError(f"{src}: published file not found in the source directory")
                tmp.write_bytes(src.read_bytes())
            else:
                try:
                    with urllib.request.urlopen(e.source, timeout=timeout) as r:  # noqa: S310 (https URL from the manifest)
                        tmp.write_bytes(r.read())
                except OSError as exc:
                    raise OSError(
                        f"{e.source}: download failed ({exc}); set --source-dir to copy a local mirror"
                    ) from None
            origin = Path(source_dir) / name if source_dir is not None else e.source
            try:
                verify_file(tmp, e.sha256)
            except ValueError as exc:
                raise ValueError(f"{origin}: {str(exc).split(': ', 1)[1]}") from None
        out.append(target)
    return out
