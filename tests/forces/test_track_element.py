"""The per-element contact both models use: contact points, the out-of-contact branch, the width."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bunker.conventions import M_AUTHORS
from bunker.forces import surface as sf
from bunker.forces import terrain_contact as tc
from bunker.forces import track_element as te
from bunker.spec import load_setup

H = 1e-3  # step [s]


def _track(width=None):
    over = [] if width is None else [f"vehicle.track.width_m={width}"]
    setup = load_setup("fig20", overrides=over)  # sandy loam
    return setup.vehicle, te.track_contact(setup.vehicle, setup.terrain), te.law_consts(setup.vehicle)


def _element_with_grouser(track) -> int:
    g = track.grousers
    return int(np.flatnonzero(g.present & g.face_plus & g.face_minus)[0])


def _motion(track, s_height, v=(0.3, 0.0, 0.0)):
    """A lower-run element (node axes = world axes, y_S up) whose S origin is s_height above z = 0."""
    pos = np.zeros(7)
    pos[2] = s_height - track.element.ground_origin[2]
    pos[3] = 1.0
    vel = np.zeros(7)
    vel[:3] = v
    return te.ElementMotion(pos, vel, np.eye(3), M_AUTHORS.copy(), np.zeros(3))


def _call(track, consts, motion, e, committed, h=H):
    trial = te.point_states(1)
    work = te.element_work()
    delayed = tc.DelayedState(np.zeros((1, 4)), np.zeros((1, 4)))
    load = te.element_contact(motion, track, e, consts, h, committed, delayed, 0, trial, work)
    return load, trial, work


def test_out_of_contact_keeps_the_point_velocities_far_or_near():
    _, track, consts = _track()
    e = _element_with_grouser(track)
    far_h = track.element.far_height
    committed = te.point_states(1)
    committed.shear_x[:] = 2e-3
    near = _call(track, consts, _motion(track, 0.05), e, committed)
    far = _call(track, consts, _motion(track, far_h + 0.5), e, committed)
    for load, trial, _ in (near, far):
        assert not load.in_contact and load.force == (0.0, 0.0, 0.0)
        np.testing.assert_allclose(trial.vel_x, 0.3, rtol=1e-14)  # the points move with the element
        np.testing.assert_array_equal(trial.shear_x, 2e-3 * np.exp(-consts[tc.C_KAPPA_J] * H))
        assert np.all(trial.pressure == 0) and np.all(trial.sinkage == 0)
    # the quick rejection above far_height changes nothing: same states as asking the terrain
    for a, b in zip(near[1], far[1], strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_quick_rejection_gives_the_rigid_elements_point_velocities():
    """A tilted, spinning element above far_height: the far branch's velocities (from the S origin's
    velocity and the angular velocity, :func:`far_states`) are those the points get when the terrain is
    asked (far_height out of reach)."""
    _, track, consts = _track()
    e = _element_with_grouser(track)
    rng = np.random.default_rng(7)
    never_far = track._replace(element=track.element._replace(far_height=1e9))
    for _ in range(5):
        a, b = rng.uniform(-0.6, 0.6, 2)
        rot = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]]) @ np.array(
            [[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]]
        )
        pos = np.zeros(7)
        pos[:3] = [rng.uniform(-2, 2), rng.uniform(-2, 2), track.element.far_height + 0.3]
        vel = np.zeros(7)
        vel[:3] = rng.normal(size=3)
        motion = te.ElementMotion(pos, vel, rot, rot @ M_AUTHORS, rng.normal(size=3) * 3.0)
        committed = te.point_states(1)
        committed.shear_z[:] = rng.uniform(-1e-3, 1e-3, (1, 4))
        far = _call(track, consts, motion, e, committed)
        asked = _call(never_far, consts, motion, e, committed)
        assert not far[0].in_contact and far[0] == asked[0]
        assert np.all(far[1].vel_x != 0) and np.all(far[1].vel_z != 0)
        for x, y in zip(far[1], asked[1], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-14)


def test_first_step_in_contact_integrates_the_real_velocity():
    """Why the out-of-contact branch keeps the velocities (the reduced model used to zero them far away).

    A point moving at a constant v that enters the soil: the trapezoidal shear update of the first step
    in contact is j = j_n + h (v_n + v)/2. With the committed v_n the point's real velocity, the shear
    displacement is h v, the exact distance slid at v; a zeroed v_n gives h v/2, half of it.
    """
    _, track, consts = _track()
    assert consts[tc.C_SHEAR_SCHEME] == tc.SHEAR_TRAPEZOIDAL
    e = _element_with_grouser(track)
    v = 0.3
    _, before, _ = _call(track, consts, _motion(track, track.element.far_height + 0.5), e, te.point_states(1))
    load, trial, _ = _call(track, consts, _motion(track, -0.004), e, before)
    assert load.in_contact and np.all(trial.pressure > 0)
    np.testing.assert_allclose(trial.shear_x, H * v, rtol=1e-12)
    zeroed = before._replace(vel_x=np.zeros((1, 4)), vel_z=np.zeros((1, 4)))
    _, wrong, _ = _call(track, consts, _motion(track, -0.004), e, zeroed)
    np.testing.assert_allclose(wrong.shear_x, 0.5 * H * v, rtol=1e-12)


@pytest.mark.parametrize("width", [0.15, 0.2])
def test_contact_points_sit_at_the_patch_centres_of_the_width(width):
    vehicle, track, consts = _track(width)
    n_z = vehicle.terrain_contact.n_lateral
    expected = width * (np.arange(n_z) + 0.5) / n_z  # w_e (m + 1/2)/n_z, the law's moment arms
    np.testing.assert_allclose(track.element.patch_z, expected, rtol=1e-15)
    assert consts[tc.C_WE] == width
    if width == 0.15:
        np.testing.assert_allclose(track.element.patch_z, [0.0375, 0.1125], rtol=1e-15)
    # on a laterally sloped plane z = g y the penetration of each point follows its lateral position:
    # z_S is world -y for a lower-run element (S = M_AUTHORS), so sigma = g (y_S - z_m) - z_point
    g = 0.1
    soils = np.stack([tc.soil_params(mu=0.9, kc=5e4, kphi=1e6, kv=5e5, n=0.9, c=0.0, tanphi=0.36, K=0.025,
                                     gamma_s=1.1e4)] * 2)  # fmt: skip
    tf = sf.pack("plane", (-5.0, 5.0, -5.0, 5.0), 2, 2, np.zeros((1, 1), int), (0.0, 0.0, 0.0, 0.0, g), True)
    track = track._replace(surface=te.Surface(tf, soils))
    e = _element_with_grouser(track)
    load, _, work = _call(track, consts, _motion(track, -0.01), e, te.point_states(1))
    assert load.in_contact
    origin = np.asarray(load.origin)
    for k in range(4):
        x, y, z = te.point_offset(track.element, track.grousers, e, k)
        assert z == track.element.patch_z[k % 2]
        point = origin + M_AUTHORS @ np.array([x, y, z])
        assert point[1] == pytest.approx(origin[1] - expected[k % 2], abs=1e-15)
        assert work.sigma[k] == pytest.approx(g * point[1] - point[2], abs=1e-15)
    assert work.sigma[0] - work.sigma[1] == pytest.approx(g * (expected[1] - expected[0]), rel=1e-9)


def test_a_far_height_inside_the_points_reach_is_refused():
    setup = load_setup("fig20", overrides=["vehicle.terrain_contact.far_height_m=0.1"])
    with pytest.raises(
        ValueError, match=r"as_published\.yaml.*terrain_contact\.far_height_m = 0\.1 must exceed"
    ):
        te.element_geometry(setup.vehicle)


def test_one_source_for_the_called_and_the_inlined_contact():
    """The inlined contact the loops use is the same Python function as :func:`element_contact`, and the
    called one runs without numba's reference counting (no allocation inside; the full model's
    Jacobian calls it 8 times per element in contact)."""
    assert te.element_contact_inline.py_func is te.element_contact.py_func
    assert te.element_contact.targetoptions.get("_nrt") is False
