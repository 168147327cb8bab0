"""Soil laws: the soil parameter columns and the registry of normal-pressure laws (docs/model.md §8.2, §9.2).

A *soil law* is the rule that turns the vertical penetration ``sigma`` of one contact point into the soil
sinkage ``dZ``, the rubber deflection ``dl`` and the common normal pressure ``P``; everything else of the
track-terrain law (Janosi shear, friction cap, bulldozing, grouser traction,
:mod:`bunker.forces.terrain_contact`) takes these three and is shared by every soil law. Each soil of
``params/terrain/soils.yaml`` selects its law with the key ``law:`` (default :data:`DEFAULT_LAW`, the
authors' law), and the kernel reads it per contact point from the soil table's ``law`` column, so two
soils of one terrain may use different laws.

The soil table (``soils`` of :func:`bunker.forces.surface.terrain_arrays`, one row per soil) has the
columns :data:`COLUMNS`: the parameters :data:`PARAMETERS` (the order of :data:`bunker.spec.SOIL_KEYS`)
and then the law's code (its index in :data:`LAWS`). This module is the one definition of both; the
column indices ``SOIL_*`` of :mod:`bunker.forces.terrain_contact` and every scratch size follow it.

Adding a soil law:

1. a module in this package with ``NAME`` (the YAML value), ``DESCRIPTION`` and a numba function
   ``split(sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay) -> (dZ, dl, P)`` with the
   units of :func:`bunker.forces.soil_laws.bekker_rubber.split` (it must return ``0 <= dZ <= sigma``,
   ``dl >= 0``, ``P >= 0`` and never raise);
2. the module in :data:`LAWS` and its branch in :func:`normal_pressure` (a test checks that every
   registered law is reached there);
3. a test against its closed form, and ``law: <NAME>`` in a soil of ``params/terrain/soils.yaml``.
"""

from __future__ import annotations

from numba import njit

from bunker.forces.soil_laws import bekker_rigid, bekker_rubber

PARAMETERS = ("mu", "kc", "kphi", "kv", "n", "c", "tanphi", "K", "gamma_s")
"""Soil parameters in table order (docs/model.md §9.2): mu [-], kc [N/m^(n+1)], kphi [N/m^(n+2)], kv [Pa s/m],
n [-], c [Pa], tanphi [-], K [m], gamma_s [N/m^3]."""

COLUMNS = (*PARAMETERS, "law")
"""Columns of the kernel's soil table: the parameters, then the law's code (index into :data:`LAWS`)."""

N_SOIL = len(COLUMNS)
"""Number of soil-table columns."""

LAWS = (bekker_rubber, bekker_rigid)
"""The registered soil laws; a law's code is its index here."""

LAW_NAMES = tuple(law.NAME for law in LAWS)
"""Valid values of a soil's ``law:`` key."""

DEFAULT_LAW = bekker_rubber.NAME
"""The law of a soil without a ``law:`` key: the authors' Bekker sinkage with the rubber in series."""

_RIGID = LAW_NAMES.index(bekker_rigid.NAME)


def law_code(name: str) -> int:
    """Code of the soil law ``name`` (its index in :data:`LAWS`).

    Raises:
        ValueError: naming the law and the valid ones.
    """
    if name not in LAW_NAMES:
        raise ValueError(f"soil law {name!r} unknown; valid: {', '.join(LAW_NAMES)}")
    return LAW_NAMES.index(name)


@njit(cache=True)
def normal_pressure(law, sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay):
    """Soil sinkage, rubber deflection and pressure of one point in contact by the soil law ``law``.

    Args:
        law: the law's code (:func:`law_code`); an unknown code runs the default law.
        sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay: as
            :func:`bunker.forces.soil_laws.bekker_rubber.split`.

    Returns:
        (dZ [m], dl [m], P [Pa]).
    """
    if law == _RIGID:
        return bekker_rigid.split(sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay)
    return bekker_rubber.split(sigma, cos_theta, k, n, kv, dz_delay, kr, kvr, dl_delay, delay)
