"""Closed-form theory beside the force laws: Bekker sinkage, Wong tractive effort, skid-steer kinematics.

Each closed form lives here once; the test rigs (:mod:`bunker.sim.rigs`) compare the model with them and
the tests check the laws of this package against them. They are not used on the simulation path.

Why in :mod:`bunker.forces`: every function here is a law of this package solved in a special case (the
Bekker pressure law of docs/model.md §8.2 inverted for a given pressure, at rest in series with the rubber,
the Janosi-Hanamoto shear law of §8.3 integrated over a uniformly loaded track, and its no-slip limit for a
skid-steered vehicle). Like the laws they are pure functions of scalars (no Exudyn, no time stepping, no
file reading); unlike the contact kernel they are plain Python (no numba).

Units: SI. Pressures in Pa, lengths in m, forces in N, sprocket speeds in rad/s. Soil parameters as in
``params/terrain/soils.yaml``: kc [N/m^(n+1)], kphi [N/m^(n+2)], n [-], c [Pa], tan(phi) [-], K [m].

Sources:

* Bekker, M. G. (1969), *Introduction to Terrain-Vehicle Systems*, University of Michigan Press: the
  pressure-sinkage relation p = (kc/b + kphi) z^n of a plate of (smaller) dimension b.
* Wong, J. Y., *Theory of Ground Vehicles* (Wiley): the tractive effort of a track with uniform pressure
  (ch. 2, eq. 2.56 in the edition cited by this project) and the Mohr-Coulomb limit A c + W tan(phi).
* Skid-steer kinematics without slip (Wong, ch. 7): each track's ground contact moves at r omega; the
  chassis speed is their mean and the yaw rate their difference over the track gauge.
"""

from __future__ import annotations

import math


def bekker_stiffness(kc: float, kphi: float, b: float) -> float:
    """Bekker's sinkage modulus of a plate of width b, k = kc / b + kphi [N/m^(n+2)] (Bekker 1969).

    Args:
        kc: cohesive modulus [N/m^(n+1)].
        kphi: frictional modulus [N/m^(n+2)].
        b: plate width [m] (the model uses the full track width, docs/model.md §8.2, §13.7), > 0.

    Raises:
        ValueError: b <= 0, naming the value.
    """
    if not b > 0.0:
        raise ValueError(f"plate width b = {b!r} m must be > 0")
    return kc / b + kphi


def bekker_sinkage(pressure: float, kc: float, kphi: float, n: float, b: float) -> float:
    """Bekker's static sinkage of a plate under a pressure, z0 = (p / (kc/b + kphi))^(1/n) [m] (Bekker 1969).

    The inverse of the model's static soil law P = k dZ^n (docs/model.md §8.2). A pressure <= 0 gives no
    sinkage (the soil carries no tension: P = max(0, ...) in the law).

    Args:
        pressure: mean ground pressure p [Pa].
        kc: cohesive modulus [N/m^(n+1)].
        kphi: frictional modulus [N/m^(n+2)].
        n: sinkage exponent [-], > 0.
        b: plate width [m] (the model uses the full track width, docs/model.md §13.7), > 0.

    Raises:
        ValueError: n <= 0 or a modulus k = kc/b + kphi <= 0 (no bearing capacity), naming the values.
    """
    if not n > 0.0:
        raise ValueError(f"sinkage exponent n = {n!r} must be > 0")
    k = bekker_stiffness(kc, kphi, b)
    if not k > 0.0:
        raise ValueError(
            f"Bekker modulus kc/b + kphi = {k!r} N/m^(n+2) must be > 0 (kc = {kc!r}, kphi = {kphi!r})"
        )
    return (max(pressure, 0.0) / k) ** (1.0 / n)


def static_soil_rubber_split(
    sigma: float, cos_theta: float, k: float, n: float, k_r: float
) -> tuple[float, float, float]:
    """Static split of a penetration between soil and rubber, two springs in series (docs/model.md §8.2).

    Solves k dZ^n = k_r dl and dZ + dl cos(theta) = sigma (at rest: no rate terms) by bisection on dZ in
    [0, sigma] to the last bit (plain Python, a reference for the contact kernel's Newton solve).

    Args:
        sigma: vertical penetration [m], > 0.
        cos_theta: cosine of the element tilt [-], > 0.
        k: Bekker modulus kc/b + kphi [N/m^(n+2)] (:func:`bekker_stiffness`).
        n: sinkage exponent [-].
        k_r: rubber stiffness [Pa/m].

    Returns:
        (dZ [m], dl [m], P [Pa]): soil sinkage, rubber compression, the common pressure.
    """
    lo, hi = 0.0, sigma
    for _ in range(2000):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if k * mid**n - k_r * (sigma - mid) / cos_theta < 0.0:
            lo = mid
        else:
            hi = mid
    dz = 0.5 * (lo + hi)
    return dz, (sigma - dz) / cos_theta, k * dz**n


def mohr_coulomb_thrust_limit(area: float, weight: float, c: float, tanphi: float) -> float:
    """Largest thrust the soil can carry under a track, F_max = A c + W tan(phi) [N] (Wong, ch. 2).

    Args:
        area: contact area A [m^2] (both tracks: 2 b L).
        weight: normal load W [N].
        c: cohesion [Pa].
        tanphi: tangent of the internal friction angle [-].
    """
    return area * c + weight * tanphi


def wong_tractive_effort(
    slip: float,
    weight: float,
    area: float,
    length: float,
    c: float,
    tanphi: float,
    K: float,
    mu: float | None = None,
) -> float:
    """Tractive effort of a track with uniform pressure (Wong, Theory of Ground Vehicles, eq. 2.56) [N].

    F = F_max [1 - K/(i L) (1 - exp(-i L/K))], the Janosi-Hanamoto shear stress (docs/model.md §8.3) with the
    shear displacement j = i x at the distance x behind the front of the contact, integrated over the
    contact length L. F_max = A c + W tan(phi) (:func:`mohr_coulomb_thrust_limit`), capped at mu W when mu
    is given (the model's shear law is min(mu P, c + P tan(phi)), integrated over a uniform pressure).

    Args:
        slip: i [-]; i <= 0 gives 0.
        weight: W [N].
        area: A = 2 b L [m^2].
        length: L [m].
        c: cohesion [Pa].
        tanphi: tan of the internal friction angle [-].
        K: shear deformation modulus [m].
        mu: friction cap [-] or None.
    """
    f_max = mohr_coulomb_thrust_limit(area, weight, c, tanphi)
    if mu is not None:
        f_max = min(f_max, mu * weight)
    if slip <= 0.0:
        return 0.0
    x = slip * length / K
    return f_max * (1.0 - (1.0 - math.exp(-x)) / x)


def kinematic_turn(
    omega_right: float, omega_left: float, r: float, gauge: float
) -> tuple[float, float, float]:
    """No-slip skid-steer kinematics: (V [m/s], yaw rate [rad/s], turning radius R = V / yaw rate [m]).

    V = r (omega_R + omega_L) / 2 and yaw rate = r (omega_R - omega_L) / B (z up: a faster right track
    turns left, positive); R = inf for straight driving, 0 when turning on the spot.

    Args:
        omega_right, omega_left: sprocket speeds [rad/s], positive forward.
        r: pitch radius [m] (ground speed of a track per sprocket speed).
        gauge: track gauge B, distance of the track planes [m].
    """
    v = r * (omega_right + omega_left) / 2.0
    w = r * (omega_right - omega_left) / gauge
    return v, w, (v / w if w != 0.0 else math.inf)
