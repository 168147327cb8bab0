"""The project's error types: one base, :class:`BunkerError`, that the command line catches.

Every error the project raises on purpose for bad input or a failed run derives from
:class:`BunkerError`, and also from the built-in type it was before (``ValueError`` or
``RuntimeError``), so existing ``except ValueError`` clauses keep working:

=========================================  ==========================  ==============================
class                                      where                       what
=========================================  ==========================  ==============================
:class:`bunker.spec.SpecError`             ``bunker/spec/_reader.py``  a parameter file or override
:class:`bunker.sim.inputs.InputError`      ``bunker/sim/inputs.py``    an input file or profile
:class:`bunker.sim.run.SimulationError`    ``bunker/sim/run.py``       the solver failed
:class:`bunker.sim.rigs.RigError`          ``bunker/sim/rigs.py``      a rig argument or parameter
:class:`ConfigError`                       here                        the workflow configuration
:class:`ArgumentError`                     here                        a function argument
:class:`DataError`                         here                        a recording or published file
=========================================  ==========================  ==============================

File-system problems stay :class:`OSError` (``FileNotFoundError``, ``PermissionError``, ...).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["ArgumentError", "BunkerError", "ConfigError", "DataError", "data_errors"]


class BunkerError(Exception):
    """Base of every error the project raises for bad input or a failed run (the message says what)."""


class ConfigError(BunkerError, ValueError):
    """The workflow configuration names something that does not exist or is inconsistent."""


class ArgumentError(BunkerError, ValueError):
    """A function or command argument is out of range or not one of the allowed choices."""


class DataError(BunkerError, ValueError):
    """A recording or published data file cannot be read, is inconsistent or fails its checksum."""


@contextlib.contextmanager
def data_errors() -> Iterator[None]:
    """Re-raise the data readers' ``ValueError`` and ``KeyError`` as :class:`DataError`.

    The readers in :mod:`bunker.data` and :mod:`bunker.published` report bad files with the built-in
    types; the command line wraps its data commands (``fetch-data``, ``preprocess``) in this so that it
    catches :class:`BunkerError` only. The message is kept as it is (a ``KeyError``'s without quotes).
    """
    try:
        yield
    except BunkerError:
        raise
    except KeyError as exc:
        raise DataError(str(exc.args[0]) if exc.args else "missing key") from exc
    except ValueError as exc:
        raise DataError(str(exc)) from exc
