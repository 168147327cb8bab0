"""Command line interface: ``bunker simulate | describe | fetch-data | preprocess | rig``.

One module per command (:mod:`bunker.cli.simulate`, ``describe``, ``fetch``, ``preprocess``,
``rigs``), each with ``add_parser(subparsers)`` and ``run(args) -> int``. Bad input or a failed run
(:class:`bunker.errors.BunkerError`) and file problems (:class:`OSError`) end the command with a
one-line message on stderr and exit status 2; anything else is a bug and shows its traceback.
"""

from __future__ import annotations

import argparse
import sys

from bunker.cli import describe, fetch, preprocess, rigs, simulate
from bunker.errors import BunkerError

__all__ = ["build_parser", "main"]

COMMANDS = {
    "simulate": simulate,
    "describe": describe,
    "fetch-data": fetch,
    "preprocess": preprocess,
    "rig": rigs,
}
"""Command name -> its module."""


def build_parser() -> argparse.ArgumentParser:
    """The ``bunker`` argument parser with every command."""
    parser = argparse.ArgumentParser(prog="bunker", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for module in COMMANDS.values():
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; 0 on success, 2 with a message on stderr for bad input or a failed run."""
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command].run(args)
    except (BunkerError, OSError) as exc:
        where = f"{args.command} {args.rig}" if args.command == "rig" else args.command
        print(f"bunker {where}: error: {exc}", file=sys.stderr)
        return 2
