"""The one adapter between Exudyn and the contact force laws.

All roller-track pairs (8 rollers x N elements per side) and all track-terrain contacts (N elements
per side, 4 points each) are evaluated by one numba kernel inside one ``ObjectGenericODE2`` that
spans every track-element and roller node (Euler-parameter nodes, 7 coordinates each). Exudyn calls
:meth:`ContactKernel.force` once per Newton residual and :meth:`ContactKernel.jacobian` once per
Jacobian; never one Python callback per contact point.

* Kinematics: node coordinates -> frames N (roller contact) and S (ground contact) in the authors'
  axis convention (x along, y inner normal, z lateral), which is what the laws in
  :mod:`bunker.forces` expect.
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

import numpy as np
from numba import njit

from bunker.forces import roller as rl
from bunker.forces import surface as sf
from bunker.forces import terrain_contact as tc

NC = 7  # coordinates per Euler-parameter node
HIST = 64  # length of the committed-state history for the delayed rates

# geometry vector indices
G_LE, G_HALF, G_KAPPA, G_NX, G_NY, G_NZ, G_SX, G_SY, G_SZ, G_HG = range(10)
N_GEO = 10

M_AUTH = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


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
                s += A[i, k] * M_AUTH_NB[k, j]
            Aa[i, j] = s
    ep_G(q[3:7], G)
    for i in range(3):
        w[i] = G[i, 0] * qt[3] + G[i, 1] * qt[4] + G[i, 2] * qt[5] + G[i, 3] * qt[6]


M_AUTH_NB = M_AUTH.copy()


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


@njit(cache=True)
def _pair(qe, qte, qr, qtr, geo, R, rc, fr, out, lin, pw, pm, fm, fv):
    """Generalized forces (14: element then roller) of one roller-element pair; returns the window s.

    lin: friction linearisation control, see :func:`bunker.forces.roller.roller_contact`.
    pw, pm: pair scratch; fm (4, 3, 3), fv (4, 3) and the G blocks in fm-sized scratch: frame scratch.
    """
    Ae = fm[0]
    Ne = fm[1]
    Ar = fm[2]
    Cr = fm[3]
    Ge = fv[0:3, :]
    Gr = fv[3:6, :]
    we = fv[6, 0:3]
    wr = fv[7, 0:3]
    rN = fv[8, 0:3]
    _frame(qe, qte, Ae, Ne, Ge, we)
    _frame(qr, qtr, Ar, Cr, Gr, wr)
    for i in range(3):
        rN[i] = qe[i] + Ae[i, 0] * geo[G_NX] + Ae[i, 1] * geo[G_NY] + Ae[i, 2] * geo[G_NZ]
    return _pair_core(qe, qte, Ne, Ge, we, rN, qr, qtr, Cr, Gr, wr, geo, R, rc, fr, out, pw, pm, lin)


@njit(cache=True)
def _pair_core(qe, qte, Ne, Ge, we, rN, qr, qtr, Cr, Gr, wr, geo, R, rc, fr, out, pw, pm, lin):
    """Pair load from precomputed frames (element: N axes Ne, G, omega, N point; roller: axes Cr, G, omega).

    pw (64,) and pm (2, 3, 3) are scratch.
    """
    rel = pw[0:3]
    for i in range(3):
        rel[i] = qr[i] - rN[i]
    dist2 = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]
    reach = R + geo[G_HALF] + 0.02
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
    kap = geo[G_KAPPA]
    if abs(d[0]) - geo[G_HALF] > 20.0 / kap or d[1] - R > 20.0 / kap:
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
    s = rl.roller_contact(d, dd, Omega, R, alpha, beta, adot, bdot, geo[G_HALF], kap, rc, fr, F, tau, lin)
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


@njit(cache=True)
def _element_terrain(
    qe,
    qte,
    geo,
    gr,
    tcon,
    tf,
    soils,
    h,
    jx_n,
    jz_n,
    vx_n,
    vz_n,
    dZd,
    dld,
    out,
    jx_o,
    jz_o,
    vx_o,
    vz_o,
    dZ_o,
    dl_o,
    P_o,
    fm,
    fv,
    wk,
    soil,
):
    """Generalized forces (7) of the terrain load on one element; writes the trial states (4 points).

    fm (4, 3, 3), fv (9, 4), wk (48,), soil (4, 9): scratch (no allocation per call).
    """
    Ae = fm[0]
    Sa = fm[1]
    Ge = fv[0:3, :]
    we = fv[6, 0:3]
    _frame(qe, qte, Ae, Sa, Ge, we)
    return _element_terrain_core_inl(
        qe,
        qte,
        Ae,
        Sa,
        Ge,
        we,
        geo,
        gr,
        tcon,
        tf,
        soils,
        h,
        jx_n,
        jz_n,
        vx_n,
        vz_n,
        dZd,
        dld,
        out,
        jx_o,
        jz_o,
        vx_o,
        vz_o,
        dZ_o,
        dl_o,
        P_o,
        wk,
        soil,
    )


@njit(cache=True)
def _element_terrain_core(
    qe,
    qte,
    Ae,
    Sa,
    Ge,
    we,
    geo,
    gr,
    tcon,
    tf,
    soils,
    h,
    jx_n,
    jz_n,
    vx_n,
    vz_n,
    dZd,
    dld,
    out,
    jx_o,
    jz_o,
    vx_o,
    vz_o,
    dZ_o,
    dl_o,
    P_o,
    wk,
    soil,
):
    """Terrain load from precomputed frames; wk (48,) and soil (4, 9) are scratch."""
    rS = wk[36:39]
    for i in range(3):
        rS[i] = qe[i] + Ae[i, 0] * geo[G_SX] + Ae[i, 1] * geo[G_SY] + Ae[i, 2] * geo[G_SZ]
    # quick rejection: S origin far above the ground (the points are within 0.2 m of it)
    zg, _ = sf.query(rS[0], rS[1], tf, soils)
    has = gr[0] > 0.5
    sigma = wk[0:4]
    vx = wk[4:8]
    vz = wk[8:12]
    cos_theta = Sa[2, 1]
    if cos_theta < 1e-6:
        cos_theta = 1e-6
    hg = geo[G_HG]
    any_contact = False
    far = rS[2] - zg > 0.25
    o = wk[12:15]
    P = wk[15:18]
    lev = wk[18:21]
    vP = wk[21:24]
    for k in range(4):
        m = k % 2
        zm = 0.0375 if m == 0 else 0.1125
        if k < 2:
            o[0] = gr[1]
            o[1] = 0.0
        else:
            o[0] = gr[2]
            o[1] = -hg
        o[2] = zm
        for i in range(3):
            P[i] = rS[i] + Sa[i, 0] * o[0] + Sa[i, 1] * o[1] + Sa[i, 2] * o[2]
            lev[i] = P[i] - qe[i]
        _cross(we, lev, vP)
        for i in range(3):
            vP[i] += qte[i]
        vx[k] = vP[0] * Sa[0, 0] + vP[1] * Sa[1, 0] + vP[2] * Sa[2, 0]
        vz[k] = vP[0] * Sa[0, 2] + vP[1] * Sa[1, 2] + vP[2] * Sa[2, 2]
        if far:
            sigma[k] = -1.0
            soil[k, :] = soils[soils.shape[0] - 1, :]
            continue
        z, isoil = sf.query(P[0], P[1], tf, soils)
        sigma[k] = z - P[2]
        for c in range(9):
            soil[k, c] = soils[isoil, c]
        if sigma[k] > 0.0 and (k < 2 or has):
            any_contact = True
    if not any_contact:
        # no point below the surface: the law reduces to the exact decay of the shear state
        # (docs/model.md §8.3)
        decay = math.exp(-tcon[tc.C_KAPPA_J] * h)
        for k in range(4):
            jx_o[k] = jx_n[k] * decay
            jz_o[k] = jz_n[k] * decay
            vx_o[k] = vx[k]
            vz_o[k] = vz[k]
            dZ_o[k] = 0.0
            dl_o[k] = 0.0
            P_o[k] = 0.0
        return False
    QM = wk[24:30]
    QM[:] = 0.0
    tc.element_terrain_load(
        sigma,
        cos_theta,
        vx,
        vz,
        soil,
        has,
        gr[1],
        gr[2],
        gr[3],
        gr[4] > 0.5,
        gr[5] > 0.5,
        tcon,
        h,
        jx_n,
        jz_n,
        vx_n,
        vz_n,
        dZd,
        dld,
        QM,
        jx_o,
        jz_o,
        dZ_o,
        dl_o,
        P_o,
    )
    for k in range(4):
        vx_o[k] = vx[k]
        vz_o[k] = vz[k]
    F = wk[30:33]
    T = wk[33:36]
    for i in range(3):
        F[i] = -(Sa[i, 0] * QM[0] + Sa[i, 1] * QM[1] + Sa[i, 2] * QM[2])
        T[i] = -(Sa[i, 0] * QM[3] + Sa[i, 1] * QM[4] + Sa[i, 2] * QM[5])
    _add_load(Ge, qe, rS, F, T, out, 0)
    return True


@njit(cache=True)
def _delayed(tq, hist_t, hist_dZ, hist_dl, head, count, dZd, dld):
    """Committed sinkage and rubber deflection at time tq (linear interpolation in the history)."""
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


# Inlined copies (same source) of the per-pair and per-element functions for the kernels below: a call
# of the non-inlined versions, with their ~20-30 array arguments, costs about as much as a far-away
# element's whole evaluation (measured 0.44 -> 0.2 us per element).
_pair_core_inl = njit(inline="always")(_pair_core.py_func)
_element_terrain_core_inl = njit(inline="always")(_element_terrain_core.py_func)


@njit(cache=True)
def kernel_force(
    t,
    q,
    qt,
    ref,
    nsides,
    ne,
    nr,
    geo,
    R,
    rc,
    fr,
    gr,
    tcon,
    tf,
    soils,
    st_t,
    jx_c,
    jz_c,
    vx_c,
    vz_c,
    hist_t,
    hist_dZ,
    hist_dl,
    hist_hc,
    jx_tr,
    jz_tr,
    vx_tr,
    vz_tr,
    dZ_tr,
    dl_tr,
    P_tr,
    pair_active,
    elem_active,
    out,
):
    """Residual generalized forces of all contacts; writes trial states and the active sets."""
    out[:] = 0.0
    nn = ne + nr
    h = t - st_t[0]
    if h < 0.0:
        h = 0.0
    dZd_all = np.empty((nsides * ne, 4))
    dld_all = np.empty((nsides * ne, 4))
    tcon = _effective_consts(tcon, h)
    _delayed(t - tcon[tc.C_DELAY], hist_t, hist_dZ, hist_dl, hist_hc[0], hist_hc[1], dZd_all, dld_all)
    loc = np.empty(2 * NC)
    loc7 = np.empty(NC)
    wk = np.empty(48)
    soilw = np.empty((4, 9))
    pw = np.empty(64)
    pm = np.empty((2, 3, 3))
    lin0 = np.zeros(3)
    ntot = nsides * nn
    X = np.empty((ntot, NC))
    XT = np.empty((ntot, NC))
    A = np.empty((ntot, 3, 3))
    Aa = np.empty((ntot, 3, 3))
    GG = np.empty((ntot, 3, 4))
    W = np.empty((ntot, 3))
    for n in range(ntot):
        for c in range(NC):
            X[n, c] = q[n * NC + c] + ref[n * NC + c]
            XT[n, c] = qt[n * NC + c]
        _frame(X[n], XT[n], A[n], Aa[n], GG[n], W[n])
    rN = np.empty(3)
    pair_active[:, :, :] = False
    for s in range(nsides):
        base = s * nn
        for e in range(ne):
            ie = base + e
            oe = ie * NC
            for i in range(3):
                rN[i] = X[ie, i] + A[ie, i, 0] * geo[G_NX] + A[ie, i, 1] * geo[G_NY] + A[ie, i, 2] * geo[G_NZ]
            for r in range(nr):
                ir = base + ne + r
                dx = X[ir, 0] - rN[0]
                dy = X[ir, 1] - rN[1]
                dz = X[ir, 2] - rN[2]
                reach = R[r] + geo[G_HALF] + 0.02
                if dx * dx + dy * dy + dz * dz > reach * reach:
                    continue
                orr = ir * NC
                loc[:] = 0.0
                sw = _pair_core_inl(
                    X[ie],
                    XT[ie],
                    Aa[ie],
                    GG[ie],
                    W[ie],
                    rN,
                    X[ir],
                    XT[ir],
                    Aa[ir],
                    GG[ir],
                    W[ir],
                    geo,
                    R[r],
                    rc[r],
                    fr,
                    loc,
                    pw,
                    pm,
                    lin0,
                )
                pair_active[s, e, r] = sw != 0.0
                if sw != 0.0:
                    for c in range(NC):
                        out[oe + c] += loc[c]
                        out[orr + c] += loc[NC + c]
            loc7[:] = 0.0
            k = s * ne + e
            act = _element_terrain_core_inl(
                X[ie],
                XT[ie],
                A[ie],
                Aa[ie],
                GG[ie],
                W[ie],
                geo,
                gr[e],
                tcon,
                tf,
                soils,
                h,
                jx_c[k],
                jz_c[k],
                vx_c[k],
                vz_c[k],
                dZd_all[k],
                dld_all[k],
                loc7,
                jx_tr[k],
                jz_tr[k],
                vx_tr[k],
                vz_tr[k],
                dZ_tr[k],
                dl_tr[k],
                P_tr[k],
                wk,
                soilw,
            )
            elem_active[s, e] = act
            if act:
                for c in range(NC):
                    out[oe + c] += loc7[c]
    # guard: never hand NaN/inf to Exudyn (EXUDYN_NOTES pitfall 13): a huge finite residual instead
    for i in range(out.shape[0]):
        if not math.isfinite(out[i]):
            out[i] = 1e30


@njit(cache=True)
def kernel_jacobian(
    t,
    q,
    qt,
    ref,
    fq,
    fqt,
    nsides,
    ne,
    nr,
    geo,
    R,
    rc,
    fr,
    gr,
    tcon,
    tf,
    soils,
    st_t,
    jx_c,
    jz_c,
    vx_c,
    vz_c,
    hist_t,
    hist_dZ,
    hist_dl,
    hist_hc,
    pair_active,
    elem_active,
    eps_q,
    eps_v,
    eps_vt,
    rows,
    cols,
    vals,
):
    """Sparse LHS Jacobian fq*K + fqt*D (K = -df/dq, D = -df/dq_t) of the contact forces, as triplets.

    Forward differences of the local pair / element functions over their own 14 / 7 coordinates.
    Returns the number of triplets written.
    """
    nn = ne + nr
    h = t - st_t[0]
    if h < 0.0:
        h = 0.0
    dZd_all = np.empty((nsides * ne, 4))
    dld_all = np.empty((nsides * ne, 4))
    tcon = _effective_consts(tcon, h)
    _delayed(t - tcon[tc.C_DELAY], hist_t, hist_dZ, hist_dl, hist_hc[0], hist_hc[1], dZd_all, dld_all)
    cnt = 0
    x = np.empty(2 * NC)
    xt = np.empty(2 * NC)
    f0 = np.empty(2 * NC)
    f1 = np.empty(2 * NC)
    idx = np.empty(2 * NC, np.int64)
    s4 = np.empty((7, 4))  # scratch states
    lin = np.zeros(3)
    pw = np.empty(64)
    pm = np.empty((2, 3, 3))
    fm = np.empty((4, 3, 3))
    fv = np.empty((9, 4))
    wk = np.empty(48)
    soilw = np.empty((4, 9))
    for s in range(nsides):
        base = s * nn
        for e in range(ne):
            oe = (base + e) * NC
            for r in range(nr):
                if not pair_active[s, e, r]:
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
                _pair(x[:NC], xt[:NC], x[NC:], xt[NC:], geo, R[r], rc[r], fr, f0, lin, pw, pm, fm, fv)
                if rc[r, rl.RC_VISCOUS] < 0.5:  # friction: iteration slope max(tangent, secant)
                    lin[2] = rl.stribeck_iteration_slope(lin[1], fr)
                    lin[0] = 1.0
                # one evaluation per column: perturb q by fq*eps and q_t by fqt*eps together, so that
                # (f1 - f0)/eps = fq df/dq + fqt df/dq_t (the combination Exudyn asks for)
                eps = eps_v / fqt if fqt > 0.0 else eps_q / fq
                for j in range(2 * NC):
                    keep = x[j]
                    keepv = xt[j]
                    x[j] = keep + fq * eps
                    xt[j] = keepv + fqt * eps
                    f1[:] = 0.0
                    _pair(x[:NC], xt[:NC], x[NC:], xt[NC:], geo, R[r], rc[r], fr, f1, lin, pw, pm, fm, fv)
                    x[j] = keep
                    xt[j] = keepv
                    for i in range(2 * NC):
                        v = -(f1[i] - f0[i]) / eps
                        if v != 0.0:
                            rows[cnt] = idx[i]
                            cols[cnt] = idx[j]
                            vals[cnt] = v
                            cnt += 1
            if not elem_active[s, e]:
                continue
            k = s * ne + e
            for c in range(NC):
                x[c] = q[oe + c] + ref[oe + c]
                xt[c] = qt[oe + c]
            f0[:NC] = 0.0
            _element_terrain(
                x[:NC],
                xt[:NC],
                geo,
                gr[e],
                tcon,
                tf,
                soils,
                h,
                jx_c[k],
                jz_c[k],
                vx_c[k],
                vz_c[k],
                dZd_all[k],
                dld_all[k],
                f0[:NC],
                s4[0],
                s4[1],
                s4[2],
                s4[3],
                s4[4],
                s4[5],
                s4[6],
                fm,
                fv,
                wk,
                soilw,
            )
            eps = eps_vt / fqt if fqt > 0.0 else eps_q / fq
            for j in range(NC):
                keep = x[j]
                keepv = xt[j]
                x[j] = keep + fq * eps
                xt[j] = keepv + fqt * eps
                f1[:NC] = 0.0
                _element_terrain(
                    x[:NC],
                    xt[:NC],
                    geo,
                    gr[e],
                    tcon,
                    tf,
                    soils,
                    h,
                    jx_c[k],
                    jz_c[k],
                    vx_c[k],
                    vz_c[k],
                    dZd_all[k],
                    dld_all[k],
                    f1[:NC],
                    s4[0],
                    s4[1],
                    s4[2],
                    s4[3],
                    s4[4],
                    s4[5],
                    s4[6],
                    fm,
                    fv,
                    wk,
                    soilw,
                )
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
    """Holds the kernel constants and states; its methods are the GenericODE2 user functions.

    Args:
        vehicle: the :class:`bunker.spec.VehicleSpec`.
        terrain: the :class:`bunker.spec.TerrainSpec`.
        ref: reference ODE2 coordinates of the GenericODE2's nodes (local order) [m, -].
        n_sides: number of tracks (2; 1 for a single-track rig).

    Attributes:
        n_force, n_jac: calls of :meth:`force` and :meth:`jacobian`.
        t_force, t_jac: wall time in the numba kernels :func:`kernel_force`, :func:`kernel_jacobian` [s].
        t_force_call, t_jac_call: wall time of the whole callbacks (Python side, kernel included) [s].
        t_matrix: wall time building the Jacobian's MatrixContainer (part of t_jac_call) [s].
    """

    def __init__(self, vehicle, terrain, ref: np.ndarray, n_sides: int = 2):
        tr = vehicle.track
        self.nsides = n_sides
        self.ne = tr.n
        self.nr = len(vehicle.rollers)
        self.ref = np.ascontiguousarray(ref, dtype=float)
        geo = np.zeros(N_GEO)
        geo[G_LE] = tr.element_length
        geo[G_HALF] = tr.element_length / 2
        geo[G_KAPPA] = vehicle.roller_window_kappa
        geo[G_NX : G_NZ + 1] = tr.roller_frame_N
        geo[G_SX : G_SZ + 1] = tr.ground_frame_S
        geo[G_HG] = tr.grouser_height
        self.geo = geo
        self.R = np.array([r.radius for r in vehicle.rollers])
        self.rc = np.stack(
            [rl.contact_params(vehicle.roller_contact_types[r.contact]) for r in vehicle.rollers]
        )
        self.fr = rl.friction_params(vehicle.friction)
        self.gr = np.stack(
            [tr.grouser_has, tr.grouser_cm1, tr.grouser_cm2, tr.grouser_lg, tr.grouser_fr, tr.grouser_fl],
            axis=1,
        ).astype(float)
        t = vehicle.terrain_contact
        self.tcon = tc.terrain_consts(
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
        self.tf, self.soils = sf.terrain_arrays(terrain)
        npt = n_sides * self.ne
        z = lambda: np.zeros((npt, 4))  # noqa: E731
        self.st_t = np.zeros(1)
        self.jx_c, self.jz_c, self.vx_c, self.vz_c = z(), z(), z(), z()
        self.jx_tr, self.jz_tr, self.vx_tr, self.vz_tr = z(), z(), z(), z()
        self.dZ_tr, self.dl_tr, self.P_tr = z(), z(), z()
        self.dZ_c, self.dl_c, self.P_c = z(), z(), z()
        self.hist_t = np.zeros(HIST)
        self.hist_dZ = np.zeros((HIST, npt, 4))
        self.hist_dl = np.zeros((HIST, npt, 4))
        self.hist_hc = np.array([1, 1], dtype=np.int64)  # entry 0: t = 0, all zero
        self.pair_active = np.zeros((n_sides, self.ne, self.nr), dtype=np.bool_)
        self.elem_active = np.zeros((n_sides, self.ne), dtype=np.bool_)
        self.ncoord = n_sides * (self.ne + self.nr) * NC
        self._f = np.zeros(self.ncoord)
        cap = 200_000
        self._rows = np.zeros(cap, np.int64)
        self._cols = np.zeros(cap, np.int64)
        self._vals = np.zeros(cap)
        self.eps_q = 1e-8
        self.eps_v = 1e-7
        # chord (not tangent) in the velocity columns of the terrain block: the shear direction is
        # regularised below 1 cm/s, and a chord keeps Newton from overshooting (iteration matrix only)
        self.eps_vt = 5e-3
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

    # Exudyn user functions -------------------------------------------------------------------
    def force(self, mbs, t, itemNumber, q, q_t):  # noqa: N803 (Exudyn's argument names)
        t_in = time.perf_counter()
        self.n_force += 1
        q = np.asarray(q)
        q_t = np.asarray(q_t)
        t_k = time.perf_counter()
        kernel_force(
            t,
            q,
            q_t,
            self.ref,
            self.nsides,
            self.ne,
            self.nr,
            self.geo,
            self.R,
            self.rc,
            self.fr,
            self.gr,
            self.tcon,
            self.tf,
            self.soils,
            self.st_t,
            self.jx_c,
            self.jz_c,
            self.vx_c,
            self.vz_c,
            self.hist_t,
            self.hist_dZ,
            self.hist_dl,
            self.hist_hc,
            self.jx_tr,
            self.jz_tr,
            self.vx_tr,
            self.vz_tr,
            self.dZ_tr,
            self.dl_tr,
            self.P_tr,
            self.pair_active,
            self.elem_active,
            self._f,
        )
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
        n = kernel_jacobian(
            t,
            q,
            q_t,
            self.ref,
            fODE2,
            fODE2_t,
            self.nsides,
            self.ne,
            self.nr,
            self.geo,
            self.R,
            self.rc,
            self.fr,
            self.gr,
            self.tcon,
            self.tf,
            self.soils,
            self.st_t,
            self.jx_c,
            self.jz_c,
            self.vx_c,
            self.vz_c,
            self.hist_t,
            self.hist_dZ,
            self.hist_dl,
            self.hist_hc,
            self.pair_active,
            self.elem_active,
            self.eps_q,
            self.eps_v,
            self.eps_vt,
            self._rows,
            self._cols,
            self._vals,
        )
        t_m = time.perf_counter()
        mc = exu.MatrixContainer()
        trip = np.empty((max(n, 1), 3))
        if n:
            trip[:, 0] = self._rows[:n]
            trip[:, 1] = self._cols[:n]
            trip[:, 2] = self._vals[:n]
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
        self.st_t[0] = t
        self.jx_c[:] = self.jx_tr
        self.jz_c[:] = self.jz_tr
        self.vx_c[:] = self.vx_tr
        self.vz_c[:] = self.vz_tr
        self.dZ_c[:] = self.dZ_tr
        self.dl_c[:] = self.dl_tr
        self.P_c[:] = self.P_tr
        head, count = int(self.hist_hc[0]), int(self.hist_hc[1])
        self.hist_t[head] = t
        self.hist_dZ[head] = self.dZ_tr
        self.hist_dl[head] = self.dl_tr
        self.hist_hc[0] = (head + 1) % HIST
        self.hist_hc[1] = min(count + 1, HIST)

    def grouser_sinkage(self, side: int, element: int) -> float:
        """Mean committed soil sinkage at the grouser points of one element [m]."""
        k = side * self.ne + element
        return float(0.5 * (self.dZ_c[k, 2] + self.dZ_c[k, 3]))
