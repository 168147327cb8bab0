"""Constitutive force laws (terrain contact, Bekker, Janosi, bulldozing, grousers, ...).

Pure functions of kinematic quantities and parameters: no Exudyn, no time stepping, no file reading.

Numba's on-disk cache only notices changes to a function's own file, while the contact kernels in
``bunker.model.adapter`` and ``bunker.reduced.model`` inline the laws of this package. Unless
``NUMBA_CACHE_DIR`` is set by the user, the cache therefore goes to a directory keyed by a hash of every
kernel source file (this package with its subpackages, the adapter and the reduced model), so editing
any law recompiles the kernel instead of running stale machine code.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _kernel_cache_dir() -> Path:
    here = Path(__file__).resolve().parent
    sources = sorted(here.rglob("*.py")) + [here.parent / "model" / "adapter.py"]
    sources.append(here.parent / "reduced" / "model.py")
    digest = hashlib.sha256()
    for p in sources:
        if p.is_file():
            digest.update(str(p.relative_to(here.parent)).encode())
            digest.update(p.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bunker" / "numba"
    return base / digest.hexdigest()[:16]


if not os.environ.get("NUMBA_CACHE_DIR"):
    import numba

    numba.config.CACHE_DIR = str(_kernel_cache_dir())
