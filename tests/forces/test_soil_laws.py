"""Soil-law registry: one definition of the soil columns, the law selected per soil, the second law."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.forces import soil_laws as sl
from bunker.forces import terrain_contact as tc
from bunker.forces.soil_laws import bekker_rigid, bekker_rubber
from bunker.spec import SOIL_KEYS, SpecError, load_setup
from bunker.spec.world import build_soil

SANDY = dict(
    mu=0.9, kc=52530.0, kphi=1127970.0, kv=530100.0, n=0.9, c=0.0, tanphi=0.364, K=0.025, gamma_s=11000.0
)
W_E = 0.15
CONSTS = tc.terrain_consts(
    l_e=0.027835, w_e=W_E, h_e=0.012, h_g=0.0125, E_r=1e7, k_vr=1000.0, n_z=2, delay=1e-3, kappa_j=1000.0,
    v_floor=0.01, v_ramp=0.01, w_step=1000.0, rigid_threshold=1e-3, shear_scheme="trapezoidal",
)  # fmt: skip
NO_GROUSER = tc.GrouserPiece(False, 0.027835 / 2, 0.0, 0.0, False, False)


def _law(sigma, law, dz_delay):
    """Element law on four points at penetration sigma [m], at rest, committed sinkage dz_delay [m]."""
    out = tc.law_output()
    four = lambda x: np.full(4, float(x))  # noqa: E731
    soil = np.tile(tc.soil_params(**SANDY, law=law), (4, 1))
    tc.element_terrain_load(
        four(sigma), 1.0, four(0.0), four(0.0), soil, NO_GROUSER, CONSTS, 1e-3,
        tc.ShearState(four(0), four(0), four(0), four(0)), tc.DelayedState(four(dz_delay), four(0)), out,
    )  # fmt: skip
    return out


def test_one_definition_of_the_soil_columns():
    assert SOIL_KEYS == sl.PARAMETERS
    assert sl.COLUMNS == (*SOIL_KEYS, "law") and tc.N_SOIL == len(sl.COLUMNS)
    assert [tc.SOIL_MU, tc.SOIL_TANPHI, tc.SOIL_GAMMA, tc.SOIL_LAW] == [0, 6, 8, 9]
    row = build_soil("s", {**{k: v for k, v in SANDY.items() if k != "tanphi"}, "phi_deg": 20.0}, "x.yaml")
    v = row.vector()
    assert v.shape == (tc.N_SOIL,) and v[tc.SOIL_LAW] == sl.law_code("bekker_rubber") == 0
    assert row.law == sl.DEFAULT_LAW == "bekker_rubber"


def test_every_registered_law_is_reached_by_the_dispatcher():
    args = (
        0.012,
        0.97,
        SANDY["kc"] / W_E + SANDY["kphi"],
        0.9,
        530100.0,
        0.004,
        1e7 / 0.006,
        1000.0,
        1e-6,
        1e-3,
    )
    for code, law in enumerate(sl.LAWS):
        assert sl.normal_pressure(code, *args) == law.split(*args), law.NAME
    assert bekker_rigid.split(*args) != bekker_rubber.split(*args)  # the laws differ at this point


def test_bekker_rigid_is_the_static_bekker_closed_form():
    # at rest (dZ = dZ_delay) a point under pressure p sinks z = (p/k)^(1/n), k = kc/b + kphi (Bekker 1956)
    k = SANDY["kc"] / W_E + SANDY["kphi"]
    for p in (2e3, 1.2e4, 5e4):
        z = (p / k) ** (1.0 / SANDY["n"])
        out = _law(z, "bekker_rigid", z)
        base = slice(0, 2)  # the base points (no grouser: the tip points are inactive)
        np.testing.assert_allclose(out.pressure[base], p, rtol=1e-12)
        np.testing.assert_array_equal(out.sinkage[base], z)  # the whole penetration is soil sinkage ...
        np.testing.assert_array_equal(out.deflection, 0.0)  # ... no rubber in series
        assert np.all(out.pressure[2:] == 0.0)
    # the authors' law at the same penetration: part of it goes into the rubber, so less pressure
    rub = _law(0.01, "bekker_rubber", 0.01)
    rig = _law(0.01, "bekker_rigid", 0.01)
    assert np.all(rub.deflection[:2] > 0) and np.all(rub.pressure[:2] < rig.pressure[:2])
    # sinkage rate: the soil damping acts on dZ = sigma
    fast = _law(0.01, "bekker_rigid", 0.009)
    np.testing.assert_allclose(fast.pressure[:2], k * 0.01**0.9 + 530100.0 * 1e-3 / 1e-3, rtol=1e-12)
    assert np.all(_law(0.01, "bekker_rigid", 0.02).pressure == 0.0)  # fast unloading: P = max(0, .)


def test_law_key_selects_the_law_and_unknown_laws_are_named():
    data = {"mu": 0.9, "kc": 1.0, "kphi": 2.0, "kv": 0.0, "n": 1.0, "c": 0.0, "phi_deg": 20.0, "K": 0.01}
    assert (
        build_soil("s", {**data, "gamma_s": 1.0, "law": "bekker_rigid"}, "soils.yaml").law == "bekker_rigid"
    )
    with pytest.raises(
        SpecError, match=r"soils\.yaml: s\.law = 'reece' is not one of bekker_rubber, bekker_rigid"
    ):
        build_soil("s", {**data, "gamma_s": 1.0, "law": "reece"}, "soils.yaml")
    with pytest.raises(ValueError, match="valid: bekker_rubber, bekker_rigid"):
        tc.soil_params(**SANDY, law="reece")


def test_a_terrain_with_the_rigid_law_runs_through_the_reduced_model():
    from bunker.reduced import run_reduced

    out = {}
    for soil in ("sandy_loam", "sandy_loam_rigid_track"):
        setup = load_setup("fig20", overrides=[f"terrain.soil_inside={soil}", "reduced.belt_path=layout"])
        assert setup.terrain.soil_inside.law == ("bekker_rigid" if "rigid" in soil else "bekker_rubber")
        res = run_reduced(setup, input_source="commanded", stop_time=0.5)
        assert np.all(np.isfinite(res.signals.to_numpy(dtype=float)))
        out[soil] = res
    dl_rubber = out["sandy_loam"].state.contact[5]
    dl_rigid = out["sandy_loam_rigid_track"].state.contact[5]
    sink_rigid = out["sandy_loam_rigid_track"].state.contact[4]
    assert dl_rubber.max() > 0 and np.all(dl_rigid == 0) and sink_rigid.max() > 5e-3  # stands in the soil
    # the vehicle's weight is carried the same way: the sinkage differs by less than the rubber's share
    s_rub = out["sandy_loam"].signals.sinkage_grouser13_left.iloc[-1]
    s_rig = out["sandy_loam_rigid_track"].signals.sinkage_grouser13_left.iloc[-1]
    # (one element at one instant of a variable-step run: the rigid/rubber ratio was 0.971 on Python 3.11
    # and 0.941 on 3.13 with their numpy/numba builds, so 10 %)
    assert s_rig == pytest.approx(s_rub, rel=0.10)
