"""Roller-track contact law (docs/model.md §7) against closed forms and signs."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.forces import roller as rl
from bunker.spec import load_vehicle

V = load_vehicle()
FR = rl.friction_params(V.friction)
IDLER = rl.contact_params(V.roller_contact_types["idler"])
SPROCKET = rl.contact_params(V.roller_contact_types["sprocket"])
HALF = V.track.element_length / 2
KAPPA = V.roller_window_kappa


def law(d, dd=(0, 0, 0), Omega=0.0, R=0.0695, rc=IDLER, ab=(0, 0, 0, 0)):
    F = np.zeros(3)
    tau = np.zeros(3)
    s = rl.roller_contact(
        np.array(d, float), np.array(dd, float), Omega, R, *ab, HALF, KAPPA, rc, FR, F, tau, np.zeros(3)
    )
    return s, F, tau


def test_zero_out_of_contact():
    s, F, tau = law([0.0, 0.0695 + 0.01, 0.0])  # roller centre 1 cm farther than R
    assert F[1] == 0.0 and abs(F[0]) == 0.0
    s, F, _ = law([0.08, 0.0695 - 1e-3, 0.0])  # far outside the element along the track
    assert s < 1e-60 and np.all(np.abs(F) < 1e-50)


def test_normal_force_closed_form_and_sign():
    pen = 2e-4
    s, F, _ = law([0.0, 0.0695 - pen, 0.0])
    # s = H(kappa pen) H(kappa l/2) with H(u) = (1 + tanh u)/2
    s_exp = 0.25 * (1 + np.tanh(KAPPA * pen)) * (1 + np.tanh(KAPPA * HALF))
    assert s == pytest.approx(s_exp, rel=1e-12)
    assert F[1] == pytest.approx(s_exp * V.roller_contact_types["idler"].Kn * pen, rel=1e-12)
    assert F[1] > 0  # pushes roller and element apart
    # approaching (dd_y < 0) adds damping, separating fast never pulls
    _, F2, _ = law([0.0, 0.0695 - pen, 0.0], dd=(0, -0.1, 0))
    assert F2[1] > F[1]
    _, F3, _ = law([0.0, 0.0695 - pen, 0.0], dd=(0, 10.0, 0))
    assert F3[1] == 0.0


def test_window_is_continuous_along_the_track():
    xs = np.linspace(HALF - 3e-3, HALF + 3e-3, 601)
    fn = np.array([law([x, 0.0695 - 2e-4, 0.0])[1][1] for x in xs])
    assert np.max(np.abs(np.diff(fn))) < 0.02 * fn[0]
    assert fn[0] > fn[-1] > 0


def test_stribeck_curve():
    v = np.linspace(-0.5, 0.5, 20001)
    mu = np.array([rl.stribeck_mu(x, FR) for x in v])
    assert rl.stribeck_mu(0.0, FR) == 0.0
    np.testing.assert_allclose(mu, -mu[::-1], atol=1e-15)  # odd
    i = np.argmax(mu)
    assert mu[i] == pytest.approx(0.3748, abs=2e-4)  # docs/model.md §7.2: peak 0.3748 at ~0.0115 m/s
    assert v[i] == pytest.approx(0.0115, abs=1e-3)
    assert rl.stribeck_mu(5.0, FR) == pytest.approx(0.3, abs=1e-6)


def test_friction_opposes_slip_and_sprocket_is_viscous():
    pen = 2e-4
    # roller surface faster than the element (v_r = dd_x + Omega R > 0): friction on the element is +x
    s, F, _ = law([0.0, 0.0695 - pen, 0.0], dd=(0.0, 0, 0), Omega=0.5 / 0.0695)
    assert F[0] == pytest.approx(-rl.stribeck_mu(0.5, FR) * F[1], rel=1e-12)
    assert F[0] < 0  # cut force on the roller opposes its surface slip; element gets -F (forward)
    s, F, _ = law([0.0, 0.08 - pen, 0.0], dd=(0.01, 0, 0), Omega=0.0, R=0.08, rc=SPROCKET)
    assert F[0] == pytest.approx(-s * 7e5 * 0.01, rel=1e-12)


def test_lateral_and_alignment():
    pen = 2e-4
    s, F, tau = law([0.0, 0.0695 - pen, 0.001], ab=(0.01, -0.02, 0.0, 0.0))
    assert F[2] == pytest.approx(-s * V.roller_contact_types["idler"].Kl * 0.001, rel=1e-12)
    # small angles: tau ~ s (Krx alpha, Kry beta, .)
    k = V.roller_contact_types["idler"].Krx
    assert tau[0] == pytest.approx(s * k * 0.01, rel=1e-3)
    assert tau[1] == pytest.approx(s * k * -0.02, rel=1e-3)
