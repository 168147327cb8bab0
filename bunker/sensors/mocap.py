"""Motion capture, VICON-like (docs/model.md §12.3): the pose of a marker body on the chassis per frame.

Per frame (rate ``rate_hz``): the body origin B = RP + R r_B (world) and the chassis' Z-Y-X angles
(roll, pitch, yaw as the ``signals.csv`` columns, yaw wrapped to (-pi, pi] as a tracker reports it),
plus white Gaussian noise (``position_std_m`` per axis, ``attitude_std_rad`` per angle). Occlusion gaps
start at ``occlusion.rate_per_s`` and last ``occlusion.mean_duration_s`` on average (a chain over
frames); an occluded frame is a row of NaN.
"""

from __future__ import annotations

import math

import numpy as np

from bunker.sensors._schedule import Schedule, episodes
from bunker.sensors.readings import Readings
from bunker.sensors.truth import TruthSamples, state_at
from bunker.spec.sensors import MocapSpec

CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
"""Mocap channels: the body origin's world position [m]; roll, pitch, yaw [rad] (Z-Y-X, yaw wrapped)."""


def euler_zyx(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (n, 3) [rad] of rotations (n, 3, 3) (Z-Y-X, the signals' convention)."""
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    pitch = np.arcsin(np.clip(-R[:, 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    return np.stack([roll, pitch, yaw], axis=1)


class Mocap:
    """The motion-capture system of a sensor suite.

    Args:
        spec: its parameters.
        rng_state, rng_noise: its generators (one uniform per frame for the occlusion chain, six
            normals per frame for the noise).
        noise: False: the exact pose, no gaps, no draws.
    """

    channels = CHANNELS

    def __init__(
        self,
        spec: MocapSpec,
        rng_state: np.random.Generator,
        rng_noise: np.random.Generator,
        noise: bool = True,
    ):
        self.spec, self.rng_state, self.rng_noise, self.noise = spec, rng_state, rng_noise, noise
        self.schedule = Schedule(spec.rate_hz)
        self.state = 0
        T = self.schedule.period
        self._enter = {1: 1 - math.exp(-spec.occlusion_rate * T)}
        self._leave = {1: 1 - math.exp(-T / spec.occlusion_duration)}

    def read(self, samples: TruthSamples, t1: float) -> Readings:
        """The frames due up to ``t1`` [s]."""
        t = self.schedule.take(t1)
        n = t.shape[0]
        if n == 0:
            return Readings.empty(CHANNELS)
        sp = self.spec
        st = state_at(samples, t)
        pose = np.concatenate([st.p + st.R @ np.asarray(sp.body_offset, float), euler_zyx(st.R)], axis=1)
        if self.noise:
            gap = episodes(self.rng_state.random(n), self.state, self._enter, self._leave)
            self.state = int(gap[-1])
            z = self.rng_noise.standard_normal((n, 6))
            pose = pose + z * np.repeat([sp.position_std, sp.attitude_std], 3)
            pose[:, 5] = np.angle(np.exp(1j * pose[:, 5]))
            pose[gap == 1] = np.nan
        return Readings(t, pose, CHANNELS)
