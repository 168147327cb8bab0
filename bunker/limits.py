"""Bounds on what an input may ask for, checked before anything is allocated.

A run's memory grows with its simulated time (the motor filter's grid at 0.1 ms, the reduced model's
tick grid, the recorded samples) and a preprocessing run's with its time base: a mistyped
``--stop-time 1e9`` or ``rate_hz: 1e9`` would otherwise end, after a while, in a ``MemoryError``
(tens of TiB). These constants are the limits the runners (:func:`bunker.sim.run.prepare` when it
builds the motor filter, :func:`bunker.reduced.run_reduced`: every ``--stop-time``), the
preprocessing options, the workflow's config schema
(``workflow/schemas/config.schema.yaml``, ``maximum``), :func:`bunker.steps.check_config` and the
experiment files' reader (``stop_time_s``) apply. No parameter file holds such a limit, so they are
documented constants here; ``tests/faults`` checks that the schema states the same numbers.
"""

from __future__ import annotations

import math

from bunker.errors import ArgumentError

__all__ = [
    "MAX_PREPROCESS_RATE_HZ",
    "MAX_STOP_TIME_S",
    "MAX_TIME_BASE_SAMPLES",
    "check_stop_time",
    "check_time_base",
]

MAX_STOP_TIME_S = 3600.0
"""Longest simulated time of one run [s]: an hour, 90 times the longest published experiment (39 s),
also the largest ``stop_time_s`` an experiment file may give. The motor filter's grid of either model
(0.1 ms, four arrays per side) then takes 2.3 GB, and a full-model solve about 8 h of wall time
(RTF ~8)."""

MAX_PREPROCESS_RATE_HZ = 10_000.0
"""Highest rate of the preprocessing time base (``rate_hz``) [Hz]: above the fastest recording the
readers take (IMUs at 1-2 kHz); the default is 50 Hz."""

MAX_TIME_BASE_SAMPLES = 5_000_000
"""Most samples of a preprocessing time base (span x ``rate_hz``): 28 h at 50 Hz, 8 min at 10 kHz;
each column then takes 40 MB."""


def check_stop_time(t_end: float, what: str = "stop time") -> float:
    """``t_end`` as a float if it is a positive finite number of seconds up to :data:`MAX_STOP_TIME_S`.

    Args:
        t_end: the simulated time asked for [s].
        what: how the message names the value (e.g. ``--stop-time``, ``config stop_time``).

    Raises:
        ArgumentError: not a number, not positive and finite, or above the limit.
    """
    try:
        t = float(t_end)
    except (TypeError, ValueError):
        raise ArgumentError(f"{what} must be a number of seconds, got {t_end!r}") from None
    if not (t > 0 and math.isfinite(t)):
        raise ArgumentError(f"{what} must be a positive number of seconds, got {t_end!r}")
    if t > MAX_STOP_TIME_S:
        raise ArgumentError(
            f"{what} {t:g} s is above the limit of {MAX_STOP_TIME_S:g} s of simulated time per run "
            "(bunker.limits.MAX_STOP_TIME_S; a longer run needs memory and hours of wall time: split it, "
            "e.g. with the reduced model's initial_state)"
        )
    return t


def check_time_base(span_s: float, rate_hz: float, where: str) -> int:
    """The number of samples of a time base over ``span_s`` at ``rate_hz``, if within the limit.

    Args:
        span_s: length of the time base [s].
        rate_hz: its rate [Hz].
        where: what the message names (the recordings).

    Raises:
        ArgumentError: more than :data:`MAX_TIME_BASE_SAMPLES` samples (or a non-finite span).
    """
    n = span_s * rate_hz
    if not math.isfinite(n) or n > MAX_TIME_BASE_SAMPLES:
        raise ArgumentError(
            f"{where}: a time base of {span_s:.6g} s at rate_hz = {rate_hz:g} Hz would have {n:.3g} samples, "
            f"above the limit of {MAX_TIME_BASE_SAMPLES:g} (bunker.limits.MAX_TIME_BASE_SAMPLES); lower "
            "rate_hz or check the recordings' time stamps"
        )
    return int(n) + 1
