"""Closed forms (bunker.forces.closed_form) against hand calculations, limits and independent integrations.

Every check here is computed another way than the function under test: by hand (numbers written out), by
numerical quadrature of the law the closed form integrates, or by a limit with a simpler closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bunker.forces import closed_form as cf

# Wong's sandy loam as in params/terrain/soils.yaml (docs/model.md §13.2): kc [N/m^1.9], kphi [N/m^2.9], n [-]
KC, KPHI, N = 52530.0, 1127970.0, 0.9
B = 0.15  # track width [m]


# ---------------------------------------------------------------------------------------------------------
# Bekker
# ---------------------------------------------------------------------------------------------------------


def test_bekker_stiffness_by_hand():
    # 52530 / 0.15 + 1127970 = 350200 + 1127970
    assert cf.bekker_stiffness(KC, KPHI, B) == pytest.approx(1478170.0, rel=1e-15)
    with pytest.raises(ValueError, match=r"plate width b = 0.0 m must be > 0"):
        cf.bekker_stiffness(KC, KPHI, 0.0)


def test_bekker_sinkage_by_hand_and_inverse():
    # n = 1: z = p / k; 0.15 m plate, kc = 3e4, kphi = 8e5: k = 2e5 + 8e5 = 1e6 N/m^3 -> 7720 Pa gives 7.72 mm
    assert cf.bekker_sinkage(7720.0, 3.0e4, 8.0e5, 1.0, 0.15) == pytest.approx(7.72e-3, rel=1e-14)
    # sandy loam at the vehicle's mean pressure: ln z = ln(7720 / 1478170) / 0.9
    z = cf.bekker_sinkage(7720.0, KC, KPHI, N, B)
    assert z == pytest.approx(math.exp(math.log(7720.0 / 1478170.0) / 0.9), rel=1e-13)
    assert 2.9e-3 < z < 3.0e-3  # about 2.9 mm
    # the inverse: the model's static soil law P = k dZ^n (docs/model.md §8.2) gives the pressure back
    assert (KC / B + KPHI) * z**N == pytest.approx(7720.0, rel=1e-12)


def test_bekker_sinkage_monotone_and_scaling():
    p = np.geomspace(10.0, 1e6, 40)
    z = [cf.bekker_sinkage(pi, KC, KPHI, N, B) for pi in p]
    assert np.all(np.diff(z) > 0)  # sinks deeper under more pressure
    # p ~ z^n: 2^n times the pressure doubles the sinkage
    assert cf.bekker_sinkage(2.0**N * 5e3, KC, KPHI, N, B) == pytest.approx(
        2.0 * cf.bekker_sinkage(5e3, KC, KPHI, N, B), rel=1e-12
    )
    # with cohesion a wider plate sinks deeper at the same pressure; without it the width does not matter
    widths = (0.05, 0.15, 0.5)
    assert np.all(np.diff([cf.bekker_sinkage(1e4, KC, KPHI, N, b) for b in widths]) > 0)
    assert len({cf.bekker_sinkage(1e4, 0.0, KPHI, N, b) for b in widths}) == 1


def test_bekker_sinkage_without_load_and_bad_parameters():
    assert cf.bekker_sinkage(0.0, KC, KPHI, N, B) == 0.0
    assert cf.bekker_sinkage(-50.0, KC, KPHI, N, B) == 0.0  # the soil carries no tension
    with pytest.raises(ValueError, match=r"sinkage exponent n = 0.0 must be > 0"):
        cf.bekker_sinkage(1e3, KC, KPHI, 0.0, B)
    with pytest.raises(ValueError, match=r"kc/b \+ kphi = 0.0 .* must be > 0 \(kc = 0.0, kphi = 0.0\)"):
        cf.bekker_sinkage(1e3, 0.0, 0.0, N, B)


# ---------------------------------------------------------------------------------------------------------
# soil and rubber in series
# ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("cos_theta", [1.0, 0.8])
def test_series_split_linear_soil_by_hand(cos_theta):
    # n = 1: k dZ = k_r dl and dZ + dl cos = sigma give dZ = sigma / (1 + k cos / k_r)
    k, k_r, sigma = 1.0e6, 4.0e6, 0.01
    dz, dl, P = cf.static_soil_rubber_split(sigma, cos_theta, k, 1.0, k_r)
    dz_hand = sigma / (1.0 + k * cos_theta / k_r)
    assert dz == pytest.approx(dz_hand, rel=1e-13)
    assert dl == pytest.approx(k * dz_hand / k_r, rel=1e-12)
    assert P == pytest.approx(k * dz_hand, rel=1e-13)


def test_series_split_balances_and_tends_to_the_limits():
    k = cf.bekker_stiffness(KC, KPHI, B)
    k_r = 1.0e7 / 0.006  # E_r / (h_e / 2), docs/model.md §8.2
    dz, dl, P = cf.static_soil_rubber_split(0.004, 0.9, k, N, k_r)
    assert k * dz**N == pytest.approx(k_r * dl, rel=1e-12)  # one pressure in both springs
    assert dz + 0.9 * dl == pytest.approx(0.004, rel=1e-14)
    assert 0.0 < dl < dz  # soft soil takes most of the penetration
    # a rigid rubber leaves all of it to the soil: P = Bekker's pressure at dZ = sigma
    dz_r, dl_r, P_r = cf.static_soil_rubber_split(0.004, 0.9, k, N, 1e30)
    assert dz_r == pytest.approx(0.004, rel=1e-12) and P_r == pytest.approx(k * 0.004**N, rel=1e-11)
    # and the sinkage under that pressure is Bekker's
    assert cf.bekker_sinkage(P, KC, KPHI, N, B) == pytest.approx(dz, rel=1e-12)


# ---------------------------------------------------------------------------------------------------------
# Wong
# ---------------------------------------------------------------------------------------------------------


def test_mohr_coulomb_limit_by_hand():
    # A = 2 x 0.15 x 0.7 = 0.21 m^2, c = 1000 Pa, W = 1800 N, tan phi = 0.5: 210 + 900
    assert cf.mohr_coulomb_thrust_limit(0.21, 1800.0, 1000.0, 0.5) == pytest.approx(1110.0, rel=1e-15)


def test_wong_tractive_effort_limits():
    W, L, K, tanphi, c = 1800.0, 0.7, 0.025, math.tan(math.radians(20)), 0.0
    A = 2 * 0.15 * L
    f_max = A * c + W * tanphi
    # large slip: the soil limit; small slip: linear, F ~ F_max i L / (2 K)
    assert cf.wong_tractive_effort(1e4, W, A, L, c, tanphi, K) == pytest.approx(f_max, rel=1e-5)
    i = 1e-4
    assert cf.wong_tractive_effort(i, W, A, L, c, tanphi, K) == pytest.approx(
        f_max * i * L / (2 * K), rel=1e-3
    )
    # monotone in slip, zero at zero (and negative) slip
    vals = [cf.wong_tractive_effort(s, W, A, L, c, tanphi, K) for s in (0.0, 0.02, 0.1, 0.3, 1.0)]
    assert vals[0] == 0.0 and np.all(np.diff(vals) > 0)
    assert cf.wong_tractive_effort(-0.1, W, A, L, c, tanphi, K) == 0.0
    # the friction cap of the model's shear law (rigid floor: huge cohesion)
    assert cf.wong_tractive_effort(1e4, W, A, L, 2.2539e6, 0.98, 2e-4, mu=0.7) == pytest.approx(
        0.7 * W, rel=1e-6
    )
    # i L / K = 2: 1 - (1 - e^-2)/2
    assert cf.wong_tractive_effort(2 * K / L, W, A, L, c, tanphi, K) == pytest.approx(
        f_max * (1 - (1 - math.exp(-2)) / 2), rel=1e-12
    )


@pytest.mark.parametrize("slip", [0.02, 0.1, 0.5])
def test_wong_is_the_janosi_law_integrated_over_the_track(slip):
    """Quadrature of tau = (c + p tan phi)(1 - exp(-j/K)), j = i x, over the footprint = the closed form."""
    W, L, b, K, c, tanphi = 1800.0, 0.7, 0.15, 0.025, 800.0, 0.45
    A = 2 * b * L
    p = W / A  # uniform pressure
    x = np.linspace(0.0, L, 20001)
    tau = (c + p * tanphi) * (1.0 - np.exp(-slip * x / K))
    F = 2 * b * float(np.sum((tau[1:] + tau[:-1]) * np.diff(x)) / 2.0)  # trapezoid rule, both tracks
    assert cf.wong_tractive_effort(slip, W, A, L, c, tanphi, K) == pytest.approx(F, rel=1e-7)


# ---------------------------------------------------------------------------------------------------------
# skid-steer kinematics
# ---------------------------------------------------------------------------------------------------------


def test_kinematic_turn_by_hand():
    # fig15 steady sprocket speeds (docs/model.md §10.1):
    # V = 0.086 (9.8776 + 1.6988)/2, w = 0.086 x 8.1788 / 0.574
    V, w, R = cf.kinematic_turn(9.8776, 1.6988, 0.086, 0.574)
    assert V == pytest.approx(0.4977852, rel=1e-12) and w == pytest.approx(1.22539512, rel=1e-8)
    assert R == pytest.approx(V / w)
    V5, w5, R5 = cf.kinematic_turn(5.0, 5.0, 0.086, 0.574)
    assert V5 == pytest.approx(0.43, rel=1e-15) and w5 == 0.0 and R5 == math.inf  # straight: R = inf
    # on the spot: no speed, R = 0; a faster left track turns right (negative yaw rate, z up)
    V0, w0, R0 = cf.kinematic_turn(3.0, -3.0, 0.086, 0.574)
    assert V0 == 0.0 and w0 == pytest.approx(2 * 3.0 * 0.086 / 0.574) and R0 == 0.0
    assert cf.kinematic_turn(1.0, 2.0, 0.086, 0.574)[1] < 0.0
