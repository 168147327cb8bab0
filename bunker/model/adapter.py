"""The one adapter between Exudyn and the contact force laws.

All roller-track pairs (8 rollers x N elements per side) and all track-terrain contacts (N elements
per side, 4 points each) are evaluated by one numba kernel inside one ``ObjectGenericODE2`` that
spans every track-element and roller node (Euler-parameter nodes, 7 coordinates each). Exudyn calls
:meth:`ContactKernel.force` once per Newton residual and :meth:`ContactKernel.jacobian` once per
Jacobian; never one Python callback per contact point.

* Kinematics: node coordinates -> frames N (roller contact) and S (ground contact) in the authors'
  axis convention (x along, y inner normal, z lateral), which is what the laws in
  :mod:`bunker.forces` expect. An element's terrain contact (its points, the out-of-contact branch and
  the law call) is :func:`bunker.forces.track_element.element_contact`, shared with the reduced model.
* Data: the static description is one :data:`KernelModel`, the evolving states one :data:`KernelState`
  (named bundles of arrays that numba takes as they are).
* Loads: each point load is mapped exactly (force at the contact point, torque about the node) to
  generalized forces, Q_pos = F and Q_ep = G(p)^T tau, G the world Euler-parameter matrix.
* Jacobian: sparse, one block per active pair / element, by forward differences of the same local
  function inside numba (consistent with the residual, exact sparsity, no Python per point).
* States: shear displacements and the 1 ms history of sinkage / rubber deflection are kept here.
  Each residual integrates the shear state from the committed one to the current iterate
  (trapezoidal rule by default, EXUDYN_NOTES §4); :meth:`commit` (post-step) accepts them.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple

import numpy as np
from numba import njit

from bunker.conventions import M_AUTHORS
from bunker.forces import roller as rl
from bunker.forces import terrain_contact as tc
from bunker.forces import track_element as te

NC = 7  # coordinates per Euler-parameter node
HIST = 64  # length of the committed-state history for the delayed rates

PairGeometry = namedtuple("PairGeometry", "roller_frame half_length window_kappa reach_margin")
"""Roller-element pair geometry shared by all pairs.

Attributes:
    roller_frame: (3,) origin of the element's roller-contact frame N in its node frame [m].
    half_length: l_e / 2 [m].
    window_kappa: sharpness of the contact window [1/m].
    reach_margin: WINDOW_REACH / kappa [m]: the window is zero (to rounding) farther than this outside
        its edges, so a pair whose roller centre is farther than R + l_e/2 + reach_margin is skipped.
"""

Rollers = namedtuple("Rollers", "radius contact friction")
"""The rollers of a side: contact radius (n_rollers,) [m], contact-type parameters (n_rollers, N_RC)
(:func:`bunker.forces.roller.contact_params`) and the friction-curve coefficients
(:func:`bunker.forces.roller.friction_params`)."""

KernelModel = namedtuple("KernelModel", "n_sides n_elements n_rollers reference pair rollers track law")
"""The static description the kernels evaluate.

Attributes:
    n_sides, n_elements, n_rollers: tracks, elements per track, rollers per side.
    reference: reference ODE2 coordinates of the GenericODE2's nodes (local order) [m, -].
    pair: :data:`PairGeometry`; rollers: :data:`Rollers`.
    track: :data:`bunker.forces.track_element.TrackContact` (element geometry, grousers, surface).
    law: the terrain law's consts vector (:func:`bunker.forces.terrain_contact.terrain_consts`).
"""

History = namedtuple("History", "time sinkage deflection head_count")
"""Ring buffer of committed states for the delayed rates: times (HIST,) [s], sinkage and rubber deflection
(HIST, n_sides n_elements, 4) [m], and (head, count) (2,) int64."""

KernelState = namedtuple("KernelState", "committed_time committed trial history pair_active element_active")
"""The evolving state: committed time (1,) [s], committed and trial
:data:`bunker.forces.track_element.PointStates`, the :data:`History`, and the active pairs
(n_sides, n_elements, n_rollers) and elements (n_sides, n_elements) of the last residual (bool)."""

JacobianSteps = namedtuple("JacobianSteps", "position velocity terrain_velocity")
"""Difference steps of the contact Jacobian: positions [m, -], velocities [m/s] (roller pairs) and the
chord of the terrain block's velocity columns [m/s]."""

Triplets = namedtuple("Triplets", "rows cols vals")
"""Output buffers of the sparse Jacobian (int64, int64, float64; same capacity)."""


@njit(cache=True)
def ep_rotation(p, A):
    """Rotation matrix of Euler parameters p (Exudyn's EP2RotationMatrix) into A (3x3)."""
    e0, e1, e2, e3 = p[0], p[1], p[2], p[3]
    A[0, 0] = -2.0 * e2 * e2 - 2.0 * e3 * e3 + 1.0
    A[0, 1] = -2.0 * e0 * e3 + 2.0 * e1 * e2
    A[0, 2] = 2.0 * e0 * e2 + 2.0 * e1 * e3
    A[1, 0] = 2.0 * e0 * e3 + 2.0 * e1 * e2
    A[1, 1] = -2.0 * e1 * e1 - 2.0 * e3 * e3 + 1.0
    A[1, 2] = -2.0 * e0 * e1 + 2.0 * e2 * e3
    A[2, 0] = -2.0 * e0 * e2 + 2.0 * e1 * e3
    A[2, 1] = 2.0 * e0 * e1 + 2.0 * e2 * e3
    A[2, 2] = -2.0 * e1 * e1 - 2.0 * e2 * e2 + 1.0


@njit(cache=True)
def ep_G(p, G):
    """World matrix G(p) with omega_world = G p_dot (Exudyn's EP2G) into G (3x4)."""
    e0, e1, e2, e3 = p[0], p[1], p[2], p[3]
    G[0, 0] = -2.0 * e1
    G[0, 1] = 2.0 * e0
    G[0, 2] = -2.0 * e3
    G[0, 3] = 2.0 * e2
    G[1, 0] = -2.0 * e2
    G[1, 1] = 2.0 * e3
    G[1, 2] = 2.0 * e0
    G[1, 3] = -2.0 * e1
    G[2, 0] = -2.0 * e3
    G[2, 1] = -2.0 * e2
    G[2, 2] = 2.0 * e1
    G[2, 3] = 2.0 * e0


@njit(cache=True)
def _frame(q, qt, A, Aa, G, w):
    """Node rotation A, authors'-axes rotation Aa = A M, G matrix and world angular velocity w."""
    ep_rotation(q[3:7], A)
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += A[i, k] * M_AUTHORS[k, j]
            Aa[i, j] = s
    ep_G(q[3:7], G)
    for i in range(3):
        w[i] = G[i, 0] * qt[3] + G[i, 1] * qt[4] + G[i, 2] * qt[5] + G[i, 3] * qt[6]


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _add_load(G, r_node, r_pt, F, T, out, off):
    """Generalized forces of a force F applied at r_pt and a torque T (world) on an EP node at offset off."""
    l0 = r_pt[0] - r_node[0]
    l1 = r_pt[1] - r_node[1]
    l2 = r_pt[2] - r_node[2]
    m0 = l1 * F[2] - l2 * F[1] + T[0]
    m1 = l2 * F[0] - l0 * F[2] + T[1]
    m2 = l0 * F[1] - l1 * F[0] + T[2]
    for i in range(3):
        out[off + i] += F[i]
    for j in range(4):
        out[off + 3 + j] += G[0, j] * m0 + G[1, j] * m1 + G[2, j] * m2


NodeFrames = namedtuple("NodeFrames", "pos vel rot axes G omega")
"""Kinematics of a set of nodes (first index: node): coordinates (n, 7) and their rates (n, 7), the
rotation A (n, 3, 3), the authors' axes A M (n, 3, 3), the Euler-parameter matrix G (n, 3, 4) and the
world angular velocity (n, 3)."""

PairWork = namedtuple("PairWork", "vec mat")
"""Scratch of :func:`_pair_core`: vectors (64,) and matrices (2, 3, 3)."""


def node_frames(n: int) -> NodeFrames:
    """Uninitialised :data:`NodeFrames` for n nodes."""
    e = np.empty
    return NodeFrames(e((n, NC)), e((n, NC)), e((n, 3, 3)), e((n, 3, 3)), e((n, 3, 4)), e((n, 3)))


@njit(cache=True)
def _node_frames(n):
    e = np.empty
    return NodeFrames(e((n, NC)), e((n, NC)), e((n, 3, 3)), e((n, 3, 3)), e((n, 3, 4)), e((n, 3)))


@njit(cache=True, inline="always")
def _set_frame(frames, i, x, xt):
    """Node i of ``frames`` from its coordinates x (7,) and rates xt (7,)."""
    for c in range(NC):
        frames.pos[i, c] = x[c]
        frames.vel[i, c] = xt[c]
    _frame(frames.pos[i], frames.vel[i], frames.rot[i], frames.axes[i], frames.G[i], frames.omega[i])


@njit(cache=True, inline="always")
def _n_point(frames, i, pair, rN):
    """World position of the roller-contact point N of element node i into rN (3,)."""
    A = frames.rot[i]
    x = frames.pos[i]
    o = pair.roller_frame
    for j in range(3):
        rN[j] = x[j] + A[j, 0] * o[0] + A[j, 1] * o[1] + A[j, 2] * o[2]


@njit(cache=True, _nrt=False)
def _pair(x, xt, frames, pair, rollers, r, out, lin, work, rN):
    """Generalized forces (14: element then roller) of one roller-element pair; returns the window s.

    x, xt: (14,) coordinates and rates of the element node then the roller node; frames: a 2-node
    :data:`NodeFrames` scratch; rN: (3,) scratch; lin: friction linearisation control, see
    :func:`bunker.forces.roller.roller_contact`.
    """
    _set_frame(frames, 0, x[:NC], xt[:NC])
    _set_frame(frames, 1, x[NC:], xt[NC:])
    _n_point(frames, 0, pair, rN)
    return _pair_core(frames, 0, 1, rN, pair, rollers, r, out, work, lin)


@njit(cache=True, _nrt=False)
def _pair_core(frames, ie, ir, rN, pair, rollers, r, out, work, lin):
    """Load of the pair (element node ie, roller node ir of ``frames``, roller r of ``rollers``) from the
    precomputed frames and the N point rN; adds the 14 generalized forces to ``out``; returns the window s.

    work: :data:`PairWork` scratch.
    """
    qe = frames.pos[ie]
    qte = frames.vel[ie]
    Ne = frames.axes[ie]
    Ge = frames.G[ie]
    we = frames.omega[ie]
    qr = frames.pos[ir]
    qtr = frames.vel[ir]
    Cr = frames.axes[ir]
    Gr = frames.G[ir]
    wr = frames.omega[ir]
    R = rollers.radius[r]
    rc = rollers.contact[r]
    fr = rollers.friction
    pw = work.vec
    pm = work.mat
    rel = pw[0:3]
    for i in range(3):
        rel[i] = qr[i] - rN[i]
    dist2 = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]
    reach = R + pair.half_length + pair.reach_margin
    if dist2 > reach * reach:
        return 0.0
    lev = pw[3:6]
    for i in range(3):
        lev[i] = rN[i] - qe[i]
    vN = pw[6:9]
    _cross(we, lev, vN)
    dv = pw[9:12]
    for i in range(3):
        vN[i] += qte[i]
        dv[i] = qtr[i] - vN[i]
    d = pw[12:15]
    dd = pw[15:18]
    for j in range(3):
        d[j] = Ne[0, j] * rel[0] + Ne[1, j] * rel[1] + Ne[2, j] * rel[2]
        dd[j] = Ne[0, j] * dv[0] + Ne[1, j] * dv[1] + Ne[2, j] * dv[2]
    # quick rejection: outside both windows by > 20/kappa, or clearly above the roller
    kap = pair.window_kappa
    if abs(d[0]) - pair.half_length > pair.reach_margin or d[1] - R > pair.reach_margin:
        return 0.0
    Omega = wr[0] * Cr[0, 2] + wr[1] * Cr[1, 2] + wr[2] * Cr[2, 2]
    # relative rotation roller vs N: Rrel = Ne^T Cr = Rx(p1) Ry(p2) Rz(p3)
    Rrel = pm[0]
    for i in range(3):
        for j in range(3):
            Rrel[i, j] = Ne[0, i] * Cr[0, j] + Ne[1, i] * Cr[1, j] + Ne[2, i] * Cr[2, j]
    s02 = Rrel[0, 2]
    if s02 > 1.0:
        s02 = 1.0
    elif s02 < -1.0:
        s02 = -1.0
    p2 = math.asin(s02)
    p1 = math.atan2(-Rrel[1, 2], Rrel[2, 2])
    alpha = -p1
    beta = -p2
    # misalignment rates (docs/model.md §7.3)
    wrel_w = pw[18:21]
    for i in range(3):
        wrel_w[i] = wr[i] - we[i]
    wl = pw[21:24]  # relative angular velocity in roller (authors') axes, spin removed
    for j in range(3):
        wl[j] = Cr[0, j] * wrel_w[0] + Cr[1, j] * wrel_w[1] + Cr[2, j] * wrel_w[2]
    wl[2] = 0.0
    wt = pw[24:27]
    for i in range(3):
        wt[i] = -(Rrel[i, 0] * wl[0] + Rrel[i, 1] * wl[1])
    E = pm[1]
    rl.cardan_rate_matrix(alpha, beta, E)
    adot = E[0, 0] * wt[0] + E[0, 1] * wt[1] + E[0, 2] * wt[2]
    bdot = E[1, 0] * wt[0] + E[1, 1] * wt[1] + E[1, 2] * wt[2]
    F = pw[27:30]
    tau = pw[30:33]
    s = rl.roller_contact(
        d, dd, Omega, R, alpha, beta, adot, bdot, pair.half_length, kap, rc, fr, F, tau, lin
    )
    if s == 0.0:
        return 0.0
    # loads, N components -> world
    te = pw[33:36]
    te[0] = -tau[0]
    te[1] = -(tau[1] - d[0] * F[2])
    te[2] = -(tau[2] + d[0] * F[1])
    tr = pw[36:39]
    tr[0] = tau[0] - R * F[2]
    tr[1] = tau[1]
    tr[2] = R * F[0]
    Fw = pw[39:42]
    Tew = pw[42:45]
    Trw = pw[45:48]
    for i in range(3):
        Fw[i] = Ne[i, 0] * F[0] + Ne[i, 1] * F[1] + Ne[i, 2] * F[2]
        Tew[i] = Ne[i, 0] * te[0] + Ne[i, 1] * te[1] + Ne[i, 2] * te[2]
        Trw[i] = Ne[i, 0] * tr[0] + Ne[i, 1] * tr[1] + Ne[i, 2] * tr[2]
    mF = pw[48:51]
    for i in range(3):
        mF[i] = -Fw[i]
    _add_load(Ge, qe, rN, mF, Tew, out, 0)
    _add_load(Gr, qr, qr, Fw, Trw, out, NC)
    return s


@njit(cache=True, _nrt=False)
def _element_terrain(x, xt, model, e, consts, h, committed, delayed, k, trial, frames, work, out):
    """Generalized forces (7, added to ``out``) of the terrain load on element e (row k) at the node
    coordinates x and rates xt; writes row k of ``trial``; returns whether a point is in contact.

    frames: a 1-node :data:`NodeFrames` scratch; work: :data:`bunker.forces.track_element.ElementWork`.
    """
    _set_frame(frames, 0, x, xt)
    motion = te.ElementMotion(x, xt, frames.rot[0], frames.axes[0], frames.omega[0])
    load = te.element_contact(motion, model.track, e, consts, h, committed, delayed, k, trial, work)
    if load.in_contact:
        _add_load(frames.G[0], x, load.origin, load.force, load.torque, out, 0)
    return load.in_contact


@njit(cache=True)
def _delayed(tq, history, delayed):
    """Committed sinkage and rubber deflection at time tq into ``delayed`` (a
    :data:`bunker.forces.terrain_contact.DelayedState` of (n, 4) arrays; linear interpolation in the
    :data:`History`)."""
    hist_t = history.time
    hist_dZ = history.sinkage
    hist_dl = history.deflection
    head = history.head_count[0]
    count = history.head_count[1]
    dZd = delayed.sinkage
    dld = delayed.deflection
    # newest entry index = head - 1; walk back
    n = count
    idx_new = (head - 1) % HIST
    if n == 0:
        dZd[:] = 0.0
        dld[:] = 0.0
        return
    # find the first entry (from newest) with time <= tq
    i1 = idx_new
    for _ in range(n):
        if hist_t[i1] <= tq:
            break
        i1 = (i1 - 1) % HIST
    if hist_t[i1] > tq:  # older than the oldest entry: use the oldest
        dZd[:] = hist_dZ[i1]
        dld[:] = hist_dl[i1]
        return
    if i1 == idx_new:
        dZd[:] = hist_dZ[i1]
        dld[:] = hist_dl[i1]
        return
    i2 = (i1 + 1) % HIST
    t1, t2 = hist_t[i1], hist_t[i2]
    w = 0.0 if t2 <= t1 else (tq - t1) / (t2 - t1)
    dZd[:] = (1.0 - w) * hist_dZ[i1] + w * hist_dZ[i2]
    dld[:] = (1.0 - w) * hist_dl[i1] + w * hist_dl[i2]


@njit(cache=True)
def _effective_consts(tcon, h):
    """Terrain constants for a step of length h [s].

    The authors' rates are backward differences over a fixed delay d = 1 ms (docs/model.md §8.2). For
    h <= d the delayed value is interpolated in the committed history. For h > d the instant t - d lies
    inside the current step, where the state is the implicit unknown; interpolating there linearly
    between the committed state (t - h) and the current iterate (t) makes the difference
    (x(t) - x(t - d)) / d equal to (x(t) - x(t - h)) / h, so the law is evaluated with the committed
    value and the delay h.
    """
    if h <= tcon[tc.C_DELAY]:
        return tcon
    out = tcon.copy()
    out[tc.C_DELAY] = h
    return out


# Inlined copy (same source) of the per-pair function for the residual kernel below; the element's is
# :data:`bunker.forces.track_element.element_contact_inline`. A call of the non-inlined versions, with
# their many array arguments, costs about as much as a far-away element's whole evaluation (measured
# 0.44 -> 0.2 us per element).
_pair_core_inl = njit(inline="always")(_pair_core.py_func)


@njit(cache=True)
def _step_setup(t, model, state):
    """Time since the committed state h [s], the law's consts for it and the delayed states at t - delay."""
    h = t - state.committed_time[0]
    if h < 0.0:
        h = 0.0
    n = model.n_sides * model.n_elements
    delayed = tc.DelayedState(np.empty((n, tc.N_POINTS)), np.empty((n, tc.N_POINTS)))
    consts = _effective_consts(model.law, h)
    _delayed(t - consts[tc.C_DELAY], state.history, delayed)
    return h, consts, delayed


@njit(cache=True)
def kernel_force(t, q, qt, model, state, out):
    """Residual generalized forces of all contacts into ``out``; writes the trial states and active sets.

    Args:
        t: time [s]; q, qt: ODE2 coordinates (relative to ``model.reference``) and their rates.
        model: :data:`KernelModel`; state: :data:`KernelState` (trial states and active sets written).
        out: (n_coordinates,) generalized forces, overwritten.
    """
    h, consts, delayed = _step_setup(t, model, state)
    loc = np.empty(2 * NC)
    loc7 = np.empty(NC)
    work = te.element_work()
    pwork = PairWork(np.empty(64), np.empty((2, 3, 3)))
    lin0 = np.zeros(3)
    frames = _node_frames(model.n_sides * (model.n_elements + model.n_rollers))
    scratch = ForceWork(loc, loc7, work, pwork, lin0, frames, np.empty(3))
    _force_loops(q, qt, model, state, out, h, consts, delayed, scratch)


ForceWork = namedtuple("ForceWork", "pair_load element_load element pair lin frames n_point")
"""Scratch of :func:`_force_loops`: a pair's 14 and an element's 7 generalized forces, the
:data:`bunker.forces.track_element.ElementWork`, the :data:`PairWork`, the friction linearisation
control (3,), the :data:`NodeFrames` of every node and an N point (3,)."""


@njit(cache=True, _nrt=False)
def _force_loops(q, qt, model, state, out, h, consts, delayed, scratch):
    """The loops of :func:`kernel_force` over the nodes, pairs and elements (``scratch``:
    :data:`ForceWork`; the other arguments as :func:`kernel_force` and :func:`_step_setup` give them).

    Compiled without numba's reference counting (``_nrt=False``; numba refuses to compile an allocation
    here, so every array is one the caller owns): taking the arrays of the bundles apart per pair and
    element cost an atomic increment and decrement each.
    """
    loc, loc7, work, pwork, lin0, frames, rN = scratch
    out[:] = 0.0
    ne = model.n_elements
    nr = model.n_rollers
    nn = ne + nr
    ref = model.reference
    pair = model.pair
    ntot = model.n_sides * nn
    for n in range(ntot):
        for c in range(NC):
            frames.pos[n, c] = q[n * NC + c] + ref[n * NC + c]
            frames.vel[n, c] = qt[n * NC + c]
        _frame(frames.pos[n], frames.vel[n], frames.rot[n], frames.axes[n], frames.G[n], frames.omega[n])
    X = frames.pos
    state.pair_active[:, :, :] = False
    for s in range(model.n_sides):
        base = s * nn
        for e in range(ne):
            ie = base + e
            oe = ie * NC
            _n_point(frames, ie, pair, rN)
            for r in range(nr):
                ir = base + ne + r
                dx = X[ir, 0] - rN[0]
                dy = X[ir, 1] - rN[1]
                dz = X[ir, 2] - rN[2]
                reach = model.rollers.radius[r] + pair.half_length + pair.reach_margin
                if dx * dx + dy * dy + dz * dz > reach * reach:
                    continue
                orr = ir * NC
                loc[:] = 0.0
                sw = _pair_core_inl(frames, ie, ir, rN, pair, model.rollers, r, loc, pwork, lin0)
                state.pair_active[s, e, r] = sw != 0.0
                if sw != 0.0:
                    for c in range(NC):
                        out[oe + c] += loc[c]
                        out[orr + c] += loc[NC + c]
            k = s * ne + e
            motion = te.ElementMotion(
                frames.pos[ie], frames.vel[ie], frames.rot[ie], frames.axes[ie], frames.omega[ie]
            )
            load = te.element_contact_inline(
                motion, model.track, e, consts, h, state.committed, delayed, k, state.trial, work
            )
            state.element_active[s, e] = load.in_contact
            if load.in_contact:
                loc7[:] = 0.0
                _add_load(frames.G[ie], frames.pos[ie], load.origin, load.force, load.torque, loc7, 0)
                for c in range(NC):
                    out[oe + c] += loc7[c]
    # guard: never hand NaN/inf to Exudyn (EXUDYN_NOTES pitfall 13): a huge finite residual instead
    for i in range(out.shape[0]):
        if not math.isfinite(out[i]):
            out[i] = 1e30


@njit(cache=True)
def kernel_jacobian(t, q, qt, fq, fqt, model, state, steps, triplets):
    """Sparse LHS Jacobian fq*K + fqt*D (K = -df/dq, D = -df/dq_t) of the contact forces, as triplets.

    Forward differences of the local pair / element functions over their own 14 / 7 coordinates, on the
    pairs and elements active in the last residual (``state``).

    Args:
        t: time [s]; q, qt: ODE2 coordinates (relative to ``model.reference``) and their rates.
        fq, fqt: Exudyn's factors of the position and velocity parts.
        model: :data:`KernelModel`; state: :data:`KernelState` (its trial states are not touched).
        steps: :data:`JacobianSteps`; triplets: :data:`Triplets` output buffers.

    Returns:
        the number of triplets written.
    """
    h, consts, delayed = _step_setup(t, model, state)
    n = model.n_sides * model.n_elements
    jw = JacobianWork(
        np.empty(2 * NC), np.empty(2 * NC), np.empty(2 * NC), np.empty(2 * NC), np.empty(2 * NC, np.int64),
        te.PointStates(
            np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4)),
            np.empty((n, 4)), np.empty((n, 4)),
        ),
        np.zeros(3), PairWork(np.empty(64), np.empty((2, 3, 3))), _node_frames(2), np.empty(3),
        te.element_work(),
    )  # fmt: skip
    return _jacobian_loops(q, qt, fq, fqt, model, state, steps, triplets, h, consts, delayed, jw)


JacobianWork = namedtuple("JacobianWork", "x xt f0 f1 index trial lin pair frames n_point element")
"""Scratch of :func:`_jacobian_loops`: a pair's coordinates, rates, unperturbed and perturbed
generalized forces (14,) and their coordinate indices (14,) int64, the trial
:data:`bunker.forces.track_element.PointStates` the differences write, the friction linearisation
control (3,), the :data:`PairWork`, a 2-node :data:`NodeFrames`, an N point (3,) and the
:data:`bunker.forces.track_element.ElementWork`."""


@njit(cache=True, _nrt=False)
def _jacobian_loops(q, qt, fq, fqt, model, state, steps, triplets, h, consts, delayed, jw):
    """The loops of :func:`kernel_jacobian` over the active pairs and elements (``jw``:
    :data:`JacobianWork`); compiled without reference counting as :func:`_force_loops`."""
    x, xt, f0, f1, idx, scratch, lin, pwork, frames, rN, work = jw
    ne = model.n_elements
    nr = model.n_rollers
    nn = ne + nr
    ref = model.reference
    rows = triplets.rows
    cols = triplets.cols
    vals = triplets.vals
    cnt = 0
    fr = model.rollers.friction
    for s in range(model.n_sides):
        base = s * nn
        for e in range(ne):
            oe = (base + e) * NC
            for r in range(nr):
                if not state.pair_active[s, e, r]:
                    continue
                orr = (base + ne + r) * NC
                for c in range(NC):
                    x[c] = q[oe + c] + ref[oe + c]
                    xt[c] = qt[oe + c]
                    x[NC + c] = q[orr + c] + ref[orr + c]
                    xt[NC + c] = qt[orr + c]
                    idx[c] = oe + c
                    idx[NC + c] = orr + c
                f0[:] = 0.0
                lin[0] = 0.0
                _pair(x, xt, frames, model.pair, model.rollers, r, f0, lin, pwork, rN)
                if model.rollers.contact[r, rl.RC_VISCOUS] < 0.5:  # friction: slope max(tangent, secant)
                    lin[2] = rl.stribeck_iteration_slope(lin[1], fr)
                    lin[0] = 1.0
                # one evaluation per column: perturb q by fq*eps and q_t by fqt*eps together, so that
                # (f1 - f0)/eps = fq df/dq + fqt df/dq_t (the combination Exudyn asks for)
                eps = steps.velocity / fqt if fqt > 0.0 else steps.position / fq
                for j in range(2 * NC):
                    keep = x[j]
                    keepv = xt[j]
                    x[j] = keep + fq * eps
                    xt[j] = keepv + fqt * eps
                    f1[:] = 0.0
                    _pair(x, xt, frames, model.pair, model.rollers, r, f1, lin, pwork, rN)
                    x[j] = keep
                    xt[j] = keepv
                    for i in range(2 * NC):
                        v = -(f1[i] - f0[i]) / eps
                        if v != 0.0:
                            rows[cnt] = idx[i]
                            cols[cnt] = idx[j]
                            vals[cnt] = v
                            cnt += 1
            if not state.element_active[s, e]:
                continue
            k = s * ne + e
            for c in range(NC):
                x[c] = q[oe + c] + ref[oe + c]
                xt[c] = qt[oe + c]
            f0[:NC] = 0.0
            _element_terrain(
                x[:NC], xt[:NC], model, e, consts, h, state.committed, delayed, k, scratch, frames, work,
                f0[:NC],
            )  # fmt: skip
            eps = steps.terrain_velocity / fqt if fqt > 0.0 else steps.position / fq
            for j in range(NC):
                keep = x[j]
                keepv = xt[j]
                x[j] = keep + fq * eps
                xt[j] = keepv + fqt * eps
                f1[:NC] = 0.0
                _element_terrain(
                    x[:NC], xt[:NC], model, e, consts, h, state.committed, delayed, k, scratch, frames,
                    work, f1[:NC],
                )  # fmt: skip
                x[j] = keep
                xt[j] = keepv
                for i in range(NC):
                    v = -(f1[i] - f0[i]) / eps
                    if v != 0.0:
                        rows[cnt] = oe + i
                        cols[cnt] = oe + j
                        vals[cnt] = v
                        cnt += 1
    return cnt


class ContactKernel:
    """Holds the kernel's model and states; its methods are the GenericODE2 user functions.

    Args:
        vehicle: the :class:`bunker.spec.VehicleSpec`.
        terrain: the :class:`bunker.spec.TerrainSpec`.
        ref: reference ODE2 coordinates of the GenericODE2's nodes (local order) [m, -].
        n_sides: number of tracks (2; 1 for a single-track rig).

    Attributes:
        model: the :data:`KernelModel` (static); state: the :data:`KernelState` (committed and trial
            contact states, history, active sets).
        steps: the Jacobian's :data:`JacobianSteps`.
        n_force, n_jac: calls of :meth:`force` and :meth:`jacobian`.
        t_force, t_jac: wall time in the numba kernels :func:`kernel_force`, :func:`kernel_jacobian` [s].
        t_force_call, t_jac_call: wall time of the whole callbacks (Python side, kernel included) [s].
        t_matrix: wall time building the Jacobian's MatrixContainer (part of t_jac_call) [s].
    """

    def __init__(self, vehicle, terrain, ref: np.ndarray, n_sides: int = 2):
        self.model = kernel_model(vehicle, terrain, ref, n_sides)
        npt = n_sides * vehicle.track.n
        self.state = KernelState(
            committed_time=np.zeros(1),
            committed=te.point_states(npt),
            trial=te.point_states(npt),
            history=History(
                time=np.zeros(HIST),
                sinkage=np.zeros((HIST, npt, tc.N_POINTS)),
                deflection=np.zeros((HIST, npt, tc.N_POINTS)),
                head_count=np.array([1, 1], dtype=np.int64),  # entry 0: t = 0, all zero
            ),
            pair_active=np.zeros((n_sides, self.model.n_elements, self.model.n_rollers), dtype=np.bool_),
            element_active=np.zeros((n_sides, self.model.n_elements), dtype=np.bool_),
        )
        self.ncoord = n_sides * (self.model.n_elements + self.model.n_rollers) * NC
        self._f = np.zeros(self.ncoord)
        cap = 200_000
        self._triplets = Triplets(np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros(cap))
        self.steps = JacobianSteps(
            position=1e-8,
            velocity=1e-7,
            terrain_velocity=vehicle.terrain_contact.jacobian_velocity_chord,
        )
        self.n_force = 0
        self.n_jac = 0
        # wall-clock accumulators [s] (time.perf_counter; about 0.1 us per reading, cheap next to the
        # kernel's 0.1-1 ms): the numba kernels alone, the whole callbacks (argument conversion,
        # kernel, result), and the MatrixContainer built from the Jacobian triplets
        self.t_force = 0.0
        self.t_force_call = 0.0
        self.t_jac = 0.0
        self.t_jac_call = 0.0
        self.t_matrix = 0.0

    @property
    def P_c(self) -> np.ndarray:
        """Committed pressure of every point (n_sides n_elements, 4) [Pa]."""
        return self.state.committed.pressure

    @property
    def dZ_c(self) -> np.ndarray:
        """Committed soil sinkage of every point (n_sides n_elements, 4) [m]."""
        return self.state.committed.sinkage

    @property
    def residual(self) -> np.ndarray:
        """The contact generalized forces of the last :meth:`force` call (node order, NC per node)."""
        return self._f

    # Exudyn user functions -------------------------------------------------------------------
    def force(self, mbs, t, itemNumber, q, q_t):  # noqa: N803 (Exudyn's argument names)
        t_in = time.perf_counter()
        self.n_force += 1
        q = np.asarray(q)
        q_t = np.asarray(q_t)
        t_k = time.perf_counter()
        kernel_force(t, q, q_t, self.model, self.state, self._f)
        t_out = time.perf_counter()
        self.t_force += t_out - t_k
        self.t_force_call += t_out - t_in
        return self._f

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):  # noqa: N803
        t_in = time.perf_counter()
        import exudyn as exu

        self.n_jac += 1
        q = np.asarray(q)
        q_t = np.asarray(q_t)
        t_k = time.perf_counter()
        n = kernel_jacobian(t, q, q_t, fODE2, fODE2_t, self.model, self.state, self.steps, self._triplets)
        t_m = time.perf_counter()
        mc = exu.MatrixContainer()
        trip = np.empty((max(n, 1), 3))
        if n:
            trip[:, 0] = self._triplets.rows[:n]
            trip[:, 1] = self._triplets.cols[:n]
            trip[:, 2] = self._triplets.vals[:n]
        else:
            trip[0] = (0.0, 0.0, 0.0)
        mc.SetWithSparseMatrix(trip, self.ncoord, self.ncoord, False)
        t_out = time.perf_counter()
        self.t_jac += t_m - t_k
        self.t_matrix += t_out - t_m
        self.t_jac_call += t_out - t_in
        return mc

    def commit(self, t: float) -> None:
        """Accept the trial states of the last residual (called once per accepted step)."""
        st = self.state
        st.committed_time[0] = t
        for c, tr in zip(st.committed, st.trial, strict=True):
            c[:] = tr
        hist = st.history
        head, count = int(hist.head_count[0]), int(hist.head_count[1])
        hist.time[head] = t
        hist.sinkage[head] = st.trial.sinkage
        hist.deflection[head] = st.trial.deflection
        hist.head_count[0] = (head + 1) % HIST
        hist.head_count[1] = min(count + 1, HIST)

    def grouser_sinkage(self, side: int, element: int) -> float:
        """Mean committed soil sinkage at the grouser points of one element [m]."""
        k = side * self.model.n_elements + element
        return float(0.5 * (self.dZ_c[k, 2] + self.dZ_c[k, 3]))


def kernel_model(vehicle, terrain, ref: np.ndarray, n_sides: int = 2) -> KernelModel:
    """The :data:`KernelModel` of a vehicle on a terrain (the contact constants both models use).

    Args:
        vehicle: the :class:`bunker.spec.VehicleSpec`; terrain: the :class:`bunker.spec.TerrainSpec`.
        ref: reference ODE2 coordinates of the GenericODE2's nodes (local order) [m, -].
        n_sides: number of tracks.
    """
    tr = vehicle.track
    kappa = float(vehicle.roller_window_kappa)
    return KernelModel(
        n_sides=int(n_sides),
        n_elements=int(tr.n),
        n_rollers=len(vehicle.rollers),
        reference=np.ascontiguousarray(ref, dtype=float),
        pair=PairGeometry(
            roller_frame=np.ascontiguousarray(tr.roller_frame_N, dtype=float),
            half_length=tr.element_length / 2,
            window_kappa=kappa,
            reach_margin=rl.WINDOW_REACH / kappa,
        ),
        rollers=Rollers(
            radius=np.array([r.radius for r in vehicle.rollers]),
            contact=np.stack(
                [rl.contact_params(vehicle.roller_contact_types[r.contact]) for r in vehicle.rollers]
            ),
            friction=rl.friction_params(vehicle.friction),
        ),
        track=te.track_contact(vehicle, terrain),
        law=te.law_consts(vehicle),
    )
