"""Command line interface: ``bunker simulate | describe | fetch-data | preprocess | rig | init``.

One module per command (:mod:`bunker.cli.simulate`, ``describe``, ``fetch``, ``preprocess``,
``rigs``, ``init``), each with ``add_parser(subparsers)`` and ``run(args) -> int``. ``--params-dir DIR``
(before the command) layers the user parameter directory ``DIR`` over the packaged defaults for the
whole command, as ``BUNKER_PARAMS_DIR`` does (:mod:`bunker.spec.layers`). Bad input or a failed run
(:class:`bunker.errors.BunkerError`) and file problems (:class:`OSError`) end the command with a
one-line message on stderr and exit status 2; Ctrl-C (``SIGINT``) ends it with ``interrupted`` and
status 130, the earlier results untouched (outputs are committed only when complete,
:mod:`bunker.atomic`); anything else is a bug and shows its traceback.
"""

from __future__ import annotations

import argparse
import os
import sys

from bunker.cli import calibrate, describe, fetch, init, preprocess, rigs, simulate, twin
from bunker.cli._args import add_params_dir
from bunker.errors import BunkerError

__all__ = ["build_parser", "main"]

COMMANDS = {
    "simulate": simulate,
    "describe": describe,
    "fetch-data": fetch,
    "preprocess": preprocess,
    "rig": rigs,
    "init": init,
    "calibrate": calibrate,
    "twin": twin,
}
"""Command name -> its module."""


def build_parser() -> argparse.ArgumentParser:
    """The ``bunker`` argument parser with every command."""
    from bunker.version import version_string

    parser = argparse.ArgumentParser(prog="bunker", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=version_string())
    add_params_dir(parser, default=None)
    sub = parser.add_subparsers(dest="command", required=True)
    for module in COMMANDS.values():
        module.add_parser(sub)
    for command in sub.choices.values():  # also accepted after the command
        add_params_dir(command)
    return parser


EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, as a shell reports it)."""


def main(argv: list[str] | None = None) -> int:
    """Run one command; 0 on success, 2 with a message on stderr for bad input or a failed run.

    Ctrl-C: the message ``interrupted`` and :data:`EXIT_INTERRUPTED`, no traceback.
    """
    args = build_parser().parse_args(argv)
    where = f"{args.command} {args.rig}" if args.command == "rig" else args.command
    try:
        return _run(args, where)
    except KeyboardInterrupt:
        print(f"bunker {where}: interrupted; earlier results are untouched", file=sys.stderr)
        return EXIT_INTERRUPTED


def _run(args: argparse.Namespace, where: str) -> int:
    """The command of ``args``, errors as one line on stderr (status 2)."""
    try:
        if args.params_dir is None:
            return COMMANDS[args.command].run(args)
        from bunker.spec import ENV_VAR, params_layers

        params_layers(args.params_dir)  # a bad directory is an error naming it, before anything runs
        # for the command's every load (runs, rigs, the belt settling), and only for this command
        before = os.environ.get(ENV_VAR)
        os.environ[ENV_VAR] = args.params_dir
        try:
            return COMMANDS[args.command].run(args)
        finally:
            if before is None:
                os.environ.pop(ENV_VAR, None)
            else:
                os.environ[ENV_VAR] = before
    except (BunkerError, OSError) as exc:
        print(f"bunker {where}: error: {exc}", file=sys.stderr)
        return 2
