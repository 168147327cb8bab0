"""Sprocket encoders / motor speeds as the robot's status message reports them (docs/model.md §12.3).

Per message (rate ``rate_hz``): each sprocket's speed relative to the chassis at the message time, plus
white Gaussian noise (``speed_std_rad_s``), quantised to ``resolution_rad_s`` (0: not); with a
``motor_gear_ratio`` also the motor speeds ratio x (noisy) sprocket speed in rpm, quantised to
``motor_rpm_resolution``.
"""

from __future__ import annotations

import math

import numpy as np

from bunker.sensors._schedule import Schedule
from bunker.sensors.readings import Readings
from bunker.sensors.truth import TruthSamples, state_at
from bunker.spec.sensors import EncoderSpec

CHANNELS = ("sprocket_right", "sprocket_left")
"""Encoder channels: sprocket speeds relative to the chassis, positive forward [rad/s]."""

MOTOR_CHANNELS = ("motor_rpm_right", "motor_rpm_left")
"""Motor speed channels when the gear ratio is known [rpm]."""


def _quantise(x: np.ndarray, step: float) -> np.ndarray:
    return x if step <= 0.0 else np.round(x / step) * step


class Encoders:
    """The status message's speeds of a sensor suite.

    Args:
        spec: its parameters.
        rng: its generator (two normals per message).
        noise: False: exact speeds (still quantised as the message is), no draws.
    """

    def __init__(self, spec: EncoderSpec, rng: np.random.Generator, noise: bool = True):
        self.spec, self.rng, self.noise = spec, rng, noise
        self.schedule = Schedule(spec.rate_hz)
        self.channels = CHANNELS + (MOTOR_CHANNELS if spec.motor_gear_ratio is not None else ())

    def read(self, samples: TruthSamples, t1: float) -> Readings:
        """The messages due up to ``t1`` [s]."""
        t = self.schedule.take(t1)
        n = t.shape[0]
        if n == 0:
            return Readings.empty(self.channels)
        sp = self.spec
        w = state_at(samples, t).sprocket
        if self.noise:
            w = w + sp.speed_std * self.rng.standard_normal((n, 2))
        cols = [_quantise(w, sp.resolution)]
        if sp.motor_gear_ratio is not None:
            cols.append(_quantise(sp.motor_gear_ratio * w * 30.0 / math.pi, sp.motor_rpm_resolution))
        return Readings(t, np.concatenate(cols, axis=1), self.channels)
