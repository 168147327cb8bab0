"""``bunker fetch-data``: download (or copy) the authors' published files and verify their checksums."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``fetch-data`` to the command's sub-parsers."""
    p = sub.add_parser(
        "fetch-data", help="download (or copy) the authors' published files and verify checksums"
    )
    p.add_argument(
        "--dest", default=None, help="target directory (default $BUNKER_DATA_DIR or raw_data/published)"
    )
    p.add_argument("--source-dir", default=None, help="copy from this local directory instead of downloading")


def run(args: argparse.Namespace) -> int:
    """Fetch and verify every published file; print each verified path."""
    from pathlib import Path

    from bunker.errors import data_errors
    from bunker.published import default_data_dir, fetch

    dest = Path(args.dest) if args.dest else default_data_dir()
    with data_errors():
        files = fetch(dest, source_dir=Path(args.source_dir) if args.source_dir else None)
    for f in files:
        print(f"verified {f}")
    return 0
