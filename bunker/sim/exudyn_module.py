"""Which Exudyn module the process uses: the standard one or the fast (AVX2) one (EXUDYN_NOTES §1.2)."""

from __future__ import annotations

import contextlib
import sys


def select_exudyn(fast: bool) -> None:
    """Import Exudyn, its fast module when ``fast`` (``solver.exudyn_fast``) and it is not yet imported.

    The choice must be made before the first ``import exudyn`` of the process; once Exudyn is imported
    this only imports it again (a no-op). Exudyn announces its module on stdout: that goes to stderr,
    so that a command's stdout stays its result.
    """
    if fast and "exudyn" not in sys.modules:
        sys.exudynFast = True
    with contextlib.redirect_stdout(sys.stderr):
        import exudyn  # noqa: F401
