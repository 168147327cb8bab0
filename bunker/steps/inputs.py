"""Input steps of the workflow: the published files, and measurement recordings -> ``measured.csv``."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from bunker.atomic import atomic_path, atomic_write_text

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
    valid copy, else downloaded (if ``download``) and verified. A file that none of these provides is
    not an error: ``inputs.json`` records it as unavailable (and why), and the experiments then run on
    their commanded profiles.

    Returns:
        The content of ``inputs.json``: ``files`` (name -> ``{"available", "origin", "experiment",
        "kind"}``), ``source`` (``copied from <dir>``, ``downloaded``, ``partial`` or ``unavailable``),
        ``directory`` and ``notes``.
    """
    from bunker.published import default_data_dir, published_entries, verify_file

    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    src = Path(source_dir) if source_dir else default_data_dir()
    notes: list[str] = []
    files: dict[str, dict[str, Any]] = {}
    for e in published_entries():
        name = Path(e.file).name
        origin, why = _provide_file(
            dest / name, src / name, e.source, e.sha256, download, timeout, verify_file
        )
        if why:
            notes.append(why)
        files[name] = {
            "available": origin is not None,
            "origin": origin,
            "kind": e.kind,
            "experiment": e.experiment,
        }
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
    info = {"source": source, "directory": str(dest), "files": files, "notes": notes}
    atomic_write_text(dest / "inputs.json", json.dumps(info, indent=2) + "\n")
    return info


def _provide_file(target, src, url, sha256, download, timeout, verify) -> tuple[str | None, str]:
    """(origin, note) of one published file: "kept", "copied", "downloaded" or None (unavailable)."""
    import urllib.request

    if target.is_file():
        try:
            verify(target, sha256)
            return "kept", ""
        except ValueError:
            target.unlink()
    attempts = [("copied", lambda: src.read_bytes())] if src.is_file() else []
    if download:
        attempts.append(("downloaded", lambda: urllib.request.urlopen(url, timeout=timeout).read()))  # noqa: S310
    notes = [] if src.is_file() else [f"{src} not found"]
    for origin, read in attempts:
        try:
            with atomic_path(target) as tmp:
                tmp.write_bytes(read())
                verify(tmp, sha256)
            return origin, ""
        except (OSError, ValueError) as exc:
            notes.append(f"{'copy' if origin == 'copied' else 'download'} failed: {exc}")
    if not download:
        notes.append("download disabled (data.download: false)")
    return None, f"{target.name} unavailable: " + "; ".join(notes)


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
