"""Soil law ``bekker_rubber`` (default): Bekker sinkage in series with the track rubber (docs/model.md §8.2).

The authors' law. Per point in contact the soil (Bekker with damping) and the rubber (a linear spring
with damping) are two springs in series sharing the penetration ``sigma`` and the pressure ``P``.

Soil-rubber split rule (docs/model.md §14.6)
-------------------------------------------------
Per point in contact, with the delayed values ``dZ_d, dl_d`` frozen, the two series springs give the
scalar equation ``g(dZ) = S(dZ) - R(dZ) = 0`` on ``dZ in [0, sigma]``, ``dl = (sigma - dZ)/cos(theta)``,
where ``S = k dZ^n + kv (dZ - dZ_d)/delay`` (soil bracket) and ``R = k_r dl + k_vr (dl - dl_d)/delay``
(rubber bracket). ``g`` is strictly increasing, so its root is unique; it is found to machine precision
by safeguarded Newton + bisection on the bracket.

* If the root exists in ``[0, sigma]`` and ``S = R >= 0`` there: ``P = S``, ``dZ`` = the root.
* Otherwise ``P = 0`` (both brackets <= 0: fast unloading) and every ``dZ`` of the interval
  ``[dZ_lo, dZ_hi] = {S <= 0} ∩ {R <= 0} ∩ [0, sigma]`` solves the pair ``max(0, S) = max(0, R)``. We keep
  the previous split scaled to ``sigma``, ``dZ_p = sigma dZ_d / (dZ_d + dl_d cos(theta))`` (``dZ_p = sigma``
  when both delayed values are 0), and **project it onto that interval**:
  ``dZ = clip(dZ_p, dZ_lo, dZ_hi)``. The projection keeps both equations satisfied and makes the split
  continuous where ``P`` reaches 0 (the interval shrinks to the root there).
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

NAME = "bekker_rubber"
DESCRIPTION = "Bekker sinkage with the soil damping, in series with the track rubber (the authors' law)"

_EPS = 2.220446049250313e-16
_MAX_IT = 60

Springs = namedtuple("Springs", "sigma cos_theta k n kv dz_delay kr kvr dl_delay inv_delay")
"""The two series springs of one point (arguments of :func:`split`, with 1/delay [1/s])."""


@njit(cache=True)
def _split_eval(z, sp, w_r):
    """g(z) = S(z) - w_r R(z), dg/dz, S(z) and a rounding-noise scale of g (see :func:`split`)."""
    sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, inv_delay = sp
    if z > 0.0:
        zn = z if n == 1.0 else z**n
        s = k * zn + kv * (z - dz_delay) * inv_delay
        ds = k * n * zn / z + kv * inv_delay
    else:
        zn = 0.0
        s = -kv * dz_delay * inv_delay
        ds = math.inf
    dl = (sigma - z) / cos_theta
    r = kr * dl + kvr * (dl - dl_delay) * inv_delay
    dr = -(kr + kvr * inv_delay) / cos_theta
    noise = k * zn + kv * (z + dz_delay) * inv_delay
    noise += w_r * (kr * abs(dl) + kvr * (abs(dl) + dl_delay) * inv_delay)
    return s - w_r * r, ds - w_r * dr, s, noise


@njit(cache=True)
def _solve_increasing(lo, hi, f_lo, f_hi, sp, w_r):
    """Root of the increasing g on [lo, hi] (g(lo) < 0 < g(hi)): safeguarded Newton + bisection.

    Deterministic; stops when the Newton step is below the rounding noise of g (relative 4 eps of z, or
    4 eps of the magnitudes that cancel in g, divided by g'), or the bracket is exhausted.
    """
    z = lo + (hi - lo) * (-f_lo / (f_hi - f_lo))
    if not (z > lo and z < hi):
        z = 0.5 * (lo + hi)
    for _ in range(_MAX_IT):
        f, df, _s, noise = _split_eval(z, sp, w_r)
        if f == 0.0:
            return z
        if f < 0.0:
            lo = z
        else:
            hi = z
        newton_ok = df > 0.0 and df < math.inf
        z_new = z - f / df if newton_ok else z
        if newton_ok and z_new >= lo and z_new <= hi:
            if abs(z_new - z) <= 4.0 * _EPS * (abs(z) + noise / df):
                return z_new
            z = z_new
        else:
            z = 0.5 * (lo + hi)
            if z <= lo or z >= hi:
                return z
        if hi - lo <= 4.0 * _EPS * hi:
            return z
    return z


@njit(cache=True)
def split(sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay):
    """Soil sinkage, rubber deflection and common pressure of one point in contact (docs/model.md §8.2).

    Solves dZ + dl cos_theta = sigma, max(0, S(dZ)) = max(0, R(dl)) for dZ in [0, sigma] with the rule of
    the module docstring (root of S = R if P >= 0 there, else the previous split scaled to sigma, projected
    onto the interval where both brackets are <= 0).

    Args:
        sigma: vertical penetration [m], > 0.
        cos_theta: cosine of the element tilt [-], in [1e-6, 1].
        k: Bekker stiffness kc/w_e + kphi [N/m^(n+2)], >= 0.
        n: sinkage exponent [-], > 0.
        kv: soil damping [Pa s/m], >= 0.
        dz_delay: sinkage at t - delay [m], >= 0.
        kr: rubber stiffness [Pa/m], > 0.
        kvr: rubber damping [Pa s/m], >= 0.
        dl_delay: rubber deflection at t - delay [m], >= 0.
        delay: rate delay [s], > 0.

    Returns:
        (dZ [m], dl [m], P [Pa]) with 0 <= dZ <= sigma, dl = (sigma - dZ)/cos_theta, P >= 0.
    """
    inv_delay = 1.0 / delay
    sp = Springs(sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, inv_delay)
    g0, _d0, _s0, _n0 = _split_eval(0.0, sp, 1.0)
    gs, _ds, s_sig, _ns = _split_eval(sigma, sp, 1.0)
    if g0 <= 0.0 and gs >= 0.0:
        if g0 == 0.0:
            z = 0.0
        elif gs == 0.0:
            z = sigma
        else:
            z = _solve_increasing(0.0, sigma, g0, gs, sp, 1.0)
        _g, _dg, s, _nz = _split_eval(z, sp, 1.0)
        if s >= 0.0:
            return z, (sigma - z) / cos_theta, s
    # P = 0: previous split scaled to sigma, projected onto {S <= 0} ∩ {R <= 0} ∩ [0, sigma].
    den = dz_delay + cos_theta * dl_delay
    z = sigma * (dz_delay / den) if den > 0.0 else sigma
    c_r = kvr * inv_delay
    dl_r = c_r * dl_delay / (kr + c_r)  # deflection where the rubber bracket vanishes
    z_lo = max(0.0, sigma - cos_theta * dl_r)
    z = min(max(z, z_lo), sigma)
    _g, _dg, s, _nz = _split_eval(z, sp, 0.0)
    if s > 0.0:
        s0 = -kv * dz_delay * inv_delay
        if s0 >= 0.0:
            z_hi = 0.0
        else:
            z_hi = _solve_increasing(0.0, z, s0, s, sp, 0.0)
        z = max(z_lo, z_hi)
    return z, (sigma - z) / cos_theta, 0.0
