"""Strict, named reading of YAML mappings: every error names the file, the key path and the value."""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bunker.errors import BunkerError
from bunker.yamlio import YamlError, parse_yaml, read_yaml


class SpecError(BunkerError, ValueError):
    """A parameter file is missing, malformed, has an unknown key or an out-of-range value."""


def load_yaml(path: Path) -> dict:
    """Load a YAML mapping (:func:`bunker.yamlio.read_yaml`), with errors naming the file (and line)."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: parameter file not found")
    try:
        data = read_yaml(path)
    except YamlError as exc:
        raise SpecError(str(exc)) from None
    if not isinstance(data, dict):
        raise SpecError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def deep_merge(base: dict, over: dict) -> dict:
    """Recursive merge of mappings (``over`` wins); lists and scalars are replaced."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def parse_scalar(text: str) -> Any:
    """Parse the value of a ``--set key=value`` override with the parameter files' YAML rules."""
    try:
        value = parse_yaml(text, "--set")
    except YamlError:
        return text
    if isinstance(value, str):  # "inf", "nan" (YAML spells them .inf, .nan)
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _part_text(parts: Sequence[str | int]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _walk(data: Any, dotted: str, source: str, prefix: str) -> tuple[Any, str | int, str]:
    """The container and key of the value at ``dotted`` (which must exist), and the path's name."""
    from bunker.spec.paths import parse_path

    parts = parse_path(dotted, source)
    full = f"{prefix}{dotted}"
    named = f"{dotted!r} ({full})" if prefix else repr(dotted)
    node: Any = data
    for i, p in enumerate(parts):
        where = _part_text(parts[:i]) or "the file's top level"
        if isinstance(p, int):
            if not isinstance(node, list):
                raise SpecError(
                    f"{source}: unknown parameter {named}: {where} is not a list, it cannot take "
                    f"the index [{p}]"
                )
            if not 0 <= p < len(node):
                raise SpecError(
                    f"{source}: parameter {named}: index [{p}] out of range ({where} has "
                    f"{len(node)} entries, indices 0..{len(node) - 1})"
                )
        elif not isinstance(node, dict) or p not in node:
            if isinstance(node, dict):
                valid = ", ".join(sorted(map(str, node)))
                close = difflib.get_close_matches(p, [str(k) for k in node], n=3, cutoff=0.6)
                hint = f"; close matches: {', '.join(close)}" if close else ""
            else:
                valid, hint = "(not a mapping)", ""
            raise SpecError(
                f"{source}: unknown parameter {named}: no key {p!r} under {where}{hint}; valid: {valid}"
            )
        if i < len(parts) - 1:
            node = node[p]
    return node, parts[-1], named


def get_value(data: dict, dotted: str, source: str, prefix: str = "") -> Any:
    """The value at ``dotted`` (syntax of :func:`apply_override`).

    Raises:
        SpecError: as :func:`apply_override` for a path that does not exist.
    """
    node, key, _ = _walk(data, dotted, source, prefix)
    return node[key]


def apply_override(data: dict, dotted: str, value: Any, source: str, prefix: str = "") -> None:
    """Set ``data[a][b][c] = value`` for ``dotted = 'a.b.c'``; the key must already exist.

    List entries are addressed by index: ``com_m[1]``, ``V_m_s[2][1]`` (0-based). A number in the file
    may only be replaced by a number, and a group of keys (a mapping) only by a mapping.

    Args:
        data: the file's data (changed in place).
        dotted: the key path inside the file (:func:`bunker.spec.paths.parse_path`).
        value: the new value.
        source: the file, for messages.
        prefix: put before ``dotted`` in messages (``"terrain.soils."``: the path as the user gave it).

    Raises:
        SpecError: naming the unknown key, the keys that exist at that level and the close matches; an
            index out of range; a value of the wrong kind (naming the value and the file's one).
    """
    node, key, named = _walk(data, dotted, source, prefix)
    old = node[key]
    if _is_number(old) and not _is_number(value):
        raise SpecError(f"{source}: parameter {named} must be a number (the file has {old!r}), got {value!r}")
    if isinstance(old, dict) and not isinstance(value, dict):
        raise SpecError(
            f"{source}: parameter {named} is a group of keys ({', '.join(map(str, old))}), not "
            f"one value; set one of them ({prefix}{dotted}.<key>=...), got {value!r}"
        )
    node[key] = value


class Section:
    """A view on one mapping of a parameter file that records which keys were read.

    Call :meth:`done` after reading to reject unknown keys.
    """

    def __init__(self, data: Any, source: str | Path, path: str = ""):
        self.source = str(source)
        self.path = path
        if not isinstance(data, dict):
            raise SpecError(f"{self.source}: {self._name('')} must be a mapping, got {data!r}")
        self.data = data
        self._read: set[str] = set()

    def _name(self, key: str) -> str:
        return ".".join(p for p in (self.path, key) if p) or "<top>"

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = ...) -> Any:
        self._read.add(key)
        if key not in self.data:
            if default is ...:
                raise SpecError(f"{self.source}: missing key {self._name(key)!r}")
            return default
        return self.data[key]

    def section(self, key: str, default: Any = ...) -> Section:
        value = self.raw(key, default)
        return Section(value, self.source, self._name(key))

    def float(
        self,
        key: str,
        default: Any = ...,
        *,
        min: float | None = None,
        max: float | None = None,
        positive: bool = False,
    ) -> float:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SpecError(f"{self.source}: {self._name(key)} must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise SpecError(f"{self.source}: {self._name(key)} must be finite, got {value!r}")
        if positive and not value > 0:
            raise SpecError(f"{self.source}: {self._name(key)} must be > 0, got {value!r}")
        if min is not None and value < min:
            raise SpecError(f"{self.source}: {self._name(key)} = {value!r} is below the minimum {min!r}")
        if max is not None and value > max:
            raise SpecError(f"{self.source}: {self._name(key)} = {value!r} is above the maximum {max!r}")
        return value

    def int(self, key: str, default: Any = ..., *, min: int | None = None, max: int | None = None) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecError(f"{self.source}: {self._name(key)} must be an integer, got {value!r}")
        if min is not None and value < min:
            raise SpecError(f"{self.source}: {self._name(key)} = {value!r} is below the minimum {min!r}")
        if max is not None and value > max:
            raise SpecError(f"{self.source}: {self._name(key)} = {value!r} is above the maximum {max!r}")
        return value

    def str(self, key: str, default: Any = ..., *, choices: tuple[str, ...] | None = None) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise SpecError(f"{self.source}: {self._name(key)} must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise SpecError(
                f"{self.source}: {self._name(key)} = {value!r} is not one of {', '.join(choices)}"
            )
        return value

    def bool(self, key: str, default: Any = ...) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise SpecError(f"{self.source}: {self._name(key)} must be true or false, got {value!r}")
        return value

    def vector(self, key: str, n: int, default: Any = ...) -> tuple[float, ...]:
        value = self.raw(key, default)
        if not isinstance(value, list | tuple) or len(value) != n:
            raise SpecError(f"{self.source}: {self._name(key)} must be a list of {n} numbers, got {value!r}")
        out = []
        for i, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
                raise SpecError(f"{self.source}: {self._name(key)}[{i}] must be a finite number, got {v!r}")
            out.append(float(v))
        return tuple(out)

    def array(self, key: str, n: int | None = None) -> tuple[float, ...]:
        value = self.raw(key)
        if not isinstance(value, list) or (n is not None and len(value) != n):
            want = f"{n} numbers" if n is not None else "numbers"
            got = f"{len(value)} entries" if isinstance(value, list) else repr(value)
            raise SpecError(f"{self.source}: {self._name(key)} must be a list of {want}, got {got}")
        return self.vector(key, len(value))

    def done(self) -> None:
        unknown = sorted(set(self.data) - self._read)
        if unknown:
            raise SpecError(
                f"{self.source}: unknown key(s) {', '.join(self._name(k) for k in unknown)}; "
                f"valid keys here: {', '.join(sorted(self._read))}"
            )
