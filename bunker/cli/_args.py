"""Arguments that several commands share (one definition each)."""

from __future__ import annotations

import argparse


def add_overrides(p: argparse.ArgumentParser, sections: str) -> None:
    """``--set SECTION.KEY=VALUE`` (repeatable), into ``args.overrides``."""
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help=f"override a parameter; {sections} (repeatable)",
    )


def add_data_dir(p: argparse.ArgumentParser, what: str) -> None:
    """``--data-dir DIR``: the published files."""
    p.add_argument("--data-dir", default=None, help=f"directory of the published files ({what})")


def add_output(p: argparse.ArgumentParser) -> None:
    """``--out DIR`` (required) and ``--quiet``."""
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def add_params_dir(p: argparse.ArgumentParser, default=argparse.SUPPRESS) -> None:
    """``--params-dir DIR``: a user parameter directory over the packaged defaults (``args.params_dir``).

    On the top-level parser with ``default=None``; on each command with the default suppressed, so
    that it may stand before or after the command.
    """
    p.add_argument(
        "--params-dir",
        default=default,
        metavar="DIR",
        help="user parameter directory layered over the packaged defaults (a file there replaces or "
        "adds one; several separated by ':'); default $BUNKER_PARAMS_DIR",
    )
