"""MkDocs hook: the CLI reference page is generated from ``bunker.cli``'s argparse parser at build time.

A page that holds the line ``<!-- cli-reference -->`` gets, in its place, the ``--help`` text of
``bunker`` and of every command (and of each ``rig`` sub-command), so the page cannot drift from the code.
"""

from __future__ import annotations

import argparse

MARKER = "<!-- cli-reference -->"


def _sections(parser: argparse.ArgumentParser, name: str, level: int) -> list[str]:
    out = [f"{'#' * level} `{name}`", "", "```text", parser.format_help().rstrip(), "```", ""]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                out += _sections(sub, f"{name} {sub_name}", min(level + 1, 4))
    return out


def on_page_markdown(markdown: str, page, config, files) -> str:
    if MARKER not in markdown:
        return markdown
    from bunker.cli import build_parser

    parser = build_parser()
    parser.prog = "bunker"
    return markdown.replace(MARKER, "\n".join(_sections(parser, "bunker", 2)))
