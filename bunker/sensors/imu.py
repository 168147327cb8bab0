"""The integrating IMU (docs/model.md §12.3): means over the output period, from the states at its ends.

A MEMS IMU samples its sensing elements at kHz and outputs, at its output rate 1/T, the integral of the
specific force and of the angular rate over the period (delta-velocity, delta-angle), or their mean. The
mean over (t - T, t] is formed here from the truth at the period's two ends only:

* the mount point P = RP + R r (r: the mount offset in chassis axes) moves with v_P = v + w x R r; the
  mean world specific force is (v_P(t) - v_P(t - T)) / T - g;
* the relative rotation R(t - T)^T R(t) has the rotation vector phi (chassis axes); the mean angular
  rate is phi / T;
* the mean world specific force is resolved in the chassis axes at the middle of the period,
  R_mid = R(t - T) exp(phi / 2), with the correction (I + c [k]x^2), c = 1 - sin(|phi|/2) / (|phi|/2),
  k = phi / |phi|, that makes it the exact mean of the body-frame specific force when the world specific
  force is constant over the period and the body turns about a fixed axis at a constant rate (at rest,
  in constant acceleration, in a steady turn).

No solver acceleration is point-sampled, so structural vibration above the output rate averages out as it
does in a real IMU. Noise (:class:`Imu`): white noise of density N gives N / sqrt(T) per output; a bias
random walk of density K steps by K sqrt(T) per output; a constant bias is added.
"""

from __future__ import annotations

import math

import numpy as np

from bunker.conventions import GRAVITY_W
from bunker.sensors._schedule import Schedule
from bunker.sensors.readings import Readings
from bunker.sensors.truth import TruthSamples, TruthState, rotation, rotvec, state_at
from bunker.spec.sensors import ImuSpec

CHANNELS = ("imu_ax", "imu_ay", "imu_az", "imu_gx", "imu_gy", "imu_gz")
"""IMU channels: specific force along the IMU (= chassis) x, y, z [m/s^2], angular rate about them
[rad/s] (the names and units of the ``signals.csv`` columns, :mod:`bunker.columns`)."""


def _one_minus_sinc(x: np.ndarray) -> np.ndarray:
    """1 - sin(x) / x, accurate for small x."""
    small = x < 1e-3
    xs = np.where(small, 1.0, x)
    return np.where(small, x**2 / 6.0 - x**4 / 120.0, 1.0 - np.sin(xs) / xs)


def imu_mean(a: TruthState, b: TruthState, period: float, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Mean specific force and angular rate over periods from the states at their starts and ends.

    Args:
        a, b: the truth at the periods' starts and ends (n instants each).
        period: T [s], the length of each period (b.t - a.t; a start clamped to the first sample is
            still divided by T: the vehicle is at rest before it).
        offset: the mount point from RP, chassis axes [m] (3,).

    Returns:
        (n, 6): mean specific force in chassis axes [m/s^2] (3) and mean angular rate in chassis axes
        [rad/s] (3).
    """
    r = np.asarray(offset, float)
    vp_a = a.v + np.cross(a.w, a.R @ r)
    vp_b = b.v + np.cross(b.w, b.R @ r)
    f_w = (vp_b - vp_a) / period - GRAVITY_W
    phi = rotvec(np.einsum("nji,njk->nik", a.R, b.R))
    R_mid = np.einsum("nij,njk->nik", a.R, rotation(0.5 * phi))
    f_b = np.einsum("nji,nj->ni", R_mid, f_w)
    ang = np.linalg.norm(phi, axis=1)
    k = phi / np.where(ang > 0.0, ang, 1.0)[:, None]
    c = _one_minus_sinc(0.5 * ang)
    # (I + c [k]x^2) f = f + c (k (k . f) - f)
    f_b = f_b + c[:, None] * (k * np.einsum("ni,ni->n", k, f_b)[:, None] - f_b)
    return np.concatenate([f_b, phi / period], axis=1)


def imu_columns(samples: TruthSamples, grid: np.ndarray, period: float) -> np.ndarray:
    """The noise-free IMU at RP averaging over ``period`` ending at each grid time (the signals' imu_*).

    Args:
        samples: the run's samples; grid: output times (n,) [s]; period: the averaging period [s]
            (the output interval).

    Returns:
        (n, 6) in :data:`CHANNELS` order.
    """
    return imu_mean(state_at(samples, grid - period), state_at(samples, grid), period)


class Imu:
    """The IMU of a sensor suite: readings at k T, k = 1, 2, ..., in order, with its noise state.

    Args:
        spec: the IMU's parameters.
        rng: its own generator (12 standard normals per output: white accel, gyro, bias steps accel,
            gyro), so the readings do not depend on how time is cut into calls.
        noise: False: the noise-free means (no bias, no draws).
    """

    channels = CHANNELS

    def __init__(self, spec: ImuSpec, rng: np.random.Generator, noise: bool = True):
        self.spec, self.rng, self.noise = spec, rng, noise
        self.schedule = Schedule(spec.rate_hz)
        self.period = self.schedule.period
        self.bias = np.zeros(6)  # the random-walk part, accel then gyro

    def read(self, samples: TruthSamples, t1: float) -> Readings:
        """The outputs due up to ``t1`` [s] (after those read before)."""
        t = self.schedule.take(t1)
        if t.size == 0:
            return Readings.empty(CHANNELS)
        T, sp = self.period, self.spec
        out = imu_mean(state_at(samples, t - T), state_at(samples, t), T, sp.mount_offset)
        if self.noise:
            z = self.rng.standard_normal((t.size, 12))
            white = np.repeat([sp.accel_noise_density, sp.gyro_noise_density], 3) / math.sqrt(T)
            walk = np.repeat([sp.accel_bias_random_walk, sp.gyro_bias_random_walk], 3) * math.sqrt(T)
            # the running sum from the carried bias: the same additions however the time is cut
            bias = np.cumsum(np.vstack([self.bias, z[:, 6:] * walk]), axis=0)[1:]
            self.bias = bias[-1].copy()
            out = out + z[:, :6] * white + bias + np.concatenate([sp.accel_bias, sp.gyro_bias])
        return Readings(t, out, CHANNELS)
