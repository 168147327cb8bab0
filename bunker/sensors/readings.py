"""Sensor readings: timestamps, values and channel names (what the plant and the bag writer hand on)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Readings:
    """The readings of one sensor over an interval.

    Attributes:
        t: reading times (n,) [s] (an IMU's at the end of its averaging period).
        values: readings (n, len(channels)); NaN where the sensor has no value (occlusion, no fix).
        channels: the value columns' names (units: :mod:`bunker.sensors`' channel tables).
    """

    t: np.ndarray
    values: np.ndarray
    channels: tuple[str, ...]

    @staticmethod
    def empty(channels: tuple[str, ...]) -> Readings:
        """No reading in the interval."""
        return Readings(np.zeros(0), np.zeros((0, len(channels))), channels)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def column(self, name: str) -> np.ndarray:
        """The values of one channel (n,).

        Raises:
            KeyError: not a channel of these readings, naming the valid ones.
        """
        if name not in self.channels:
            raise KeyError(f"channel {name!r} not in {', '.join(self.channels)}")
        return self.values[:, self.channels.index(name)]

    @staticmethod
    def concat(parts: list[Readings], channels: tuple[str, ...]) -> Readings:
        """The readings of consecutive intervals as one (channels must match)."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return Readings.empty(channels)
        for p in parts:
            if p.channels != channels:
                raise ValueError(f"Readings.concat: channels {p.channels} differ from {channels}")
        return Readings(
            np.concatenate([p.t for p in parts]), np.concatenate([p.values for p in parts]), channels
        )
