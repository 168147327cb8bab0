"""Is a TIC about the model or about the measurement? The TIC floor of a noisy measurement.

A measured signal ``m = s + noise`` with noise of RMS ``e`` (e.g. ``vx`` differentiated from the
positions of a 1 m GNSS receiver, :mod:`bunker.data.gnss_quality`) limits what any model can score: a
perfect model ``s`` gets ``TIC = rms(m - s) / (rms(s) + rms(m)) = e / (sqrt(rms(m)^2 - e^2) + rms(m))``
(paper eq. 6 with ``rms(s)^2 = rms(m)^2 - e^2``). :func:`tic_floor` computes it from the measured RMS
over the scored samples; a score whose floor is at least :data:`TIC_FLOOR_LIMIT` is marked
:data:`RECEIVER_LIMITED`: its TIC measures the receiver, not the model.
"""

from __future__ import annotations

import math

TIC_FLOOR_LIMIT = 0.1
"""A TIC whose floor is at least this is :data:`RECEIVER_LIMITED` [-]: a third of the TIC < 0.3 that
the paper calls good would be the receiver's alone."""

RECEIVER_LIMITED = "receiver-limited"
"""``accuracy`` of a score whose TIC floor reaches :data:`TIC_FLOOR_LIMIT`."""

ACCURACY_OK = "ok"
"""``accuracy`` of a score whose measurement noise is known and small enough."""

ACCURACY_UNKNOWN = "unknown"
"""``accuracy`` of a score from GNSS positions whose receiver sigma is unknown."""

NOT_ASSESSED = "not assessed"
"""``accuracy`` of a score whose measured signal has no noise estimate (not from GNSS positions)."""


def tic_floor(noise: float, rms_measured: float) -> float:
    """TIC a perfect model scores against a measurement of RMS ``rms_measured`` carrying noise of RMS
    ``noise`` (same unit): ``e / (sqrt(max(r^2 - e^2, 0)) + r)``, at most 1 [-]; NaN for NaN inputs.

    Args:
        noise: RMS ``e`` of the measurement noise [unit of the signal].
        rms_measured: RMS ``r`` of the measured signal over the scored samples [unit of the signal].
    """
    if not (math.isfinite(noise) and math.isfinite(rms_measured)):
        return math.nan
    if noise <= 0:
        return 0.0
    if rms_measured <= 0:
        return 1.0
    return min(1.0, noise / (math.sqrt(max(rms_measured**2 - noise**2, 0.0)) + rms_measured))


def accuracy_flag(floor: float, assessed: bool) -> str:
    """``accuracy`` of one score: :data:`NOT_ASSESSED` (no noise estimate for the signal),
    :data:`ACCURACY_UNKNOWN` (an estimate is due but unknown, NaN floor), :data:`RECEIVER_LIMITED`
    (floor at least :data:`TIC_FLOOR_LIMIT`) or :data:`ACCURACY_OK`."""
    if not assessed:
        return NOT_ASSESSED
    if not math.isfinite(floor):
        return ACCURACY_UNKNOWN
    return RECEIVER_LIMITED if floor >= TIC_FLOOR_LIMIT else ACCURACY_OK
