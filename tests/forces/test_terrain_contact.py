"""Tests of the per-element track-terrain contact law (docs/model.md §8): signs, zero load out of contact,
continuity (and the specified jumps) at switches, closed-form static cases, shear-state updates, the
§8.5 resultant, and robustness against NaN/huge inputs."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from bunker.forces import closed_form as cf
from bunker.forces import terrain_contact as tc

# Reference numbers of the authors' model (docs/model.md §8 and §9.2; bunker_pro.yaml `terrain_contact`,
# `terrain_presets`). Tests hold them as golden values; the simulator takes them from params/.
CONSTS_KW = dict(
    l_e=0.027835,
    w_e=0.15,
    h_e=0.012,
    h_g=0.0125,
    E_r=1.0e7,
    k_vr=1000.0,
    n_z=2,
    delay=1.0e-3,
    kappa_j=1000.0,
    v_floor=0.01,
    v_ramp=0.01,
    w_step=1000.0,
    rigid_threshold=1.0e-3,
    shear_scheme=0,
)
CONSTS = tc.terrain_consts(**CONSTS_KW)
CONSTS_TRAP = tc.terrain_consts(**{**CONSTS_KW, "shear_scheme": "trapezoidal"})
L_E, W_E, H_E, H_G = 0.027835, 0.15, 0.012, 0.0125
KR_BASE = 1.0e7 / (H_E / 2)  # 1.6666667e9 Pa/m
KR_GROUSER = 1.0e7 / (H_E / 2 + H_G)  # 5.4054054e8 Pa/m
Z_M = (0.0375, 0.1125)

SANDY = dict(
    mu=0.9,
    kc=52530.0,
    kphi=1127970.0,
    kv=530100.0,
    n=0.9,
    c=0.0,
    tanphi=0.36397023426620234,
    K=0.025,
    gamma_s=11000.0,
)
RIGID = dict(
    mu=0.7,
    kc=0.0,
    kphi=1.0e10,
    kv=1.0e5,
    n=1.0,
    c=2.2539e6,
    tanphi=0.9826972631156902,
    K=0.0002,
    gamma_s=14126.4,
)
K_SANDY = SANDY["kc"] / W_E + SANDY["kphi"]

# Grouser data of three elements (docs/model.md Appendix A): 7 (complete grouser), 1 (half, fr only),
# 6 (none).
FULL = dict(has_grouser=True, cm1=0.019573828, cm2=0.00879, lg=0.0146, fr=True, fl=True)
HALF = dict(has_grouser=True, cm1=0.0175675, cm2=0.00365, lg=0.0073, fr=True, fl=False)
NONE = dict(has_grouser=False, cm1=L_E / 2, cm2=0.0, lg=0.0, fr=False, fl=False)


def _four(a) -> np.ndarray:
    return np.broadcast_to(np.asarray(a, dtype=float), (4,)).copy()


def _soil(soil) -> np.ndarray:
    if isinstance(soil, dict):
        return np.tile(tc.soil_params(**soil), (4, 1))
    soil = np.asarray(soil, dtype=float)
    return np.tile(soil, (4, 1)) if soil.ndim == 1 else soil.copy()


def run(
    sigma,
    *,
    cos_theta=1.0,
    vx=0.0,
    vz=0.0,
    soil=SANDY,
    element=FULL,
    consts=CONSTS,
    h=1.0e-3,
    jx_n=0.0,
    jz_n=0.0,
    vx_n=0.0,
    vz_n=0.0,
    dZ_delay=0.0,
    dl_delay=0.0,
):
    """Call the kernel with scalars broadcast to the 4 points; return the outputs."""
    out = SimpleNamespace(
        QM=np.zeros(6), jx=np.zeros(4), jz=np.zeros(4), dZ=np.zeros(4), dl=np.zeros(4), P=np.zeros(4)
    )
    tc.element_terrain_load(
        _four(sigma),
        float(cos_theta),
        _four(vx),
        _four(vz),
        _soil(soil),
        tc.GrouserPiece(*(element[k] for k in ("has_grouser", "cm1", "cm2", "lg", "fr", "fl"))),
        consts,
        float(h),
        tc.ShearState(_four(jx_n), _four(jz_n), _four(vx_n), _four(vz_n)),
        tc.DelayedState(_four(dZ_delay), _four(dl_delay)),
        tc.LawOutput(out.QM, out.jx, out.jz, out.dZ, out.dl, out.P),
    )
    return out


def _areas(element):
    a_g = element["lg"] * W_E / 2 if element["has_grouser"] else 0.0
    return L_E * W_E / 2 - a_g, a_g


def _nphi(tanphi):
    return math.tan(math.pi / 4 + 0.5 * math.atan(tanphi)) ** 2


def _H(v):
    return 0.5 * (math.tanh(1000.0 * v) + 1.0)


def _sat(v):
    return min(abs(v) / 0.01, 1.0)


def reference_resultant(o, *, cos_theta, vx, vz, soil, element):
    """§8.4-§8.5 written out verbatim from docs/model.md, from the per-point outputs of the kernel."""
    vx, vz, S = _four(vx), _four(vz), _soil(soil)
    P, dZ, dl, jx, jz = o.P, o.dZ, o.dl, o.jx, o.jz
    a_f, a_g = _areas(element)
    g = element["has_grouser"]
    x1, x2, lg = element["cm1"], element["cm2"], element["lg"]
    thr = 1.0e-3

    def par(k, name):
        return S[k, ["mu", "kc", "kphi", "kv", "n", "c", "tanphi", "K", "gamma_s"].index(name)]

    def bull(depth, hmax, k, length):
        if not depth > thr:
            return 0.0
        hh = min(depth, hmax)
        nphi = _nphi(par(k, "tanphi"))
        return (0.5 * par(k, "gamma_s") * hh**2 * nphi + 2 * par(k, "c") * hh * math.sqrt(nphi)) * length

    tau = [
        min(par(k, "mu") * P[k], par(k, "c") + par(k, "tanphi") * P[k])
        * (1 - math.exp(-math.hypot(jx[k], jz[k]) / par(k, "K")))
        for k in range(4)
    ]
    c = [vx[k] / max(0.01, math.hypot(vx[k], vz[k])) for k in range(4)]
    s = [vz[k] / max(0.01, math.hypot(vx[k], vz[k])) for k in range(4)]
    h1 = min(dZ[1] / cos_theta, H_E)
    h2 = min(dZ[0] / cos_theta, H_E)
    F_br = bull(dZ[1] / cos_theta, H_E, 1, L_E) * _sat(vz[1]) * _H(vz[1])
    F_bl = -bull(dZ[0] / cos_theta, H_E, 0, L_E) * _sat(vz[0]) * _H(-vz[0])
    Fp_br = Fp_bl = 0.0
    b = [0.0, 0.0]
    Fg = [0.0, 0.0]  # F_gr,m + F_gl,m
    if g:
        Fp_br = bull(dZ[3] / cos_theta, H_G, 3, lg) * _sat(vz[3]) * _H(vz[3])
        Fp_bl = -bull(dZ[2] / cos_theta, H_G, 2, lg) * _sat(vz[2]) * _H(-vz[2])
        for m in range(2):
            k = 2 + m
            b[m] = H_G - dl[k] - 0.5 * min(dZ[k] / cos_theta, H_G - dl[k])
            d = dZ[k] / cos_theta
            if d > thr:
                ht = min(d, H_G)
                nphi = _nphi(par(k, "tanphi"))
                Ft = (
                    (
                        0.5 * par(k, "gamma_s") * ht**2 * nphi
                        + P[m] * ht * nphi
                        + 2 * par(k, "c") * ht * math.sqrt(nphi)
                    )
                    * (W_E / 2)
                    * (1 - math.exp(-abs(jx[k]) / par(k, "K")))
                )
                Fg[m] = (Ft * _H(vx[k]) if element["fr"] else 0.0) - (
                    Ft * _H(-vx[k]) if element["fl"] else 0.0
                )
    Qx = a_f * (tau[0] * c[0] + tau[1] * c[1]) + a_g * (tau[2] * c[2] + tau[3] * c[3]) + sum(Fg)
    Qy = -(a_f * (P[0] + P[1]) + a_g * (P[2] + P[3]))
    Qz = (
        a_f * (tau[0] * s[0] + tau[1] * s[1])
        + a_g * (tau[2] * s[2] + tau[3] * s[3])
        + F_br
        + F_bl
        + Fp_br
        + Fp_bl
    )
    Mx = (
        a_f * (P[0] * Z_M[0] + P[1] * Z_M[1])
        + a_g * (P[2] * Z_M[0] + P[3] * Z_M[1])
        - a_g * (tau[2] * H_G * s[2] + tau[3] * H_G * s[3])
        - Fp_br * b[1]
        - Fp_bl * b[0]
        + 0.5 * (F_br * h1 + F_bl * h2)
    )
    My = (
        a_f * sum(tau[m] * (Z_M[m] * c[m] - x1 * s[m]) for m in range(2))
        + a_g * sum(tau[2 + m] * (Z_M[m] * c[2 + m] - x2 * s[2 + m]) for m in range(2))
        - x1 * (F_br + F_bl)
        - x2 * (Fp_br + Fp_bl)
        + sum(Fg[m] * Z_M[m] for m in range(2))
    )
    Mz = (
        -a_f * x1 * (P[0] + P[1])
        - a_g * x2 * (P[2] + P[3])
        + a_g * (tau[2] * H_G * c[2] + tau[3] * H_G * c[3])
        + sum(Fg[m] * b[m] for m in range(2))
    )
    return np.array([Qx, Qy, Qz, Mx, My, Mz])


# ----------------------------------------------------------------------------------------------------------
# Out of contact
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("element", [FULL, HALF, NONE])
@pytest.mark.parametrize(
    "sigma", [[-1e-3, 0.0, -0.5, -1e-12], [0.0, 0.0, 0.0, 0.0], [-1.0, -1.0, -1.0, -1.0]]
)
def test_zero_load_out_of_contact(element, sigma):
    o = run(sigma, vx=0.3, vz=-0.2, jx_n=0.01, jz_n=-0.02, dZ_delay=0.004, dl_delay=1e-4, element=element)
    assert np.all(o.QM == 0.0)
    assert np.all(o.P == 0.0) and np.all(o.dZ == 0.0) and np.all(o.dl == 0.0)


def test_no_grouser_makes_o2_points_inactive():
    sigma = [0.01, 0.012, 0.02, 0.03]
    o = run(sigma, vx=0.2, vz=0.1, jx_n=0.01, element=NONE)
    assert np.all(o.P[2:] == 0.0) and np.all(o.dZ[2:] == 0.0) and np.all(o.dl[2:] == 0.0)
    assert np.all(o.P[:2] > 0.0)
    ref = run([0.01, 0.012, -1.0, -1.0], vx=0.2, vz=0.1, jx_n=0.01, element=NONE)
    np.testing.assert_array_equal(o.QM, ref.QM)
    # Grouser data are ignored without a grouser.
    junk = dict(NONE, cm2=0.02, lg=0.01, fr=True, fl=True)
    np.testing.assert_array_equal(run(sigma, vx=0.2, vz=0.1, jx_n=0.01, element=junk).QM, o.QM)
    # The O2 shear states decay as out of contact.
    np.testing.assert_allclose(o.jx[2:], 0.01 * math.exp(-1000.0 * 1e-3), rtol=1e-15)


# ----------------------------------------------------------------------------------------------------------
# Normal pressure: static Bekker, series springs, the P = 0 rule
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("cos_theta", [1.0, 0.8])
@pytest.mark.parametrize("sig", [0.002, 0.01, 0.03])
def test_static_bekker_split_sandy_loam(cos_theta, sig):
    sigma = np.array([sig, 0.7 * sig, 1.3 * sig, 0.5 * sig])
    kr = [KR_BASE, KR_BASE, KR_GROUSER, KR_GROUSER]
    ref = [cf.static_soil_rubber_split(sigma[k], cos_theta, K_SANDY, 0.9, kr[k]) for k in range(4)]
    dz_ref = np.array([r[0] for r in ref])
    dl_ref = np.array([r[1] for r in ref])
    # Steady state: the delayed values equal the static solution, so the rate terms vanish.
    o = run(sigma, cos_theta=cos_theta, dZ_delay=dz_ref, dl_delay=dl_ref)
    for k in range(4):
        assert o.P[k] == pytest.approx(K_SANDY * o.dZ[k] ** 0.9, rel=1e-10)
        assert o.P[k] == pytest.approx(kr[k] * o.dl[k], rel=1e-10)
        assert o.dZ[k] + o.dl[k] * cos_theta == pytest.approx(sigma[k], rel=1e-10)
        assert o.dZ[k] == pytest.approx(dz_ref[k], rel=1e-10)


@pytest.mark.parametrize("p", [1.0e3, 5.0e4, 3.0e5])
def test_static_sinkage_under_given_pressure(p):
    kc, kphi, n = SANDY["kc"], SANDY["kphi"], SANDY["n"]
    z = cf.bekker_sinkage(p, kc, kphi, n, W_E)
    assert K_SANDY * z**n == pytest.approx(p, rel=1e-14)
    assert cf.bekker_sinkage(p, 0.0, 2.0e6, 1.0, W_E) == pytest.approx(p / 2.0e6, rel=1e-15)
    cos_theta = 0.9
    dl = p / KR_BASE
    o = run(z + dl * cos_theta, cos_theta=cos_theta, dZ_delay=z, dl_delay=dl, element=NONE)
    assert o.dZ[0] == pytest.approx(z, rel=1e-10)
    assert o.P[0] == pytest.approx(p, rel=1e-10)
    assert o.dl[0] == pytest.approx(dl, rel=1e-8)


@pytest.mark.parametrize("cos_theta", [1.0, 0.5])
def test_series_spring_limit_on_rigid_soil(cos_theta):
    """n = 1: dZ = P/k, dl = P/k_r; the rubber takes cos k/(k_r + cos k) of sigma (86 %/95 % at cos = 1)."""
    k = RIGID["kphi"]
    sig = 1.0e-4
    kr = np.array([KR_BASE, KR_BASE, KR_GROUSER, KR_GROUSER])
    p = sig / (1.0 / k + cos_theta / kr)
    o = run(sig, cos_theta=cos_theta, soil=RIGID, dZ_delay=p / k, dl_delay=p / kr)
    share = o.dl * cos_theta / sig
    np.testing.assert_allclose(share, cos_theta * k / (kr + cos_theta * k), rtol=1e-10)
    assert np.all(share[:2] > 0.74) and np.all(share[2:] > 0.9)
    np.testing.assert_allclose(o.P, p, rtol=1e-10)
    # Sinkage stays micrometres: bulldozing and traction are off (rigid-ground switch).
    assert np.all(o.dZ < 1e-3)


def test_transient_split_includes_rates():
    """Unloaded history (delays 0): both rates act, P = k dZ^n + kv dZ/delay = (k_r + k_vr/delay) dl."""
    o = run(0.01, element=NONE, dZ_delay=0.0, dl_delay=0.0)
    z, dl, p = o.dZ[0], o.dl[0], o.P[0]
    assert p == pytest.approx(K_SANDY * z**0.9 + SANDY["kv"] * z / 1e-3, rel=1e-12)
    assert p == pytest.approx((KR_BASE + 1000.0 / 1e-3) * dl, rel=1e-9)
    assert z + dl == pytest.approx(0.01, rel=1e-14)


def test_unloading_rule_keeps_scaled_split_in_admissible_interval():
    """P = 0 (fast unloading): both brackets <= 0, dZ + dl cos = sigma, and dZ is the delayed split scaled
    to sigma, sigma dZ_d/(dZ_d + dl_d cos), projected onto the interval where both brackets are <= 0."""

    def brackets(z, dl, zd, dld, kv=SANDY["kv"]):
        return K_SANDY * z**0.9 + kv * (z - zd) / 1e-3, KR_BASE * dl + 1000.0 * (dl - dld) / 1e-3

    cos_theta = 0.9
    # Admissible scaled split: sigma drops to 1e-4 of its delayed value.
    zd, dld = 1.0e-3, 1.0e-3
    sig = 1.0e-4 * (zd + dld * cos_theta)
    o = run(sig, cos_theta=cos_theta, dZ_delay=zd, dl_delay=dld, element=NONE)
    z, dl = o.dZ[0], o.dl[0]
    assert o.P[0] == 0.0
    assert z + dl * cos_theta == pytest.approx(sig, rel=1e-14)
    assert max(brackets(z, dl, zd, dld)) <= 0.0
    assert z == pytest.approx(sig * zd / (zd + dld * cos_theta), rel=1e-14)
    # (a) Projection from above onto S(dZ) = 0: nearly undamped soil (kv = 0.1 Pa s/m); the scaled split
    # 1e-7 m has S > 0.
    zd, dld, sig = 1.0e-3, 1.0e-3, 2.0e-7
    z, dl, p = tc.soil_rubber_split(sig, 1.0, K_SANDY, 0.9, 0.1, zd, KR_BASE, 1000.0, dld, 1e-3)
    s_br, r_br = brackets(z, dl, zd, dld, kv=0.1)
    assert p == 0.0 and z < 0.2 * sig
    assert s_br == pytest.approx(0.0, abs=1e-9) and r_br < 0.0
    # (b) Projection from below onto R(dl) = 0: sigma halves from a soil-dominated split; the rubber
    # bracket allows only dl <= k_vr/delay dl_d/(k_r + k_vr/delay).
    zd, dld, sig = 0.012, 2.0e-5, 0.006
    o = run(sig, cos_theta=cos_theta, dZ_delay=zd, dl_delay=dld, element=NONE)
    z, dl = o.dZ[0], o.dl[0]
    s_br, r_br = brackets(z, dl, zd, dld)
    assert o.P[0] == 0.0 and z > sig * zd / (zd + dld * cos_theta)
    assert s_br < 0.0 and r_br == pytest.approx(0.0, abs=1e-6)
    # (c) No resistance at all (k = kv = 0): the rubber is unloaded and the soil takes sigma.
    assert tc.soil_rubber_split(0.01, 0.8, 0.0, 1.0, 0.0, 0.0, KR_BASE, 1000.0, 0.0, 1e-3) == (0.01, 0.0, 0.0)


def test_split_is_continuous_where_pressure_reaches_zero():
    """Scanning the delayed sinkage through the P > 0 / P = 0 boundary gives continuous dZ and P."""
    sig, cos_theta, dld = 0.006, 1.0, 3.0e-6
    zds = np.linspace(0.0058, 0.0066, 4001)
    res = np.array(
        [
            tc.soil_rubber_split(sig, cos_theta, K_SANDY, 0.9, SANDY["kv"], zd, KR_BASE, 1000.0, dld, 1e-3)
            for zd in zds
        ]
    )
    assert np.any(res[:, 2] > 0.0) and np.any(res[:, 2] == 0.0)
    step = zds[1] - zds[0]
    assert np.max(np.abs(np.diff(res[:, 0]))) < 2.0 * step
    assert np.max(np.abs(np.diff(res[:, 2]))) < 2.0 * SANDY["kv"] / 1e-3 * step


def test_force_continuous_as_sigma_crosses_zero():
    """P -> 0 as sigma -> 0+ (nearly linearly: the delayed-rate terms dominate), exactly 0 below."""
    kw = dict(vx=0.1, vz=-0.05, jx_n=0.01, jz_n=0.002)
    for soil in (SANDY, RIGID):
        ref = np.max(np.abs(run(1e-6, soil=soil, **kw).QM))
        assert ref > 0.0
        for eps in (1e-9, 1e-12):
            qm = run(eps, soil=soil, **kw).QM
            assert np.max(np.abs(qm)) <= 1.5 * (eps / 1e-6) * ref
            assert np.all(run(-eps, soil=soil, **kw).QM == 0.0)


def test_finite_differences_are_clean():
    """The split is solved to machine precision: central differences at two steps agree."""
    base = np.array([0.01, 0.008, 0.015, 0.012])
    kw = dict(cos_theta=0.95, vx=0.2, vz=0.05, jx_n=0.004, dZ_delay=0.007, dl_delay=2e-5)
    for d_k in range(4):
        derivs = []
        for rel in (1e-6, 1e-7):
            e = np.zeros(4)
            e[d_k] = rel * base[d_k]
            qp = run(base + e, **kw).QM
            qm = run(base - e, **kw).QM
            derivs.append((qp - qm) / (2 * e[d_k]))
        scale = np.max(np.abs(derivs[0]))
        np.testing.assert_allclose(derivs[1], derivs[0], rtol=0, atol=1e-5 * scale)
    a, b = run(base, **kw), run(base, **kw)
    np.testing.assert_array_equal(a.QM, b.QM)


# ----------------------------------------------------------------------------------------------------------
# Shear
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("soil", [SANDY, RIGID])
def test_janosi_shear_stress(soil):
    mu, c, tanphi, K = soil["mu"], soil["c"], soil["tanphi"], soil["K"]
    p = 2.0e5
    limit = min(mu * p, c + tanphi * p)
    assert tc.janosi_shear_stress(p, 0.0, mu, c, tanphi, K) == 0.0
    assert tc.janosi_shear_stress(p, 60.0 * K, mu, c, tanphi, K) == pytest.approx(limit, rel=1e-15)
    assert tc.janosi_shear_stress(p, K, mu, c, tanphi, K) == pytest.approx(
        limit * (1 - math.exp(-1)), rel=1e-14
    )
    # Sandy loam is Mohr-Coulomb limited, the rigid default friction limited (docs/model.md §9.2).
    assert limit == pytest.approx(tanphi * p if soil is SANDY else mu * p, rel=1e-15)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_shear_force_opposes_sliding(sign):
    """Rigid soil (no bulldozing): Qx = A_f sum tau c has the sign of vx; the load -Qx opposes sliding."""
    sig = [2e-5, 2e-5, -1, -1]
    o = run(sig, soil=RIGID, element=NONE, vx=0.3 * sign, h=0.0, jx_n=0.3 * sign * 1e-3)
    a_f, _ = _areas(NONE)
    tau = [tc.janosi_shear_stress(o.P[k], 3e-4, 0.7, 2.2539e6, RIGID["tanphi"], 2e-4) for k in range(2)]
    assert np.sign(o.QM[0]) == sign
    assert o.QM[0] == pytest.approx(a_f * sign * sum(tau), rel=1e-13)
    assert o.QM[2] == 0.0
    o = run(sig, soil=RIGID, element=NONE, vz=0.3 * sign, h=0.0, jz_n=0.3 * sign * 1e-3)
    assert np.sign(o.QM[2]) == sign
    assert o.QM[2] == pytest.approx(a_f * sign * sum(tau), rel=1e-13)
    # Sandy loam with bulldozing on the side faces: the same sign.
    o = run([0.01, 0.01, 0.012, 0.012], vz=0.3 * sign, jz_n=0.01 * sign)
    assert np.sign(o.QM[2]) == sign
    o = run([0.01, 0.01, 0.012, 0.012], vx=0.3 * sign, jx_n=0.01 * sign)
    assert np.sign(o.QM[0]) == sign


def test_shear_direction_shrinks_below_speed_floor():
    sig = [2e-5, 2e-5, -1, -1]
    q1 = run(sig, soil=RIGID, element=NONE, vx=0.01, h=0.0, jx_n=1e-3).QM[0]
    q_half = run(sig, soil=RIGID, element=NONE, vx=0.005, h=0.0, jx_n=1e-3).QM[0]
    q_fast = run(sig, soil=RIGID, element=NONE, vx=0.5, h=0.0, jx_n=1e-3).QM[0]
    assert q_half == pytest.approx(0.5 * q1, rel=1e-14)
    assert q_fast == pytest.approx(q1, rel=1e-14)
    assert tc.shear_direction(3e-3, 4e-3, 0.01) == pytest.approx((0.3, 0.4), rel=1e-15)
    assert tc.shear_direction(0.3, 0.4, 0.01) == pytest.approx((0.6, 0.8), rel=1e-15)


def test_shear_state_updates():
    h = 2.0e-4
    jx_n = np.array([1e-3, -2e-3, 3e-3, 4e-3])
    jz_n = np.array([-1e-3, 5e-4, 0.0, 2e-3])
    vx = np.array([0.3, -0.1, 0.2, 0.05])
    vz = np.array([0.02, 0.0, -0.1, 0.07])
    vx_n = np.array([0.25, -0.2, 0.1, 0.0])
    vz_n = np.array([0.0, 0.01, -0.05, 0.1])
    sig = np.array([0.005, -0.001, 0.006, 0.004])  # point 1 out of contact
    inc = sig > 0
    decay = math.exp(-1000.0 * h)
    kw = dict(h=h, jx_n=jx_n, jz_n=jz_n, vx=vx, vz=vz, vx_n=vx_n, vz_n=vz_n)
    o = run(sig, **kw)
    np.testing.assert_allclose(o.jx, np.where(inc, jx_n + h * vx, jx_n * decay), rtol=1e-15)
    np.testing.assert_allclose(o.jz, np.where(inc, jz_n + h * vz, jz_n * decay), rtol=1e-15)
    o = run(sig, consts=CONSTS_TRAP, **kw)
    np.testing.assert_allclose(o.jx, np.where(inc, jx_n + 0.5 * h * (vx_n + vx), jx_n * decay), rtol=1e-15)
    np.testing.assert_allclose(o.jz, np.where(inc, jz_n + 0.5 * h * (vz_n + vz), jz_n * decay), rtol=1e-15)
    # h = 0 returns the committed state.
    o = run(sig, consts=CONSTS_TRAP, **dict(kw, h=0.0))
    np.testing.assert_array_equal(o.jx, jx_n)
    assert tc.shear_update(1e-3, 0.5, 0.1, 1e-3, False, 1000.0, 1) == pytest.approx(
        1e-3 * math.exp(-1.0), rel=1e-15
    )


# ----------------------------------------------------------------------------------------------------------
# Bulldozing and grouser traction: thresholds (jumps), smooth steps, ramp
# ----------------------------------------------------------------------------------------------------------


def test_bulldozing_force_threshold_jump_and_caps():
    gamma, c, nphi, le, thr = 11000.0, 500.0, _nphi(SANDY["tanphi"]), L_E, 1e-3

    def bracket(hh):
        return (0.5 * gamma * hh**2 * nphi + 2 * c * hh * math.sqrt(nphi)) * le

    assert tc.bulldozing_force(thr, H_E, gamma, c, nphi, le, thr) == 0.0
    assert tc.bulldozing_force(0.999e-3, H_E, gamma, c, nphi, le, thr) == 0.0
    # The code switches on at full value: the jump at the threshold is the bracket at h = 1 mm.
    above = tc.bulldozing_force(thr * (1 + 1e-12), H_E, gamma, c, nphi, le, thr)
    assert above == pytest.approx(bracket(thr), rel=1e-10)
    assert tc.bulldozing_force(0.005, H_E, gamma, c, nphi, le, thr) == pytest.approx(
        bracket(0.005), rel=1e-14
    )
    assert tc.bulldozing_force(0.05, H_E, gamma, c, nphi, le, thr) == pytest.approx(bracket(H_E), rel=1e-14)
    assert tc.n_phi(SANDY["tanphi"]) == pytest.approx(2.0396067, rel=1e-7)
    assert tc.n_phi(RIGID["tanphi"]) == pytest.approx(5.686934, rel=1e-6)


def test_smooth_step_and_ramp():
    assert tc.smooth_step(0.0, 1000.0) == 0.5
    for v in (1e-4, 1e-3, 0.01):
        assert tc.smooth_step(v, 1000.0) + tc.smooth_step(-v, 1000.0) == pytest.approx(1.0, rel=1e-15)
    assert tc.smooth_step(0.05, 1000.0) == pytest.approx(1.0, abs=1e-20)
    assert tc.speed_ramp(-0.004, 0.01) == pytest.approx(0.4, rel=1e-15)
    assert tc.speed_ramp(0.02, 0.01) == 1.0


def _bisect_sigma_for_depth(make, k, depth, lo, hi):
    """sigma values just below / above the one where dZ_out[k] = depth (dZ increases with sigma)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if make(mid).dZ[k] > depth:
            hi = mid
        else:
            lo = mid
    return lo, hi


@pytest.mark.parametrize("cos_theta", [1.0, 0.7])
def test_side_bulldozing_switch_in_the_element(cos_theta):
    """Side face at the +z edge (patch 2): 0 below the 1 mm threshold, the full bracket above."""
    vz = 0.05

    def make(s):
        return run([-1.0, s, -1.0, -1.0], cos_theta=cos_theta, vz=vz, h=0.0, element=NONE)

    lo, hi = _bisect_sigma_for_depth(make, 1, 1e-3 * cos_theta, 1e-4, 0.05)
    below, above = make(lo), make(hi)
    assert below.dZ[1] / cos_theta <= 1e-3 < above.dZ[1] / cos_theta
    assert below.QM[2] == 0.0  # no shear (j = 0) and no bulldozing below
    f1 = (0.5 * SANDY["gamma_s"] * 1e-6 * _nphi(SANDY["tanphi"])) * L_E * _sat(vz) * _H(vz)
    jump = above.QM - below.QM
    assert jump[2] == pytest.approx(f1, rel=1e-8)
    assert jump[3] == pytest.approx(0.5 * f1 * 1e-3, rel=1e-4)  # + F_br h1/2 with h1 = 1 mm
    assert jump[4] == pytest.approx(-L_E / 2 * f1, rel=1e-7)


def test_grouser_traction_switch_in_the_element():
    """Grouser tip of patch 1: traction jumps at 1 mm by F_t(1 mm) (H(vx) - H(-vx)) with fr and fl."""
    vx, jx2 = 0.05, 0.01

    def make(s):
        return run([0.01, 0.01, s, -1.0], vx=vx, h=0.0, jx_n=[0.0, 0.0, jx2, 0.0], element=FULL)

    lo, hi = _bisect_sigma_for_depth(make, 2, 1e-3, 1e-4, 0.05)
    below, above = make(lo), make(hi)
    assert below.dZ[2] <= 1e-3 < above.dZ[2]
    nphi = _nphi(SANDY["tanphi"])
    p1 = above.P[0]
    ft = (0.5 * 11000.0 * 1e-6 * nphi + p1 * 1e-3 * nphi) * (W_E / 2) * (1 - math.exp(-jx2 / 0.025))
    expected = ft * (_H(vx) - _H(-vx))
    jump = above.QM - below.QM
    assert jump[0] == pytest.approx(expected, rel=1e-6)
    assert jump[4] == pytest.approx(expected * Z_M[0], rel=1e-6)
    b1 = H_G - above.dl[2] - 0.5 * min(above.dZ[2], H_G - above.dl[2])
    assert jump[5] == pytest.approx(expected * b1, rel=1e-5)
    # fr only (half grouser): F_t H(vx) only.

    def make_half(s):
        return run([0.01, 0.01, s, -1.0], vx=vx, h=0.0, jx_n=[0.0, 0.0, jx2, 0.0], element=HALF)

    lo, hi = _bisect_sigma_for_depth(make_half, 2, 1e-3, 1e-4, 0.05)
    below, above = make_half(lo), make_half(hi)
    p1 = above.P[0]
    ft = (0.5 * 11000.0 * 1e-6 * nphi + p1 * 1e-3 * nphi) * (W_E / 2) * (1 - math.exp(-jx2 / 0.025))
    assert above.QM[0] - below.QM[0] == pytest.approx(ft * _H(vx), rel=1e-6)


@pytest.mark.parametrize("vz", [-0.02, -0.005, -1e-9, 0.0, 1e-9, 0.003, 0.02])
def test_lateral_bulldozing_ramp_and_step(vz):
    """Base side faces: F_br = F1 sat(|vz|/0.01) H(vz), F_bl = -F2 sat H(-vz); continuous through vz = 0."""
    o = run([0.01, 0.01, -1.0, -1.0], vz=vz, h=0.0, element=NONE)
    nphi = _nphi(SANDY["tanphi"])
    F = [tc.bulldozing_force(o.dZ[k], H_E, 11000.0, 0.0, nphi, L_E, 1e-3) for k in range(2)]
    assert F[0] > 0.0 and F[1] > 0.0
    expected = F[1] * _sat(vz) * _H(vz) - F[0] * _sat(vz) * _H(-vz)
    assert o.QM[2] == pytest.approx(expected, rel=1e-13, abs=1e-300)
    assert abs(o.QM[2]) <= max(F) * _sat(vz)


# ----------------------------------------------------------------------------------------------------------
# Resultant (§8.5)
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("element", [FULL, HALF, NONE])
def test_symmetric_case_moments(element):
    """Equal sigma on both patches, no velocity: Qx = Qz = 0, My = 0, Mz = -(A_f x1 sum P1 + A_g x2 sum P2),
    and Mx = A_f sum P1 z_m + A_g sum P2 z_m, which is -Qy w_e/2: zero moment about the element centre
    line (the S origin is at the -z edge, so Mx about S itself is not zero)."""
    o = run([0.01, 0.01, 0.013, 0.013], cos_theta=0.9, element=element)
    a_f, a_g = _areas(element)
    QM = o.QM
    assert QM[0] == 0.0 and QM[2] == 0.0 and QM[4] == 0.0
    mx = a_f * (o.P[0] * Z_M[0] + o.P[1] * Z_M[1]) + a_g * (o.P[2] * Z_M[0] + o.P[3] * Z_M[1])
    assert QM[3] == pytest.approx(mx, rel=1e-14)
    assert QM[3] + QM[1] * W_E / 2 == pytest.approx(0.0, abs=1e-14 * abs(QM[3]))
    mz = -(a_f * element["cm1"] * (o.P[0] + o.P[1]) + a_g * element["cm2"] * (o.P[2] + o.P[3]))
    assert QM[5] == pytest.approx(mz, rel=1e-14)
    assert QM[1] < 0.0  # the load -Qy pushes the element out of the ground


@pytest.mark.parametrize("element", [FULL, HALF, NONE])
@pytest.mark.parametrize("cos_theta", [1.0, 0.85])
def test_resultant_matches_model_formulas(element, cos_theta):
    """A general asymmetric case with every term active, against §8.4-§8.5 written out verbatim."""
    soil = _soil(SANDY)
    soil[1, tc.SOIL_C] = 800.0  # patch-dependent soil parameters
    soil[3, tc.SOIL_TANPHI] = 0.5
    soil[2, tc.SOIL_GAMMA] = 15000.0
    kw = dict(
        cos_theta=cos_theta,
        vx=[0.3, 0.25, -0.004, 0.31],
        vz=[-0.006, 0.02, -0.03, 0.004],
        soil=soil,
        element=element,
        jx_n=[0.01, 0.012, -0.003, 0.02],
        jz_n=[-0.002, 0.004, -0.005, 0.001],
        dZ_delay=[0.004, 0.006, 0.005, 0.009],
        dl_delay=[1e-5, 2e-5, 1e-5, 3e-5],
    )
    o = run([0.006, 0.008, 0.007, 0.011], **kw)
    n_active = 4 if element["has_grouser"] else 2
    assert np.all(o.dZ[:n_active] / cos_theta > 1e-3)
    ref = reference_resultant(o, cos_theta=cos_theta, vx=kw["vx"], vz=kw["vz"], soil=soil, element=element)
    np.testing.assert_allclose(o.QM, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


# ----------------------------------------------------------------------------------------------------------
# Robustness and parameter validation
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        dict(sigma=[math.nan, math.inf, 1e300, -math.inf]),
        dict(sigma=[1e300] * 4, cos_theta=0.0),
        dict(sigma=[0.01] * 4, cos_theta=math.nan),
        dict(
            sigma=[0.01] * 4,
            vx=[math.inf, -math.inf, math.nan, 1e300],
            vz=[math.nan, 1e300, -1e300, math.inf],
        ),
        dict(sigma=[0.01] * 4, h=math.inf, jx_n=math.nan, jz_n=1e300),
        dict(
            sigma=[0.01] * 4, h=math.nan, dZ_delay=[math.nan, 1e300, -1.0, math.inf], dl_delay=[math.inf] * 4
        ),
        dict(sigma=[0.01] * 4, soil=[math.nan] * 9),
        dict(sigma=[0.01] * 4, soil=[math.inf] * 9),
        dict(sigma=[0.01] * 4, soil=[-1.0] * 9),
        dict(sigma=[0.01] * 4, soil=[1e300, 1e300, 1e300, 1e300, 1e-300, 1e300, 1e300, 1e-300, 1e300]),
        dict(sigma=[0.01] * 4, element=dict(FULL, cm1=math.nan, cm2=math.inf, lg=math.nan)),
    ],
)
def test_finite_output_for_nan_and_huge_inputs(bad):
    kw = dict(bad)
    sigma = kw.pop("sigma")
    kw.setdefault("vx", 0.2)
    o = run(sigma, **kw)
    for arr in (o.QM, o.jx, o.jz, o.dZ, o.dl, o.P):
        assert np.all(np.isfinite(arr))
    assert np.all(o.P >= 0.0)


def test_terrain_consts_validation():
    with pytest.raises(ValueError, match="n_z"):
        tc.terrain_consts(**{**CONSTS_KW, "n_z": 3})
    with pytest.raises(ValueError, match="shear_scheme"):
        tc.terrain_consts(**{**CONSTS_KW, "shear_scheme": "midpoint"})
    with pytest.raises(ValueError, match="delay"):
        tc.terrain_consts(**{**CONSTS_KW, "delay": 0.0})
    with pytest.raises(ValueError, match="K"):
        tc.soil_params(**{**SANDY, "K": math.nan})
    c = tc.terrain_consts(**CONSTS_KW)
    assert c.shape == (tc.N_CONSTS,)
    assert c[tc.C_LE] == 0.027835 and c[tc.C_SHEAR_SCHEME] == 0.0
    assert CONSTS_TRAP[tc.C_SHEAR_SCHEME] == 1.0


def test_callable_from_a_numba_kernel_with_array_views():
    """The caller's kernel passes row views of its per-element tables; results equal the direct call."""
    from numba import njit

    @njit
    def kernel(sigma, vx, soil, consts, state, out_qm, out_pts):
        piece = tc.GrouserPiece(True, 0.019573828, 0.00879, 0.0146, True, True)
        for e in range(sigma.shape[0]):
            tc.element_terrain_load(
                sigma[e],
                1.0,
                vx[e],
                vx[e],
                soil[e],
                piece,
                consts,
                1e-3,
                tc.ShearState(state[e, 0], state[e, 1], state[e, 2], state[e, 3]),
                tc.DelayedState(state[e, 4], state[e, 5]),
                tc.LawOutput(
                    out_qm[e], out_pts[e, 0], out_pts[e, 1], out_pts[e, 2], out_pts[e, 3], out_pts[e, 4]
                ),
            )

    n_el = 3
    sigma = np.array([[0.01, 0.008, 0.012, 0.011], [-1.0, 0.002, 0.004, -0.001], [0.0, 0.0, 0.0, 0.0]])
    vx = np.array([[0.2] * 4, [-0.1] * 4, [0.0] * 4])
    soil = np.tile(tc.soil_params(**SANDY), (n_el, 4, 1))
    state = np.zeros((n_el, 6, 4))
    state[:, 0, :] = 0.003
    out_qm, out_pts = np.zeros((n_el, 6)), np.zeros((n_el, 5, 4))
    kernel(sigma, vx, soil, CONSTS, state, out_qm, out_pts)
    for e in range(n_el):
        o = run(sigma[e], vx=vx[e], vz=vx[e], jx_n=0.003, element=FULL)
        np.testing.assert_array_equal(out_qm[e], o.QM)
        np.testing.assert_array_equal(out_pts[e, 4], o.P)
