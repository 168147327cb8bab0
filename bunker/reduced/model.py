"""Rigid-track body model: the reduced mode for control design (issue 5, point 4).

The vehicle is ONE rigid body (chassis, suspension links, rollers and both track loops lumped with
their composite mass and inertia in the initial configuration). Each track is a belt that moves along
its closed path at the sprocket's pitch speed; the path is fixed relative to the chassis (no suspension
travel): by default the full model's own track shape at rest under load (:mod:`bunker.reduced.belt`),
or its initial layout. The belt is still made of the N material elements of the full model, each carrying its
own grouser piece and its own shear-displacement and sinkage states, and each element's contact with the
soil is evaluated by the SAME function as in the full model
(:func:`bunker.forces.track_element.element_contact` calling
:func:`bunker.forces.terrain_contact.element_terrain_load`: Bekker sinkage with rubber in
series, Janosi-Hanamoto shear, the friction cap, bulldozing and grouser traction, nz = 2 lateral patches,
per-face soils and the terrain surface of :mod:`bunker.forces.surface`).

What the reduction drops: roller-track contacts and bushings (the belt is inextensible and follows the
sprocket without slip), suspension springs and stops, the chain compliance and every inertia effect of
the moving belt (the lumped inertia is that of the initial configuration).

Time integration: implicit Euler on the six body velocities (world linear velocity of the centre of
mass, body-frame angular velocity) with a modified Newton iteration whose 6 x 6 iteration matrix is
refreshed by forward differences only when the iteration slows down, and a variable step (halved when
the local error estimate or Newton fails, doubled again when calm; :func:`integrate`). Each Newton
residual integrates the contact states from the committed ones over the step (as the full model does
inside its residuals); the states of the converged iterate are committed. Everything runs in one numba
function: no Python per step, no allocation per step.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from bunker.conventions import M_AUTHORS, rot_y
from bunker.forces import terrain_contact as tc
from bunker.forces import track_element as te
from bunker.model import adapter as ad
from bunker.spec import SIDES

N_OUT = 26
"""Columns of one recorded sample (layout of bunker.sim.run._signals' input)."""


@dataclass(frozen=True)
class ReducedVehicle:
    """Constants of the rigid-track body model (chassis frame C, project axes).

    Attributes:
        mass: total mass [kg] (the full model's bodies, stand-in link masses included).
        com: centre of mass in C [m] (3,).
        inertia: inertia about the centre of mass in C axes [kg m^2] (3, 3).
        slot_p: belt path: frame_a position of slot k in C [m] (2, n, 3), sides in :data:`SIDES` order.
        slot_d: slot_p[k + 1] - slot_p[k] (cyclic) [m] (2, n, 3).
        slot_th: element angle about +y_C of slot k [rad] (2, n).
        slot_dth: slot_th[k + 1] - slot_th[k] wrapped to (-pi, pi] [rad] (2, n).
        belt_sign: d(belt coordinate)/dt per unit sprocket surface speed [-] (+-1: forward drive moves
            the lower run backwards).
        sprocket_radius: belt-coordinate rate per sprocket speed [m/rad] (element index x l_e per rad).
        pitch_radius: speed of the lower run per sprocket speed [m/rad] (0.0867 m for the Bunker Pro,
            the firmware's r_k = 0.0866 m).
        drive_ratio: sprocket speed per motor speed [-].
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    slot_p: np.ndarray
    slot_d: np.ndarray
    slot_th: np.ndarray
    slot_dth: np.ndarray
    belt_sign: float
    sprocket_radius: float
    pitch_radius: float
    drive_ratio: float


def lumped_vehicle(vehicle, path=None) -> ReducedVehicle:
    """Composite rigid body (initial configuration) and belt paths of a :class:`bunker.spec.VehicleSpec`.

    Args:
        path: a :class:`bunker.reduced.belt.BeltPath` (default: the initial layout).
    """
    tr = vehicle.track
    ch = vehicle.chassis
    bodies: list[tuple[float, np.ndarray, np.ndarray]] = [(ch.mass, np.asarray(ch.com, float), ch.inertia)]
    link_inertia = np.eye(3) * vehicle.suspension.link_inertia
    for side in SIDES:
        off = vehicle.side_offset(side)
        for r in vehicle.rollers:
            bodies.append((r.mass, np.array([r.center[0], off, r.center[1]]), np.diag(r.inertia)))
        for pos in vehicle.link_positions().values():
            bodies.append((vehicle.suspension.link_mass, np.array([pos[0], off, pos[1]]), link_inertia))
        for i in range(tr.n):
            R = rot_y(tr.layout_pitch[i])
            p0 = np.array([tr.layout_xz[i, 0], off, tr.layout_xz[i, 1]])
            bodies.append(
                (float(tr.element_mass[i]), p0 + R @ tr.element_com[i], R @ tr.element_inertia[i] @ R.T)
            )
    m = sum(b[0] for b in bodies)
    com = sum(b[0] * b[1] for b in bodies) / m
    inertia = np.zeros((3, 3))
    for mi, ci, Ii in bodies:
        d = ci - com
        inertia += Ii + mi * (float(d @ d) * np.eye(3) - np.outer(d, d))
    if path is None:
        from bunker.reduced.belt import layout_path

        path = layout_path(vehicle)
    n = tr.n
    slot_p = np.ascontiguousarray(path.p, dtype=float)
    slot_th = np.ascontiguousarray(path.th, dtype=float)
    slot_d = np.roll(slot_p, -1, axis=1) - slot_p
    slot_dth = (np.roll(slot_th, -1, axis=1) - slot_th + math.pi) % (2 * math.pi) - math.pi
    # lower run: the slots nearest the ground; their path direction fixes the belt sign
    low = np.argsort(slot_p[0, :, 2])[: max(3, n // 10)]
    along = float(np.mean(slot_d[0, low, 0]))
    if abs(along) < 0.5 * tr.element_length:
        raise ValueError(
            "track layout: the lower run is not along the chassis x axis; cannot set belt direction"
        )
    sprocket = next(r for r in vehicle.rollers if r.name == "sprocket")
    # The element chain on the sprocket: the inner surfaces touch it at the elements' middles, the joints
    # (frame_a, mid-thickness) lie on r_j; one element passes per angle 2 asin(d / (2 r_j)), d the joint
    # spacing on this path (the pre-stretched track: d > l_e). The belt coordinate counts elements in
    # units of l_e, so d(belt)/dt = omega * l_e / angle, and the lower run moves at omega * d / angle.
    le = tr.element_length
    d_mean = float(np.mean(np.linalg.norm(slot_d, axis=2)))
    r_j = math.hypot(sprocket.radius + 0.5 * tr.thickness, 0.5 * d_mean)
    angle = 2.0 * math.asin(d_mean / (2.0 * r_j))
    return ReducedVehicle(
        mass=float(m),
        com=com,
        inertia=inertia,
        slot_p=slot_p,
        slot_d=slot_d,
        slot_th=slot_th,
        slot_dth=slot_dth,
        belt_sign=-1.0 if along > 0 else 1.0,
        sprocket_radius=float(le / angle),
        pitch_radius=float(d_mean / angle),
        drive_ratio=float(vehicle.drive.ratio),
    )


# ---------------------------------------------------------------------------------------------------------
# compiled core
# ---------------------------------------------------------------------------------------------------------


@njit(cache=True)
def _expm_so3(w, h, out):
    """Rotation matrix exp(h [w]x) (Rodrigues) into out (3x3)."""
    a0, a1, a2 = w[0] * h, w[1] * h, w[2] * h
    th2 = a0 * a0 + a1 * a1 + a2 * a2
    if th2 < 1e-16:
        s = 1.0 - th2 / 6.0
        c = 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        s = math.sin(th) / th
        c = (1.0 - math.cos(th)) / th2
    out[0, 0] = 1.0 - c * (a1 * a1 + a2 * a2)
    out[1, 1] = 1.0 - c * (a0 * a0 + a2 * a2)
    out[2, 2] = 1.0 - c * (a0 * a0 + a1 * a1)
    out[0, 1] = -s * a2 + c * a0 * a1
    out[1, 0] = s * a2 + c * a0 * a1
    out[0, 2] = s * a1 + c * a0 * a2
    out[2, 0] = -s * a1 + c * a0 * a2
    out[1, 2] = -s * a0 + c * a1 * a2
    out[2, 1] = s * a0 + c * a1 * a2


@njit(cache=True)
def _matmul3(A, B, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True)
def _config(r_n, R_n, nu, h, r, R, dR):
    """Configuration at the end of the step for the end velocities nu = (v_world, w_body)."""
    for i in range(3):
        r[i] = r_n[i] + h * nu[i]
    _expm_so3(nu[3:6], h, dR)
    _matmul3(R_n, dR, R)


BeltModel = namedtuple("BeltModel", "com slot_p slot_d slot_th slot_dth element_length track law")
"""The constants of the compiled core (:func:`bunker.reduced.run._consts`).

Attributes:
    com: centre of mass in C [m] (3,).
    slot_p, slot_d, slot_th, slot_dth: the belt path (:class:`ReducedVehicle`).
    element_length: l_e [m], the unit of the belt coordinate.
    track: :data:`bunker.forces.track_element.TrackContact` (element geometry, grousers, surface).
    law: the terrain law's consts vector (its delay adapted per step size in :func:`integrate`).
"""

Body = namedtuple("Body", "mass inertia gravity")
"""The lumped rigid body: mass [kg], inertia about the CoM in C axes [kg m^2] (3, 3), gravity (world)
[m/s^2] (3,)."""

Step = namedtuple("Step", "h nu_n r_n R_n belt_pos belt_speed")
"""One implicit-Euler step: length h [s], the committed velocities nu_n (6,) (world CoM velocity [m/s],
body angular velocity [rad/s]), CoM position r_n (3,) [m] and rotation R_n (3, 3), and the belt
coordinates [m] and speeds [m/s] per side at the end of the step (2,)."""

Settings = namedtuple(
    "Settings",
    "max_iterations iterations_before_refresh broyden tolerance_velocity tolerance_angular fd_velocity "
    "fd_angular error_velocity error_angular",
)
"""Newton and step-size settings (``params/reduced``): iterations (int), Broyden updates (bool),
Newton tolerances [m/s], [rad/s], forward-difference steps [m/s], [rad/s], local error tolerances [m/s],
[rad/s]."""

Grid = namedtuple("Grid", "hmin levels ticks stride")
"""Time grid of :func:`integrate`: the smallest step hmin [s], steps hmin 2^j for j = 0 ... levels,
ticks of hmin to integrate, record every stride-th tick."""

Drive = namedtuple("Drive", "belt_pos belt_speed sprocket")
"""Belt coordinate [m] and speed [m/s] per side at the ticks (2, ticks + 1), and the sprocket speeds
(right, left) for the outputs [rad/s] (2, ticks + 1)."""

Recording = namedtuple("Recording", "reference_point sinkage_element")
"""What the samples report: the reference point RP in C [m] (3,), the element whose grouser sinkage is
recorded."""

_element_contact = te.element_contact_inline


@njit(cache=True, _nrt=False)
def _loads_track(s, r, R, nu, step, model, committed, trial, sc):
    """Terrain force and torque about the CoM (both world) of the elements of track s at (r, R, nu).

    Writes the trial contact states of that track's elements; the force and torque go to ``sc.Fp``,
    ``sc.Tp`` (``sc``: this track's :data:`Scratch`).

    Compiled without numba's reference counting (``_nrt=False``; numba refuses to compile an
    allocation here, so every array is one the caller owns): taking the ~30 arrays of the bundles apart
    per element cost an atomic increment and decrement each, 48 of 78 us per residual on fig15 (100 of the
    160 elements near the ground, 21 in contact).
    """
    slot_p = model.slot_p
    slot_d = model.slot_d
    slot_th = model.slot_th
    slot_dth = model.slot_dth
    com = model.com
    le = model.element_length
    ne = slot_p.shape[1]
    qe = sc.qe
    qte = sc.qte
    Ae = sc.Ae
    Sa = sc.Sa
    we = sc.we
    Ry = sc.Ry
    pc = sc.pc
    dp = sc.dp
    wloc = sc.wloc
    tmp = sc.tmp
    F = sc.Fp
    Tw = sc.Tp
    delayed = tc.DelayedState(committed.sinkage, committed.deflection)
    motion = te.ElementMotion(qe, qte, Ae, Sa, we)
    for i in range(3):
        F[i] = 0.0
        Tw[i] = 0.0
    org = sc.org  # chassis frame origin (world)
    for i in range(3):
        org[i] = r[i] - (R[i, 0] * com[0] + R[i, 1] * com[1] + R[i, 2] * com[2])
    wb = nu[3:6]
    shift = step.belt_pos[s] / le
    sdot = step.belt_speed[s]
    track = model.track
    so = track.element.ground_origin
    decay = math.exp(-model.law[tc.C_KAPPA_J] * step.h)
    # CoM velocity in C
    vn0 = R[0, 0] * nu[0] + R[1, 0] * nu[1] + R[2, 0] * nu[2]
    vn1 = R[0, 1] * nu[0] + R[1, 1] * nu[1] + R[2, 1] * nu[2]
    vn2 = R[0, 2] * nu[0] + R[1, 2] * nu[1] + R[2, 2] * nu[2]
    for e in range(ne):
        sig = e + shift
        fl = math.floor(sig)
        f = sig - fl
        k = int(fl) % ne
        if k < 0:
            k += ne
        for i in range(3):
            pc[i] = slot_p[s, k, i] + f * slot_d[s, k, i]
        th = slot_th[s, k] + f * slot_dth[s, k]
        c, sn = math.cos(th), math.sin(th)
        # S origin: Ry(th) S_E (C components) from the element's position pc, then world
        a0 = c * so[0] + sn * so[2]
        a2 = -sn * so[0] + c * so[2]
        sx = pc[0] + a0
        sy = pc[1] + so[1]
        sz = pc[2] + a2
        if te.far_above(
            org[0] + R[0, 0] * sx + R[0, 1] * sy + R[0, 2] * sz,
            org[1] + R[1, 0] * sx + R[1, 1] * sy + R[1, 2] * sz,
            org[2] + R[2, 0] * sx + R[2, 1] * sy + R[2, 2] * sz,
            track.element,
            track.surface,
        ):
            # far above the ground (the upper run): no frame needed, the S origin's velocity and the
            # angular velocity in C, rotated to E (Ry^T) and to S (M_AUTHORS^T) give the points' velocities
            thd = slot_dth[s, k] / le * sdot
            l0 = sx - com[0]
            l1 = sy - com[1]
            l2 = sz - com[2]
            vc0 = vn0 + (wb[1] * l2 - wb[2] * l1) + slot_d[s, k, 0] / le * sdot + thd * a2
            vc1 = vn1 + (wb[2] * l0 - wb[0] * l2) + slot_d[s, k, 1] / le * sdot
            vc2 = vn2 + (wb[0] * l1 - wb[1] * l0) + slot_d[s, k, 2] / le * sdot - thd * a0
            ve0 = c * vc0 - sn * vc2
            ve2 = sn * vc0 + c * vc2
            oe0 = c * wb[0] - sn * wb[2]
            oe1 = wb[1] + thd
            oe2 = sn * wb[0] + c * wb[2]
            vs = (
                M_AUTHORS[0, 0] * ve0 + M_AUTHORS[1, 0] * vc1 + M_AUTHORS[2, 0] * ve2,
                M_AUTHORS[0, 1] * ve0 + M_AUTHORS[1, 1] * vc1 + M_AUTHORS[2, 1] * ve2,
                M_AUTHORS[0, 2] * ve0 + M_AUTHORS[1, 2] * vc1 + M_AUTHORS[2, 2] * ve2,
            )
            ws = (
                M_AUTHORS[0, 0] * oe0 + M_AUTHORS[1, 0] * oe1 + M_AUTHORS[2, 0] * oe2,
                M_AUTHORS[0, 1] * oe0 + M_AUTHORS[1, 1] * oe1 + M_AUTHORS[2, 1] * oe2,
                M_AUTHORS[0, 2] * oe0 + M_AUTHORS[1, 2] * oe1 + M_AUTHORS[2, 2] * oe2,
            )
            te.far_states(track.element, track.grousers, e, decay, vs, ws, committed, s * ne + e, trial)
            continue
        for i in range(3):
            dp[i] = slot_d[s, k, i] / le * sdot  # belt velocity in C
        thd = slot_dth[s, k] / le * sdot
        Ry[0, 0] = c
        Ry[0, 1] = 0.0
        Ry[0, 2] = sn
        Ry[1, 0] = 0.0
        Ry[1, 1] = 1.0
        Ry[1, 2] = 0.0
        Ry[2, 0] = -sn
        Ry[2, 1] = 0.0
        Ry[2, 2] = c
        _matmul3(R, Ry, Ae)
        _matmul3(Ae, M_AUTHORS, Sa)
        # lever from the CoM in C, and the element's velocity / angular velocity (C then world)
        for i in range(3):
            tmp[i] = pc[i] - com[i]
        wloc[0] = wb[0]
        wloc[1] = wb[1] + thd
        wloc[2] = wb[2]
        # v_C = w_b x lever + belt velocity
        vc0 = wb[1] * tmp[2] - wb[2] * tmp[1] + dp[0]
        vc1 = wb[2] * tmp[0] - wb[0] * tmp[2] + dp[1]
        vc2 = wb[0] * tmp[1] - wb[1] * tmp[0] + dp[2]
        for i in range(3):
            qe[i] = org[i] + R[i, 0] * pc[0] + R[i, 1] * pc[1] + R[i, 2] * pc[2]
            qte[i] = nu[i] + R[i, 0] * vc0 + R[i, 1] * vc1 + R[i, 2] * vc2
            we[i] = R[i, 0] * wloc[0] + R[i, 1] * wloc[1] + R[i, 2] * wloc[2]
        load = _element_contact(
            motion, model.track, e, model.law, step.h, committed, delayed, s * ne + e, trial, sc.element
        )
        if load.in_contact:
            # force at the S origin, torque about it (world)
            fw = load.force
            tw = load.torque
            l0 = load.origin[0] - r[0]
            l1 = load.origin[1] - r[1]
            l2 = load.origin[2] - r[2]
            F[0] += fw[0]
            F[1] += fw[1]
            F[2] += fw[2]
            Tw[0] += l1 * fw[2] - l2 * fw[1] + tw[0]
            Tw[1] += l2 * fw[0] - l0 * fw[2] + tw[1]
            Tw[2] += l0 * fw[1] - l1 * fw[0] + tw[2]


Scratch = namedtuple(
    "Scratch", "qe qte Ae Sa we Ry element pc dp wloc tmp Tw org r R dR F Tb res dnu res_old dx Fp Tp"
)
"""Work arrays of :func:`_loads_track` / :func:`_residual` (allocated once per run by :func:`scratch`);
``element`` is the :data:`bunker.forces.track_element.ElementWork` of the element law."""


def scratch() -> tuple[Scratch, Scratch]:
    """Fresh work arrays for the compiled core: one set per track."""
    return (_scratch1(), _scratch1())


def _scratch1() -> Scratch:
    z = np.zeros
    return Scratch(
        qe=z(7),
        qte=z(7),
        Ae=z((3, 3)),
        Sa=z((3, 3)),
        we=z(3),
        Ry=z((3, 3)),
        element=te.element_work(),
        pc=z(3),
        dp=z(3),
        wloc=z(3),
        tmp=z(3),
        Tw=z(3),
        org=z(3),
        r=z(3),
        R=np.eye(3),
        dR=np.eye(3),
        F=z(3),
        Tb=z(3),
        res=z(6),
        dnu=z(6),
        res_old=z(6),
        dx=z(6),
        Fp=z(3),
        Tp=z(3),
    )


@njit(cache=True)
def _loads_serial(r, R, nu, step, model, committed, trial, sc):
    """Both tracks, one after the other (partial sums in sc[s].Fp, sc[s].Tp)."""
    for s in range(2):
        _loads_track(s, r, R, nu, step, model, committed, trial, sc[s])


@njit(cache=True)
def _residual(nu, step, body, model, committed, trial, sc, res):
    """Implicit-Euler residual G(nu) = M (nu - nu_n)/h + gyroscopic - loads - gravity (6,) into res.

    Args:
        nu: end-of-step velocities (6,); step: :data:`Step`; body: :data:`Body`; model: :data:`BeltModel`
            (its law consts for this step length); committed, trial:
            :data:`bunker.forces.track_element.PointStates` (trial written); sc: both tracks' scratch.
    """
    h = step.h
    nu_n = step.nu_n
    mass = body.mass
    Ib = body.inertia
    grav = body.gravity
    r = sc[0].r
    R = sc[0].R
    _config(step.r_n, step.R_n, nu, h, r, R, sc[0].dR)
    F = sc[0].F
    Tb = sc[0].Tb
    _loads_serial(r, R, nu, step, model, committed, trial, sc)
    # per-track partial sums added in a fixed order
    for i in range(3):
        F[i] = sc[0].Fp[i] + sc[1].Fp[i]
        sc[0].Tw[i] = sc[0].Tp[i] + sc[1].Tp[i]
    Tw = sc[0].Tw
    for i in range(3):
        Tb[i] = R[0, i] * Tw[0] + R[1, i] * Tw[1] + R[2, i] * Tw[2]
    w0, w1, w2 = nu[3], nu[4], nu[5]
    for i in range(3):
        res[i] = mass * (nu[i] - nu_n[i]) / h - F[i] - mass * grav[i]
    Iw0 = Ib[0, 0] * w0 + Ib[0, 1] * w1 + Ib[0, 2] * w2
    Iw1 = Ib[1, 0] * w0 + Ib[1, 1] * w1 + Ib[1, 2] * w2
    Iw2 = Ib[2, 0] * w0 + Ib[2, 1] * w1 + Ib[2, 2] * w2
    gy0 = w1 * Iw2 - w2 * Iw1
    gy1 = w2 * Iw0 - w0 * Iw2
    gy2 = w0 * Iw1 - w1 * Iw0
    d0, d1, d2 = w0 - nu_n[3], w1 - nu_n[4], w2 - nu_n[5]
    res[3] = (Ib[0, 0] * d0 + Ib[0, 1] * d1 + Ib[0, 2] * d2) / h + gy0 - Tb[0]
    res[4] = (Ib[1, 0] * d0 + Ib[1, 1] * d1 + Ib[1, 2] * d2) / h + gy1 - Tb[1]
    res[5] = (Ib[2, 0] * d0 + Ib[2, 1] * d1 + Ib[2, 2] * d2) / h + gy2 - Tb[2]


@njit(cache=True)
def _iteration_matrix(nu, step, body, model, committed, trial, sc, res0, W, eps):
    """Forward-difference dG/dnu (6 x 6) at nu; res0 is G(nu). The trial states are overwritten."""
    nup = nu.copy()
    rp = np.empty(6)
    for j in range(6):
        nup[:] = nu
        nup[j] += eps[j]
        _residual(nup, step, body, model, committed, trial, sc, rp)
        for i in range(6):
            W[i, j] = (rp[i] - res0[i]) / eps[j]


@njit(cache=True)
def _solve6(W, b, x):
    """x = W^-1 b by Gaussian elimination with partial pivoting (W, b are copied)."""
    A = W.copy()
    y = b.copy()
    n = 6
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(A[i, c]) > abs(A[p, c]):
                p = i
        if A[p, c] == 0.0:
            return False
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            y[c], y[p] = y[p], y[c]
        for i in range(c + 1, n):
            m = A[i, c] / A[c, c]
            for j in range(c, n):
                A[i, j] -= m * A[c, j]
            y[i] -= m * y[c]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, n):
            s -= A[i, j] * x[j]
        x[i] = s / A[i, i]
    return True


@njit(cache=True)
def _newton(nu, step, body, model, committed, trial, sc, W, wstate, eps, settings, stats):
    """Modified Newton for one implicit-Euler :data:`Step` from nu (the predictor, overwritten).

    ``wstate`` = (step length the iteration matrix W belongs to, 1 if W must be refreshed first).
    Returns True when converged; the trial states then belong to the accepted velocities.
    """
    hs = step.h
    res = sc[0].res
    dnu = sc[0].dnu
    tol_v = settings.tolerance_velocity
    tol_w = settings.tolerance_angular
    its_since_W = 0
    last = math.inf
    res_old = sc[0].res_old
    dx = sc[0].dx
    for it in range(settings.max_iterations):
        _residual(nu, step, body, model, committed, trial, sc, res)
        stats[0] += 1
        if it > 0 and settings.broyden:
            # Broyden's rank-one update of the iteration matrix with the secant of the last correction
            # (dx = -dnu of the previous iteration), so later iterations converge faster
            xx = 0.0
            for i in range(6):
                dx[i] = -dnu[i]
                xx += dx[i] * dx[i]
            if xx > 0.0:
                for i in range(6):
                    u = res[i] - res_old[i]
                    for j in range(6):
                        u -= W[i, j] * dx[j]
                    for j in range(6):
                        W[i, j] += u * dx[j] / xx
        if wstate[1] > 0.5 or wstate[0] != hs or its_since_W >= settings.iterations_before_refresh:
            # iteration matrix at this iterate (its trial states are recomputed below)
            _iteration_matrix(nu, step, body, model, committed, trial, sc, res, W, eps)
            stats[0] += 6
            stats[1] += 1
            wstate[0] = hs
            wstate[1] = 0.0
            its_since_W = 0
            _residual(nu, step, body, model, committed, trial, sc, res)
            stats[0] += 1
        res_old[:] = res
        if not _solve6(W, res, dnu):
            wstate[1] = 1.0
            return False
        dv = math.sqrt(dnu[0] ** 2 + dnu[1] ** 2 + dnu[2] ** 2)
        dw = math.sqrt(dnu[3] ** 2 + dnu[4] ** 2 + dnu[5] ** 2)
        for i in range(6):
            nu[i] -= dnu[i]
        if dv <= tol_v and dw <= tol_w:
            # the states of the evaluated iterate are committed; the correction below tolerance is applied
            stats[2] += it + 1
            return True
        size = dv + dw
        if not math.isfinite(size) or (it >= 2 and size > last):
            break  # diverging: let the caller refresh the matrix or split the step
        last = size
        its_since_W += 1
    wstate[1] = 1.0
    return False


GROW_ESTIMATE = 0.2
"""The step is doubled when the error estimate of the last step is below this fraction of the tolerance
(the local error of implicit Euler grows 4x when the step doubles) ..."""
HOLD_STEPS = 4
"""... and at least this many steps were accepted since the last change of the step size, each with at
most :data:`CALM_ITERATIONS` Newton iterations."""
CALM_ITERATIONS = 2
SLOW_ITERATIONS = 3
"""An accepted step that needed more Newton iterations halves the following steps."""

MEM_HAVE, MEM_HPREV, MEM_STEP, MEM_CALM, MEM_WVALID, MEM_WH = 0, 1, 2, 3, 4, 5
MEM_NUPREV, MEM_W, MEM_R, MEM_ROT, MEM_NU = 6, 12, 48, 51, 60
N_MEM = 66
"""Layout of :func:`integrate`'s memory: flags and last step, previous velocities (6), iteration matrix
(36, row-major), final r (3), R (9, row-major), nu (6)."""

N_STATS = 10
"""stats entries: residual evaluations, iteration-matrix refreshes, Newton iterations, tick of the failed
step (-1 = none), retried steps (fresh matrix), halvings after Newton failures, steps rejected by the error
test, accepted steps, doublings, halvings after steps with more than SLOW_ITERATIONS Newton iterations."""


@njit(cache=True)
def integrate(
    grid, r0, R0, nu0, body, drive, model, committed, trial, sc, recording, settings, out, stats, mem
):
    """Integrate grid.ticks ticks of hmin with steps of hmin 2^j, j = 0 ... grid.levels; record every
    grid.stride-th tick.

    The step starts at the largest, hmin 2^levels. Newton starts from the last velocities. A step is
    accepted when Newton converges and the local error estimate of implicit Euler, half the difference
    between the converged velocities and the linear extrapolation of the last two steps, is within the
    error tolerances (``settings.error_*``); a step that needed more than :data:`SLOW_ITERATIONS` Newton
    iterations halves the following ones. A step
    whose Newton iteration fails is retried once with a fresh iteration matrix; a failing or rejected
    step is halved (down to hmin, then the run fails). After :data:`HOLD_STEPS` accepted steps with an
    estimate below :data:`GROW_ESTIMATE` the step doubles again where the time is a multiple of the
    doubled step, so every step ends on the tick grid and the outputs stay on the output grid.

    Args:
        grid: :data:`Grid`.
        r0, R0, nu0: start: CoM position (world) [m] (3,), rotation (3, 3), velocities (6,).
        body: :data:`Body`; drive: :data:`Drive`; model: :data:`BeltModel`.
        committed, trial: :data:`bunker.forces.track_element.PointStates` of both tracks' elements
            (committed: read and updated on every accepted step).
        sc: :func:`scratch`; recording: :data:`Recording`; settings: :data:`Settings`.
        out: (ticks // stride + 1, N_OUT) samples: t, RP position, velocity, acceleration (world),
            angular velocity (world), R (row-major), sprocket right/left, sinkage left/right.
        stats: (N_STATS,) int64 output, see :data:`N_STATS`.
        mem: (N_MEM,) the integrator's memory (``MEM_*``): read at the start when its ``MEM_HAVE`` entry
            is 1 (a continued run: last step size, previous velocities, calm count, iteration matrix),
            written at the end of a run that reached the last tick, together with the final r, R, nu.

    Returns:
        number of samples written.
    """
    hmin = grid.hmin
    nlev = grid.levels
    nticks = grid.ticks
    stride = grid.stride
    mass = body.mass
    Ib = body.inertia
    s_belt = drive.belt_pos
    u_belt = drive.belt_speed
    spr_out = drive.sprocket
    rp_c = recording.reference_point
    sink_elem = recording.sinkage_element
    com = model.com
    ne = model.slot_p.shape[1]
    r_n = r0.copy()
    R_n = R0.copy()
    nu_n = nu0.copy()
    nu = nu0.copy()
    nu_prev = nu0.copy()
    pred = nu0.copy()
    W = np.zeros((6, 6))
    wstate = np.array([0.0, 1.0])
    eps = np.empty(6)
    eps[0:3] = settings.fd_velocity
    eps[3:6] = settings.fd_angular
    err_v = settings.error_velocity
    err_w = settings.error_angular
    tcon = model.law
    tc_lev = np.empty((nlev + 1, tcon.shape[0]))
    for j in range(nlev + 1):
        tc_lev[j, :] = ad._effective_consts(tcon, hmin * 2.0**j)
    sb = np.empty(2)
    ub = np.empty(2)
    lever = np.empty(3)
    ww = np.empty(3)
    wl = np.empty(3)
    alpha = np.zeros(3)
    acc = np.zeros(3)
    nsamp = 0
    stats[:] = 0
    stats[3] = -1
    tick = 0
    j = nlev
    h_prev = 0.0
    have_prev = False
    calm = 0
    if mem[MEM_HAVE] > 0.5:
        # continue where an earlier run ended
        have_prev = True
        h_prev = mem[MEM_HPREV]
        for i in range(6):
            nu_prev[i] = mem[MEM_NUPREV + i]
        j = min(max(int(round(math.log2(mem[MEM_STEP] / hmin))), 0), nlev)
        calm = int(mem[MEM_CALM])
        if mem[MEM_WVALID] > 0.5:
            for i in range(6):
                for k in range(6):
                    W[i, k] = mem[MEM_W + 6 * i + k]
            wstate[0] = mem[MEM_WH]
            wstate[1] = 0.0
    retried = False
    failed = False
    fresh = True  # tick reached by an accepted step (or the start): record it once
    while True:
        if fresh and tick % stride == 0:
            row = out[nsamp]
            row[0] = tick * hmin
            # RP: r + R (rp - com); velocity v + w x lever; acceleration a + dw/dt x lever + w x (w x lever)
            for i in range(3):
                lever[i] = (
                    R_n[i, 0] * (rp_c[0] - com[0])
                    + R_n[i, 1] * (rp_c[1] - com[1])
                    + R_n[i, 2] * (rp_c[2] - com[2])
                )
            for i in range(3):
                ww[i] = R_n[i, 0] * nu_n[3] + R_n[i, 1] * nu_n[4] + R_n[i, 2] * nu_n[5]
            wl[0] = ww[1] * lever[2] - ww[2] * lever[1]
            wl[1] = ww[2] * lever[0] - ww[0] * lever[2]
            wl[2] = ww[0] * lever[1] - ww[1] * lever[0]
            wwl0 = ww[1] * wl[2] - ww[2] * wl[1]
            wwl1 = ww[2] * wl[0] - ww[0] * wl[2]
            wwl2 = ww[0] * wl[1] - ww[1] * wl[0]
            for i in range(3):
                row[1 + i] = r_n[i] + lever[i]
                row[4 + i] = nu_n[i] + wl[i]
                row[10 + i] = ww[i]
            row[7] = acc[0] + alpha[1] * lever[2] - alpha[2] * lever[1] + wwl0
            row[8] = acc[1] + alpha[2] * lever[0] - alpha[0] * lever[2] + wwl1
            row[9] = acc[2] + alpha[0] * lever[1] - alpha[1] * lever[0] + wwl2
            for i in range(3):
                for k in range(3):
                    row[13 + 3 * i + k] = R_n[i, k]
            row[22] = spr_out[0, tick]
            row[23] = spr_out[1, tick]
            # grouser-tip sinkage (points 2, 3) of the recorded element, committed; sides left, right
            dZ = committed.sinkage
            row[24] = 0.5 * (dZ[sink_elem, 2] + dZ[sink_elem, 3])
            row[25] = 0.5 * (dZ[ne + sink_elem, 2] + dZ[ne + sink_elem, 3])
            nsamp += 1
        fresh = False
        if tick >= nticks:
            break
        while j > 0 and tick + (1 << j) > nticks:
            j -= 1
        m = 1 << j
        hs = m * hmin
        model_h = BeltModel(
            model.com, model.slot_p, model.slot_d, model.slot_th, model.slot_dth, model.element_length,
            model.track, tc_lev[j],
        )  # fmt: skip
        if wstate[1] < 0.5 and wstate[0] != hs:
            # a new step size: shift the inertia part of the iteration matrix (M / h); the load part is
            # left to the Broyden updates and to the refresh when the iteration slows down
            dh = 1.0 / hs - 1.0 / wstate[0]
            for i in range(3):
                W[i, i] += mass * dh
                for k in range(3):
                    W[3 + i, 3 + k] += Ib[i, k] * dh
            wstate[0] = hs
        for s in range(2):
            sb[s] = s_belt[s, tick + m]
            ub[s] = u_belt[s, tick + m]
        # Newton starts from the last velocities; the linear extrapolation of the last two steps is only
        # the reference of the error estimate (as a start it costs more iterations: the contact noise in
        # the velocities is extrapolated too; fig16: 1.75 -> 1.6 iterations per step, 300 -> 28 matrices)
        extrapolate = have_prev and not failed
        for i in range(6):
            pred[i] = nu_n[i] + (hs / h_prev) * (nu_n[i] - nu_prev[i]) if extrapolate else nu_n[i]
            nu[i] = nu_n[i]
        its0 = stats[2]
        step = Step(hs, nu_n, r_n, R_n, sb, ub)
        ok = _newton(nu, step, body, model_h, committed, trial, sc, W, wstate, eps, settings, stats)
        if not ok:
            failed = True
            if not retried:
                # once with a fresh iteration matrix at the same step
                retried = True
                stats[4] += 1
                wstate[1] = 1.0
                continue
            retried = False
            if j == 0:
                stats[3] = tick
                return nsamp
            j -= 1
            calm = 0
            stats[5] += 1
            continue
        retried = False
        est = 0.0
        if extrapolate:
            ev = 0.0
            ew = 0.0
            for i in range(3):
                ev += (nu[i] - pred[i]) ** 2
                ew += (nu[3 + i] - pred[3 + i]) ** 2
            est = 0.5 * max(math.sqrt(ev) / err_v, math.sqrt(ew) / err_w)
            if est > 1.0 and j > 0:
                j -= 1
                calm = 0
                stats[6] += 1
                continue
        # accept: configuration, states
        _config(r_n, R_n, nu, hs, sc[0].r, sc[0].R, sc[0].dR)
        r_n[:] = sc[0].r
        R_n[:, :] = sc[0].R
        for a in range(7):
            committed[a][:, :] = trial[a]
        for i in range(3):
            acc[i] = (nu[i] - nu_n[i]) / hs
        for i in range(3):  # world angular acceleration
            alpha[i] = (
                R_n[i, 0] * (nu[3] - nu_n[3]) + R_n[i, 1] * (nu[4] - nu_n[4]) + R_n[i, 2] * (nu[5] - nu_n[5])
            ) / hs
        nu_prev[:] = nu_n
        nu_n[:] = nu
        h_prev = hs
        have_prev = True
        tick += m
        fresh = True
        failed = False
        stats[7] += 1
        if not math.isfinite(r_n[0] + r_n[1] + r_n[2] + nu_n[0] + nu_n[3]):
            stats[3] = tick
            return nsamp
        its = stats[2] - its0
        if its > SLOW_ITERATIONS and j > 0:
            # Newton struggled: the next steps are shorter (cheaper than long steps that need many
            # iterations and matrix refreshes)
            j -= 1
            calm = 0
            stats[9] += 1
            continue
        calm = calm + 1 if (est < GROW_ESTIMATE and its <= CALM_ITERATIONS) else 0
        if j < nlev and calm >= HOLD_STEPS and tick % (2 * m) == 0:
            j += 1
            calm = 0
            stats[8] += 1
    mem[MEM_HAVE] = 1.0 if have_prev else 0.0
    mem[MEM_HPREV] = h_prev
    mem[MEM_STEP] = hmin * 2.0**j
    mem[MEM_CALM] = calm
    mem[MEM_WVALID] = 1.0 if wstate[1] < 0.5 else 0.0
    mem[MEM_WH] = wstate[0]
    for i in range(6):
        mem[MEM_NUPREV + i] = nu_prev[i]
        mem[MEM_NU + i] = nu_n[i]
        for k in range(6):
            mem[MEM_W + 6 * i + k] = W[i, k]
    for i in range(3):
        mem[MEM_R + i] = r_n[i]
        for k in range(3):
            mem[MEM_ROT + 3 * i + k] = R_n[i, k]
    return nsamp
