"""Parameter paths (bunker.spec.paths, issue 13 item 0): every number of params/ by one syntax, the soils
as ``terrain.soils.<soil>.<key>``, override files, precedence, and the errors that name the path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bunker.forces import soil_laws
from bunker.forces import track_element as te
from bunker.spec import (
    SpecError,
    format_override,
    load_setup,
    load_terrain,
    parameter_paths,
    parameter_value,
    parse_override,
    read_override_file,
)
from bunker.spec.paths import parse_path

TANPHI = soil_laws.PARAMETERS.index("tanphi")


def _soil(setup, name):
    return next(s for s in setup.terrain.soils if s.name == name)


def test_soil_override_changes_the_built_world_and_what_the_models_read():
    base = load_setup("fig18")
    s = load_setup(
        "fig18", overrides=["terrain.soils.sandy_loam.phi_deg=25", "terrain.soils.sandy_loam.K=0.03"]
    )
    loam = _soil(s, "sandy_loam")
    assert loam.tanphi == pytest.approx(math.tan(math.radians(25.0)))
    assert loam.K == 0.03
    assert _soil(base, "sandy_loam").tanphi == pytest.approx(math.tan(math.radians(20.0)))
    assert _soil(s, "rigid_default") == _soil(base, "rigid_default")  # the other soil of fig18 untouched
    # the soil table both models' contact kernels are built from (full: bunker.model.adapter, reduced:
    # bunker.reduced.run._consts) holds the new constants in sandy loam's row
    row = s.terrain.soil_names.index("sandy_loam")
    table = te.track_contact(s.vehicle, s.terrain).surface.soils
    assert table[row, TANPHI] == pytest.approx(math.tan(math.radians(25.0)))
    assert table[row, soil_laws.PARAMETERS.index("K")] == 0.03
    assert s.overrides == ("terrain.soils.sandy_loam.phi_deg=25", "terrain.soils.sandy_loam.K=0.03")


def test_soil_override_reaches_every_face_of_that_soil_and_only_that_soil():
    base = load_terrain("bumpy_field")
    names = base.soil_names
    assert "lete_sand" in names and len(set(names)) >= 2
    t = load_terrain("bumpy_field", overrides=[("soils.lete_sand.n", 0.8)])
    for s0, s1 in zip(base.soils, t.soils, strict=True):
        assert s1.n == (0.8 if s0.name == "lete_sand" else s0.n)
    np.testing.assert_array_equal(t.face_soil, base.face_soil)
    # a soil derived with a YAML merge key (sandy_loam_rigid_track: <<: *sandy_loam) is its own soil:
    # overriding sandy_loam leaves it as the file gives it
    assert parameter_value("fig18", "terrain.soils.sandy_loam_rigid_track.phi_deg") == 20.0
    val = parameter_value(
        "fig18",
        "terrain.soils.sandy_loam_rigid_track.phi_deg",
        overrides=["terrain.soils.sandy_loam.phi_deg=30"],
    )
    assert val == 20.0


def test_every_listed_path_is_accepted_with_its_value_and_reads_back():
    listed = parameter_paths("fig18")
    paths = [p.path for p in listed]
    assert len(paths) == len(set(paths))
    files = {p.file for p in listed}
    assert {
        "experiments/fig18.yaml",
        "firmware.yaml",
        "vehicle/as_published.yaml",
        "vehicle/track_layout_80.yaml",
        "terrain/sandy_loam.yaml",
        "terrain/soils.yaml",
        "solver/default.yaml",
        "reduced/default.yaml",
        "sensors/imu.yaml",
    } <= files
    # every soil constant of soils.yaml, for every soil; those fig18's terrain does not use flagged
    for soil in ("rigid_default", "sandy_loam", "concrete", "lete_sand", "sandy_loam_rigid_track"):
        for key in ("mu", "kc", "kphi", "kv", "n", "c", "phi_deg", "K", "gamma_s"):
            p = next(q for q in listed if q.path == f"terrain.soils.{soil}.{key}")
            assert p.in_use == (soil in ("rigid_default", "sandy_loam"))
    assert "vehicle.chassis.com_m[1]" in paths and "vehicle.track_layout.thZ_rad[79]" in paths
    assert "experiment.inputs.commanded.V_m_s[1][0]" in paths and "firmware.wheel_radius_m" in paths
    # all of them set to their own values at once: accepted, nothing changes
    setup = load_setup("fig18", overrides=[format_override(p.path, p.value) for p in listed])
    again = parameter_paths(setup)
    assert [(p.path, p.value) for p in again] == [(p.path, p.value) for p in listed]
    assert setup.terrain.soils == load_setup("fig18").terrain.soils


@pytest.mark.parametrize(
    ("path", "value"),
    [
        ("experiment.yaw_rad", 0.25),
        ("experiment.inputs.commanded.V_m_s[1][1]", 0.3),
        ("firmware.track_base_m", 0.71),
        ("vehicle.chassis.mass_kg", 150.0),
        ("vehicle.chassis.com_m[1]", 0.13),
        ("vehicle.track_layout.thZ_rad[3]", 0.001),
        ("terrain.area.x_m[1]", 8.0),
        ("terrain.soils.sandy_loam.phi_deg", 25.0),
        ("solver.newton.max_iterations", 20),
        ("reduced.error_tolerance.velocity_m_s", 0.05),
        ("sensors.imu.rate_hz", 200.0),
    ],
)
def test_a_path_of_every_file_sets_and_reads_its_value(path, value):
    assert parameter_value("fig18", path) != value
    setup = load_setup("fig18", overrides=[f"{path}={value}"])
    assert parameter_value(setup, path) == value


def test_set_values_reach_the_specs():
    s = load_setup(
        "fig18",
        overrides=[
            "firmware.wheel_radius_m=0.09",
            "vehicle.chassis.mass_kg=150",
            "vehicle.track_layout.thZ_rad[0]=0.0",
            "sensors.imu.rate_hz=200",
        ],
    )
    assert s.experiment.commanded.wheel_radius == 0.09
    base = load_setup("fig18")
    assert s.vehicle.chassis.mass - base.vehicle.chassis.mass == pytest.approx(150.0 - 149.4571417177305)
    assert s.sensors.imu.rate_hz == 200.0
    assert not np.array_equal(s.vehicle.track.layout_pitch, base.vehicle.track.layout_pitch)


def test_vehicle_paths_name_the_file_of_the_chain_that_gives_them():
    listed = {p.path: p.file for p in parameter_paths("fig15", "corrected")}
    assert listed["vehicle.chassis.mass_kg"] == "vehicle/as_published.yaml"  # corrected.yaml only has strings


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "terrain.soils.sandy_lom.phi_deg=25",
            r"soils\.yaml \(override\): unknown parameter .*terrain\.soils\.sandy_lom\.phi_deg.*"
            r"close matches: sandy_loam; valid: concrete, lete_sand, rigid_default, sandy_loam, "
            r"sandy_loam_rigid_track",
        ),
        (
            "terrain.soils.sandy_loam.phi=25",
            r"soils\.yaml \(override\): unknown parameter .*no key 'phi' under sandy_loam; "
            r"close matches: kphi, phi_deg; valid: K, c, gamma_s, kc, kphi, kv, mu, n, phi_deg",
        ),
        (
            "terrain.soils.sandy_loam.phi_deg=steep",
            r"terrain\.soils\.sandy_loam\.phi_deg\) must be a number \(the file has 20\.0\), got 'steep'",
        ),
        (
            "terrain.soils.sandy_loam.phi_deg=90",
            r"soils\.yaml \(override\): sandy_loam\.phi_deg = 90\.0 is above",
        ),
        ("terrain.soils.sandy_loam.phi_deg=-1", r"sandy_loam\.phi_deg = -1\.0 is below the minimum 0\.0"),
        ("terrain.soils.sandy_loam.n=0", r"sandy_loam\.n must be > 0, got 0\.0"),
        ("terrain.soils.sandy_loam.K=0", r"sandy_loam\.K must be > 0, got 0\.0"),
        ("terrain.soils.sandy_loam.gamma_s=-5", r"sandy_loam\.gamma_s = -5\.0 is below the minimum 0\.0"),
        ("terrain.soils.sandy_loam.mu=.nan", r"sandy_loam\.mu must be finite"),
        # a soil the terrain (linoleum) does not use is checked all the same
        ("terrain.soils.lete_sand.n=0", r"lete_sand\.n must be > 0"),
        ("terrain.soils.sandy_loam=3", r"is a group of keys \(mu, kc, .*set one of them"),
        ("terrain.soils=3", r"names a whole parameter file; set one of its keys \(soils\.<key>\)"),
        ("terrain.soil_inside.x=1", r"terrain\.soil_inside\.x.*not a mapping"),
        ("vehicle.chassis.com_m[3]=0.1", r"index \[3\] out of range \(chassis\.com_m has 3 entries"),
        ("vehicle.chassis.mass_kg[0]=1", r"chassis\.mass_kg is not a list"),
        ("vehicle.chassis.mas_kg=150", r"as_published\.yaml \(override\): .*close matches: mass_kg"),
        (
            "vehicl.chassis.mass_kg=150",
            r"must start with one of experiment, firmware, .*close matches: vehicle",
        ),
        ("firmware.wheel_radius_m=0", r"firmware\.yaml: wheel_radius_m must be > 0"),
        (
            "firmware.radius=1",
            r"firmware\.yaml \(override\): unknown parameter .*valid: track_base_m, wheel_radius_m",
        ),
        ("rig.settle_s=1", r"rig\.<key> addresses a rig's file .* `bunker rig` only"),
        ("sensors.imuu.rate_hz=1", r"unknown sensor 'imuu'.*close matches: imu"),
        ("terrain.soils.sandy loam.n=1", r"part 'sandy loam' is not a key"),
        ("terrain.soils..n=1", r"part '' is not a key"),
    ],
)
def test_bad_paths_and_values_are_named(override, message):
    with pytest.raises(SpecError, match=message):
        load_setup("fig15", overrides=[override])


def test_parameter_value_errors_and_setup_arguments():
    with pytest.raises(SpecError, match=r"close matches: phi_deg"):
        parameter_value("fig18", "terrain.soils.sandy_loam.ph_deg")
    with pytest.raises(SpecError, match="must start with one of"):
        parameter_value("fig18", "soils.sandy_loam.phi_deg")
    with pytest.raises(SpecError, match="give its variant and overrides when loading it"):
        parameter_value(load_setup("fig18"), "solver.step_size_s", overrides=["solver.step_size_s=1e-3"])
    assert parameter_value("fig18", "vehicle.chassis.com_m") == pytest.approx([0.03535770079, 0.12598, 0.287])


def test_parse_path_and_text_round_trip():
    assert parse_path("vehicle.chassis.com_m[1]") == ("vehicle", "chassis", "com_m", 1)
    assert parse_path("experiment.inputs.commanded.V_m_s[2][1]")[-2:] == (2, 1)
    values = (25, 25.0, 1e-5, -3.5e12, float("inf"), True, None, "fig15", "a: b", "true", [1, 2.5], [[0, 1]])
    for value in values:
        assert parse_override(format_override("a.b", value)) == ("a.b", value)
    with pytest.raises(SpecError, match="does not survive as text"):  # --set reads "1.0" as a number
        format_override("a.b", "1.0")
    assert parse_override("a.b=2e-3") == ("a.b", 0.002)


def _write(tmp_path, text, name="fitted.yaml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_override_file_flat_nested_mixed_and_precedence(tmp_path):
    flat = _write(tmp_path, "terrain.soils.sandy_loam.phi_deg: 22\nsolver.step_size_s: 1.0e-3\n", "flat.yaml")
    nested = _write(
        tmp_path,
        "terrain:\n  soils:\n    sandy_loam: {phi_deg: 22, K: 0.03}\nvehicle.chassis: {mass_kg: 151}\n",
        "nested.yaml",
    )
    f = read_override_file(nested)
    assert f.values == {
        "terrain.soils.sandy_loam.phi_deg": 22,
        "terrain.soils.sandy_loam.K": 0.03,
        "vehicle.chassis.mass_kg": 151,
    }
    assert len(f.sha256) == 64
    s = load_setup("fig18", overrides=[f"@{flat}"])
    assert _soil(s, "sandy_loam").tanphi == pytest.approx(math.tan(math.radians(22)))
    assert s.solver.step_size == 1e-3
    assert [o.path for o in s.override_files] == [str(flat)]
    # in order: the later file wins over the earlier, a string after them over both
    s = load_setup("fig18", overrides=[f"@{flat}", f"@{nested}", "vehicle.chassis.mass_kg=152"])
    assert parameter_value(s, "vehicle.chassis.mass_kg") == 152 and _soil(s, "sandy_loam").K == 0.03
    assert s.overrides[-1] == "vehicle.chassis.mass_kg=152"
    assert s.overrides[:2] == ("terrain.soils.sandy_loam.phi_deg=22", "solver.step_size_s=0.001")
    # the applied strings load the same setup again (what the settled-start and belt caches hash)
    again = load_setup("fig18", overrides=list(s.overrides))
    assert again.vehicle.chassis.mass == s.vehicle.chassis.mass and again.terrain.soils == s.terrain.soils


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("- a.b: 1\n", r"expected a mapping of parameter paths to values"),
        ("{}\n", r"sets no parameter"),
        ("solver.step_size_s: 1e-3\nsolver: {step_size_s: 2e-3}\n", r"solver\.step_size_s is given twice"),
        ("terrain: {soils: {}}\n", r"terrain\.soils: an empty mapping sets nothing"),
        ("'bad key': 1\n", r"part 'bad key' is not a key"),
        ("a: [1\n", r"not valid YAML at line"),
    ],
)
def test_override_file_errors_name_the_file_and_key(tmp_path, text, message):
    f = _write(tmp_path, text)
    with pytest.raises(SpecError, match=rf"override file .*fitted\.yaml.*{message}|{message}"):
        read_override_file(f)
    with pytest.raises(SpecError, match=message):
        load_setup("fig15", overrides=[f"@{f}"])


def test_override_file_values_are_checked_against_the_params(tmp_path):
    f = _write(tmp_path, "terrain.soils.sandy_loam.phi_deg: 95\n")
    with pytest.raises(SpecError, match=r"sandy_loam\.phi_deg = 95\.0 is above the maximum"):
        load_setup("fig18", overrides=[f"@{f}"])
    with pytest.raises(SpecError, match=r"override file .*nope\.yaml: not found"):
        load_setup("fig18", overrides=[f"@{tmp_path / 'nope.yaml'}"])


def test_write_override_file_round_trips_and_loads(tmp_path):
    from bunker.spec import write_override_file

    values = {
        "terrain.soils.sandy_loam.phi_deg": 23.25,
        "terrain.soils.sandy_loam.K": 0.0312,
        "vehicle.chassis.com_m": [0.035, 0.126, 0.287],
        "experiment.initial_state": "layout",
    }
    out = tmp_path / "calib" / "fitted.yaml"
    f = write_override_file(out, values, header="fitted to fig18\nsecond line")
    assert f.values == values and out.read_text().startswith("# fitted to fig18\n# second line\n")
    assert read_override_file(out) == f
    s = load_setup("fig18", overrides=[f"@{out}"])
    assert parameter_value(s, "terrain.soils.sandy_loam.phi_deg") == 23.25
    assert s.experiment.initial_state == "layout"
    with pytest.raises(SpecError, match="no values to write"):
        write_override_file(tmp_path / "empty.yaml", {})
    with pytest.raises(SpecError, match="is not a key"):
        write_override_file(tmp_path / "bad.yaml", {"terrain soils": 1})
    assert not (tmp_path / "bad.yaml").exists()


def test_setup_files_follow_the_overrides_that_name_files():
    """experiment.terrain=... reads another terrain file: the setup's files (run.json parameter_files,
    workflow inputs, the settled-start cache key) name that file, not the experiment file's terrain."""
    from bunker.sim.settle import cache_key

    base = load_setup("fig18")
    other = load_setup("fig18", overrides=["experiment.terrain=linoleum"])
    names = {f.name for f in other.sources}
    assert "terrain/linoleum.yaml" in names and "terrain/sandy_loam.yaml" not in names
    assert "terrain/sandy_loam.yaml" in {f.name for f in base.sources}
    # the settled start at rest on linoleum is not the one on sandy loam (same start pose)
    assert cache_key(other, "full") != cache_key(base, "full")
    hill = load_setup("fig18", overrides=["experiment.terrain=hill"])
    assert {"terrain/hill.yaml", "terrain/hill.csv"} <= {f.name for f in hill.sources}
