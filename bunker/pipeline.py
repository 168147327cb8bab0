"""Old import path of the workflow's steps: every name of :mod:`bunker.steps`, no logic of its own."""

from typing import Any

import bunker.steps as _steps

__all__ = list(_steps.__all__)


def __getattr__(name: str) -> Any:  # PEP 562: bunker.pipeline.X is bunker.steps.X
    if name in _steps.__all__:
        return getattr(_steps, name)
    raise AttributeError(f"module 'bunker.pipeline' has no attribute {name!r}; see bunker.steps")
