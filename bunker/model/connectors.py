"""The track bushings, the chains and the cart stops as one compiled connector kernel (issue 15).

With ``solver.connectors: kernel`` these connectors are not Exudyn items but one ``ObjectGenericODE2``
over the nodes they join, driven by :class:`ConnectorKernel` (the same mechanism as the contact
kernel of :mod:`bunker.model.adapter`): one numba call per Newton residual for all of them, and one
per Jacobian returning their exact (forward-mode differentiated) Jacobian as sparse triplets.
Exudyn would otherwise form the 160 bushings' Jacobians by numerical differentiation and call a
Python ``springTorqueUserFunction`` for the chains and stops at every evaluation.

The laws are those of the Exudyn items they replace, term by term:

* bushing (docs/model.md §6.3): ``ObjectConnectorRigidBodySpringDamper`` with
  ``useIntrinsicFormulation = False`` between marker A (element i, at ``lever`` in its node frame, the
  authors' element axes A_A = A_i M) and marker B (element i+1 at its origin, A_B = A_j M):
  delta = A_A^T (r_B - r_A), delta_dot = A_A^T (v_B - v_A), theta = x-y-z Cardan angles of A_A^T A_B
  (Exudyn's ``RotationMatrix2RotXYZ``, wrapped into (-pi, pi]), omega_rel = A_A^T (omega_B - omega_A);
  f = K delta + D delta_dot, tau = K_theta theta + D_theta omega_rel (component-wise); the force
  A_A f acts at r_A on element i and -A_A f at r_B on element j, the torque A_A tau on i and -A_A tau
  on j (no moment of the force pair over delta, as in Exudyn and the authors' model).
* torsional connector (chain §4.6, cart stops §4.5): ``ObjectConnectorTorsionalSpringDamper`` between
  marker 0 (body a) and marker 1 (body b), both with the rotation ``axes`` in their node frames: angle =
  z Cardan angle of A_0^T A_1, rate = z component of A_0^T (omega_b - omega_a); the torque T(angle,
  rate, t) about the marker-0 z axis acts as A_0 e_z T on body a and -A_0 e_z T on body b. The chain's
  angle counts whole turns about its drive angle phi_d(t) (Exudyn counts them against the last step's
  angle; the two agree while the chain's deflection stays below pi, which its stiffness keeps to
  milliradians).

Generalized forces of a world force F at r and torque T on an Euler-parameter node at x:
Q_pos = F, Q_ep = G(p)^T ((r - x) x F + T), G the world Euler-parameter matrix (Exudyn's marker
Jacobians). The Jacobian is the directional derivative of these forces along (fq e_c, fqt e_c) for each
coordinate c of a connector's two nodes (Exudyn's LHS convention: fq K + fqt D, K = -dQ/dq,
D = -dQ/dq_t), computed in closed form by the chain rule through every intermediate quantity (forward
mode), so it is exact to rounding; tests/model/test_connectors.py checks it against central differences.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple

import numpy as np
from numba import njit

from bunker.model.adapter import NC, ep_G, ep_rotation

Bushings = namedtuple("Bushings", "nodes lever axes stiffness damping")
"""The bushings of the connector object.

Attributes:
    nodes: (nb, 2) int64 local node indices (i: marker A, j: marker B) in the object's node list.
    lever: (nb, 3) position of marker A in node i's frame [m] (marker B is at node j's origin).
    axes: (3, 3) rotation of both markers in their node frames (the authors' element axes M).
    stiffness: (nb, 6) diagonal of K: x, y, z [N/m], rotations about x, y, z [N m/rad].
    damping: (nb, 6) diagonal of D: [N s/m], [N m s/rad].
"""

Torsions = namedtuple("Torsions", "nodes axes law params")
"""The torsional connectors (chains and cart stops) of the connector object.

Attributes:
    nodes: (nt, 2) int64 local node indices (a: marker 0, b: marker 1).
    axes: (nt, 3, 3) rotation of both markers in their node frames (z: the connector's axis).
    law: (nt,) int64, :data:`LAW_CHAIN` or :data:`LAW_STOP`.
    params: (nt, 3): chain: stiffness [N m/rad], damping [N m s/rad], drive index (its side, into
        the drive arrays of :func:`connector_forces`); stop: limit [rad], stiffness, damping.
"""

LAW_CHAIN = 0
"""Chain law T = k (phi - phi_d(t)) + d (w - w_d(t)) (docs/model.md §4.6)."""
LAW_STOP = 1
"""Cart stop law (docs/model.md §4.5): zero inside +-limit, outside max(0, k (phi - lim) + d w) (upper)
and min(0, k (phi + lim) + d w) (lower)."""

BushingWork = namedtuple(
    "BushingWork",
    "Ai Aj A0 A1 R Gi Gj wi wj ai rA vA gap vgap wrel delta vdelta theta wrel_a f tau F T "
    "dAi dAj dA0 dA1 dR dGi dGj dwi dwj dai drA dvA dgap dvgap dwrel ddelta dvdelta dtheta dwrel_a df "
    "dtau dF dT s1 s2 s3 S Q dQ",
)
"""Scratch of one bushing's evaluation: the primal quantities of the module docstring (world: rotations
Ai, Aj of the nodes, A0 = Ai M, A1 = Aj M, R = A0^T A1, Euler-parameter matrices Gi, Gj, angular
velocities wi, wj, lever ai = Ai lever, marker A position rA and velocity vA, gap = x_j - rA, its rate
vgap, wrel = wj - wi; in A: delta, vdelta, theta, wrel_a, f, tau; world F = A0 f, T = A0 tau), their
tangents (prefix d), three 3-vectors of scratch, the translational block S (3, 3) of the Jacobian,
the generalized forces Q (14,) and their tangent dQ."""

TorsionWork = namedtuple(
    "TorsionWork", "Aa Ab A0 A1 R Ga Gb wa wb n dAa dAb dA0 dA1 dR dGa dGb dwa dwb dn Q dQ"
)
"""Scratch of one torsional connector's evaluation (as :data:`BushingWork`; n = A0 e_z, the world axis)."""

_MATRICES = {"Ai", "Aj", "A0", "A1", "R", "Aa", "Ab", "S"}
_G = {"Gi", "Gj", "Ga", "Gb"}


def _work(fields: tuple[str, ...]) -> list[np.ndarray]:
    out = []
    for name in fields:
        base = name[1:] if name[0] == "d" and name[1:] in fields else name
        if base in _MATRICES:
            shape: tuple[int, ...] = (3, 3)
        elif base in _G:
            shape = (3, 4)
        elif base == "Q":
            shape = (2 * NC,)
        else:
            shape = (3,)
        out.append(np.zeros(shape))
    return out


def bushing_work() -> BushingWork:
    """Allocated :data:`BushingWork`."""
    return BushingWork(*_work(BushingWork._fields))


def torsion_work() -> TorsionWork:
    """Allocated :data:`TorsionWork`."""
    return TorsionWork(*_work(TorsionWork._fields))


# ---- small linear algebra (no allocation) ----------------------------------------------------------


@njit(cache=True, inline="always")
def _ep_rotation_tangent(p, dp, dA):
    """Directional derivative of :func:`bunker.model.adapter.ep_rotation` at p along dp into dA."""
    e0, e1, e2, e3 = p[0], p[1], p[2], p[3]
    d0, d1, d2, d3 = dp[0], dp[1], dp[2], dp[3]
    dA[0, 0] = -4.0 * (e2 * d2 + e3 * d3)
    dA[0, 1] = -2.0 * (d0 * e3 + e0 * d3) + 2.0 * (d1 * e2 + e1 * d2)
    dA[0, 2] = 2.0 * (d0 * e2 + e0 * d2) + 2.0 * (d1 * e3 + e1 * d3)
    dA[1, 0] = 2.0 * (d0 * e3 + e0 * d3) + 2.0 * (d1 * e2 + e1 * d2)
    dA[1, 1] = -4.0 * (e1 * d1 + e3 * d3)
    dA[1, 2] = -2.0 * (d0 * e1 + e0 * d1) + 2.0 * (d2 * e3 + e2 * d3)
    dA[2, 0] = -2.0 * (d0 * e2 + e0 * d2) + 2.0 * (d1 * e3 + e1 * d3)
    dA[2, 1] = 2.0 * (d0 * e1 + e0 * d1) + 2.0 * (d2 * e3 + e2 * d3)
    dA[2, 2] = -4.0 * (e1 * d1 + e2 * d2)


@njit(cache=True, inline="always")
def _mat_mul(A, B, C):
    """C = A B (3x3)."""
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True, inline="always")
def _mat_tmul(A, B, C):
    """C = A^T B (3x3)."""
    for i in range(3):
        for j in range(3):
            C[i, j] = A[0, i] * B[0, j] + A[1, i] * B[1, j] + A[2, i] * B[2, j]


@njit(cache=True, inline="always")
def _mat_tmul_add(A, B, C):
    """C += A^T B (3x3)."""
    for i in range(3):
        for j in range(3):
            C[i, j] += A[0, i] * B[0, j] + A[1, i] * B[1, j] + A[2, i] * B[2, j]


@njit(cache=True, inline="always")
def _mv(A, v, out):
    """out = A v (3x3)."""
    for i in range(3):
        out[i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]


@njit(cache=True, inline="always")
def _mtv(A, v, out):
    """out = A^T v (3x3)."""
    for i in range(3):
        out[i] = A[0, i] * v[0] + A[1, i] * v[1] + A[2, i] * v[2]


@njit(cache=True, inline="always")
def _g_times(G, p, out):
    """out = G p (3x4 times 4)."""
    for i in range(3):
        out[i] = G[i, 0] * p[0] + G[i, 1] * p[1] + G[i, 2] * p[2] + G[i, 3] * p[3]


@njit(cache=True, inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _atan2_tangent(y, x, dy, dx):
    """Derivative of atan2(y, x) along (dy, dx)."""
    return (x * dy - y * dx) / (x * x + y * y)


@njit(cache=True, inline="always")
def _rot_xyz(R, theta):
    """x-y-z Cardan angles of R into theta (3,), as Exudyn's RotationMatrix2RotXYZ with its wrap of
    angles above pi."""
    c1 = math.sqrt(R[1, 2] * R[1, 2] + R[2, 2] * R[2, 2])
    theta[1] = math.atan2(R[0, 2], c1)
    if c1 > 1e-14:
        theta[0] = math.atan2(-R[1, 2], R[2, 2])
        theta[2] = math.atan2(-R[0, 1], R[0, 0])
    else:
        theta[0] = 0.0
        theta[2] = math.atan2(R[1, 0], R[1, 1])
    for k in range(3):
        if theta[k] > math.pi:
            theta[k] -= 2.0 * math.pi


@njit(cache=True, inline="always")
def _rot_xyz_tangent(R, dR, dtheta):
    """Directional derivative of :func:`_rot_xyz` at R along dR (the regular branch, c1 > 1e-14)."""
    c1 = math.sqrt(R[1, 2] * R[1, 2] + R[2, 2] * R[2, 2])
    if c1 > 1e-14:
        dc1 = (R[1, 2] * dR[1, 2] + R[2, 2] * dR[2, 2]) / c1
        dtheta[1] = _atan2_tangent(R[0, 2], c1, dR[0, 2], dc1)
        dtheta[0] = _atan2_tangent(-R[1, 2], R[2, 2], -dR[1, 2], dR[2, 2])
        dtheta[2] = _atan2_tangent(-R[0, 1], R[0, 0], -dR[0, 1], dR[0, 0])
    else:
        dtheta[0] = 0.0
        dtheta[1] = 0.0
        dtheta[2] = _atan2_tangent(R[1, 0], R[1, 1], dR[1, 0], dR[1, 1])


@njit(cache=True, inline="always")
def _add_ep_load(G, lever, F, T, out, off):
    """out[off:off+7] += (F, G^T (lever x F + T)): a world force F at lever from the node and a torque T."""
    m0 = lever[1] * F[2] - lever[2] * F[1] + T[0]
    m1 = lever[2] * F[0] - lever[0] * F[2] + T[1]
    m2 = lever[0] * F[1] - lever[1] * F[0] + T[2]
    for i in range(3):
        out[off + i] += F[i]
    for j in range(4):
        out[off + 3 + j] += G[0, j] * m0 + G[1, j] * m1 + G[2, j] * m2


# ---- bushing -----------------------------------------------------------------------------------------


@njit(cache=True, _nrt=False)
def _bushing_primal(x, xt, lever, axes, K, D, w):
    """Primal quantities of one bushing into ``w`` (:data:`BushingWork`) at node coordinates x (14,)
    and rates xt (14,) (node i then node j: position, Euler parameters); w.Q gets its generalized
    forces (right-hand side)."""
    ep_rotation(x[3:7], w.Ai)
    ep_rotation(x[10:14], w.Aj)
    ep_G(x[3:7], w.Gi)
    ep_G(x[10:14], w.Gj)
    _g_times(w.Gi, xt[3:7], w.wi)
    _g_times(w.Gj, xt[10:14], w.wj)
    _mat_mul(w.Ai, axes, w.A0)
    _mat_mul(w.Aj, axes, w.A1)
    _mat_tmul(w.A0, w.A1, w.R)
    _mv(w.Ai, lever, w.ai)
    _cross(w.wi, w.ai, w.vA)
    for k in range(3):
        w.rA[k] = x[k] + w.ai[k]
        w.vA[k] += xt[k]
        w.gap[k] = x[7 + k] - w.rA[k]
        w.vgap[k] = xt[7 + k] - w.vA[k]
        w.wrel[k] = w.wj[k] - w.wi[k]
    _mtv(w.A0, w.gap, w.delta)
    _mtv(w.A0, w.vgap, w.vdelta)
    _mtv(w.A0, w.wrel, w.wrel_a)
    _rot_xyz(w.R, w.theta)
    for k in range(3):
        w.f[k] = K[k] * w.delta[k] + D[k] * w.vdelta[k]
        w.tau[k] = K[3 + k] * w.theta[k] + D[3 + k] * w.wrel_a[k]
    _mv(w.A0, w.f, w.F)
    _mv(w.A0, w.tau, w.T)
    Q = w.Q
    Q[:] = 0.0
    _add_ep_load(w.Gi, w.ai, w.F, w.T, Q, 0)
    for k in range(3):
        w.s1[k] = -w.F[k]
        w.s2[k] = -w.T[k]
        w.s3[k] = 0.0  # marker B sits at node j's origin
    _add_ep_load(w.Gj, w.s3, w.s1, w.s2, Q, NC)


@njit(cache=True, _nrt=False)
def _bushing_tangent(x, xt, dx, dxt, lever, axes, K, D, w):
    """Tangent w.dQ (14,) of :func:`_bushing_primal`'s forces along (dx, dxt); the primal quantities
    in ``w`` must be those at (x, xt)."""
    _ep_rotation_tangent(x[3:7], dx[3:7], w.dAi)
    _ep_rotation_tangent(x[10:14], dx[10:14], w.dAj)
    ep_G(dx[3:7], w.dGi)  # G is linear in p
    ep_G(dx[10:14], w.dGj)
    _g_times(w.dGi, xt[3:7], w.dwi)
    _g_times(w.Gi, dxt[3:7], w.s1)
    _g_times(w.dGj, xt[10:14], w.dwj)
    _g_times(w.Gj, dxt[10:14], w.s2)
    for k in range(3):
        w.dwi[k] += w.s1[k]
        w.dwj[k] += w.s2[k]
    _mat_mul(w.dAi, axes, w.dA0)
    _mat_mul(w.dAj, axes, w.dA1)
    _mat_tmul(w.dA0, w.A1, w.dR)
    _mat_tmul_add(w.A0, w.dA1, w.dR)
    _mv(w.dAi, lever, w.dai)
    _cross(w.dwi, w.ai, w.dvA)
    _cross(w.wi, w.dai, w.s1)
    for k in range(3):
        w.drA[k] = dx[k] + w.dai[k]
        w.dvA[k] += w.s1[k] + dxt[k]
        w.dgap[k] = dx[7 + k] - w.drA[k]
        w.dvgap[k] = dxt[7 + k] - w.dvA[k]
        w.dwrel[k] = w.dwj[k] - w.dwi[k]
    # (delta, vdelta, wrel_a) = A0^T (gap, vgap, wrel)
    _mtv(w.dA0, w.gap, w.ddelta)
    _mtv(w.A0, w.dgap, w.s1)
    _mtv(w.dA0, w.vgap, w.dvdelta)
    _mtv(w.A0, w.dvgap, w.s2)
    _mtv(w.dA0, w.wrel, w.dwrel_a)
    _mtv(w.A0, w.dwrel, w.s3)
    for k in range(3):
        w.ddelta[k] += w.s1[k]
        w.dvdelta[k] += w.s2[k]
        w.dwrel_a[k] += w.s3[k]
    _rot_xyz_tangent(w.R, w.dR, w.dtheta)
    for k in range(3):
        w.df[k] = K[k] * w.ddelta[k] + D[k] * w.dvdelta[k]
        w.dtau[k] = K[3 + k] * w.dtheta[k] + D[3 + k] * w.dwrel_a[k]
    # (F, T) = A0 (f, tau)
    _mv(w.dA0, w.f, w.dF)
    _mv(w.A0, w.df, w.s1)
    _mv(w.dA0, w.tau, w.dT)
    _mv(w.A0, w.dtau, w.s2)
    for k in range(3):
        w.dF[k] += w.s1[k]
        w.dT[k] += w.s2[k]
    # Q_i = (F, Gi^T m), m = a_i x F + T; Q_j = (-F, -Gj^T T)
    _cross(w.ai, w.F, w.s1)  # m
    _cross(w.dai, w.F, w.s2)  # dm = da_i x F + a_i x dF + dT
    _cross(w.ai, w.dF, w.s3)
    for k in range(3):
        w.s1[k] += w.T[k]
        w.s2[k] += w.s3[k] + w.dT[k]
    dQ = w.dQ
    for k in range(3):
        dQ[k] = w.dF[k]
        dQ[NC + k] = -w.dF[k]
    for c in range(4):
        dQ[3 + c] = (
            w.dGi[0, c] * w.s1[0] + w.dGi[1, c] * w.s1[1] + w.dGi[2, c] * w.s1[2]
            + w.Gi[0, c] * w.s2[0] + w.Gi[1, c] * w.s2[1] + w.Gi[2, c] * w.s2[2]
        )  # fmt: skip
        dQ[NC + 3 + c] = -(
            w.dGj[0, c] * w.T[0] + w.dGj[1, c] * w.T[1] + w.dGj[2, c] * w.T[2]
            + w.Gj[0, c] * w.dT[0] + w.Gj[1, c] * w.dT[1] + w.Gj[2, c] * w.dT[2]
        )  # fmt: skip


@njit(cache=True, _nrt=False)
def _bushing_tangent_node_j(x, xt, dx, dxt, axes, K, D, w):
    """:func:`_bushing_tangent` for a tangent that moves node j's Euler parameters and their rates only
    (dx, dxt zero elsewhere): A0, the lever, marker A and the translational law do not change, so
    dF = 0, dT = A0 (K_theta dtheta + D_theta A0^T dw_j), dQ_i = (0, Gi^T dT),
    dQ_j = (0, -(dGj^T T + Gj^T dT))."""
    _ep_rotation_tangent(x[10:14], dx[10:14], w.dAj)
    ep_G(dx[10:14], w.dGj)
    _g_times(w.dGj, xt[10:14], w.dwj)
    _g_times(w.Gj, dxt[10:14], w.s2)
    for k in range(3):
        w.dwj[k] += w.s2[k]
    _mat_mul(w.dAj, axes, w.dA1)
    _mat_tmul(w.A0, w.dA1, w.dR)
    _rot_xyz_tangent(w.R, w.dR, w.dtheta)
    _mtv(w.A0, w.dwj, w.dwrel_a)
    for k in range(3):
        w.dtau[k] = K[3 + k] * w.dtheta[k] + D[3 + k] * w.dwrel_a[k]
    _mv(w.A0, w.dtau, w.dT)
    dQ = w.dQ
    for k in range(3):
        dQ[k] = 0.0
        dQ[NC + k] = 0.0
    for c in range(4):
        dQ[3 + c] = w.Gi[0, c] * w.dT[0] + w.Gi[1, c] * w.dT[1] + w.Gi[2, c] * w.dT[2]
        dQ[NC + 3 + c] = -(
            w.dGj[0, c] * w.T[0] + w.dGj[1, c] * w.T[1] + w.dGj[2, c] * w.T[2]
            + w.Gj[0, c] * w.dT[0] + w.Gj[1, c] * w.dT[1] + w.Gj[2, c] * w.dT[2]
        )  # fmt: skip


@njit(cache=True, _nrt=False)
def _bushing_translation_stiffness(fq, fqt, K, D, w):
    """w.S = A0 diag(fq K + fqt D) A0^T (the translational block, primal in ``w``): moving node j
    by e_k (and its rate by the same, scaled by fq, fqt) changes F by S e_k, moving node i by -S e_k;
    nothing else changes (no rotation, no lever)."""
    S = w.S
    for a in range(3):
        for b in range(3):
            v = 0.0
            for k in range(3):
                v += w.A0[a, k] * (fq * K[k] + fqt * D[k]) * w.A0[b, k]
            S[a, b] = v


@njit(cache=True, _nrt=False)
def _bushing_translation_column(c, w):
    """w.dQ along the position column c (0-2: node i, NC to NC+2: node j) from w.S (see
    :func:`_bushing_translation_stiffness`): dQ_i = (dF, Gi^T (a_i x dF)), dQ_j = (-dF, 0)."""
    sign = -1.0 if c < 3 else 1.0
    k = c if c < 3 else c - NC
    for a in range(3):
        w.dF[a] = sign * w.S[a, k]
    _cross(w.ai, w.dF, w.s1)
    dQ = w.dQ
    for a in range(3):
        dQ[a] = w.dF[a]
        dQ[NC + a] = -w.dF[a]
    for j in range(4):
        dQ[3 + j] = w.Gi[0, j] * w.s1[0] + w.Gi[1, j] * w.s1[1] + w.Gi[2, j] * w.s1[2]
        dQ[NC + 3 + j] = 0.0


# ---- torsional connector (chain, cart stop) ------------------------------------------------------------


@njit(cache=True, inline="always")
def _torsion_law(law, params, angle, rate, drive):
    """Torque [N m] of a torsional connector and its partial derivatives by angle and rate.

    Returns (T, dT/dangle, dT/drate); ``angle`` is the raw z Cardan angle in (-pi, pi], the chain
    counts whole turns against its drive angle drive[side, 0]."""
    if law == LAW_CHAIN:
        k = params[0]
        d = params[1]
        side = int(params[2])
        phi_d = drive[side, 0]
        turns = round((phi_d - angle) / (2.0 * math.pi))
        phi = angle + turns * 2.0 * math.pi
        return k * (phi - phi_d) + d * (rate - drive[side, 1]), k, d
    lim = params[0]
    k = params[1]
    d = params[2]
    if angle > lim:
        v = k * (angle - lim) + d * rate
        if v > 0.0:
            return v, k, d
        return 0.0, 0.0, 0.0
    if angle < -lim:
        v = k * (angle + lim) + d * rate
        if v < 0.0:
            return v, k, d
        return 0.0, 0.0, 0.0
    return 0.0, 0.0, 0.0


@njit(cache=True, _nrt=False)
def _torsion_primal(x, xt, axes, w):
    """Kinematics of one torsional connector into ``w`` (:data:`TorsionWork`); returns (angle, rate):
    the raw z Cardan angle of A0^T A1 [rad] and the relative rate about n = A0 e_z [rad/s]."""
    ep_rotation(x[3:7], w.Aa)
    ep_rotation(x[10:14], w.Ab)
    ep_G(x[3:7], w.Ga)
    ep_G(x[10:14], w.Gb)
    _g_times(w.Ga, xt[3:7], w.wa)
    _g_times(w.Gb, xt[10:14], w.wb)
    _mat_mul(w.Aa, axes, w.A0)
    _mat_mul(w.Ab, axes, w.A1)
    _mat_tmul(w.A0, w.A1, w.R)
    rate = 0.0
    for k in range(3):
        w.n[k] = w.A0[k, 2]
        rate += w.n[k] * (w.wb[k] - w.wa[k])
    c1 = math.sqrt(w.R[1, 2] * w.R[1, 2] + w.R[2, 2] * w.R[2, 2])
    if c1 > 1e-14:
        angle = math.atan2(-w.R[0, 1], w.R[0, 0])
    else:
        angle = math.atan2(w.R[1, 0], w.R[1, 1])
    if angle > math.pi:
        angle -= 2.0 * math.pi
    return angle, rate


@njit(cache=True, _nrt=False)
def _torsion_load(w, torque):
    """w.Q = the generalized forces of the torque about n: +G_a^T n T on a, -G_b^T n T on b."""
    Q = w.Q
    for k in range(2 * NC):
        Q[k] = 0.0
    for c in range(4):
        ga = w.Ga[0, c] * w.n[0] + w.Ga[1, c] * w.n[1] + w.Ga[2, c] * w.n[2]
        gb = w.Gb[0, c] * w.n[0] + w.Gb[1, c] * w.n[1] + w.Gb[2, c] * w.n[2]
        Q[3 + c] = ga * torque
        Q[NC + 3 + c] = -gb * torque


@njit(cache=True, _nrt=False)
def _torsion_tangent(x, xt, dx, dxt, axes, w, torque, dT_dangle, dT_drate):
    """Tangent w.dQ of :func:`_torsion_load` along (dx, dxt) (the primal in ``w`` at (x, xt))."""
    _ep_rotation_tangent(x[3:7], dx[3:7], w.dAa)
    _ep_rotation_tangent(x[10:14], dx[10:14], w.dAb)
    ep_G(dx[3:7], w.dGa)
    ep_G(dx[10:14], w.dGb)
    for k in range(3):
        w.dwa[k] = 0.0
        w.dwb[k] = 0.0
        for c in range(4):
            w.dwa[k] += w.dGa[k, c] * xt[3 + c] + w.Ga[k, c] * dxt[3 + c]
            w.dwb[k] += w.dGb[k, c] * xt[10 + c] + w.Gb[k, c] * dxt[10 + c]
    _mat_mul(w.dAa, axes, w.dA0)
    _mat_mul(w.dAb, axes, w.dA1)
    _mat_tmul(w.dA0, w.A1, w.dR)
    _mat_tmul_add(w.A0, w.dA1, w.dR)
    R, dR = w.R, w.dR
    c1 = math.sqrt(R[1, 2] * R[1, 2] + R[2, 2] * R[2, 2])
    if c1 > 1e-14:
        dangle = _atan2_tangent(-R[0, 1], R[0, 0], -dR[0, 1], dR[0, 0])
    else:
        dangle = _atan2_tangent(R[1, 0], R[1, 1], dR[1, 0], dR[1, 1])
    drate = 0.0
    for k in range(3):
        w.dn[k] = w.dA0[k, 2]
        drate += w.dn[k] * (w.wb[k] - w.wa[k]) + w.n[k] * (w.dwb[k] - w.dwa[k])
    dT = dT_dangle * dangle + dT_drate * drate
    dQ = w.dQ
    for k in range(2 * NC):
        dQ[k] = 0.0
    for c in range(4):
        ga = w.Ga[0, c] * w.n[0] + w.Ga[1, c] * w.n[1] + w.Ga[2, c] * w.n[2]
        gb = w.Gb[0, c] * w.n[0] + w.Gb[1, c] * w.n[1] + w.Gb[2, c] * w.n[2]
        dga = (
            w.dGa[0, c] * w.n[0] + w.dGa[1, c] * w.n[1] + w.dGa[2, c] * w.n[2]
            + w.Ga[0, c] * w.dn[0] + w.Ga[1, c] * w.dn[1] + w.Ga[2, c] * w.dn[2]
        )  # fmt: skip
        dgb = (
            w.dGb[0, c] * w.n[0] + w.dGb[1, c] * w.n[1] + w.dGb[2, c] * w.n[2]
            + w.Gb[0, c] * w.dn[0] + w.Gb[1, c] * w.dn[1] + w.Gb[2, c] * w.dn[2]
        )  # fmt: skip
        dQ[3 + c] = dga * torque + ga * dT
        dQ[NC + 3 + c] = -(dgb * torque + gb * dT)


# ---- the object's kernels ------------------------------------------------------------------------------

ConnectorModel = namedtuple("ConnectorModel", "reference bushings torsions")
"""The static description of the connector object: reference ODE2 coordinates of its nodes (local order,
NC per node) [m, -], the :data:`Bushings` and the :data:`Torsions`."""

ConnectorWork = namedtuple("ConnectorWork", "x xt dx dxt index bushing torsion")
"""Scratch of the kernels: one connector's coordinates, rates and their tangent (14,), its coordinate
indices (14,) int64, a :data:`BushingWork` and a :data:`TorsionWork`."""


def connector_work() -> ConnectorWork:
    """Allocated :data:`ConnectorWork`."""
    z = np.zeros
    return ConnectorWork(
        z(2 * NC), z(2 * NC), z(2 * NC), z(2 * NC), np.zeros(2 * NC, np.int64), bushing_work(), torsion_work()
    )


@njit(cache=True, inline="always")
def _gather(q, qt, ref, a, b, wk):
    """Coordinates (with the reference added) and rates of nodes a and b into wk.x, wk.xt; indices."""
    for c in range(NC):
        wk.x[c] = q[a * NC + c] + ref[a * NC + c]
        wk.xt[c] = qt[a * NC + c]
        wk.x[NC + c] = q[b * NC + c] + ref[b * NC + c]
        wk.xt[NC + c] = qt[b * NC + c]
        wk.index[c] = a * NC + c
        wk.index[NC + c] = b * NC + c


@njit(cache=True, _nrt=False)
def connector_forces(q, qt, model, drive, wk, out):
    """Generalized forces (right-hand side) of every bushing and torsional connector into ``out``.

    Args:
        q, qt: the object's ODE2 coordinates (relative to ``model.reference``) and rates.
        model: :data:`ConnectorModel`.
        drive: (n_sides, 2) the chains' drive angle phi_d(t) [rad] and speed w_d(t) [rad/s] per side.
        wk: :data:`ConnectorWork`.
        out: (n,) the forces, overwritten.
    """
    for i in range(out.shape[0]):
        out[i] = 0.0
    ref = model.reference
    bu = model.bushings
    bw = wk.bushing
    for b in range(bu.nodes.shape[0]):
        _gather(q, qt, ref, bu.nodes[b, 0], bu.nodes[b, 1], wk)
        _bushing_primal(wk.x, wk.xt, bu.lever[b], bu.axes, bu.stiffness[b], bu.damping[b], bw)
        for r in range(2 * NC):
            out[wk.index[r]] += bw.Q[r]
    to = model.torsions
    tw = wk.torsion
    for k in range(to.nodes.shape[0]):
        _gather(q, qt, ref, to.nodes[k, 0], to.nodes[k, 1], wk)
        angle, rate = _torsion_primal(wk.x, wk.xt, to.axes[k], tw)
        torque, _ka, _kr = _torsion_law(to.law[k], to.params[k], angle, rate, drive)
        _torsion_load(tw, torque)
        for r in range(2 * NC):
            out[wk.index[r]] += tw.Q[r]
    for i in range(out.shape[0]):
        if not math.isfinite(out[i]):  # never hand NaN/inf to Exudyn (EXUDYN_NOTES pitfall 13)
            out[i] = 1e30


@njit(cache=True, _nrt=False)
def connector_jacobian(q, qt, fq, fqt, model, drive, wk, rows, cols, vals):
    """Sparse LHS Jacobian fq K + fqt D (K = -dQ/dq, D = -dQ/dq_t) of :func:`connector_forces`, as
    triplets; exact (forward-mode chain rule), one tangent per coordinate of each connector.

    Returns:
        the number of triplets written into rows, cols (integer or float arrays: the kernel object
        passes the columns of one (n, 3) float array) and vals.
    """
    ref = model.reference
    bu = model.bushings
    bw = wk.bushing
    cnt = 0
    for b in range(bu.nodes.shape[0]):
        _gather(q, qt, ref, bu.nodes[b, 0], bu.nodes[b, 1], wk)
        lever, K, D = bu.lever[b], bu.stiffness[b], bu.damping[b]
        _bushing_primal(wk.x, wk.xt, lever, bu.axes, K, D, bw)
        _bushing_translation_stiffness(fq, fqt, K, D, bw)
        for c in range(2 * NC):
            if c < 3 or NC <= c < NC + 3:  # a position column: closed form through S
                _bushing_translation_column(c, bw)
            else:
                for r in range(2 * NC):
                    wk.dx[r] = 0.0
                    wk.dxt[r] = 0.0
                wk.dx[c] = fq
                wk.dxt[c] = fqt
                if c < NC:
                    _bushing_tangent(wk.x, wk.xt, wk.dx, wk.dxt, lever, bu.axes, K, D, bw)
                else:
                    _bushing_tangent_node_j(wk.x, wk.xt, wk.dx, wk.dxt, bu.axes, K, D, bw)
            for r in range(2 * NC):
                v = -bw.dQ[r]
                if v != 0.0:
                    rows[cnt] = wk.index[r]
                    cols[cnt] = wk.index[c]
                    vals[cnt] = v
                    cnt += 1
    to = model.torsions
    tw = wk.torsion
    for k in range(to.nodes.shape[0]):
        _gather(q, qt, ref, to.nodes[k, 0], to.nodes[k, 1], wk)
        angle, rate = _torsion_primal(wk.x, wk.xt, to.axes[k], tw)
        torque, ka, kr = _torsion_law(to.law[k], to.params[k], angle, rate, drive)
        for c in range(2 * NC):
            for r in range(2 * NC):
                wk.dx[r] = 0.0
                wk.dxt[r] = 0.0
            wk.dx[c] = fq
            wk.dxt[c] = fqt
            _torsion_tangent(wk.x, wk.xt, wk.dx, wk.dxt, to.axes[k], tw, torque, ka, kr)
            for r in range(2 * NC):
                v = -tw.dQ[r]
                if v != 0.0:
                    rows[cnt] = wk.index[r]
                    cols[cnt] = wk.index[c]
                    vals[cnt] = v
                    cnt += 1
    return cnt


class ConnectorKernel:
    """Holds the connector object's model and scratch; its methods are the GenericODE2 user functions.

    Args:
        model: the :data:`ConnectorModel`.
        drive_angle, drive_speed: per side (index = the chains' drive index), the filtered motor angle
            phi_d(t) [rad] and speed w_d(t) [rad/s] as functions of time [s].

    Attributes:
        n_force, n_jac: calls of :meth:`force` and :meth:`jacobian`.
        t_force, t_jac: wall time in the numba kernels [s]; t_force_call, t_jac_call: in the whole
            callbacks [s]; t_matrix: building the Jacobian's MatrixContainer (part of t_jac_call) [s].
    """

    def __init__(self, model: ConnectorModel, drive_angle, drive_speed):
        self.model = model
        self._angle = list(drive_angle)
        self._speed = list(drive_speed)
        self.drive = np.zeros((max(len(self._angle), 1), 2))
        self.ncoord = model.reference.shape[0]
        self._f = np.zeros(self.ncoord)
        self._work = connector_work()
        n_entries = (model.bushings.nodes.shape[0] + model.torsions.nodes.shape[0]) * (2 * NC) ** 2
        # the kernel writes (row, column, value) straight into the rows Exudyn's MatrixContainer reads
        self._triplets = np.zeros((max(n_entries, 1), 3))
        self.n_force = 0
        self.n_jac = 0
        self.t_force = 0.0
        self.t_force_call = 0.0
        self.t_jac = 0.0
        self.t_jac_call = 0.0
        self.t_matrix = 0.0

    def _drive_at(self, t: float) -> None:
        for s, (fa, fs) in enumerate(zip(self._angle, self._speed, strict=True)):
            self.drive[s, 0] = fa(t)
            self.drive[s, 1] = fs(t)

    def force(self, mbs, t, itemNumber, q, q_t):  # noqa: N803 (Exudyn's argument names)
        t_in = time.perf_counter()
        self.n_force += 1
        self._drive_at(t)
        q = np.asarray(q)
        q_t = np.asarray(q_t)
        t_k = time.perf_counter()
        connector_forces(q, q_t, self.model, self.drive, self._work, self._f)
        t_out = time.perf_counter()
        self.t_force += t_out - t_k
        self.t_force_call += t_out - t_in
        return self._f

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):  # noqa: N803
        import exudyn as exu

        t_in = time.perf_counter()
        self.n_jac += 1
        self._drive_at(t)
        q = np.asarray(q)
        q_t = np.asarray(q_t)
        t_k = time.perf_counter()
        tr = self._triplets
        n = connector_jacobian(
            q, q_t, fODE2, fODE2_t, self.model, self.drive, self._work, tr[:, 0], tr[:, 1], tr[:, 2]
        )
        t_m = time.perf_counter()
        if n == 0:
            tr[0] = (0.0, 0.0, 0.0)
        mc = exu.MatrixContainer()
        mc.SetWithSparseMatrix(tr[: max(n, 1)], self.ncoord, self.ncoord, False)
        t_out = time.perf_counter()
        self.t_jac += t_m - t_k
        self.t_matrix += t_out - t_m
        self.t_jac_call += t_out - t_in
        return mc
