"""Roller-track contact law (docs/model.md §7), pure numba.

Frames: the law is written in the authors' N frame of a track element (x along the track, y inner
normal pointing towards the roller side, z lateral). The caller (``bunker.model.adapter``) computes
the kinematics and maps the loads to the bodies.

Contact-type parameter vector (``RC_*`` indices): Kn [N/m], Dn [N s/m], Kl [N/m], Dl [N s/m],
Krx, Kry [N m/rad], Drx, Dry [N m s/rad], viscous flag (1 sprocket / 0 friction), Dt [N s/m].
Friction vector (``FR_*``): the Stribeck coefficients g1..g6 of mu(v) (docs/model.md §7.2).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

RC_KN, RC_DN, RC_KL, RC_DL, RC_KRX, RC_DRX, RC_KRY, RC_DRY, RC_VISCOUS, RC_DT = range(10)
N_RC = 10

WINDOW_REACH = 20.0
"""Reach of the contact window in units of 1/kappa [-]: beyond 20/kappa outside an edge the window
(1 + tanh(-kappa u))/2 is below 1e-17 (e^-40), so the kernels skip the pair (exact to rounding)."""


def contact_params(ct) -> np.ndarray:
    """Parameter vector of a :class:`bunker.spec.vehicle.RollerContactType`."""
    return np.array(
        [ct.Kn, ct.Dn, ct.Kl, ct.Dl, ct.Krx, ct.Drx, ct.Kry, ct.Dry, 1.0 if ct.viscous else 0.0, ct.Dt]
    )


def friction_params(fc) -> np.ndarray:
    """Coefficient vector (g1..g6) of a :class:`bunker.spec.vehicle.FrictionCurve`."""
    return np.array([fc.g1, fc.g2, fc.g3, fc.g4, fc.g5, fc.g6])


@njit(cache=True)
def stribeck_mu(v, fr):
    """Signed friction coefficient mu(v) = g1 [tanh(g2 v) - tanh(g3 v)] + g4 tanh(g5 v) + g6 v [-].

    The curve is odd, so mu(|v|) sign(v) = mu(v) and F_t = -mu(v_r) F_n (docs/model.md §7.2).
    """
    return fr[0] * (math.tanh(fr[1] * v) - math.tanh(fr[2] * v)) + fr[3] * math.tanh(fr[4] * v) + fr[5] * v


@njit(cache=True)
def window(dy, dx, R, half_length, kappa):
    """Smooth contact window s = H(-(dy - R)) H(-(|dx| - l/2)) with H(u) = (1 + tanh(kappa u))/2 [-]."""
    return 0.25 * (1.0 + math.tanh(-kappa * (dy - R))) * (1.0 + math.tanh(-kappa * (abs(dx) - half_length)))


@njit(cache=True)
def cardan_rate_matrix(a1, a2, out):
    """E(theta) of docs/model.md §6.3 (x-y-z Cardan rates from the relative angular velocity), into out."""
    s1, c1 = math.sin(a1), math.cos(a1)
    s2, c2 = math.sin(a2), math.cos(a2)
    if abs(c2) < 1e-9:
        c2 = 1e-9
    out[0, 0] = 1.0
    out[0, 1] = s1 * s2 / c2
    out[0, 2] = -c1 * s2 / c2
    out[1, 0] = 0.0
    out[1, 1] = c1
    out[1, 2] = s1
    out[2, 0] = 0.0
    out[2, 1] = -s1 / c2
    out[2, 2] = c1 / c2


@njit(cache=True)
def stribeck_iteration_slope(v, fr):
    """Slope for Newton iteration matrices: max(mu'(v), mu(v)/v) [s/m].

    The tangent of the saturating curve vanishes at large slip, where Newton steps overshoot; the
    secant through the origin keeps the iteration bounded. It changes only the iteration matrix, not
    the residual, so converged solutions are those of the law itself.
    """
    e = 1e-7
    tang = (stribeck_mu(v + e, fr) - stribeck_mu(v - e, fr)) / (2 * e)
    if abs(v) < 1e-9:
        return tang
    sec = stribeck_mu(v, fr) / v
    return tang if tang > sec else sec


@njit(cache=True)
def roller_contact(
    d, dd, Omega, R, alpha, beta, alpha_dot, beta_dot, half_length, kappa, rc, fr, F, tau, lin
):
    """Roller-track contact cut vector in N components (docs/model.md §7.2-7.3).

    Args:
        d: (3,) roller centre seen from N, in N components [m] (d[1] = normal distance).
        dd: (3,) world velocity difference roller centre - N point, in N components [m/s].
        Omega: roller spin rate about its own lateral axis z_c [rad/s].
        R: roller contact radius [m].
        alpha, beta: misalignment angles [rad]; alpha_dot, beta_dot: their rates [rad/s].
        half_length: l_e / 2 [m]; kappa: window sharpness [1/m].
        rc: contact-type parameters (RC_*); fr: friction coefficients (FR g1..g6).
        F: out (3,) cut force (F_t, F_n, F_l) [N]; the load on the roller is +F, on the element -F.
        tau: out (3,) alignment torque [N m] (N components).
        lin: (3,) [flag, v0, slope]: with flag 1 the friction coefficient is linearised about the slip v0
            with the given slope (used only to build iteration matrices, see stribeck_iteration_slope);
            lin[1] receives the slip v_r when flag is 0.

    Returns:
        The window value s [-] (0 means the pair is inactive).
    """
    s = window(d[1], d[0], R, half_length, kappa)
    Fn = -(rc[RC_KN] * (d[1] - R) + rc[RC_DN] * dd[1])
    if Fn < 0.0:
        Fn = 0.0
    Fn *= s
    vr = dd[0] + Omega * R
    if rc[RC_VISCOUS] > 0.5:
        Ft = -s * rc[RC_DT] * vr
    else:
        if lin[0] < 0.5:
            Ft = -stribeck_mu(vr, fr) * Fn
            lin[1] = vr
        else:
            Ft = -(stribeck_mu(lin[1], fr) + lin[2] * (vr - lin[1])) * Fn
    Fl = -s * (rc[RC_KL] * d[2] + rc[RC_DL] * dd[2])
    F[0] = Ft
    F[1] = Fn
    F[2] = Fl
    # alignment torques: tau = E(alpha, beta)^T [s (Drx a' + Krx a), s (Dry b' + Kry b), 0]
    t1 = s * (rc[RC_DRX] * alpha_dot + rc[RC_KRX] * alpha)
    t2 = s * (rc[RC_DRY] * beta_dot + rc[RC_KRY] * beta)
    s1, c1 = math.sin(alpha), math.cos(alpha)
    s2, c2 = math.sin(beta), math.cos(beta)
    if abs(c2) < 1e-9:
        c2 = 1e-9
    # E^T rows: E[0,:] = (1, s1 s2/c2, -c1 s2/c2), E[1,:] = (0, c1, s1)
    tau[0] = t1
    tau[1] = s1 * s2 / c2 * t1 + c1 * t2
    tau[2] = -c1 * s2 / c2 * t1 + s1 * t2
    return s
