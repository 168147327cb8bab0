"""Where parameter files come from: user directories layered over the packaged defaults.

A parameter file is named by its path relative to a parameter directory (``experiments/fig15.yaml``,
``terrain/soils.yaml``, ``firmware.yaml``). It is looked up in an ordered list of layers, first hit wins,
file by file:

1. the user parameter directories: the explicit ``params_dir`` argument (the CLI's ``--params-dir``) or,
   when none is given, ``$BUNKER_PARAMS_DIR``. Either may name several directories separated by
   :data:`os.pathsep` (``:`` on Linux), the first on top. An explicit argument replaces the environment
   variable (as ``--data-dir`` replaces ``$BUNKER_DATA_DIR``); it does not add to it.
2. the packaged defaults: ``bunker/params`` of an installed package (the repository's top-level
   ``params/``, mapped into the package by ``pyproject.toml``) or, in a source checkout, ``params/``
   beside the ``bunker/`` directory. Found through :mod:`importlib.resources`, so an installed package
   works from any directory.

A file in a user directory replaces the packaged file of the same relative path as a whole (a user
``terrain/soils.yaml`` is the soil table, not a patch of it) or adds a new name (``experiments/my_run.yaml``);
every packaged file it does not replace stays visible. A vehicle's ``base:`` chain, its ``track.layout_file``
and ``firmware.yaml`` are looked up through the same layers; a terrain's grid file is read from beside the
terrain's own YAML. A user directory that is the packaged one (``BUNKER_PARAMS_DIR=params`` in a checkout)
is the same layer, listed once.

A user directory is checked when the layers are built: it must exist; a YAML file must be where the
loader looks (in a subdirectory the packaged directory has, ``experiments``, ``terrain``, ..., or a
top-level file it has, ``firmware.yaml``); a ``.yml`` file is an error (the loader reads ``.yaml``). So a
misspelt directory or extension is reported instead of silently ignored; other files (notes, data) are
left alone. The content of a file is validated when it is read, with errors
naming the file and key (:mod:`bunker.spec._reader`).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from bunker.spec._reader import SpecError

ENV_VAR = "BUNKER_PARAMS_DIR"
"""Environment variable naming the user parameter directories (``os.pathsep``-separated)."""

PACKAGED = "packaged"
"""``ParamsLayer.origin`` of the packaged defaults."""

KIND_LABELS = {
    "experiments": "experiment",
    "terrain": "terrain",
    "vehicle": "vehicle variant",
    "solver": "solver",
    "reduced": "reduced-mode settings",
    "rigs": "rig",
}
"""Name of one file of each kind of named parameter file, for messages."""

_NOT_NAMES = {"terrain": ("soils",), "vehicle": ("track_layout",)}
"""Files of a kind's directory that are not selectable names (prefixes of their stems)."""

_DATA_SUFFIXES = (".yaml", ".csv", ".npz", ".md")
"""Suffixes of the files that make up a parameter directory (what ``init_params_dir`` copies)."""


@dataclass(frozen=True)
class ParamsLayer:
    """One directory of parameter files.

    Attributes:
        path: the directory (absolute).
        origin: where it was named: ``"packaged"`` (the defaults shipped with the package),
            ``"params_dir"`` (the explicit argument / CLI ``--params-dir``) or ``"BUNKER_PARAMS_DIR"``.
    """

    path: Path
    origin: str

    def as_dict(self) -> dict[str, str]:
        """JSON-ready ``{"origin", "path"}``."""
        return {"origin": self.origin, "path": str(self.path)}

    def __str__(self) -> str:
        return f"{self.origin} {self.path}"


@dataclass(frozen=True)
class ParamFile:
    """A parameter file and the layer it was found in.

    Attributes:
        name: path relative to the layer (``"experiments/fig15.yaml"``, POSIX separators).
        path: the file (absolute).
        layer: the layer that provided it (the topmost one that has ``name``).
    """

    name: str
    path: Path
    layer: ParamsLayer

    def as_dict(self) -> dict[str, str]:
        """JSON-ready ``{"file", "layer", "path"}`` (``layer`` is the layer's origin)."""
        return {"file": self.name, "layer": self.layer.origin, "path": str(self.path)}


Layers = tuple[ParamsLayer, ...]
ParamsDirArg = str | os.PathLike | Sequence[str | os.PathLike] | Sequence[ParamsLayer] | None
"""What a ``params_dir`` argument accepts: None (``$BUNKER_PARAMS_DIR``, else only the defaults), a
directory, an ``os.pathsep``-separated string of directories, a sequence of directories, or the layers
returned by :func:`params_layers`."""


def _package_root() -> Path:
    root = resources.files("bunker")
    if not isinstance(root, Path):
        raise SpecError(
            f"bunker is imported from {root!r}, not from a directory; its parameter files can only be read "
            "from a regular (unzipped) installation"
        )
    return root.resolve()


def packaged_params_dir() -> Path:
    """The packaged default parameter directory.

    ``bunker/params`` inside an installed package (wheel, non-editable install), else the repository's
    ``params/`` beside ``bunker/`` (source checkout, editable install).

    Raises:
        SpecError: neither exists (a broken installation), naming both places looked at.
    """
    pkg = _package_root()
    for cand in (pkg / "params", pkg.parent / "params"):
        if (cand / "experiments").is_dir():
            return cand
    raise SpecError(
        f"the packaged parameter files are missing: neither {pkg / 'params'} (installed package) nor "
        f"{pkg.parent / 'params'} (source checkout) has an experiments/ directory; reinstall bunker"
    )


def _split_dirs(value: str | os.PathLike | Sequence) -> list[Path]:
    if isinstance(value, str):
        return [Path(p) for p in value.split(os.pathsep) if p.strip()]
    if isinstance(value, os.PathLike):
        return [Path(value)]
    out: list[Path] = []
    for v in value:
        out += _split_dirs(v)
    return out


def _check_user_dir(path: Path, origin: str, packaged: Path) -> None:
    where = f"parameter directory {path} (from {origin})"
    if not path.exists():
        raise SpecError(f"{where} does not exist (create it, e.g. with `bunker init {path}`)")
    if not path.is_dir():
        raise SpecError(f"{where} is not a directory")
    kinds = sorted(p.name for p in packaged.iterdir() if p.is_dir() and not p.name.startswith(("_", ".")))
    top_files = sorted(p.name for p in packaged.iterdir() if p.is_file())
    for entry in sorted(path.iterdir()):
        if entry.name.startswith("."):
            continue
        if entry.is_dir():
            yamls = sorted(entry.rglob("*.yaml")) + sorted(entry.rglob("*.yml"))
            if entry.name not in kinds and yamls:
                raise SpecError(
                    f"{yamls[0]}: in the {where}, directory {entry.name!r} is not one the loader reads; "
                    f"parameter files go in one of {', '.join(kinds)}"
                )
            for f in yamls:
                if f.suffix == ".yml":
                    raise SpecError(
                        f"{f}: parameter files end in .yaml, not .yml (rename it to {f.stem}.yaml)"
                    )
        elif entry.suffix == ".yml":
            raise SpecError(
                f"{entry}: parameter files end in .yaml, not .yml (rename it to {entry.stem}.yaml)"
            )
        elif entry.suffix == ".yaml" and entry.name not in top_files:
            raise SpecError(
                f"{entry}: in the {where}, {entry.name!r} is not a file the loader reads at the top level "
                f"({', '.join(n for n in top_files if n.endswith('.yaml'))}); named files go in one of "
                f"{', '.join(kinds)}"
            )


def params_layers(params_dir: ParamsDirArg = None) -> Layers:
    """The parameter layers, topmost first; the packaged defaults always last.

    Args:
        params_dir: user parameter directories (see :data:`ParamsDirArg`); None reads
            ``$BUNKER_PARAMS_DIR``. Layers returned by an earlier call are passed through unchanged.

    Raises:
        SpecError: a user directory that does not exist, is not a directory, or holds an entry the
            parameter directory has no place for (the message names the entry and the valid ones).
    """
    if (
        isinstance(params_dir, tuple | list)
        and params_dir
        and all(isinstance(x, ParamsLayer) for x in params_dir)
    ):
        return tuple(params_dir)
    if params_dir is not None:
        dirs, origin = _split_dirs(params_dir), "params_dir"
    else:
        dirs, origin = _split_dirs(os.environ.get(ENV_VAR, "")), ENV_VAR
    packaged = packaged_params_dir()
    layers: list[ParamsLayer] = []
    seen = {packaged}
    for d in dirs:
        d = d.expanduser().absolute()
        _check_user_dir(d, origin, packaged)
        if d.resolve() in seen:
            continue
        seen.add(d.resolve())
        layers.append(ParamsLayer(d, origin))
    layers.append(ParamsLayer(packaged, PACKAGED))
    return tuple(layers)


def _describe(layers: Layers) -> str:
    return "; ".join(str(layer) for layer in layers)


def find_param_file(name: str, params_dir: ParamsDirArg = None) -> ParamFile:
    """The topmost layer's copy of the file ``name`` (a path relative to a parameter directory).

    Raises:
        SpecError: no layer has it, naming the file and the directories searched.
    """
    layers = params_layers(params_dir)
    hit = _find(name, layers)
    if hit is None:
        raise SpecError(f"parameter file {name} not found in any parameter layer ({_describe(layers)})")
    return hit


def _find(name: str, layers: Layers) -> ParamFile | None:
    for layer in layers:
        path = layer.path / name
        if path.is_file():
            return ParamFile(name, path, layer)
    return None


def _is_name(kind: str, stem: str) -> bool:
    return not any(stem.startswith(p) for p in _NOT_NAMES.get(kind, ()))


def names_by_layer(kind: str, params_dir: ParamsDirArg = None) -> dict[str, ParamFile]:
    """The selectable names of one kind (``experiments``, ``terrain``, ...) over all layers, sorted.

    Each name maps to the file that is used for it (its topmost layer's). Soil tables and track
    layouts are not names.
    """
    layers = params_layers(params_dir)
    out: dict[str, ParamFile] = {}
    for layer in layers:
        for p in sorted((layer.path / kind).glob("*.yaml")):
            if _is_name(kind, p.stem) and p.stem not in out:
                out[p.stem] = ParamFile(f"{kind}/{p.name}", p, layer)
    return dict(sorted(out.items()))


def valid_names_text(kind: str, layers: Layers) -> str:
    """``"a, b (packaged /x); c (params_dir /y)"``: the names of a kind, grouped by the layer they are in."""
    parts = []
    for layer in layers:
        names = sorted(p.stem for p in (layer.path / kind).glob("*.yaml") if _is_name(kind, p.stem))
        parts.append(f"{', '.join(names) or '(none)'} ({layer})")
    return "; ".join(parts)


def find_named(kind: str, name: str, params_dir: ParamsDirArg = None) -> ParamFile:
    """The file of a named experiment, terrain, vehicle variant, solver, reduced setting or rig.

    Raises:
        SpecError: ``unknown <kind> <name>; valid: ...``, listing the names in every layer.
    """
    layers = params_layers(params_dir)
    label = KIND_LABELS.get(kind, kind)
    if not name or "/" in name or "\\" in name or not _is_name(kind, name):
        hit = None
    else:
        hit = _find(f"{kind}/{name}.yaml", layers)
    if hit is None:
        raise SpecError(
            f"unknown {label} {name!r} (no {kind}/{name}.yaml in any parameter layer); "
            f"valid: {valid_names_text(kind, layers)}"
        )
    return hit


def source_of(path: str | os.PathLike, layers: Layers) -> ParamFile:
    """The :class:`ParamFile` of a path that lies inside one of ``layers`` (the first that contains it).

    Raises:
        SpecError: the path is in none of them.
    """
    p = Path(path)
    for layer in layers:
        try:
            rel = p.relative_to(layer.path)
        except ValueError:
            continue
        return ParamFile(rel.as_posix(), p, layer)
    raise SpecError(f"{p} is in none of the parameter layers ({_describe(layers)})")


def catalog(params_dir: ParamsDirArg = None) -> dict:
    """What the layers offer, JSON-ready, for ``bunker describe``.

    Returns:
        ``{"layers": [{"origin", "path"}, ...], "<kind>": {name: {"file", "layer", "path"}}}`` for each
        kind of :data:`KIND_LABELS` (``experiments``, ``terrain``, ``vehicle``, ``solver``, ``reduced``,
        ``rigs``), each name with the file that is used for it.
    """
    layers = params_layers(params_dir)
    out: dict = {"layers": [layer.as_dict() for layer in layers]}
    for kind in KIND_LABELS:
        out[kind] = {n: f.as_dict() for n, f in names_by_layer(kind, layers).items()}
    return out


def packaged_files() -> list[str]:
    """Every file of the packaged defaults, as names relative to the directory (sorted)."""
    root = packaged_params_dir()
    return sorted(
        p.relative_to(root).as_posix()
        for p in root.rglob("*")
        if p.is_file() and p.suffix in _DATA_SUFFIXES and not p.name.startswith(".")
    )


def init_params_dir(
    dest: str | os.PathLike, files: Iterable[str] | None = None, overwrite: bool = False
) -> list[Path]:
    """Copy the packaged default parameter files into ``dest``, as a start for a user directory.

    Args:
        dest: the user parameter directory (created with its parents if needed).
        files: names relative to the parameter directory to copy (``"experiments/fig15.yaml"``); a
            directory name (``"terrain"``) copies all its files. None copies every file.
        overwrite: replace files that already exist in ``dest``; without it nothing is copied when any
            of them exists.

    Returns:
        The files written, sorted.

    Raises:
        SpecError: an unknown file name (listing the valid ones), ``dest`` is the packaged directory or
            not a directory, or files exist and ``overwrite`` is false (naming them).
    """
    dest = Path(dest).expanduser().absolute()
    root = packaged_params_dir()
    every = packaged_files()
    if files is None:
        chosen = every
    else:
        chosen = []
        for f in files:
            f = Path(f).as_posix().strip("/")
            sel = [n for n in every if n == f or n.startswith(f + "/")]
            if not sel:
                raise SpecError(
                    f"init: {f!r} is not a packaged parameter file or directory; valid: {', '.join(every)}"
                )
            chosen += [n for n in sel if n not in chosen]
    if dest.exists() and not dest.is_dir():
        raise SpecError(f"init: {dest} exists and is not a directory")
    if dest.exists() and dest.resolve() == root:
        raise SpecError(f"init: {dest} is the packaged parameter directory itself")
    existing = [n for n in chosen if (dest / n).exists()]
    if existing and not overwrite:
        raise SpecError(
            f"init: {len(existing)} file(s) already exist in {dest} ({', '.join(existing[:5])}"
            f"{', ...' if len(existing) > 5 else ''}); nothing copied (overwrite to replace them)"
        )
    out = []
    for n in chosen:
        target = dest / n
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / n, target)
        out.append(target)
    return sorted(out)
