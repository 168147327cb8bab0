"""The simulated truth at the sensors' instants, from the runs' recorded samples (docs/model.md §12.3).

Both models record the same sample layout (:data:`bunker.sim.run.N_SAMPLE` values per sample, see
:func:`bunker.sim.run.signals_table`): RP position, velocity and acceleration (world), the chassis
angular velocity (world), the rotation matrix (world from chassis, row major), the sprocket speeds
(right, left), then ground-truth extras. A sensor's instant between two samples gets positions,
velocities, angular velocity and sprocket speeds interpolated linearly and the rotation by spherical
linear interpolation (the relative rotation's rotation vector scaled); before the first sample the
vehicle is held at its first sample at rest, after the last one at its last sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from bunker.spec.sensors import SensorsSpec

P, V, W, ROT, SPR_RIGHT, SPR_LEFT = slice(0, 3), slice(3, 6), slice(9, 12), slice(12, 21), 21, 22
"""Where the truth sensors read lives in a sample row (the signals' 33-value layout)."""


@dataclass(frozen=True)
class TruthSamples:
    """A run's recorded samples (``Result.samples``): what every sensor reading is made from.

    Attributes:
        t: sample times (n,) [s], increasing (a stepped run's samples, absolute time).
        rows: samples (n, 33) in the layout of :func:`bunker.sim.run.signals_table`.
        interval: the nominal sample interval the run recorded at [s] (:func:`sample_interval`; the
            reduced model's long steps may leave gaps, see docs/model.md §12.3).
    """

    t: np.ndarray
    rows: np.ndarray
    interval: float

    def since(self, t0: float) -> TruthSamples:
        """The samples from the last one at or before ``t0`` on [s]."""
        k = max(int(np.searchsorted(self.t, t0, side="right")) - 1, 0)
        return TruthSamples(self.t[k:], self.rows[k:], self.interval)


@dataclass(frozen=True)
class TruthState:
    """The truth at n instants (world frame unless said).

    Attributes:
        t: the instants (n,) [s].
        p: RP position (n, 3) [m]; v: RP velocity (n, 3) [m/s]; w: chassis angular velocity (n, 3)
            [rad/s]; R: rotation world from chassis (n, 3, 3); sprocket: sprocket speeds relative to the
            chassis, right and left (n, 2) [rad/s].
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    w: np.ndarray
    R: np.ndarray
    sprocket: np.ndarray


def rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3) of rotation matrices (n, 3, 3) [rad] (the log map).

    Closed form (the skew part scaled by angle / (2 sin angle)); rotations within 0.1 rad of pi, rare
    for the small relative rotations the sensors need, go through :mod:`scipy.spatial.transform`.
    """
    R = np.asarray(R, float)
    skew = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    cos = np.clip(0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    ang = np.arccos(cos)
    sin = np.sin(ang)
    small = ang < 1e-4
    scale = np.where(small, 0.5 + ang**2 / 12.0, 0.5 * ang / np.where(small, 1.0, sin))
    out = skew * scale[:, None]
    near_pi = ang > np.pi - 0.1
    if np.any(near_pi):
        out[near_pi] = Rotation.from_matrix(R[near_pi]).as_rotvec()
    return out


def rotation(v: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of rotation vectors (n, 3) [rad] (Rodrigues' formula, the exp map)."""
    v = np.asarray(v, float)
    ang = np.linalg.norm(v, axis=1)
    small = ang < 1e-4
    a = np.where(small, 1.0 - ang**2 / 6.0, np.sin(ang) / np.where(small, 1.0, ang))
    b = np.where(small, 0.5 - ang**2 / 24.0, (1.0 - np.cos(ang)) / np.where(small, 1.0, ang) ** 2)
    K = np.zeros((v.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return np.eye(3) + a[:, None, None] * K + b[:, None, None] * (K @ K)


def _unique(t: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t, keep = np.unique(np.asarray(t, float), return_index=True)
    return t, np.asarray(rows, float)[keep]


def state_at(samples: TruthSamples, times: np.ndarray) -> TruthState:
    """The truth at ``times`` [s] (any order), interpolated from the samples (see the module text).

    Raises:
        ValueError: no samples.
    """
    t, d = _unique(samples.t, samples.rows)
    if t.shape[0] == 0:
        raise ValueError("state_at: no truth samples")
    times = np.asarray(times, float)
    tc = np.clip(times, t[0], t[-1])
    n = t.shape[0]
    if n == 1:
        i0 = np.zeros(times.shape, int)
        s = np.zeros(times.shape)
    else:
        i0 = np.clip(np.searchsorted(t, tc, side="right") - 1, 0, n - 2)
        s = (tc - t[i0]) / (t[i0 + 1] - t[i0])
    i1 = np.minimum(i0 + 1, n - 1)

    def lin(j):
        a, b = d[i0, j], d[i1, j]
        return a + (s if a.ndim == 1 else s[:, None]) * (b - a)

    Ra = d[i0, ROT].reshape(-1, 3, 3)
    Rb = d[i1, ROT].reshape(-1, 3, 3)
    rel = rotvec(np.einsum("nji,njk->nik", Ra, Rb))
    R = np.einsum("nij,njk->nik", Ra, rotation(s[:, None] * rel))
    rest = times < t[0]
    v, w = lin(V), lin(W)
    v[rest] = 0.0
    w[rest] = 0.0
    spr = np.stack([lin(SPR_RIGHT), lin(SPR_LEFT)], axis=1)
    spr[rest] = 0.0
    return TruthState(times, lin(P), v, w, R, spr)


MAX_SUBSAMPLES = 256
"""Most truth samples per output interval :func:`sample_interval` considers."""


def sample_interval(dt_out: float, sensors: SensorsSpec | None) -> float:
    """The truth sample interval a run records at so that its sensors can be read [s].

    The output interval divided by the smallest n that makes it no longer than the shortest sensor
    period, preferring (up to 4 n) a divisor of the IMU's period, so that the IMU's averaging periods
    start and end on samples. Without sensors: the output interval.

    Args:
        dt_out: the experiment's output interval [s].
        sensors: the sensor suite, or None.
    """
    if sensors is None:
        return float(dt_out)
    t_min = min(1.0 / r for r in sensors.rates_hz.values())
    t_imu = 1.0 / sensors.imu.rate_hz
    n0 = max(1, math.ceil(dt_out / t_min * (1 - 1e-9)))
    for n in range(n0, min(4 * n0, MAX_SUBSAMPLES) + 1):
        m = t_imu / (dt_out / n)
        if abs(m - round(m)) < 1e-6 * max(1.0, m):
            return dt_out / n
    return dt_out / min(n0, MAX_SUBSAMPLES)
