"""``python -m bunker.cli ...`` runs the ``bunker`` command."""

import sys

from bunker.cli import main

sys.exit(main())
