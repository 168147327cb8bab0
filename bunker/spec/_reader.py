"""Strict, named reading of YAML mappings: every error names the file, the key path and the value."""

from __future__ import annotations

import math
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


def apply_override(data: dict, dotted: str, value: Any, source: str) -> None:
    """Set ``data[a][b][c] = value`` for ``dotted = 'a.b.c'``; the key must already exist.

    Raises:
        SpecError: naming the unknown key and the keys that exist at that level.
    """
    parts = dotted.split(".")
    node = data
    for i, p in enumerate(parts):
        if not isinstance(node, dict) or p not in node:
            where = ".".join(parts[:i]) or "<top>"
            valid = ", ".join(sorted(node)) if isinstance(node, dict) else "(not a mapping)"
            raise SpecError(
                f"{source}: unknown parameter {dotted!r} (no key {p!r} under {where}; valid: {valid})"
            )
        if i == len(parts) - 1:
            node[p] = value
        else:
            node = node[p]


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
