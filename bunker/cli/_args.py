"""Arguments that several commands share (one definition each)."""

from __future__ import annotations

import argparse


def add_overrides(p: argparse.ArgumentParser, sections: str) -> None:
    """``--set PATH=VALUE`` and ``--set-file FILE`` (repeatable; ``args.overrides``, ``args.override_files``).

    The paths are those of :mod:`bunker.spec.paths`; :func:`overrides_of` puts them in the order they
    apply: every ``--set-file`` first (in the order given), then every ``--set``, so ``--set`` wins.
    """
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help=f"override a parameter (any number of params/, docs/parameters.md); {sections} (repeatable; "
        "applied after --set-file, so it wins)",
    )
    p.add_argument(
        "--set-file",
        dest="override_files",
        action="append",
        default=[],
        metavar="FILE",
        help="YAML file of overrides {path: value, ...} (flat dotted paths or nested mappings, e.g. a "
        "calibration's fitted.yaml); repeatable, later files win, --set wins over all",
    )


def overrides_of(args: argparse.Namespace) -> list[str]:
    """The override list of ``args``: ``@FILE`` for each ``--set-file`` (in order), then the ``--set``."""
    from bunker.spec import FILE_PREFIX

    return [f"{FILE_PREFIX}{f}" for f in getattr(args, "override_files", [])] + list(args.overrides)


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


def add_input(p: argparse.ArgumentParser) -> None:
    """Add ``--input`` (the sprocket input: ``auto``, ``recorded`` or ``commanded``)."""
    p.add_argument(
        "--input",
        default="auto",
        choices=("auto", "recorded", "commanded"),
        help="sprocket input: recorded file when available (auto), or force one",
    )
