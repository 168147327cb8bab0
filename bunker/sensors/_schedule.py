"""Readings at k T, k = 1, 2, ...: which are due, in order (shared by the sensors of a suite)."""

from __future__ import annotations

import math

import numpy as np


class Schedule:
    """The output instants k T of one sensor and the next one not yet read.

    Args:
        rate_hz: output rate 1/T [Hz].
    """

    def __init__(self, rate_hz: float):
        self.period = 1.0 / rate_hz
        self.k_next = 1

    def take(self, t1: float) -> np.ndarray:
        """The instants k T <= t1 not read before [s] (and mark them read)."""
        k_end = math.floor(t1 / self.period + 1e-9)
        ks = np.arange(self.k_next, k_end + 1)
        if ks.size:
            self.k_next = int(ks[-1]) + 1
        return ks * self.period


def episodes(u: np.ndarray, state: int, enter: dict[int, float], leave: dict[int, float]) -> np.ndarray:
    """A two-or-more-state chain stepped once per uniform draw (outages, occlusions).

    State 0 is the normal one; from it state j starts with probability ``enter[j]`` per step (the
    uniform falling in consecutive bands); state j != 0 ends (back to 0) with probability ``leave[j]``.

    Args:
        u: one uniform [0, 1) per step (n,).
        state: the state before the first step.

    Returns:
        The state after each step (n,) (int).
    """
    out = np.empty(u.shape[0], int)
    for i, x in enumerate(u):
        if state == 0:
            edge = 0.0
            for j, p in enter.items():
                edge += p
                if x < edge:
                    state = j
                    break
        elif x < leave[state]:
            state = 0
        out[i] = state
    return out
