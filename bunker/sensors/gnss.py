"""RTK GNSS (docs/model.md §12.3): the antenna's position with the receiver's error, as latitude,
longitude, altitude and as world (ENU) coordinates, with a fix status.

Per epoch (rate ``rate_hz``): the antenna A = RP + R r_A; its world (ENU about the origin) position plus
white Gaussian noise of standard deviations std_h (each horizontal axis) and std_v, with
std = figure + ppm x |A - base station|; the fix status follows a chain over epochs (fixed -> float at
``float.rate_per_s``, fixed -> no fix at ``no_fix.rate_per_s``, each episode ending with its mean
duration): 4 RTK fixed, 5 float (the float standard deviations), 0 no fix (NaN position and deviations).
Geodetic coordinates: :func:`pymap3d.enu2geodetic` (WGS84, ellipsoidal height).
"""

from __future__ import annotations

import math

import numpy as np
import pymap3d

from bunker.sensors._schedule import Schedule, episodes
from bunker.sensors.readings import Readings
from bunker.sensors.truth import TruthSamples, state_at
from bunker.spec.sensors import GnssSpec

CHANNELS = ("lat_deg", "lon_deg", "alt_m", "x", "y", "z", "fix", "std_h_m", "std_v_m")
"""GNSS channels: latitude, longitude [deg], ellipsoidal height [m], the antenna's ENU position (world
x, y, z) [m], the NMEA GGA fix quality (4 RTK fixed, 5 float, 0 none), the reported horizontal and
vertical standard deviations [m]."""

FIXED, FLOAT, NO_FIX = 4, 5, 0
_FLOAT_STATE, _NONE_STATE = 1, 2


class Gnss:
    """The GNSS receiver of a sensor suite.

    Args:
        spec: its parameters.
        rng_state, rng_noise: its generators (one uniform per epoch for the fix chain, three normals
            per epoch for the position error).
        noise: False: the exact antenna position, always fixed, no draws.
    """

    channels = CHANNELS

    def __init__(
        self,
        spec: GnssSpec,
        rng_state: np.random.Generator,
        rng_noise: np.random.Generator,
        noise: bool = True,
    ):
        self.spec, self.rng_state, self.rng_noise, self.noise = spec, rng_state, rng_noise, noise
        self.schedule = Schedule(spec.rate_hz)
        self.state = 0
        T = self.schedule.period
        self._enter = {
            _FLOAT_STATE: 1 - math.exp(-spec.float_rate * T),
            _NONE_STATE: 1 - math.exp(-spec.no_fix_rate * T),
        }
        self._leave = {
            _FLOAT_STATE: 1 - math.exp(-T / spec.float_duration),
            _NONE_STATE: 1 - math.exp(-T / spec.no_fix_duration),
        }

    def read(self, samples: TruthSamples, t1: float) -> Readings:
        """The epochs due up to ``t1`` [s]."""
        t = self.schedule.take(t1)
        n = t.shape[0]
        if n == 0:
            return Readings.empty(CHANNELS)
        sp = self.spec
        st = state_at(samples, t)
        enu = st.p + st.R @ np.asarray(sp.antenna_offset, float)
        baseline = np.linalg.norm(enu - np.asarray(sp.base_station, float), axis=1)
        if self.noise:
            chain = episodes(self.rng_state.random(n), self.state, self._enter, self._leave)
            self.state = int(chain[-1])
            z = self.rng_noise.standard_normal((n, 3))
        else:
            chain = np.zeros(n, int)
            z = np.zeros((n, 3))
        fixed = chain == 0
        std_h = np.where(fixed, sp.horizontal_std, sp.float_horizontal_std) + sp.baseline_ppm * baseline
        std_v = np.where(fixed, sp.vertical_std, sp.float_vertical_std) + sp.baseline_ppm * baseline
        if not self.noise:
            std_h, std_v = std_h * 0.0, std_v * 0.0
        pos = enu + z * np.stack([std_h, std_h, std_v], axis=1)
        fix = np.select([chain == 0, chain == _FLOAT_STATE], [FIXED, FLOAT], NO_FIX).astype(float)
        none = chain == _NONE_STATE
        pos[none] = np.nan
        std_h = np.where(none, np.nan, std_h)
        std_v = np.where(none, np.nan, std_v)
        lat, lon, alt = pymap3d.enu2geodetic(
            pos[:, 0], pos[:, 1], pos[:, 2], sp.origin_lat_deg, sp.origin_lon_deg, sp.origin_alt_m
        )
        values = np.column_stack([lat, lon, alt, pos, fix, std_h, std_v])
        return Readings(t, values, CHANNELS)
