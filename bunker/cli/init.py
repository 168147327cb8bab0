"""``bunker init DIR``: copy the packaged parameter files into a user parameter directory."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``init`` to the command's sub-parsers."""
    p = sub.add_parser(
        "init",
        help="copy the default parameter files into DIR, a start for --params-dir / BUNKER_PARAMS_DIR",
    )
    p.add_argument("dir", help="the user parameter directory (created if needed)")
    p.add_argument(
        "files",
        nargs="*",
        help="only these files or folders, relative to the parameter directory "
        "(e.g. experiments/fig15.yaml terrain); default: every file",
    )
    p.add_argument("--force", action="store_true", help="replace files that already exist in DIR")


def run(args: argparse.Namespace) -> int:
    """Copy the files and list them."""
    from bunker.spec import init_params_dir

    written = init_params_dir(args.dir, args.files or None, overwrite=args.force)
    for path in written:
        print(path)
    print(f"{len(written)} files in {args.dir}; use it with --params-dir {args.dir} or BUNKER_PARAMS_DIR")
    return 0
