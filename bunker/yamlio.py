"""The one YAML reader of the project: every YAML file bunker reads goes through :func:`read_yaml`.

PyYAML implements YAML 1.1, where a number in scientific notation without a decimal point (``2e-3``,
``1e5``) is a *string*; YAML 1.2 (and every other tool a user writes parameters with) reads it as a
float. :class:`Loader` is PyYAML's safe loader with the YAML 1.2 float rule added, so ``2e-3`` is
``0.002`` in parameter files, preprocess options, sidecars, manifests and the workflow config alike,
as it already was in ``--set`` overrides. Everything else is as in ``yaml.safe_load`` (YAML 1.1
booleans, ``.inf``, ``.nan``, integers), except that a key given twice in one mapping is an error
instead of the last one silently winning.

A file that is not valid YAML raises :class:`YamlError`, whose message names the file, the line and the
column (1-based) and quotes the line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from bunker.errors import BunkerError

__all__ = ["Loader", "YamlError", "parse_yaml", "read_yaml"]


class YamlError(BunkerError, ValueError):
    """A YAML text is not valid YAML (or repeats a key); the message names the file, line and column.

    Attributes:
        source: the file (or other name) the text came from.
        line: 1-based line of the problem, or None when the parser gave no position.
        column: 1-based column of the problem, or None.
        problem: the parser's description of the problem.
    """

    def __init__(self, source: str, line: int | None, column: int | None, problem: str, text: str = ""):
        self.source, self.line, self.column, self.problem = source, line, column, problem
        where = f" at line {line}, column {column}" if line is not None else ""
        quote = f": {text.strip()!r}" if text.strip() else ""
        super().__init__(f"{source}: not valid YAML{where}: {problem}{quote}")


_FLOAT_1_2 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+
    |[-+]?\.[0-9_]+[eE][-+]?[0-9]+)$""",
    re.X,
)
"""Scientific notation that YAML 1.1 leaves a string: ``2e-3``, ``1E5``, ``-3.5e+2``, ``.5e-1``."""


class Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` plus YAML 1.2 floats (``2e-3``) and an error for a key repeated in a mapping."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # ``<<: *anchor``: its keys may be overridden
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node)
            except TypeError:  # an unhashable key: the base class reports it
                break
            if first is not key_node:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"key {key!r} given twice (first at line {first.start_mark.line + 1})",
                    key_node.start_mark,
                )
        return yaml.constructor.SafeConstructor.construct_mapping(self, node, deep=deep)


Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+.0123456789"))


class _CLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """:class:`Loader`'s constructors and resolvers on libyaml's parser (about 5x faster; PyYAML's own
    parser when PyYAML was built without libyaml). A text it rejects is parsed again with
    :class:`Loader`, whose messages name the offending character."""

    construct_mapping = Loader.construct_mapping


_CLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+.0123456789"))


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """Parse a YAML text with :class:`Loader`.

    Args:
        text: the YAML document.
        source: what to call the text in an error message (a file name).

    Returns:
        The document (None for an empty text).

    Raises:
        YamlError: the text is not valid YAML or repeats a key in a mapping (naming ``source``, the line
            and the column).
    """
    try:
        return yaml.load(text, Loader=_CLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError:
        pass  # the pure-Python parser again, for its message
    try:
        return yaml.load(text, Loader=Loader)  # noqa: S506 (Loader is a SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem and exc.context_mark is not None:
            problem += f" ({exc.context} at line {exc.context_mark.line + 1})"
        if mark is None:
            raise YamlError(source, None, None, problem) from None
        lines = text.splitlines()
        quoted = lines[mark.line] if mark.line < len(lines) else ""
        raise YamlError(source, mark.line + 1, mark.column + 1, problem, quoted) from None
    except yaml.YAMLError as exc:
        raise YamlError(source, None, None, str(exc)) from None


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file with :class:`Loader`.

    Args:
        path: the file.

    Returns:
        The document (None for an empty file).

    Raises:
        FileNotFoundError: the file does not exist (from :meth:`pathlib.Path.read_text`).
        YamlError: not UTF-8 text, not valid YAML or a key repeated, naming the file (and the line and
            column).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise YamlError(str(path), None, None, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return parse_yaml(text, str(path))
