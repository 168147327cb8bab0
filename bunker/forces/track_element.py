"""One track element against the terrain: its contact points, the out-of-contact branch and the law call.

The one home of the per-element track-terrain contact used by both models: the full model
(:mod:`bunker.model.adapter`, elements are Exudyn nodes) and the reduced model
(:mod:`bunker.reduced.model`, elements ride on a rigid belt path). The caller supplies the element's
pose and motion; :func:`element_contact` finds the contact points, asks the terrain for the elevation
and the soil under each of them, evaluates the law :func:`bunker.forces.terrain_contact.element_terrain_load`
when a point is below the surface, and returns the load.

Frames (docs/model.md §6.1): world W (z up). The element's node frame E (position ``node_pos``, rotation
``node_rot``: W from E) and the authors' S frame of the element (axes ``s_axes`` = ``node_rot`` times
:data:`bunker.conventions.M_AUTHORS`, columns x_S along the track, y_S the inner normal, z_S lateral;
origin at ``ground_origin`` in E: the x = 0 end, outer surface, -z edge).

Contact points (index ``k``, the law's order ``PT_*``), in S coordinates::

    0: O1,1  (base_x, 0,    z_1)     2: O2,1  (tip_x, -h_g, z_1)
    1: O1,2  (base_x, 0,    z_2)     3: O2,2  (tip_x, -h_g, z_2)

with the patch centres ``z_m`` = :func:`bunker.forces.terrain_contact.patch_centre` of the track width and
n_z (0.0375, 0.1125 m for the 0.15 m track), ``base_x``, ``tip_x`` the element's grouser data
(:data:`Grousers`) and ``h_g`` the grouser height. Elements without a grouser have no active O2 points.

Signs: the returned :data:`ElementLoad` is the load ON the element (world components): the force at
the S origin and the torque about it (the law's code cut vector QM with the sign flipped).

Out of contact (no active point below the surface) the load is zero, sinkage, deflection and pressure
are zero, the shear displacements decay exactly, j = j_n exp(-kappa_j h) (docs/model.md §8.3), and the
points' velocities ARE recorded: the committed velocity is the v_n of the trapezoidal shear update of
the first step in contact, and a point's velocity does not depend on whether it touches the ground.
When the S origin is more than ``far_height`` above the ground below it (:func:`far_above`), no point
can touch and the terrain is not asked under the points (quick rejection, :func:`far_states`: the same
results as asking, the velocities to rounding). The reduced model asks :func:`far_above` before it
builds an element's frame and calls :func:`far_states` itself. On flat ground
(z = 0) the elevation needs no lookup and the soils are looked up only for an element in contact.

Non-smooth places: the contact switch of each point (sigma = 0), the quick rejection (exact, no effect on
the results) and those of the law (see :mod:`bunker.forces.terrain_contact`).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from bunker.forces import surface as sf
from bunker.forces import terrain_contact as tc

ElementGeometry = namedtuple("ElementGeometry", "ground_origin grouser_height patch_z far_height")
"""Geometry shared by the elements of a track.

Attributes:
    ground_origin: (3,) S origin in the element's node frame E [m].
    grouser_height: h_g [m].
    patch_z: (n_z,) lateral positions z_S of the patch centres [m] (:func:`patch_centres`).
    far_height: quick-rejection height of the S origin above the ground [m]
        (``vehicle.terrain_contact.far_height_m``).
"""

ElementMotion = namedtuple("ElementMotion", "pos vel rot axes omega")
"""Pose and motion of one element (world components): node position (>= 3,) [m] and velocity (>= 3,)
[m/s], node rotation (3, 3) (world from E), S axes (3, 3) (world from S: ``rot`` times
:data:`bunker.conventions.M_AUTHORS`), angular velocity (3,) [rad/s]."""

Grousers = namedtuple("Grousers", "present base_x tip_x length face_plus face_minus")
"""The grouser piece of each element of a track ((n,) arrays; fields as
:data:`bunker.forces.terrain_contact.GrouserPiece`)."""

Surface = namedtuple("Surface", "elevation soils")
"""The terrain for the kernels: the packed surface ``tf`` and the soil table
(:func:`bunker.forces.surface.terrain_arrays`)."""

TrackContact = namedtuple("TrackContact", "element grousers surface")
"""What the contact of a track's elements needs besides the law's constants: the
:data:`ElementGeometry`, the :data:`Grousers` and the :data:`Surface`."""

PointStates = namedtuple("PointStates", "shear_x shear_z vel_x vel_z sinkage deflection pressure")
"""Contact states of the four points of every element, (n_elements, 4) arrays: shear displacements
along x_S, z_S [m], point velocities along x_S, z_S [m/s], soil sinkage [m], rubber deflection [m],
pressure [Pa]. One bundle holds the committed states, another the trial states of the last residual."""

ElementWork = namedtuple("ElementWork", "origin points sigma vel_x vel_z soil cut")
"""Scratch of :func:`element_contact` (allocated once per kernel call, :func:`element_work`): S origin
(3,) and contact points (4, 3) (world) [m], penetration [m], velocities along x_S and z_S [m/s] of the
points (4,), their soil rows (4, N_SOIL) (filled when a point is in contact), the law's cut vector
(6,)."""

ElementLoad = namedtuple("ElementLoad", "in_contact force torque origin")
"""Result of :func:`element_contact`: whether a point is in contact, the force [N] and the torque about
the S origin [N m] on the element and the S origin itself [m], world components (3-tuples)."""


def patch_centres(width: float, n_z: int) -> np.ndarray:
    """Lateral positions z_S of the patch centres, w_e (m + 1/2)/n_z, m = 0 ... n_z - 1 [m].

    The same expression as the law's (:func:`bunker.forces.terrain_contact.patch_centre`), so the points
    and the law's moment arms agree for any track width.
    """
    return np.array([tc.patch_centre(float(width), float(n_z), m) for m in range(int(n_z))])


def element_geometry(vehicle) -> ElementGeometry:
    """The :data:`ElementGeometry` of a :class:`bunker.spec.VehicleSpec`'s track."""
    tr = vehicle.track
    t = vehicle.terrain_contact
    z = patch_centres(tr.width, t.n_lateral)
    # the quick rejection is exact only if every contact point lies within far_height of the S origin
    reach = math.sqrt(tr.element_length**2 + tr.grouser_height**2 + float(np.max(z)) ** 2)
    if not t.far_height > reach:
        raise ValueError(
            f"{vehicle.source}: terrain_contact.far_height_m = {t.far_height} must exceed the contact "
            f"points' distance from the S origin, {reach:.4f} m (element, grouser, patches)"
        )
    return ElementGeometry(
        ground_origin=np.ascontiguousarray(tr.ground_frame_S, dtype=float),
        grouser_height=float(tr.grouser_height),
        patch_z=z,
        far_height=float(t.far_height),
    )


def grousers(track) -> Grousers:
    """The :data:`Grousers` of a :class:`bunker.spec.TrackSpec` (one entry per element)."""
    b = lambda a: np.ascontiguousarray(a, dtype=np.bool_)  # noqa: E731
    f = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
    return Grousers(
        present=b(track.grouser_has),
        base_x=f(track.grouser_cm1),
        tip_x=f(track.grouser_cm2),
        length=f(track.grouser_lg),
        face_plus=b(track.grouser_fr),
        face_minus=b(track.grouser_fl),
    )


def law_consts(vehicle) -> np.ndarray:
    """The law's consts vector (:func:`bunker.forces.terrain_contact.terrain_consts`) of a vehicle."""
    tr = vehicle.track
    t = vehicle.terrain_contact
    return tc.terrain_consts(
        l_e=tr.element_length,
        w_e=tr.width,
        h_e=tr.thickness,
        h_g=tr.grouser_height,
        E_r=t.E_rubber,
        k_vr=t.rubber_damping,
        n_z=t.n_lateral,
        delay=t.rate_delay,
        kappa_j=t.shear_reset_rate,
        v_floor=t.direction_speed_floor,
        v_ramp=t.bulldozing_speed_ramp,
        w_step=t.step_sharpness,
        rigid_threshold=t.rigid_threshold,
        shear_scheme=t.shear_scheme,
    )


def surface(terrain) -> Surface:
    """The :data:`Surface` of a :class:`bunker.spec.TerrainSpec`."""
    return Surface(*sf.terrain_arrays(terrain))


def track_contact(vehicle, terrain) -> TrackContact:
    """The :data:`TrackContact` of a vehicle's track on a terrain."""
    return TrackContact(element_geometry(vehicle), grousers(vehicle.track), surface(terrain))


def point_states(n_elements: int) -> PointStates:
    """Zeroed :data:`PointStates` for ``n_elements`` elements."""
    return PointStates(*(np.zeros((n_elements, tc.N_POINTS)) for _ in PointStates._fields))


@njit(cache=True)
def element_work():
    """Fresh :data:`ElementWork` scratch."""
    n = tc.N_POINTS
    return ElementWork(
        np.zeros(3), np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, tc.N_SOIL)),
        np.zeros(6),
    )  # fmt: skip


@njit(cache=True, inline="always")
def point_offset(geometry, grousers, e, k):
    """S coordinates (x, y, z) [m] of contact point k (``PT_*`` order) of element e."""
    if k < 2:
        x = grousers.base_x[e]
        y = 0.0
    else:
        x = grousers.tip_x[e]
        y = -geometry.grouser_height
    return x, y, geometry.patch_z[k % 2]


@njit(cache=True, inline="always")
def far_above(x, y, z, geometry, surface):
    """Whether the S origin at (x, y, z) (world) [m] is more than ``far_height`` above the ground below it.

    Then no contact point can touch (:func:`element_geometry` checks the points' reach) and the element's
    trial states are those of :func:`far_states`. The quick rejection of :func:`element_contact`; the
    reduced model asks it before it builds an element's frame (its far elements are the upper run, half
    the track), the full model's elements come with their frames and go straight to
    :func:`element_contact`.
    """
    tf = surface.elevation
    zg = 0.0
    if tf[sf.H_KIND] != sf.KIND_FLAT:
        zg, _ = sf.query(x, y, tf, surface.soils)
    return z - zg > geometry.far_height


@njit(cache=True, inline="always")
def far_states(geometry, grousers, e, decay, v_origin, omega, committed, k, trial):
    """Trial states (row k) of element e far above the ground (:func:`far_above`): out of contact.

    The shear displacements decay exactly (``decay`` = exp(-kappa_j h)), sinkage, deflection and
    pressure are zero, and the points' velocities along x_S, z_S are those of the rigid element,
    v_p = v_origin + omega x o_p (o_p the point's S coordinates, :func:`point_offset`).

    Args:
        geometry, grousers, e: the track's :data:`ElementGeometry`, :data:`Grousers`, the element.
        decay: exp(-kappa_j h) [-].
        v_origin: velocity of the S origin [m/s], omega: angular velocity [rad/s], both S components
            (3-tuples).
        committed, k, trial: as :func:`element_contact`.
    """
    for p in range(tc.N_POINTS):
        o0, o1, o2 = point_offset(geometry, grousers, e, p)
        trial.shear_x[k, p] = committed.shear_x[k, p] * decay
        trial.shear_z[k, p] = committed.shear_z[k, p] * decay
        trial.vel_x[k, p] = v_origin[0] + (omega[1] * o2 - omega[2] * o1)
        trial.vel_z[k, p] = v_origin[2] + (omega[0] * o1 - omega[1] * o0)
        trial.sinkage[k, p] = 0.0
        trial.deflection[k, p] = 0.0
        trial.pressure[k, p] = 0.0


@njit(cache=True, _nrt=False)
def element_contact(motion, track, e, consts, h, committed, delayed, k, trial, work):
    """Terrain load on one element and its trial contact states (module docstring: frames, points, signs).

    Args:
        motion: the element's :data:`ElementMotion`.
        track: :data:`TrackContact` (geometry, grousers, surface); e: the element's index in the track.
        consts: the law's consts vector (:func:`bunker.forces.terrain_contact.terrain_consts`; the delay
            already adapted to the step).
        h: time since the committed state [s].
        committed: :data:`PointStates` at the committed time; delayed:
            :data:`bunker.forces.terrain_contact.DelayedState` of (n_elements, 4) arrays at t - delay.
        k: the element's row in committed, delayed and trial.
        trial: :data:`PointStates`, row k overwritten (shear, velocities, sinkage, deflection, pressure).
        work: :data:`ElementWork` scratch.

    Returns:
        :data:`ElementLoad` (zero force and torque out of contact).
    """
    node_pos = motion.pos
    node_vel = motion.vel
    node_rot = motion.rot
    s_axes = motion.axes
    omega = motion.omega
    geometry = track.element
    grousers = track.grousers
    surface = track.surface
    so = geometry.ground_origin
    rs = work.origin
    for i in range(3):
        rs[i] = node_pos[i] + node_rot[i, 0] * so[0] + node_rot[i, 1] * so[1] + node_rot[i, 2] * so[2]
    tf = surface.elevation
    soils = surface.soils
    if far_above(rs[0], rs[1], rs[2], geometry, surface):
        # quick rejection: no point can touch; the points' velocities are still recorded
        v0 = node_vel[0] + (omega[1] * (rs[2] - node_pos[2]) - omega[2] * (rs[1] - node_pos[1]))
        v1 = node_vel[1] + (omega[2] * (rs[0] - node_pos[0]) - omega[0] * (rs[2] - node_pos[2]))
        v2 = node_vel[2] + (omega[0] * (rs[1] - node_pos[1]) - omega[1] * (rs[0] - node_pos[0]))
        vs = (
            v0 * s_axes[0, 0] + v1 * s_axes[1, 0] + v2 * s_axes[2, 0],
            v0 * s_axes[0, 1] + v1 * s_axes[1, 1] + v2 * s_axes[2, 1],
            v0 * s_axes[0, 2] + v1 * s_axes[1, 2] + v2 * s_axes[2, 2],
        )
        ws = (
            omega[0] * s_axes[0, 0] + omega[1] * s_axes[1, 0] + omega[2] * s_axes[2, 0],
            omega[0] * s_axes[0, 1] + omega[1] * s_axes[1, 1] + omega[2] * s_axes[2, 1],
            omega[0] * s_axes[0, 2] + omega[1] * s_axes[1, 2] + omega[2] * s_axes[2, 2],
        )
        far_states(geometry, grousers, e, math.exp(-consts[tc.C_KAPPA_J] * h), vs, ws, committed, k, trial)
        return ElementLoad(False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (rs[0], rs[1], rs[2]))
    # flat ground (z = 0 everywhere): the elevation needs no lookup, the soil rows only under contact
    flat = tf[sf.H_KIND] == sf.KIND_FLAT
    has = grousers.present[e]
    pts = work.points
    sigma = work.sigma
    vx = work.vel_x
    vz = work.vel_z
    soil = work.soil
    cos_theta = s_axes[2, 1]
    if cos_theta < 1e-6:
        cos_theta = 1e-6
    any_contact = False
    for p in range(tc.N_POINTS):
        o0, o1, o2 = point_offset(geometry, grousers, e, p)
        px = rs[0] + s_axes[0, 0] * o0 + s_axes[0, 1] * o1 + s_axes[0, 2] * o2
        py = rs[1] + s_axes[1, 0] * o0 + s_axes[1, 1] * o1 + s_axes[1, 2] * o2
        pz = rs[2] + s_axes[2, 0] * o0 + s_axes[2, 1] * o1 + s_axes[2, 2] * o2
        pts[p, 0] = px
        pts[p, 1] = py
        pts[p, 2] = pz
        l0 = px - node_pos[0]
        l1 = py - node_pos[1]
        l2 = pz - node_pos[2]
        v0 = (omega[1] * l2 - omega[2] * l1) + node_vel[0]
        v1 = (omega[2] * l0 - omega[0] * l2) + node_vel[1]
        v2 = (omega[0] * l1 - omega[1] * l0) + node_vel[2]
        vx[p] = v0 * s_axes[0, 0] + v1 * s_axes[1, 0] + v2 * s_axes[2, 0]
        vz[p] = v0 * s_axes[0, 2] + v1 * s_axes[1, 2] + v2 * s_axes[2, 2]
        if flat:
            sigma[p] = 0.0 - pz
        else:
            z, isoil = sf.query(px, py, tf, soils)
            sigma[p] = z - pz
            for c in range(soils.shape[1]):
                soil[p, c] = soils[isoil, c]
        if sigma[p] > 0.0 and (p < 2 or has):
            any_contact = True
    if any_contact and flat:
        for p in range(tc.N_POINTS):
            _, isoil = sf.query(pts[p, 0], pts[p, 1], tf, soils)
            for c in range(soils.shape[1]):
                soil[p, c] = soils[isoil, c]
    if not any_contact:
        # no active point below the surface: the law reduces to the exact decay of the shear state
        decay = math.exp(-consts[tc.C_KAPPA_J] * h)
        for p in range(tc.N_POINTS):
            trial.shear_x[k, p] = committed.shear_x[k, p] * decay
            trial.shear_z[k, p] = committed.shear_z[k, p] * decay
            trial.vel_x[k, p] = vx[p]
            trial.vel_z[k, p] = vz[p]
            trial.sinkage[k, p] = 0.0
            trial.deflection[k, p] = 0.0
            trial.pressure[k, p] = 0.0
        return ElementLoad(False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (rs[0], rs[1], rs[2]))
    cut = work.cut
    cut[:] = 0.0
    piece = tc.GrouserPiece(
        has, grousers.base_x[e], grousers.tip_x[e], grousers.length[e], grousers.face_plus[e],
        grousers.face_minus[e],
    )  # fmt: skip
    before = tc.ShearState(committed.shear_x[k], committed.shear_z[k], committed.vel_x[k], committed.vel_z[k])
    out = tc.LawOutput(
        cut, trial.shear_x[k], trial.shear_z[k], trial.sinkage[k], trial.deflection[k], trial.pressure[k]
    )
    tc.element_terrain_load(
        sigma, cos_theta, vx, vz, soil, piece, consts, h, before,
        tc.DelayedState(delayed.sinkage[k], delayed.deflection[k]), out,
    )  # fmt: skip
    for p in range(tc.N_POINTS):
        trial.vel_x[k, p] = vx[p]
        trial.vel_z[k, p] = vz[p]
    f0 = -(s_axes[0, 0] * cut[0] + s_axes[0, 1] * cut[1] + s_axes[0, 2] * cut[2])
    f1 = -(s_axes[1, 0] * cut[0] + s_axes[1, 1] * cut[1] + s_axes[1, 2] * cut[2])
    f2 = -(s_axes[2, 0] * cut[0] + s_axes[2, 1] * cut[1] + s_axes[2, 2] * cut[2])
    t0 = -(s_axes[0, 0] * cut[3] + s_axes[0, 1] * cut[4] + s_axes[0, 2] * cut[5])
    t1 = -(s_axes[1, 0] * cut[3] + s_axes[1, 1] * cut[4] + s_axes[1, 2] * cut[5])
    t2 = -(s_axes[2, 0] * cut[3] + s_axes[2, 1] * cut[4] + s_axes[2, 2] * cut[5])
    return ElementLoad(True, (f0, f1, f2), (t0, t1, t2), (rs[0], rs[1], rs[2]))


element_contact_inline = njit(inline="always")(element_contact.py_func)
""":func:`element_contact` inlined into the caller (same source; the law stays a call): a call with this
many array arguments costs about as much as a far-away element's whole evaluation. Inlined into a
function compiled without reference counting (``_nrt=False``, :func:`bunker.reduced.model._loads_track`)
it costs no reference-count updates for the arrays it takes out of its bundles."""
