"""Which parameter paths the reduced model reads: the ones it does not are declared here, once.

The reduced model (docs/model.md §16) keeps the full model's vehicle, terrain and experiment but drops
the roller-track contacts and the bushings (the belt is inextensible and follows a fixed path), and it
has its own numerical settings (``reduced.*``) instead of the full model's solver. A path under one of
:data:`NOT_READ` leaves the reduced model's signals byte-identical whatever its value (a test moves
each of them; moving any other path, e.g. a soil constant, changes them). The calibration uses it
(:func:`reads`) to keep such a parameter out of a reduced-model fit (rule ``not_in_model``,
docs/calibration.md).

Not listed, although the rigid belt has no such element in its equations: the roller-contact
stiffnesses, the bushings and the track's own geometry, because the settled belt path is the full
model's rest shape under load (:mod:`bunker.reduced.belt`), which they shape. With ``belt_path:
layout`` they are not read either; this list is what holds for both belt paths.
"""

from __future__ import annotations

from bunker.reduced.belt import SETTLE_FIXED

__all__ = ["NOT_READ", "reads"]

NOT_READ: tuple[str, ...] = (
    *SETTLE_FIXED,  # no roller-track contact; the settled belt path uses the files' values
    "solver.",  # the full model's integrator; the reduced model's settings are reduced.*
)
"""Path prefixes (the ``--set`` syntax) the reduced model does not read."""


def reads(path: str) -> bool:
    """Whether the reduced model's signals can depend on the parameter ``path``.

    Args:
        path: a parameter path, e.g. ``vehicle.roller_contact.friction.mu_k``.

    Returns:
        False for a path under one of :data:`NOT_READ`, else True.
    """
    return not str(path).strip().startswith(NOT_READ)
