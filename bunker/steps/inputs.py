"""Input steps of the workflow: the published files, and measurement recordings -> ``measured.csv``."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from bunker.atomic import atomic_dir

__all__ = ["preprocess_experiment", "provide_published"]


def provide_published(
    dest: str | Path,
    source_dir: str | Path | None = None,
    download: bool = True,
    timeout: float = 30.0,
) -> dict[str, Any]:
    """Make the authors' published files available in ``dest`` (verified) and write ``dest/inputs.json``.

    Each file of ``raw_data/manifest.yaml`` is kept if ``dest`` already has it with the right SHA-256,
    else copied from ``source_dir`` (default :func:`bunker.published.default_data_dir`) when that has a
    valid copy, else downloaded (if ``download``) and verified. A file that none of these provides
    because it is nowhere to be found (not in ``source_dir``, download disabled or failed) is not an
    error: ``inputs.json`` records it as unavailable (and why), the experiments then run on their
    commanded profiles and say so (run.json ``warnings``, the runs table). A file that is there but
    fails its checksum (in ``dest``, ``source_dir`` or downloaded) and has no good copy is an error: a
    corrupt or edited recording must not turn an experiment into a commanded-input run unnoticed.

    The new files and ``inputs.json`` are committed together (:func:`bunker.atomic.atomic_dir`).

    Returns:
        The content of ``inputs.json``: ``files`` (name -> ``{"available", "origin", "experiment",
        "kind"}``), ``source`` (``copied from <dir>``, ``downloaded``, ``partial`` or ``unavailable``),
        ``directory`` and ``notes``.

    Raises:
        DataError: a published file fails its checksum and no good copy is available (naming the file,
            where it came from and both checksums); nothing is written then.
    """
    from bunker.errors import DataError
    from bunker.published import default_data_dir, published_entries
    from bunker.version import provenance

    dest = Path(dest)
    src = Path(source_dir) if source_dir else default_data_dir()
    notes: list[str] = []
    corrupt: list[str] = []
    files: dict[str, dict[str, Any]] = {}
    with atomic_dir(dest) as tmp:
        for e in published_entries():
            name = Path(e.file).name
            origin, why, bad = _provide_file(dest / name, tmp / name, src / name, e, download, timeout)
            if why:
                (corrupt if bad else notes).append(why)
            files[name] = {
                "available": origin is not None,
                "origin": origin,
                "kind": e.kind,
                "experiment": e.experiment,
            }
        if corrupt:
            raise DataError(
                "published inputs: " + "; ".join(corrupt) + ". A file that fails its checksum is not "
                "replaced by the commanded profile: restore a good copy (bunker fetch-data) or remove it"
            )
        origins = {f["origin"] for f in files.values()}
        if None in origins:
            source = "partial" if len(origins) > 1 else "unavailable"
            notes.append("experiments whose recording is unavailable run on their commanded profiles")
        elif origins == {"downloaded"}:
            source = "downloaded"
        elif origins <= {"copied", "kept"}:
            source = f"copied from {src}"
        else:
            source = f"copied from {src} and downloaded"
        info = {
            "source": source,
            "directory": str(dest),
            "files": files,
            "notes": notes,
            "bunker": provenance(),
        }
        (tmp / "inputs.json").write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    return info


def _provide_file(target, staged, src, entry, download, timeout) -> tuple[str | None, str, bool]:
    """(origin, note, checksum failure) of one published file.

    ``origin`` is "kept" (``target`` is good), "copied" or "downloaded" (written to ``staged`` and
    verified), or None (unavailable); the note says why it is unavailable or what failed its checksum.
    """
    import urllib.request

    from bunker.manifest import sha256_of

    def mismatch(path: Path) -> str:
        got = sha256_of(path)
        return "" if got == entry.sha256 else f"SHA-256 {got}, the manifest's {entry.sha256}"

    failed: list[str] = []  # checksum failures
    notes: list[str] = []
    if target.is_file():
        why = mismatch(target)
        if not why:
            return "kept", "", False
        failed.append(f"{target} fails its checksum ({why})")
    attempts = [("copied", lambda: src.read_bytes())] if src.is_file() else []
    if download:
        attempts.append(
            ("downloaded", lambda: urllib.request.urlopen(entry.source, timeout=timeout).read())  # noqa: S310
        )
    if not src.is_file():
        notes.append(f"{src} not found")
    for origin, read in attempts:
        what = "copy" if origin == "copied" else "download"
        try:
            staged.write_bytes(read())
        except OSError as exc:
            notes.append(f"{what} failed: {exc}")
            continue
        why = mismatch(staged)
        if not why:
            return origin, "", False
        failed.append(f"{src if origin == 'copied' else entry.source} fails its checksum ({why})")
        staged.unlink()
    if failed:
        return None, f"{target.name}: " + "; ".join(failed), True
    if not download:
        notes.append("download disabled (data.download: false)")
    return None, f"{target.name} unavailable: " + "; ".join(notes), False


def preprocess_experiment(
    sources: Sequence[str | Path], out_dir: str | Path, options: str | Path | Mapping | None = None
) -> dict[str, Any]:
    """Run :func:`bunker.data.preprocess.preprocess` on an experiment's recordings.

    Args:
        sources: recordings (files or ROS 2 bag directories).
        out_dir: directory for ``measured.csv`` and ``preprocess.json``.
        options: a preprocess YAML path, a mapping of options, or None for the defaults.

    Returns:
        The content of ``preprocess.json``.
    """
    from bunker.data.preprocess import load_options, options_from_dict, preprocess

    if options is None:
        opt = None
    elif isinstance(options, Mapping):
        opt = options_from_dict(dict(options), where="config measured options")
    else:
        opt = load_options(options)
    return preprocess([Path(s) for s in sources], Path(out_dir), opt)
