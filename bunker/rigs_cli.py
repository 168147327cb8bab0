"""Old entry point of the test rigs: ``python -m bunker.rigs_cli rig drawbar ...`` = ``bunker rig ...``.

The command lives in :mod:`bunker.cli.rigs`; :func:`main` is :func:`bunker.cli.main`.
"""

import sys

from bunker.cli import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
