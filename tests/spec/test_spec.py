"""Parameters as data: transcription checks against docs/model.md and validation errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from bunker.spec import SpecError, experiment_files, list_experiments, load_setup, load_vehicle

PARAMS = Path(__file__).resolve().parents[2] / "params"


def test_all_experiments_load():
    assert list_experiments() == ["fig15", "fig16", "fig18", "fig20", "fig21"]
    for name in list_experiments():
        s = load_setup(name)
        assert s.experiment.name == name
        assert s.experiment.stop_time > 0
        assert all(p.is_file() for p in s.files)


def test_mass_as_published_and_corrected():
    m, com = load_vehicle("as_published").mass_properties()
    # docs/model.md §5: 56 grouser pieces of 0.03285 kg per side
    assert m == pytest.approx(181.1826, abs=1e-4)
    # docs/model.md §5: CoM (0.029913, 0.103600, 0.287) in the authors' C -> project (x, -z, y)
    np.testing.assert_allclose(com, [0.029913, -0.287, 0.103600], atol=2e-6)
    m2, _ = load_vehicle("corrected").mass_properties()
    assert m2 == pytest.approx(180.0, abs=1e-9)


def test_bushing_and_contact_constants_match_model_md():
    v = load_vehicle()
    np.testing.assert_allclose(
        v.track.bushing_stiffness,
        [6.4666786e7, 2.1555595e7, 2.1555595e7, 40416.74, 121250.22, 7.7600144],
        rtol=1e-7,
    )
    np.testing.assert_allclose(v.track.bushing_damping[-1], 0.077600144, rtol=1e-7)
    assert v.roller_contact_types["sprocket"].Kn == pytest.approx(1.0993708e6, rel=1e-7)
    assert v.roller_contact_types["idler"].Krx == pytest.approx(1994.6984, rel=1e-7)
    assert v.roller_contact_types["road_wheel"].Dry == pytest.approx(0.0090462514, rel=1e-7)
    assert v.friction.g1 == pytest.approx(0.12459123488206353, rel=1e-12)
    sprocket = v.rollers[0]
    assert sprocket.mass == pytest.approx(2.954367, rel=1e-6)
    # MSL quirk: spin (y) inertia is the transverse value m (L^2 + 3 r^2)/12
    assert sprocket.inertia[1] == pytest.approx(0.007441312, rel=1e-6)
    assert load_vehicle("corrected").rollers[0].inertia[1] == pytest.approx(0.009453974, rel=1e-6)


def test_grouser_layout_reproduces_published_arrays():
    t = load_vehicle().track
    assert t.grouser_has.sum() == 56
    assert np.sum(t.grouser_lg == pytest.approx(0.0146)) >= 0
    full = [i + 1 for i in range(80) if abs(t.grouser_lg[i] - 0.0146) < 1e-12]
    assert full == [7, 9, 11, 13, 15, 26, 28, 30, 32, 34, 47, 49, 51, 53, 55, 66, 68, 70, 72, 74]
    assert t.grouser_lg.sum() == pytest.approx(38 * 0.0146, abs=1e-12)
    # Appendix A rows 1, 13, 17, 80
    np.testing.assert_allclose(
        t.grouser_cm1[[0, 12, 16, 79]], [0.0175675, 0.009877265, 0.00807, 0.0102675], atol=1e-9
    )
    np.testing.assert_allclose(
        t.grouser_cm2[[0, 12, 16, 79]], [0.00365, 0.01758, 0.0219875, 0.024185], atol=1e-9
    )
    assert list(t.grouser_fr[[0, 1, 12, 16]]) == [True, False, True, False]
    assert list(t.grouser_fl[[0, 1, 12, 16]]) == [False, True, True, True]
    assert not t.grouser_has[5] and t.grouser_cm1[5] == pytest.approx(t.element_length / 2)


def test_experiment_start_converted_once():
    s = load_setup("fig15")
    np.testing.assert_allclose(s.experiment.start_rp, [5.423789574846624, -2.5839762253052942, 0.45838])
    assert s.experiment.yaw == pytest.approx(-0.162526466768425)
    assert s.terrain.soil_inside.name == "rigid_default"
    assert load_setup("fig18").terrain.soil_inside.kc == 52530.0


def test_experiment_files_lists_every_file():
    names = {p.name for p in experiment_files("fig18")}
    assert {
        "fig18.yaml",
        "as_published.yaml",
        "track_layout_80.yaml",
        "sandy_loam.yaml",
        "soils.yaml",
        "default.yaml",
        "firmware.yaml",
    } <= names
    assert "corrected.yaml" in {p.name for p in experiment_files("fig18", "corrected")}


def test_overrides_apply_and_unknown_keys_are_named():
    s = load_setup(
        "fig15", overrides=["vehicle.track.bushing.stiffening_factor=50", "solver.step_size_s=5e-4"]
    )
    assert s.vehicle.track.bushing_stiffness[0] == pytest.approx(6.4666786e7 / 2, rel=1e-7)
    assert s.solver.step_size == 5e-4
    with pytest.raises(SpecError, match="stiffening_factr"):
        load_setup("fig15", overrides=["vehicle.track.bushing.stiffening_factr=50"])
    with pytest.raises(SpecError, match="must start with one of"):
        load_setup("fig15", overrides=["bogus.x=1"])
    with pytest.raises(SpecError, match="step_size_s.*above the maximum"):
        load_setup("fig15", overrides=["solver.step_size_s=1"])
    with pytest.raises(SpecError, match="must be > 0"):
        load_setup("fig15", overrides=["vehicle.chassis.mass_kg=-3"])
    with pytest.raises(SpecError, match="must be a number"):
        load_setup("fig15", overrides=["vehicle.chassis.mass_kg=heavy"])
    with pytest.raises(SpecError, match="unknown experiment 'fig99'.*fig15"):
        load_setup("fig99")
    with pytest.raises(SpecError, match="unknown vehicle variant"):
        load_setup("fig15", variant="nope")


def _copy_params(tmp_path: Path) -> Path:
    dst = tmp_path / "params"
    shutil.copytree(PARAMS, dst)
    return dst


def test_bad_files_name_file_and_key(tmp_path):
    p = _copy_params(tmp_path)
    f = p / "terrain" / "soils.yaml"
    f.write_text(f.read_text().replace("  K: 0.025", "  K: 0.025\n  Kx: 1.0"))
    with pytest.raises(SpecError, match=r"soils\.yaml.*sandy_loam\.Kx"):
        load_setup("fig18", params_dir=p)
    p2 = _copy_params(tmp_path / "b")
    (p2 / "solver" / "default.yaml").write_text("integrator: [unclosed\n")
    with pytest.raises(SpecError, match=r"default\.yaml: not valid YAML"):
        load_setup("fig15", params_dir=p2)
    p3 = _copy_params(tmp_path / "c")
    lay = p3 / "vehicle" / "track_layout_80.yaml"
    lay.write_text(lay.read_text().replace("thZ_rad: [-0.0003167978, ", "thZ_rad: ["))
    with pytest.raises(
        SpecError, match=r"track_layout_80\.yaml: thZ_rad must be a list of 80 numbers, got 79"
    ):
        load_setup("fig15", params_dir=p3)


def test_element_count_resamples_the_published_layout():
    from bunker.spec.vehicle import resample_layout

    t = load_vehicle().track
    xz, pitch = resample_layout(t.layout_xz, 80)
    assert np.abs(xz - t.layout_xz).max() < 5e-5  # m: the published loop itself
    assert np.abs(np.angle(np.exp(1j * (pitch - t.layout_pitch)))).max() < 5e-3  # rad
    t76 = load_vehicle(overrides=[("track.n_elements", 76)]).track
    assert t76.n == 76 and t76.layout_xz.shape == (76, 2)
    assert t76.element_length == pytest.approx(2.2268 / 76)
    gaps = np.linalg.norm(np.diff(np.vstack([t76.layout_xz, t76.layout_xz[:1]]), axis=0), axis=1)
    assert np.ptp(gaps) < 1e-3  # equal arcs along the loop (chords shorter at the wraps)
    assert gaps.mean() > t76.element_length  # pre-stretched like the published layout
    with pytest.raises(SpecError, match="two grouser pieces"):
        load_vehicle(overrides=[("track.n_elements", 40)])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (("chassis.inertia_kgm2", [3.5, -2.0, 8.0]), r"chassis\.inertia_kgm2\[1\] must be > 0, got -2\.0"),
        (
            ("suspension.springs.bogie.body_a", "wheel"),
            r"suspension\.springs\.bogie\.body_a = 'wheel' is not one of chassis, sprocket_arm, ",
        ),
        (
            ("suspension.cart_stops.limit_rad", 2.0),
            r"suspension\.cart_stops\.limit_rad = 2\.0 is above the maximum",
        ),
        (
            ("rolling_bodies.idler_2.contact", "belt"),
            r"rolling_bodies\.idler_2\.contact = 'belt' is not one of",
        ),
        (("drive.chain_ratio", 2.0), r"drive\.chain_ratio = 2\.0 is not supported \(only 1\.0"),
        (
            ("track.bushing.poisson_rubber", 0.7),
            r"track\.bushing\.poisson_rubber = 0\.7 is above the maximum 0\.5",
        ),
        (
            ("track.grousers.length_m", 0.05),
            r"track\.grousers\.length_m = 0\.05 must be shorter than an element \(0\.027835 m\)",
        ),
        (("track.grousers.count", 39), r"39 grousers at pitch 0\.0586 m do not fit on a 2\.2268 m track"),
        (
            ("roller_contact.types.sprocket.tangential_damping_Ns_m", 0.0),
            r"roller_contact\.types\.sprocket\.tangential_damping_Ns_m must be > 0 for viscous",
        ),
        (
            ("roller_contact.friction.mu_s", "high"),  # caught by the override: the file has a number
            r"parameter 'roller_contact\.friction\.mu_s' \(vehicle\.roller_contact\.friction\.mu_s\) "
            r"must be a number \(the file has 0\.\d+\), got 'high'",
        ),
        (("terrain_contact.n_lateral", 1), r"terrain_contact\.n_lateral = 1: only 2 lateral patches"),
        (("terrain_contact.shear_scheme", "euler"), r"terrain_contact\.shear_scheme = 'euler' is not one of"),
    ],
)
def test_every_vehicle_section_names_file_and_key(override, message):
    """Each section's parser (bunker.spec.vehicle.parse_*) names the variant's file and the dotted key."""
    with pytest.raises(SpecError, match=r"params/vehicle/as_published\.yaml(?: \(override\))?: " + message):
        load_vehicle(overrides=[override])


def test_link_stand_in_masses_must_leave_a_chassis():
    over = [("chassis.mass_kg", 5.0), ("suspension.massless_links.mass_kg", 0.5)]  # 2 x 6 x 0.5 kg > 5 kg
    with pytest.raises(SpecError, match=r"massless_links\.mass_kg = 0\.5 is too large for the chassis mass"):
        load_vehicle(overrides=over)
    ok = load_vehicle(overrides=[("suspension.massless_links.mass_kg", 0.5)])
    assert ok.mass_properties()[0] == pytest.approx(load_vehicle().mass_properties()[0], rel=1e-13)
    assert ok.chassis.mass == pytest.approx(load_vehicle().chassis.mass - 12 * (0.5 - 0.01), rel=1e-13)


def test_experiment_solver_overrides():
    """fig21's climb runs at h = 1 ms (its ``solver_overrides``); a run's ``solver.`` override wins; the
    other experiments keep the solver file's 2 ms."""
    from bunker.spec import SpecError, load_setup

    assert load_setup("fig21").solver.step_size == 1e-3
    assert load_setup("fig21").experiment.solver_overrides == (("step_size_s", 1e-3),)
    assert load_setup("fig21", overrides=["solver.step_size_s=2e-3"]).solver.step_size == 2e-3
    for name in ("fig15", "fig16", "fig18", "fig20"):
        assert load_setup(name).solver.step_size == 2e-3
    from bunker.spec import find_param_file
    from bunker.spec._reader import load_yaml
    from bunker.spec.world import build_experiment

    path = find_param_file("experiments/fig21.yaml").path
    fw_path = find_param_file("firmware.yaml").path
    data, fw = load_yaml(path), load_yaml(fw_path)
    for bad in (3, {"newton": {"relative_tolerance": 1e-3}}):
        with pytest.raises(SpecError, match=r"fig21.yaml: solver_overrides must map keys of the solver file"):
            build_experiment({**data, "solver_overrides": bad}, str(path), fw, str(fw_path))
    with pytest.raises(SpecError, match="step_sise_s"):
        load_setup("fig15", overrides=["experiment.solver_overrides.step_sise_s=1e-3"])
