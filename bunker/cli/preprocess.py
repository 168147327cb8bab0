"""``bunker preprocess --source FILE ... --out DIR``: measurement recordings -> ``DIR/measured.csv``."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``preprocess`` to the command's sub-parsers."""
    p = sub.add_parser("preprocess", help="read measurement recordings and write DIR/measured.csv")
    p.add_argument("--source", action="append", required=True, help="recording file (repeatable)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--config", default=None, help="optional YAML with preprocessing options")


def run(args: argparse.Namespace) -> int:
    """Read the recordings and write the tidy table (:func:`bunker.data.preprocess.preprocess_cli`)."""
    from bunker.atomic import check_output_dir
    from bunker.data.preprocess import preprocess_cli
    from bunker.errors import data_errors

    check_output_dir(args.out, ("measured.csv", "preprocess.json"), "--out")  # before reading anything
    with data_errors():
        return preprocess_cli(args)
