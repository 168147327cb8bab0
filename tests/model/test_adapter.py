"""The contact adapter: generalized forces by virtual work, the kernel Jacobian against central
differences, and the kernel's contact geometry against the spec (width, reach margin, chords)."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.forces import roller as rl
from bunker.model import adapter as ad
from bunker.spec import load_setup

T = 1e-3  # time of the evaluations: h = 1 ms after the committed state at t = 0


def _unit(v):
    return v / np.linalg.norm(v)


def test_generalized_forces_do_the_virtual_work_of_the_load():
    """Q . dq = F . dr_point + T . dtheta for any virtual displacement dq = (dx, dp), p . dp = 0."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        p = _unit(rng.normal(size=4))
        x = rng.normal(size=3)
        s_local = rng.normal(size=3) * 0.1
        F, Tq = rng.normal(size=3) * 100.0, rng.normal(size=3) * 10.0
        A, G = np.empty((3, 3)), np.empty((3, 4))
        ad.ep_rotation(p, A)
        ad.ep_G(p, G)
        Q = np.zeros(7)
        ad._add_load(G, x, x + A @ s_local, F, Tq, Q, 0)
        dx = rng.normal(size=3)
        dp = rng.normal(size=4)
        dp -= (dp @ p) * p  # tangent to the unit sphere
        eps = 1e-6

        def point(sign, p=p, x=x, dx=dx, dp=dp, eps=eps, s_local=s_local):
            Ai = np.empty((3, 3))
            ad.ep_rotation(_unit(p + sign * eps * dp), Ai)
            return x + sign * eps * dx + Ai @ s_local

        dr = (point(1.0) - point(-1.0)) / (2 * eps)
        dtheta = G @ dp  # world rotation of the virtual displacement (omega = G p_dot)
        work = F @ dr + Tq @ dtheta
        assert Q @ np.concatenate([dx, dp]) == pytest.approx(work, rel=1e-7, abs=1e-9)


def _kernel_on_soil():
    """One-track kernel on sandy loam: every node far above the ground except element 3, which stands
    in the soil, tilted and moving (no roller pairs)."""
    setup = load_setup("fig20")
    v = setup.vehicle
    n_nodes = v.track.n + len(v.rollers)
    k = ad.ContactKernel(v, setup.terrain, np.zeros(n_nodes * ad.NC), n_sides=1)
    q = np.zeros(n_nodes * ad.NC)
    qt = np.zeros_like(q)
    for n in range(n_nodes):  # 5 m apart and 5 m up: no roller touches an element, no element the soil
        q[n * ad.NC] = 5.0 * (n + 1)
        q[n * ad.NC + 2] = 5.0
        q[n * ad.NC + 3] = 1.0
    e = 3
    o = e * ad.NC
    p = _unit(np.array([1.0, 0.02, -0.03, 0.01]))
    so = k.model.track.element.ground_origin
    A = np.empty((3, 3))
    ad.ep_rotation(p, A)
    q[o : o + 3] = np.array([0.2, -0.1, -0.006]) - A @ so  # S origin 6 mm in the soil
    q[o + 3 : o + 7] = p
    qt[o : o + 3] = [0.25, 0.04, -0.01]
    qt[o + 3 : o + 7] = [0.0, 0.05, -0.02, 0.03]
    k.state.committed.shear_x[e] = 1e-3
    k.state.committed.vel_x[e] = 0.2
    return k, q, qt, o


def _residual(k, t, q, qt):
    out = np.zeros(k.ncoord)
    ad.kernel_force(t, q, qt, k.model, k.state, out)
    return out


@pytest.mark.parametrize("part", ["position", "velocity"])
def test_kernel_jacobian_matches_central_differences_of_the_residual(part):
    k, q, qt, o = _kernel_on_soil()
    f0 = _residual(k, T, q, qt)
    assert k.state.element_active[0].sum() == 1 and not k.state.pair_active.any()
    assert np.abs(f0[o : o + 7]).max() > 10.0  # the element carries load
    # the derivative the kernel hands to Exudyn; the terrain chord set to a tangent step for this check
    steps = k.steps._replace(terrain_velocity=1e-7)
    fq, fqt = (1.0, 0.0) if part == "position" else (0.0, 1.0)
    n = ad.kernel_jacobian(T, q, qt, fq, fqt, k.model, k.state, steps, k._triplets)
    J = np.zeros((k.ncoord, k.ncoord))
    np.add.at(J, (k._triplets.rows[:n], k._triplets.cols[:n]), k._triplets.vals[:n])
    cd = np.zeros((7, 7))
    for j in range(7):
        d = 1e-7
        a, b = q.copy(), q.copy()
        av, bv = qt.copy(), qt.copy()
        if part == "position":
            a[o + j] += d
            b[o + j] -= d
        else:
            av[o + j] += d
            bv[o + j] -= d
        cd[:, j] = -(_residual(k, T, a, av) - _residual(k, T, b, bv))[o : o + 7] / (2 * d)
    block = J[o : o + 7, o : o + 7]
    assert np.count_nonzero(J) == np.count_nonzero(block)  # only the active element's block
    np.testing.assert_allclose(block, cd, rtol=1e-3, atol=1e-4 * np.abs(cd).max())


def test_production_chord_is_the_spec_value_and_the_reach_margin_the_window_reach():
    setup = load_setup("fig20", overrides=["vehicle.terrain_contact.jacobian_velocity_chord_m_s=2e-3"])
    k = ad.ContactKernel(setup.vehicle, setup.terrain, np.zeros(2 * 88 * ad.NC))
    assert k.steps.terrain_velocity == 2e-3
    base = load_setup("fig20").vehicle
    assert base.terrain_contact.jacobian_velocity_chord == 5e-3 and base.terrain_contact.far_height == 0.25
    kappa = setup.vehicle.roller_window_kappa
    assert k.model.pair.reach_margin == rl.WINDOW_REACH / kappa == 0.02  # the former literal
    # beyond the margin the window is below 1e-17
    R = setup.vehicle.rollers[0].radius
    half = k.model.pair.half_length
    assert rl.window(R + k.model.pair.reach_margin, 0.0, R, half, kappa) < 1e-17
    assert rl.window(R, half + k.model.pair.reach_margin, R, half, kappa) < 1e-17


def test_kernel_patch_centres_follow_the_track_width():
    setup = load_setup("fig20", overrides=["vehicle.track.width_m=0.2"])
    k = ad.ContactKernel(setup.vehicle, setup.terrain, np.zeros(2 * 88 * ad.NC))
    np.testing.assert_allclose(k.model.track.element.patch_z, [0.05, 0.15], rtol=1e-15)
