"""Per-element track-terrain contact law (docs/model.md §8), as allocation-free numba code.

One call of :func:`element_terrain_load` evaluates the contact of ONE track element with the soil: the
four contact points of the authors' model (``nz = 2`` lateral patches, a base point and, on elements that
carry a grouser, a grouser-tip point per patch), their soil-rubber pressure split (§8.2), Janosi shear
(§8.3), bulldozing and grouser traction (§8.4) and the resultant cut vector (§8.5).

Frame: everything is in the **authors' S frame** of the element (docs/model.md §6.1): origin at the element's
x = 0 end, on the outer (ground-side) surface, at the -z edge; ``x_S`` along the track, ``y_S`` the inner
normal (away from the ground on the lower run), ``z_S`` lateral. The caller does all frame work (world
positions, terrain elevation, velocities, the cosine of the tilt) and converts the result.

Point order everywhere (index ``k`` of the per-point arrays)::

    0: O1,1  base point, patch 1 (z = z_1)      2: O2,1  grouser tip, patch 1
    1: O1,2  base point, patch 2 (z = z_2)      3: O2,2  grouser tip, patch 2

with the patch centres ``z_m = w_e (m - 1/2)/n_z`` (:func:`patch_centre`; 0.0375 and 0.1125 m for the
0.15 m track). Soil parameters per point (columns of ``soil``, see ``SOIL_*``, defined once in
:mod:`bunker.forces.soil_laws`): ``mu`` [-], ``kc`` [N/m^(n+1)], ``kphi`` [N/m^(n+2)], ``kv`` [Pa s/m],
``n`` [-], ``c`` [Pa], ``tanphi`` [-], ``K`` [m], ``gamma_s`` [N/m^3] (docs/model.md §9.2 units) and the
code of the point's soil law. Numerical constants come in one float64 vector built by :func:`terrain_consts`
(indices ``C_*``).

Sign convention (docs/model.md §1, §8.5): the function returns the authors' *code cut vector*
``QM = (Qx, Qy, Qz, Mx, My, Mz)``; the **load on the element is -QM** (force -Q and torque -M at the S
origin). Pressure therefore gives ``Qy < 0`` (load +y_S, out of the ground) and shear gives ``Qx`` with the
sign of the sliding velocity ``vx`` (the load opposes sliding).

Soil laws (docs/model.md §8.2)
-------------------------
The normal pressure of a point in contact comes from the point's *soil law*, selected per soil by the
``law:`` key of ``params/terrain/soils.yaml`` and carried in the soil table's ``law`` column: the
authors' Bekker sinkage in series with the rubber (``bekker_rubber``, the default; its split rule is in
:mod:`bunker.forces.soil_laws.bekker_rubber`) or Bekker under a rigid track (``bekker_rigid``). The
registry and the soil-table columns are :mod:`bunker.forces.soil_laws`.

Delayed values are clipped to ``>= 0`` (they are outputs of this law, which are never negative).

Moments are about the S origin, which lies at the -z edge: a laterally symmetric pressure gives
``Mx = -Qy w_e/2`` (zero about the element centre line), not ``Mx = 0``.

Robustness: nothing here raises. NaN inputs are replaced by neutral values (NaN penetration means "not in
contact") and every input is clipped to a wide physical range (``_GUARD_*``; never active in a sane
simulation), so all outputs are finite.

Known non-smooth points that come from the authors' model itself (not from the numerics): the contact
switch at ``sigma = 0`` (force continuous, derivative not), the ``min()`` friction cap, the 1 mm
rigid-ground threshold of bulldozing and grouser traction (a *jump*: the force switches on at its full
value at a depth of 1 mm, see :func:`bulldozing_force`), ``min(depth, h_max)``, the speed ramp at
``|v| = v_ramp`` and the direction floor at ``|v| = v_floor``.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from bunker.forces import soil_laws as sl
from bunker.forces.soil_laws.bekker_rigid import bekker_pressure  # noqa: F401 (re-exported)
from bunker.forces.soil_laws.bekker_rubber import split as soil_rubber_split  # noqa: F401 (re-exported)

# ---------------------------------------------------------------------------------------------------------
# Index constants
# ---------------------------------------------------------------------------------------------------------

C_LE = 0
"""consts index: element length l_e [m] (0.027835)."""
C_WE = 1
"""consts index: element (track) width w_e [m] (0.15); also the b of k = kc/b + kphi."""
C_HE = 2
"""consts index: element thickness h_e [m] (0.012); cap of the side-face bulldozing depth."""
C_HG = 3
"""consts index: grouser height h_g [m] (0.0125)."""
C_ER = 4
"""consts index: rubber Young's modulus E_r [Pa] (1e7); k_r = E_r/(h_e/2) base, E_r/(h_e/2 + h_g) grouser."""
C_KVR = 5
"""consts index: rubber damping k_vr [Pa s/m] (1000)."""
C_NZ = 6
"""consts index: number of lateral patches n_z [-] (must be 2)."""
C_DELAY = 7
"""consts index: delay of the backward-difference rates [s] (1e-3)."""
C_KAPPA_J = 8
"""consts index: shear-displacement decay rate out of contact kappa_j [1/s] (1000)."""
C_V_FLOOR = 9
"""consts index: speed floor of the shear direction [m/s] (0.01)."""
C_V_RAMP = 10
"""consts index: speed of the bulldozing ramp min(|v_z|/v_ramp, 1) [m/s] (0.01)."""
C_W_STEP = 11
"""consts index: sharpness of the smooth step H(v) = (tanh(w v) + 1)/2 [s/m] (1000)."""
C_RIGID_THRESHOLD = 12
"""consts index: depth threshold (along the normal) of bulldozing and grouser traction [m] (1e-3)."""
C_SHEAR_SCHEME = 13
"""consts index: shear update in contact: 0 = backward Euler, 1 = trapezoidal."""
N_CONSTS = 14
"""Length of the consts vector."""

SHEAR_BACKWARD_EULER = 0
"""Shear scheme: j = j_n + h v (in contact)."""
SHEAR_TRAPEZOIDAL = 1
"""Shear scheme: j = j_n + h/2 (v_n + v) (in contact)."""

SOIL_MU = sl.COLUMNS.index("mu")
"""soil column: friction coefficient mu_s [-]."""
SOIL_KC = sl.COLUMNS.index("kc")
"""soil column: cohesive modulus k_c [N/m^(n+1)]."""
SOIL_KPHI = sl.COLUMNS.index("kphi")
"""soil column: frictional modulus k_phi [N/m^(n+2)]."""
SOIL_KV = sl.COLUMNS.index("kv")
"""soil column: soil damping k_v [Pa s/m]."""
SOIL_N = sl.COLUMNS.index("n")
"""soil column: sinkage exponent n [-]."""
SOIL_C = sl.COLUMNS.index("c")
"""soil column: cohesion c_s [Pa]."""
SOIL_TANPHI = sl.COLUMNS.index("tanphi")
"""soil column: tangent of the internal friction angle [-]."""
SOIL_K = sl.COLUMNS.index("K")
"""soil column: Janosi shear modulus K [m]."""
SOIL_GAMMA = sl.COLUMNS.index("gamma_s")
"""soil column: soil weight density gamma_s [N/m^3]."""
SOIL_LAW = sl.COLUMNS.index("law")
"""soil column: code of the soil law (:func:`bunker.forces.soil_laws.law_code`)."""
N_SOIL = sl.N_SOIL
"""Number of soil columns."""

PT_O1_1 = 0
"""Point index: base point of patch 1."""
PT_O1_2 = 1
"""Point index: base point of patch 2."""
PT_O2_1 = 2
"""Point index: grouser tip of patch 1."""
PT_O2_2 = 3
"""Point index: grouser tip of patch 2."""
N_POINTS = 4
"""Number of contact points per element."""

QM_QX, QM_QY, QM_QZ, QM_MX, QM_MY, QM_MZ = 0, 1, 2, 3, 4, 5
"""Indices of the cut vector QM_out."""

# Numerical guards (never active in a sane simulation; they only keep outputs finite).
_GUARD_SIGMA = 1.0  # max penetration [m]
_GUARD_DL = 1.0e6  # max delayed rubber deflection [m] (sigma/cos_theta with cos_theta >= 1e-6)
_GUARD_V = 1.0e3  # max |velocity| [m/s]
_GUARD_J = 1.0e3  # max |shear displacement| [m]
_GUARD_H = 1.0e3  # max time since the committed state [s]
_GUARD_PARAM = 1.0e20  # max soil parameter
_GUARD_N = (0.05, 10.0)  # range of the sinkage exponent
_GUARD_K = 1.0e-12  # min Janosi modulus [m]
_COS_FLOOR = 1.0e-6  # floor of cos(theta) (docs/model.md §8.1; the caller applies it too)


# ---------------------------------------------------------------------------------------------------------
# Python helpers (parameter vectors; the closed-form references are in bunker.forces.closed_form)
# ---------------------------------------------------------------------------------------------------------

_SCHEME_NAMES = {"backward_euler": SHEAR_BACKWARD_EULER, "trapezoidal": SHEAR_TRAPEZOIDAL}


def _check(name: str, value: float, *, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"terrain contact: {name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0.0 or (positive and v == 0.0):
        allowed = "> 0" if positive else ">= 0"
        raise ValueError(f"terrain contact: {name} must be finite and {allowed}, got {value!r}")
    return v


def terrain_consts(
    *,
    l_e: float,
    w_e: float,
    h_e: float,
    h_g: float,
    E_r: float,
    k_vr: float,
    n_z: int,
    delay: float,
    kappa_j: float,
    v_floor: float,
    v_ramp: float,
    w_step: float,
    rigid_threshold: float,
    shear_scheme: int | str,
) -> np.ndarray:
    """Build the consts vector of :func:`element_terrain_load` (docs/model.md §8, YAML ``terrain_contact``).

    Args:
        l_e: element length [m] (authors: 0.027835).
        w_e: element width [m] (0.15); also the plate width b in k = kc/b + kphi.
        h_e: element thickness [m] (0.012).
        h_g: grouser height [m] (0.0125).
        E_r: rubber Young's modulus [Pa] (1e7).
        k_vr: rubber damping [Pa s/m] (1000).
        n_z: number of lateral patches [-]; the kernel implements exactly 2.
        delay: delay of the backward-difference rates [s] (1e-3).
        kappa_j: decay rate of the shear displacement out of contact [1/s] (1000).
        v_floor: speed floor of the shear direction [m/s] (0.01).
        v_ramp: speed of the bulldozing ramp [m/s] (0.01).
        w_step: sharpness of H(v) = (tanh(w v) + 1)/2 [s/m] (1000).
        rigid_threshold: depth along the normal below which bulldozing and grouser traction are off [m]
            (1e-3).
        shear_scheme: 0 or ``"backward_euler"`` (j = j_n + h v), 1 or ``"trapezoidal"``
            (j = j_n + h/2 (v_n + v)).

    Returns:
        float64 array of length ``N_CONSTS``, indexed by the ``C_*`` constants.

    Raises:
        ValueError: naming the argument, its value and what is allowed.
    """
    out = np.empty(N_CONSTS)
    out[C_LE] = _check("l_e", l_e, positive=True)
    out[C_WE] = _check("w_e", w_e, positive=True)
    out[C_HE] = _check("h_e", h_e, positive=True)
    out[C_HG] = _check("h_g", h_g)
    out[C_ER] = _check("E_r", E_r, positive=True)
    out[C_KVR] = _check("k_vr", k_vr)
    if n_z != 2:
        raise ValueError(f"terrain contact: n_z must be 2 (the kernel has two lateral patches), got {n_z!r}")
    out[C_NZ] = 2.0
    out[C_DELAY] = _check("delay", delay, positive=True)
    out[C_KAPPA_J] = _check("kappa_j", kappa_j)
    out[C_V_FLOOR] = _check("v_floor", v_floor, positive=True)
    out[C_V_RAMP] = _check("v_ramp", v_ramp, positive=True)
    out[C_W_STEP] = _check("w_step", w_step, positive=True)
    out[C_RIGID_THRESHOLD] = _check("rigid_threshold", rigid_threshold)
    if isinstance(shear_scheme, str):
        if shear_scheme not in _SCHEME_NAMES:
            raise ValueError(
                f"terrain contact: shear_scheme {shear_scheme!r} unknown; "
                f"valid: {sorted(_SCHEME_NAMES)} or 0, 1"
            )
        scheme = _SCHEME_NAMES[shear_scheme]
    elif shear_scheme in (SHEAR_BACKWARD_EULER, SHEAR_TRAPEZOIDAL) and not isinstance(shear_scheme, bool):
        scheme = int(shear_scheme)
    else:
        raise ValueError(
            "terrain contact: shear_scheme must be 0, 1, 'backward_euler' or 'trapezoidal', "
            f"got {shear_scheme!r}"
        )
    out[C_SHEAR_SCHEME] = float(scheme)
    return out


def soil_params(
    *,
    mu: float,
    kc: float,
    kphi: float,
    kv: float,
    n: float,
    c: float,
    tanphi: float,
    K: float,
    gamma_s: float,
    law: str = sl.DEFAULT_LAW,
) -> np.ndarray:
    """One row of the ``soil`` table (docs/model.md §9.2, YAML ``terrain_presets``), in ``SOIL_*`` order.

    Args:
        mu: friction coefficient mu_s [-].
        kc: cohesive modulus [N/m^(n+1)].
        kphi: frictional modulus [N/m^(n+2)].
        kv: soil damping [Pa s/m].
        n: sinkage exponent [-], > 0.
        c: cohesion [Pa].
        tanphi: tangent of the internal friction angle [-].
        K: Janosi shear modulus [m], > 0.
        gamma_s: weight density [N/m^3].
        law: soil law (:data:`bunker.forces.soil_laws.LAW_NAMES`).

    Returns:
        float64 array of length ``N_SOIL``.

    Raises:
        ValueError: naming the parameter and its value, or the unknown law and the valid ones.
    """
    row = np.empty(N_SOIL)
    row[SOIL_MU] = _check("mu", mu)
    row[SOIL_KC] = _check("kc", kc)
    row[SOIL_KPHI] = _check("kphi", kphi)
    row[SOIL_KV] = _check("kv", kv)
    row[SOIL_N] = _check("n", n, positive=True)
    row[SOIL_C] = _check("c", c)
    row[SOIL_TANPHI] = _check("tanphi", tanphi)
    row[SOIL_K] = _check("K", K, positive=True)
    row[SOIL_GAMMA] = _check("gamma_s", gamma_s)
    row[SOIL_LAW] = sl.law_code(law)
    return row


# ---------------------------------------------------------------------------------------------------------
# Small numba pieces
# ---------------------------------------------------------------------------------------------------------


@njit(cache=True)
def _clean(x, default, lo, hi):
    """x clipped to [lo, hi]; NaN -> default."""
    if math.isnan(x):
        return default
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@njit(cache=True)
def smooth_step(v, w):
    """Smooth step H_w(v) = (tanh(w v) + 1)/2 [-] (v [m/s], w [s/m])."""
    return 0.5 * (math.tanh(w * v) + 1.0)


@njit(cache=True)
def speed_ramp(v, v_ramp):
    """Linear ramp sat(|v|/v_ramp) = min(|v|/v_ramp, 1) [-] (v, v_ramp [m/s])."""
    return min(abs(v) / v_ramp, 1.0)


@njit(cache=True)
def n_phi(tanphi):
    """Passive earth-pressure coefficient N_phi = tan^2(pi/4 + atan(tanphi)/2) [-]."""
    t = math.tan(0.25 * math.pi + 0.5 * math.atan(tanphi))
    return t * t


@njit(cache=True)
def rubber_pressure(dl, dl_delay, kr, kvr, delay):
    """Rubber pressure P = max(0, k_r dl + k_vr (dl - dl_delay)/delay) [Pa] (docs/model.md §8.2).

    Args:
        dl: rubber deflection [m].
        dl_delay: deflection at t - delay [m].
        kr: rubber stiffness [Pa/m].
        kvr: rubber damping [Pa s/m].
        delay: rate delay [s].
    """
    return max(0.0, kr * dl + kvr * (dl - dl_delay) / delay)


@njit(cache=True)
def shear_update(j_n, v, v_n, h, in_contact, kappa_j, scheme):
    """Shear displacement at t_n + h (docs/model.md §8.3; one component).

    In contact: j = j_n + h v (scheme 0, backward Euler) or j = j_n + h/2 (v_n + v) (scheme 1,
    trapezoidal). Out of contact: the exact decay j = j_n exp(-kappa_j h). The contact state is the one at
    t_n + h only (the authors' switch has no event); the trapezoidal form uses v_n also when the point
    was out of contact at t_n.

    Args:
        j_n: committed shear displacement [m].
        v: current material velocity of the point along the component [m/s].
        v_n: committed velocity [m/s] (used by scheme 1 only).
        h: time since the committed state [s].
        in_contact: whether the point is in contact now.
        kappa_j: decay rate out of contact [1/s].
        scheme: SHEAR_BACKWARD_EULER or SHEAR_TRAPEZOIDAL.
    """
    if in_contact:
        if scheme == SHEAR_TRAPEZOIDAL:
            return j_n + 0.5 * h * (v_n + v)
        return j_n + h * v
    return j_n * math.exp(-kappa_j * h)


@njit(cache=True)
def shear_direction(vx, vz, v_floor):
    """Direction cosines (c, s) = (vx, vz)/max(v_floor, |v|) [-] (docs/model.md §8.3).

    Below v_floor the cosines shrink linearly.
    """
    d = max(v_floor, math.hypot(vx, vz))
    return vx / d, vz / d


@njit(cache=True)
def janosi_shear_stress(p, j, mu, c, tanphi, K):
    """Janosi-Hanamoto shear stress tau = min(mu P, c + tanphi P)(1 - exp(-j/K)) [Pa] (docs/model.md §8.3).

    Args:
        p: normal pressure P >= 0 [Pa].
        j: magnitude of the shear displacement [m], >= 0.
        mu: friction coefficient [-].
        c: cohesion [Pa].
        tanphi: tangent of the internal friction angle [-].
        K: shear modulus [m], > 0.
    """
    return min(mu * p, c + tanphi * p) * -math.expm1(-j / K)


@njit(cache=True)
def bulldozing_force(depth, depth_max, gamma, c, nphi, length, threshold):
    """Bulldozing force magnitude on a face (docs/model.md §8.4; Wong's form, docs/model.md §13.5) [N].

    F = (gamma h^2 N_phi/2 + 2 c h sqrt(N_phi)) length with h = min(depth, depth_max), and F = 0 unless
    depth > threshold. **Jump at the threshold** (as in the authors' code): F switches from 0 to the full
    value at depth = threshold (for depth_max >= threshold it is the bracket at h = threshold times length).

    Args:
        depth: sinkage along the element normal dZ/cos(theta) [m].
        depth_max: face height (h_e for element side faces, h_g for grouser end faces) [m].
        gamma: soil weight density [N/m^3].
        c: cohesion [Pa].
        nphi: N_phi [-].
        length: face length (l_e or the grouser part length lg) [m].
        threshold: rigid-ground depth threshold [m].
    """
    if not depth > threshold:
        return 0.0
    hc = min(depth, depth_max)
    return (0.5 * gamma * hc * hc * nphi + 2.0 * c * hc * math.sqrt(nphi)) * length


@njit(cache=True)
def grouser_traction(depth, h_g, p_base, gamma, c, nphi, K, jx, width, threshold):
    """Grouser traction magnitude F_t of one patch (docs/model.md §8.4) [N].

    F_t = (gamma h^2 N_phi/2 + P1 h N_phi + 2 c h sqrt(N_phi)) width (1 - exp(-|jx|/K)) with
    h = min(depth, h_g), and F_t = 0 unless depth > threshold (jump at the threshold, as in the code).
    The caller applies the direction: F_gr = F_t H(vx) if fr, F_gl = -F_t H(-vx) if fl.

    Args:
        depth: grouser-tip sinkage along the element normal dZ2/cos(theta) [m].
        h_g: grouser height [m].
        p_base: base-point pressure P1 of the same patch [Pa].
        gamma: soil weight density [N/m^3] (at the grouser point).
        c: cohesion [Pa] (grouser point).
        nphi: N_phi [-] (grouser point).
        K: Janosi modulus [m] (grouser point).
        jx: longitudinal shear displacement of the grouser point [m].
        width: patch width w_e/n_z [m].
        threshold: rigid-ground depth threshold [m].
    """
    if not depth > threshold:
        return 0.0
    ht = min(depth, h_g)
    bracket = 0.5 * gamma * ht * ht * nphi + p_base * ht * nphi + 2.0 * c * ht * math.sqrt(nphi)
    return bracket * width * -math.expm1(-abs(jx) / K)


@njit(cache=True)
def _soil(soil, k, col):
    """Cleaned soil parameter of point k (NaN -> neutral, clipped to the guard range)."""
    x = soil[k, col]
    if col == SOIL_N:
        return _clean(x, 1.0, _GUARD_N[0], _GUARD_N[1])
    if col == SOIL_K:
        return _clean(x, _GUARD_K, _GUARD_K, _GUARD_PARAM)
    return _clean(x, 0.0, 0.0, _GUARD_PARAM)


@njit(cache=True)
def patch_centre(w_e, n_z, m):
    """Lateral z_S of the centre of patch m = 0 ... n_z - 1: w_e (m + 1/2)/n_z [m] (docs/model.md §8.1).

    Args:
        w_e: element (track) width [m].
        n_z: number of lateral patches [-] (a float, as in the consts vector).
        m: patch index (0: the patch at the -z edge).
    """
    return w_e * (m + 0.5) / n_z


@njit(cache=True, inline="always")
def _face_bulldozing(dz, k, cth, depth_max, soil, nphi, length, thr, vz, v_ramp, w_step, toward_plus):
    """Signed lateral bulldozing force of one face from the sinkage dz[k] of point k (docs/model.md §8.4) [N].

    The face at the +z edge (``toward_plus``) pushes soil only while the element moves towards +z, the
    one at the -z edge only towards -z: F = +-F_b min(|vz|/v_ramp, 1) H(+-vz).
    """
    gamma = _soil(soil, k, SOIL_GAMMA)
    f = bulldozing_force(dz[k] / cth, depth_max, gamma, _soil(soil, k, SOIL_C), nphi, length, thr)
    v = _clean(vz[k], 0.0, -_GUARD_V, _GUARD_V)
    if toward_plus:
        return f * speed_ramp(v, v_ramp) * smooth_step(v, w_step)
    return -f * speed_ramp(v, v_ramp) * smooth_step(-v, w_step)


# ---------------------------------------------------------------------------------------------------------
# The element law
# ---------------------------------------------------------------------------------------------------------

GrouserPiece = namedtuple("GrouserPiece", "present base_x tip_x length face_plus face_minus")
"""The grouser piece an element carries (docs/model.md Appendix A), in its S frame.

Attributes:
    present: whether the element carries (part of) a grouser; without one the O2 points are inactive.
    base_x: x_S of the base points O1 [m] (l_e/2 when there is no grouser).
    tip_x: x_S of the grouser points O2 [m] (ignored without grouser).
    length: length of the grouser part in the element [m] (ignored without grouser).
    face_plus: the grouser face at the larger-x end lies in the element (traction F_gr acts).
    face_minus: the grouser face at the smaller-x end lies in the element (traction F_gl acts).
"""

ShearState = namedtuple("ShearState", "shear_x shear_z vel_x vel_z")
"""Committed shear state of the four points, (4,) arrays each: shear displacement along x_S and z_S [m]
and the point velocity along x_S and z_S [m/s] (the latter for the trapezoidal shear scheme only)."""

DelayedState = namedtuple("DelayedState", "sinkage deflection")
"""The four points' soil sinkage dZ and rubber deflection dl at t - delay [m], (4,) arrays."""

LawOutput = namedtuple("LawOutput", "cut shear_x shear_z sinkage deflection pressure")
"""Outputs of :func:`element_terrain_load`, written in place.

Attributes:
    cut: (6,) code cut vector (Qx, Qy, Qz [N], Mx, My, Mz [N m]) in S components about the S origin. The
        LOAD ON THE ELEMENT is -cut.
    shear_x, shear_z: (4,) shear displacement along x_S, z_S at t [m].
    sinkage: (4,) soil sinkage dZ [m] (0 out of contact).
    deflection: (4,) rubber deflection dl [m] (0 out of contact).
    pressure: (4,) normal pressure P >= 0 [Pa].
"""


def law_output() -> LawOutput:
    """Zeroed output arrays of :func:`element_terrain_load`."""
    return LawOutput(np.zeros(6), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4))


@njit(cache=True)
def element_terrain_load(sigma, cos_theta, vel_x, vel_z, soil, grouser, consts, h, committed, delayed, out):
    """Track-terrain load of one element (docs/model.md §8) in the S frame; writes ``out`` (a LawOutput).

    Per-point arrays have length 4 in the order O1,1, O1,2, O2,1, O2,2 (``PT_*``). Frame: S of the element
    (x along the track, y inner normal, z lateral; origin at the x = 0 end, outer surface, -z edge).

    Args:
        sigma: (4,) vertical penetration [m] = terrain elevation below the point minus the point's vertical
            coordinate; > 0 means below the surface (in contact). NaN = not in contact.
        cos_theta: cosine between the element normal y_S and the world vertical [-] (floored at 1e-6).
        vel_x: (4,) material velocity of the point along x_S [m/s].
        vel_z: (4,) material velocity of the point along z_S [m/s].
        soil: (4, N_SOIL) soil table rows of the points, columns ``SOIL_*`` (mu [-], kc [N/m^(n+1)],
            kphi [N/m^(n+2)], kv [Pa s/m], n [-], c [Pa], tanphi [-], K [m], gamma_s [N/m^3], law code).
        grouser: the element's :data:`GrouserPiece` (scalars).
        consts: (N_CONSTS,) float64 vector from :func:`terrain_consts` (``C_*``).
        h: time since the committed state [s] (>= 0).
        committed: :data:`ShearState` of the four points at the committed time.
        delayed: :data:`DelayedState` (sinkage, rubber deflection at t - delay).
        out: :data:`LawOutput`, overwritten.
    """
    l_e = consts[C_LE]
    w_e = consts[C_WE]
    h_e = consts[C_HE]
    h_g = consts[C_HG]
    e_r = consts[C_ER]
    k_vr = consts[C_KVR]
    n_z = consts[C_NZ]
    delay = consts[C_DELAY]
    kappa_j = consts[C_KAPPA_J]
    v_floor = consts[C_V_FLOOR]
    v_ramp = consts[C_V_RAMP]
    w_step = consts[C_W_STEP]
    thr = consts[C_RIGID_THRESHOLD]
    scheme = int(consts[C_SHEAR_SCHEME])
    jx_out = out.shear_x
    jz_out = out.shear_z
    dZ_out = out.sinkage
    dl_out = out.deflection
    P_out = out.pressure

    has = bool(grouser.present)
    cth = _clean(cos_theta, 1.0, _COS_FLOOR, 1.0)
    hs = _clean(h, 0.0, 0.0, _GUARD_H)
    x1 = _clean(grouser.base_x, 0.5 * l_e, 0.0, l_e)
    if has:
        lgc = _clean(grouser.length, 0.0, 0.0, l_e)
        x2 = _clean(grouser.tip_x, 0.5 * l_e, 0.0, l_e)
    else:
        lgc = 0.0
        x2 = 0.0
    a_g = lgc * w_e / n_z
    a_f = l_e * w_e / n_z - a_g
    kr_base = e_r / (0.5 * h_e)
    kr_grouser = e_r / (0.5 * h_e + h_g)
    decay = math.exp(-kappa_j * hs)

    qx = 0.0
    qy = 0.0
    qz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0

    # Pressure and shear at the four points (§8.2, §8.3) and their share of §8.5.
    for k in range(N_POINTS):
        on_grouser = k >= PT_O2_1
        m = k - PT_O2_1 if on_grouser else k
        z_m = patch_centre(w_e, n_z, m)
        vxk = _clean(vel_x[k], 0.0, -_GUARD_V, _GUARD_V)
        vzk = _clean(vel_z[k], 0.0, -_GUARD_V, _GUARD_V)
        jxn = _clean(committed.shear_x[k], 0.0, -_GUARD_J, _GUARD_J)
        jzn = _clean(committed.shear_z[k], 0.0, -_GUARD_J, _GUARD_J)
        sig = sigma[k]
        active = sig > 0.0 and (has or not on_grouser)
        dz = 0.0
        dl = 0.0
        p = 0.0
        tau = 0.0
        if active:
            sig = min(sig, _GUARD_SIGMA)
            kb = _soil(soil, k, SOIL_KC) / w_e + _soil(soil, k, SOIL_KPHI)
            kr = kr_grouser if on_grouser else kr_base
            zd = _clean(delayed.sinkage[k], 0.0, 0.0, _GUARD_SIGMA)
            dld = _clean(delayed.deflection[k], 0.0, 0.0, _GUARD_DL)
            n_k = _soil(soil, k, SOIL_N)
            kv_k = _soil(soil, k, SOIL_KV)
            law = soil[k, SOIL_LAW]
            dz, dl, p = sl.normal_pressure(law, sig, cth, kb, n_k, kv_k, zd, kr, k_vr, dld, delay)
            vxnk = _clean(committed.vel_x[k], 0.0, -_GUARD_V, _GUARD_V)
            vznk = _clean(committed.vel_z[k], 0.0, -_GUARD_V, _GUARD_V)
            jx = shear_update(jxn, vxk, vxnk, hs, True, kappa_j, scheme)
            jz = shear_update(jzn, vzk, vznk, hs, True, kappa_j, scheme)
            jx = _clean(jx, 0.0, -_GUARD_J, _GUARD_J)
            jz = _clean(jz, 0.0, -_GUARD_J, _GUARD_J)
            tau = janosi_shear_stress(
                p,
                math.hypot(jx, jz),
                _soil(soil, k, SOIL_MU),
                _soil(soil, k, SOIL_C),
                _soil(soil, k, SOIL_TANPHI),
                _soil(soil, k, SOIL_K),
            )
        else:
            jx = jxn * decay
            jz = jzn * decay
        jx_out[k] = jx
        jz_out[k] = jz
        dZ_out[k] = dz
        dl_out[k] = dl
        P_out[k] = p

        cd, sd = shear_direction(vxk, vzk, v_floor)
        area = a_g if on_grouser else a_f
        fp = area * p  # pressure force magnitude (acts as Qy = -fp)
        fx = area * tau * cd
        fz = area * tau * sd
        qx += fx
        qy -= fp
        qz += fz
        if on_grouser:  # applied at the grouser tip (x2, -h_g, z_m)
            mx += fp * z_m - h_g * fz
            my += z_m * fx - x2 * fz
            mz += -x2 * fp + h_g * fx
        else:  # applied at the base point (x1, 0, z_m)
            mx += fp * z_m
            my += z_m * fx - x1 * fz
            mz += -x1 * fp

    # N_phi per point: the four points usually share one soil, so tan/atan run once (same values)
    tp0 = _soil(soil, PT_O1_1, SOIL_TANPHI)
    np0 = n_phi(tp0)
    tp = _soil(soil, PT_O1_2, SOIL_TANPHI)
    np1 = np0 if tp == tp0 else n_phi(tp)
    tp = _soil(soil, PT_O2_1, SOIL_TANPHI)
    np2 = np0 if tp == tp0 else n_phi(tp)
    tp = _soil(soil, PT_O2_2, SOIL_TANPHI)
    np3 = np0 if tp == tp0 else n_phi(tp)

    # Lateral bulldozing on the element side faces (§8.4): F1 at the +z edge (patch 2), F2 at the -z edge.
    h1 = min(dZ_out[PT_O1_2] / cth, h_e)
    h2 = min(dZ_out[PT_O1_1] / cth, h_e)
    f_br = _face_bulldozing(dZ_out, PT_O1_2, cth, h_e, soil, np1, l_e, thr, vel_z, v_ramp, w_step, True)
    f_bl = _face_bulldozing(dZ_out, PT_O1_1, cth, h_e, soil, np0, l_e, thr, vel_z, v_ramp, w_step, False)

    fg_br = 0.0
    fg_bl = 0.0
    b1 = 0.0
    b2 = 0.0
    if has:
        # Grouser levers b_m (§8.5) and end-face bulldozing F3 (patch 2), F4 (patch 1).
        b1 = h_g - dl_out[PT_O2_1] - 0.5 * min(dZ_out[PT_O2_1] / cth, h_g - dl_out[PT_O2_1])
        b2 = h_g - dl_out[PT_O2_2] - 0.5 * min(dZ_out[PT_O2_2] / cth, h_g - dl_out[PT_O2_2])
        fg_br = _face_bulldozing(dZ_out, PT_O2_2, cth, h_g, soil, np3, lgc, thr, vel_z, v_ramp, w_step, True)
        fg_bl = _face_bulldozing(dZ_out, PT_O2_1, cth, h_g, soil, np2, lgc, thr, vel_z, v_ramp, w_step, False)

        # Longitudinal grouser traction per patch, applied at (x2, -b_m, z_m).
        for m in range(2):
            k = PT_O2_1 + m
            z_m = patch_centre(w_e, n_z, m)
            b_m = b1 if m == 0 else b2
            ft = grouser_traction(
                dZ_out[k] / cth,
                h_g,
                P_out[PT_O1_1 + m],
                _soil(soil, k, SOIL_GAMMA),
                _soil(soil, k, SOIL_C),
                np2 if m == 0 else np3,
                _soil(soil, k, SOIL_K),
                jx_out[k],
                w_e / n_z,
                thr,
            )
            vxk = _clean(vel_x[k], 0.0, -_GUARD_V, _GUARD_V)
            f_t = 0.0
            if grouser.face_plus:
                f_t += ft * smooth_step(vxk, w_step)
            if grouser.face_minus:
                f_t -= ft * smooth_step(-vxk, w_step)
            qx += f_t
            my += f_t * z_m
            mz += f_t * b_m

    qz += f_br + f_bl + fg_br + fg_bl
    mx += -fg_br * b2 - fg_bl * b1 + 0.5 * (f_br * h1 + f_bl * h2)
    my += -x1 * (f_br + f_bl) - x2 * (fg_br + fg_bl)

    cut = out.cut
    cut[QM_QX] = qx
    cut[QM_QY] = qy
    cut[QM_QZ] = qz
    cut[QM_MX] = mx
    cut[QM_MY] = my
    cut[QM_MZ] = mz
