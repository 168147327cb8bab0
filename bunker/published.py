"""The authors' published files (sprocket speeds, chassis mesh): where they are, fetching, checksums.

The files are never committed. They are found in a data directory chosen, in this order, by an explicit
argument, ``$BUNKER_DATA_DIR`` or ``raw_data/published`` of the repository; ``bunker fetch-data``
downloads them from the authors' repository into such a directory and verifies the SHA-256 checksums
recorded in ``raw_data/manifest.yaml``.
"""

from __future__ import annotations

import os
import urllib.request
from pathlib import Path

from bunker.atomic import atomic_path

REPO_ROOT = Path(__file__).resolve().parents[1]
MANIFEST = REPO_ROOT / "raw_data" / "manifest.yaml"


def default_data_dir() -> Path:
    """``$BUNKER_DATA_DIR`` or ``<repo>/raw_data/published``."""
    env = os.environ.get("BUNKER_DATA_DIR")
    return Path(env) if env else REPO_ROOT / "raw_data" / "published"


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
