"""Soil law ``bekker_rigid``: Bekker sinkage under a rigid track (no rubber in series; docs/model.md §8.2).

The whole vertical penetration goes into the soil: ``dZ = sigma``, ``dl = 0`` and
``P = max(0, k dZ^n + kv (dZ - dZ_delay)/delay)`` with ``k = kc/b + kphi`` (b the track width). At rest
(``dZ = dZ_delay``) this is Bekker's static pressure-sinkage relation ``z = (p/k)^(1/n)``. Use it for a
track (or a test plate) whose own compliance is negligible against the soil's; the series rubber of the
authors' law (:mod:`bunker.forces.soil_laws.bekker_rubber`) is then left out. Non-smooth: the contact
switch at ``sigma = 0`` and the ``max(0, .)`` of fast unloading.
"""

from __future__ import annotations

from numba import njit

NAME = "bekker_rigid"
DESCRIPTION = "Bekker sinkage with the soil damping, rigid track (no rubber in series)"


@njit(cache=True)
def bekker_pressure(dz, dz_delay, k, n, kv, delay):
    """Soil pressure P = max(0, k |dZ|^n + kv (dZ - dZ_delay)/delay) [Pa] (docs/model.md §8.2).

    Args:
        dz: soil sinkage [m].
        dz_delay: sinkage at t - delay [m].
        k: Bekker stiffness kc/w_e + kphi [N/m^(n+2)].
        n: sinkage exponent [-].
        kv: soil damping [Pa s/m].
        delay: rate delay [s].
    """
    return max(0.0, k * abs(dz) ** n + kv * (dz - dz_delay) / delay)


@njit(cache=True)
def split(sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay):
    """dZ = sigma, dl = 0 and the Bekker pressure (arguments as :func:`..bekker_rubber.split`).

    The rubber's ``cos_theta, kr, kvr, dl_delay`` are not used (the signature is the registry's).

    Returns:
        (dZ [m], dl [m], P [Pa]).
    """
    return sigma, 0.0, bekker_pressure(sigma, dz_delay, k, n, kv, delay)
