"""One path syntax for every number of ``params/``: ``<section>.<dotted key>``, with list indices.

A parameter path names one value of one parameter file (docs/parameters.md, "Parameter paths"):

==================================  ==========================================================================
path                                file (looked up through the parameter layers)
==================================  ==========================================================================
``experiment.<key>``                ``experiments/<experiment>.yaml``
``firmware.<key>``                  ``firmware.yaml`` (the sprocket-speed mapping)
``vehicle.<key>``                   ``vehicle/<variant>.yaml`` merged onto its ``base`` chain
``vehicle.track_layout.<key>``      the vehicle's ``track.layout_file`` (``vehicle/track_layout_80.yaml``)
``terrain.<key>``                   ``terrain/<terrain>.yaml`` (the experiment's terrain)
``terrain.soils.<soil>.<key>``      ``terrain/soils.yaml``: the soil's constants wherever it is used
``solver.<key>``                    ``solver/<solver>.yaml`` (the experiment's solver)
``reduced.<key>``                   ``reduced/default.yaml`` (the reduced mode's settings)
``sensors.<sensor>.<key>``          ``sensors/<sensor>.yaml`` (``imu``, ``gnss``, ``mocap``, ``encoders``)
``rig.<key>``                       ``rigs/<rig>.yaml`` (``bunker rig`` only)
==================================  ==========================================================================

``<key>`` is dotted for nested mappings; a list entry takes a 0-based index in brackets
(``vehicle.chassis.com_m[1]``, ``experiment.inputs.commanded.V_m_s[2][1]``). The same path is used by
``--set PATH=VALUE``, sweep rows and table columns, the workflow config's ``overrides:``, override files
(``--set-file``, the config's ``override_files:``) and the calibration's ``--fit``.

An override file is a YAML mapping of paths to values (:func:`read_override_file`): flat dotted paths
(``terrain.soils.sandy_loam.phi_deg: 25``), nested mappings (``terrain: {soils: {sandy_loam: {phi_deg:
25}}}``) or a mix; every mapping is descended (a mapping is never a value), every other value (a
number, a string, a list) is the value of the path that leads to it; the same path reached twice is an
error. In an override list (:func:`bunker.spec.load_setup`'s ``overrides``) an entry ``@<file>`` stands
for the file's overrides, in place: later entries win, so ``--set`` given after ``--set-file`` wins.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bunker.spec._reader import SpecError, parse_scalar
from bunker.yamlio import YamlError, read_yaml

__all__ = [
    "FILE_PREFIX",
    "RIG_SECTION",
    "SECTIONS",
    "OverrideFile",
    "expand_overrides",
    "format_override",
    "numeric_leaves",
    "parse_override",
    "parse_path",
    "read_override_file",
    "split_sections",
    "write_override_file",
]

SECTIONS = ("experiment", "firmware", "vehicle", "terrain", "solver", "reduced", "sensors")
"""The first component of a parameter path for an experiment's setup (:func:`bunker.spec.load_setup`)."""

RIG_SECTION = "rig"
"""The section of a rig's own file (``rigs/<rig>.yaml``), known to ``bunker rig`` only."""

FILE_PREFIX = "@"
"""An override-list entry ``@<file>`` is the override file ``<file>`` (:func:`expand_overrides`)."""

_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)$")
_INDEX = re.compile(r"\[(\d+)\]")


def parse_path(path: str, source: str = "parameter path") -> tuple[str | int, ...]:
    """Split ``"a.b.c[1][0]"`` into ``("a", "b", "c", 1, 0)``.

    Args:
        path: a dotted key, each part a name with optional 0-based ``[index]`` suffixes.
        source: what to call the path's origin in an error message.

    Raises:
        SpecError: an empty part, a part that is not a name (letters, digits, ``_``, ``-``) with
            bracketed indices, naming the path.
    """
    if not isinstance(path, str) or not path.strip():
        raise SpecError(f"{source}: empty parameter path {path!r}")
    out: list[str | int] = []
    for part in path.strip().split("."):
        m = _PART.match(part)
        if m is None:
            raise SpecError(
                f"{source}: parameter path {path!r}: part {part!r} is not a key (letters, digits, _ and -, "
                "then optional list indices like [0])"
            )
        out.append(m.group(1))
        out += [int(i) for i in _INDEX.findall(m.group(2))]
    return tuple(out)


def parse_override(text: str) -> tuple[str, Any]:
    """``"section.key=value"`` -> (``"section.key"``, value parsed with the parameter files' YAML rules).

    Raises:
        SpecError: no ``=`` or an empty path, quoting the text.
    """
    if "=" not in text:
        raise SpecError(f"override {text!r} must have the form section.key=value")
    key, value = text.split("=", 1)
    if not key.strip():
        raise SpecError(f"override {text!r}: the path before '=' is empty")
    return key.strip(), parse_scalar(value.strip())


def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        plain = value.strip() == value and value and not any(c in value for c in ",[]{}#:\"'")
        if plain and parse_scalar(value) == value:
            return value
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_value_text(str(k))}: {_value_text(v)}" for k, v in value.items()) + "}"
    raise SpecError(f"override value {value!r} ({type(value).__name__}) is not a YAML value")


def format_override(path: str, value: Any) -> str:
    """The ``"path=value"`` string of an override that :func:`parse_override` reads back to ``value``.

    Raises:
        SpecError: a value that has no YAML text (an object), or one that would not read back the same.
    """
    text = f"{path}={_value_text(value)}"
    back = parse_override(text)[1]
    if back != value and not (isinstance(value, tuple) and back == list(value)):
        same_nan = isinstance(value, float) and math.isnan(value) and math.isnan(back)
        if not same_nan:
            raise SpecError(f"override {path}: value {value!r} does not survive as text ({text!r})")
    return text


@dataclass(frozen=True)
class OverrideFile:
    """An override file as read (:func:`read_override_file`).

    Attributes:
        path: the file (as given, absolute if it was).
        sha256: SHA-256 of its bytes (hex).
        values: path -> value, in file order (the nested mappings flattened).
    """

    path: str
    sha256: str
    values: dict[str, Any] = field(default_factory=dict)

    def overrides(self) -> list[str]:
        """The file's ``"path=value"`` strings (:func:`format_override`), in file order."""
        return [format_override(k, v) for k, v in self.values.items()]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"path", "sha256", "values"}`` (for ``run.json``)."""
        return {"path": self.path, "sha256": self.sha256, "values": dict(self.values)}


def _flatten(node: Mapping, prefix: str, src: str, out: dict[str, Any]) -> None:
    for key, value in node.items():
        if not isinstance(key, str) or not key.strip():
            raise SpecError(f"{src}: key {key!r} under {prefix or '<top>'} is not a parameter path")
        path = f"{prefix}.{key.strip()}" if prefix else key.strip()
        if isinstance(value, Mapping):
            if not value:
                raise SpecError(f"{src}: {path}: an empty mapping sets nothing (give the keys under it)")
            _flatten(value, path, src, out)
            continue
        if path in out:
            raise SpecError(f"{src}: {path} is given twice (as a dotted key and nested, or both nested)")
        parse_path(path, src)
        out[path] = value


def read_override_file(path: str | Path) -> OverrideFile:
    """Read an override file: a YAML mapping of parameter paths to values.

    Keys may be flat dotted paths, nested mappings or both (``vehicle.chassis: {mass_kg: 150}``); every
    mapping is descended, every other value belongs to the path leading to it. The paths are checked for
    their syntax here and against the parameter files when the overrides are applied
    (:func:`bunker.spec.load_setup`).

    Raises:
        SpecError: the file is missing, not YAML, not a mapping, empty, or gives a path twice or a key
            that is not a path, naming the file and the key.
    """
    p = Path(path)
    src = f"override file {p}"
    if not p.is_file():
        raise SpecError(f"{src}: not found" + (" (it is a directory)" if p.is_dir() else ""))
    raw = p.read_bytes()
    try:
        data = read_yaml(p)
    except YamlError as exc:
        raise SpecError(f"override file: {exc}") from None
    if not isinstance(data, Mapping):
        raise SpecError(
            f"{src}: expected a mapping of parameter paths to values "
            f"(e.g. terrain.soils.sandy_loam.phi_deg: 25), got {type(data).__name__}"
        )
    if not data:
        raise SpecError(f"{src}: sets no parameter (an empty mapping)")
    values: dict[str, Any] = {}
    _flatten(data, "", src, values)
    for key, value in values.items():
        try:
            format_override(key, value)
        except SpecError as exc:
            raise SpecError(f"{src}: {exc}") from None
    return OverrideFile(str(path), hashlib.sha256(raw).hexdigest(), values)


def write_override_file(path: str | Path, values: Mapping[str, Any], header: str = "") -> OverrideFile:
    """Write an override file: one flat ``path: value`` line per entry, in order (atomically).

    Args:
        path: the file to write (its parent directories are created).
        values: parameter path -> value (numbers, strings, lists; e.g. a calibration's fitted values).
        header: text written first as ``#`` comment lines (provenance: what fitted the values, when).

    Returns:
        The file as :func:`read_override_file` reads it back (the same values, its SHA-256).

    Raises:
        SpecError: no values, a key that is not a parameter path, or a value without a YAML text.
    """
    from bunker.atomic import atomic_write_text

    if not values:
        raise SpecError(f"override file {path}: no values to write")
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for key, value in values.items():
        parse_path(key, f"override file {path}")
        lines.append(f"{key}: {format_override(key, value).split('=', 1)[1]}")
    atomic_write_text(path, "\n".join(lines) + "\n")
    out = read_override_file(path)
    if list(out.values) != list(values):
        raise SpecError(f"override file {path}: wrote {list(values)}, read back {list(out.values)}")
    return out


def expand_overrides(overrides: Sequence[str]) -> tuple[tuple[str, ...], tuple[OverrideFile, ...]]:
    """Replace each ``@<file>`` entry of an override list by its file's overrides, in place.

    Args:
        overrides: ``"path=value"`` strings and ``"@<file>"`` entries (:data:`FILE_PREFIX`).

    Returns:
        (the ``"path=value"`` strings in order, the files read in order).

    Raises:
        SpecError: an entry that is not a string, a bad file (:func:`read_override_file`).
    """
    out: list[str] = []
    files: list[OverrideFile] = []
    for item in overrides:
        if not isinstance(item, str):
            raise SpecError(f"override {item!r} must be a 'section.key=value' string or '@<file>'")
        text = item.strip()
        if text.startswith(FILE_PREFIX):
            f = read_override_file(text[len(FILE_PREFIX) :].strip())
            files.append(f)
            out += f.overrides()
        else:
            out.append(item)
    return tuple(out), tuple(files)


def split_sections(
    overrides: Sequence[str], sections: Sequence[str] = SECTIONS
) -> dict[str, list[tuple[str, Any]]]:
    """Group ``"section.key=value"`` strings by section: {section: [(key, value), ...]} in order.

    Raises:
        SpecError: a string without ``=``, a path without a known section, naming it and the sections
            (a ``rig.`` path outside ``bunker rig`` is named as such).
    """
    out: dict[str, list[tuple[str, Any]]] = {s: [] for s in sections}
    for item in overrides:
        key, value = parse_override(item)
        section, _, rest = key.partition(".")
        if section in out and rest:
            parse_path(rest, f"override {item!r}")
            out[section].append((rest, value))
            continue
        if section == RIG_SECTION:
            raise SpecError(
                f"override {item!r}: rig.<key> addresses a rig's file (rigs/<rig>.yaml) and is taken by "
                "`bunker rig` only"
            )
        close = difflib.get_close_matches(section, sections, n=2)
        hint = f"; close matches: {', '.join(close)}" if close else ""
        raise SpecError(
            f"override {item!r}: the path must start with one of {', '.join(sections)} and a dot "
            f"(e.g. terrain.soils.sandy_loam.phi_deg=25){hint}"
        )
    return out


def numeric_leaves(node: Any, prefix: str = "") -> Iterator[tuple[str, int | float]]:
    """Every number under ``node`` (mappings and lists, depth first): (path, value).

    Booleans are not numbers; list entries get ``[index]`` suffixes.
    """
    if isinstance(node, Mapping):
        for k, v in node.items():
            yield from numeric_leaves(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(node, list | tuple):
        for i, v in enumerate(node):
            yield from numeric_leaves(v, f"{prefix}[{i}]")
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield prefix, node
