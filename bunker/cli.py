"""Command line interface: ``bunker simulate | describe | fetch-data | preprocess | rig``."""

from __future__ import annotations

import argparse
import sys


def _add_preprocess(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("preprocess", help="read measurement recordings and write DIR/measured.csv")
    p.add_argument("--source", action="append", required=True, help="recording file (repeatable)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--config", default=None, help="optional YAML with preprocessing options")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bunker", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_preprocess(sub)
    args = parser.parse_args(argv)
    try:
        if args.command == "preprocess":
            from bunker.data.preprocess import preprocess_cli

            return preprocess_cli(args)
    except (ValueError, FileNotFoundError, KeyError) as exc:
        print(f"bunker {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
