"""Terrain files: the shipped terrains, grid sources, and errors naming the file, key and value."""

from __future__ import annotations

import copy
import shutil
from pathlib import Path

import numpy as np
import pytest

from bunker.spec import SpecError, load_terrain
from bunker.spec._reader import load_yaml
from bunker.spec.world import build_terrain

PARAMS = Path(__file__).resolve().parents[2] / "params"
SOILS_PATH = PARAMS / "terrain" / "soils.yaml"
SOILS = load_yaml(SOILS_PATH)


def grid_data(nu: int = 3, nv: int = 2, **surface) -> dict:
    return {
        "frame": "project_z_up",
        "area": {"x_m": [0.0, 2.0], "y_m": [0.0, 1.0], "nu": nu, "nv": nv},
        "surface": {"kind": "grid", **surface},
        "soil_inside": "sandy_loam",
        "soil_outside": "rigid_default",
    }


def build(data: dict, source: str = "params/terrain/bad.yaml", soils: dict = SOILS):
    return build_terrain("bad", data, source, soils, str(SOILS_PATH))


def test_every_shipped_terrain_loads():
    names = sorted(p.stem for p in (PARAMS / "terrain").glob("*.yaml") if p.stem != "soils")
    assert {"linoleum", "sandy_loam", "concrete_step", "bumpy_field"} <= set(names)
    for name in names:
        t = load_terrain(name)
        assert t.face_soil.shape == (t.nv - 1, t.nu - 1)
        assert t.soil_outside.name == "rigid_default"


def test_paper_terrains_keep_their_meaning():
    lin, sand, step = load_terrain("linoleum"), load_terrain("sandy_loam"), load_terrain("concrete_step")
    assert (lin.kind, lin.area, lin.soil_names) == ("flat", (-2.5, 12.3, -5.6, 1.7), ("rigid_default",) * 2)
    assert (sand.kind, sand.area, sand.soil_names) == (
        "flat",
        (-7.4, 7.4, -3.6, 3.6),
        ("sandy_loam", "rigid_default"),
    )
    assert sand.soil_inside.kc == 52530.0 and (sand.nu, sand.nv) == (2, 2)
    assert step.kind == "step" and step.extent == "area" and step.soil_inside.name == "concrete"
    assert (step.step_height, step.step_x, step.step_sharpness) == (0.153, 0.3, 1.0e4)


def test_bumpy_field_slopes_are_central_differences():
    t = load_terrain("bumpy_field")
    assert (t.kind, t.nu, t.nv) == ("grid", 7, 5)
    assert t.soil_names == ("sandy_loam", "lete_sand", "rigid_default")
    assert t.grid_source == "inline; slopes_x central differences, slopes_y central differences"
    h = t.heights
    np.testing.assert_allclose(t.slopes_x[2, 1:-1], (h[2, 2:] - h[2, :-2]) / 2.0)  # dx = 1 m
    np.testing.assert_allclose(t.slopes_y[1:-1, 3], (h[2:, 3] - h[:-2, 3]) / 2.0)  # dy = 1 m
    np.testing.assert_allclose(t.slopes_x[:, 0], h[:, 1] - h[:, 0])  # one-sided at the edges
    assert not t.heights.flags.writeable and not t.face_soil.flags.writeable


def test_grid_from_npz_and_csv_files(tmp_path):
    h = np.array([[0.0, 0.1, 0.0], [0.05, 0.2, 0.05]])
    sx = np.array([[0.1, 0.0, -0.1], [0.1, 0.0, -0.1]])
    np.savez(tmp_path / "g.npz", heights_m=h, slopes_x=sx)
    t = build(grid_data(file="g.npz"), str(tmp_path / "g.yaml"))
    np.testing.assert_array_equal(t.heights, h)
    np.testing.assert_array_equal(t.slopes_x, sx)
    np.testing.assert_allclose(t.slopes_y, np.gradient(h, 1.0, axis=0))
    assert t.files == (str(tmp_path / "g.npz"),)
    assert t.grid_source == "file g.npz; slopes_x given, slopes_y central differences"
    (tmp_path / "g.csv").write_text("# heights\n0, 0.1, 0\n0.05, 0.2, 0.05\n")
    t = build(grid_data(file="g.csv"), str(tmp_path / "g.yaml"))
    np.testing.assert_array_equal(t.heights, h)
    # a terrain with its grid file loads through load_terrain from a params directory
    (tmp_path / "terrain").mkdir()
    shutil.copy(PARAMS / "terrain" / "hill.yaml", tmp_path / "terrain")
    shutil.copy(PARAMS / "terrain" / "hill.csv", tmp_path / "terrain")
    shutil.copy(SOILS_PATH, tmp_path / "terrain")
    assert load_terrain("hill", tmp_path).heights.max() == pytest.approx(0.1)


def test_grid_file_errors(tmp_path):
    src = str(tmp_path / "g.yaml")
    with pytest.raises(SpecError, match=r"g\.yaml: surface\.file = 'missing\.npz': file .* not found"):
        build(grid_data(file="missing.npz"), src)
    with pytest.raises(SpecError, match=r"surface\.file = '\.\./x\.csv' must be a \.npz or \.csv file name"):
        build(grid_data(file="../x.csv"), src)
    np.savez(tmp_path / "extra.npz", heights_m=np.zeros((2, 3)), twist=np.zeros((2, 3)))
    with pytest.raises(SpecError, match=r"must hold the array heights_m .* got \['heights_m', 'twist'\]"):
        build(grid_data(file="extra.npz"), src)
    np.savez(tmp_path / "shape.npz", heights_m=np.zeros((3, 3)))
    with pytest.raises(
        SpecError, match=r"shape\.npz: heights_m must have shape \(nv, nu\) = \(2, 3\).*got \(3, 3\)"
    ):
        build(grid_data(file="shape.npz"), src)
    (tmp_path / "nan.csv").write_text("0, nan, 0\n0, 0, 0\n")
    with pytest.raises(SpecError, match=r"nan\.csv: heights_m\[0\]\[1\] must be finite, got nan"):
        build(grid_data(file="nan.csv"), src)
    (tmp_path / "text.csv").write_text("0, a, 0\n0, 0, 0\n")
    with pytest.raises(SpecError, match=r"surface\.file: cannot read"):
        build(grid_data(file="text.csv"), src)


H23 = [[0.0, 0.1, 0.0], [0.0, 0.1, 0.0]]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: d["surface"].update(heights_m=[[0.0, 0.1, 0.0]]),
            r"surface\.heights_m must have nv = 2 rows",
        ),
        (
            lambda d: d["surface"].update(heights_m=[[0, 1, 2], [0, 1]]),
            r"heights_m: row 1 has 2 entries, expected nu = 3",
        ),
        (lambda d: d["surface"].update(heights_m=0.1), r"surface\.heights_m must be a list of 2 rows"),
        (
            lambda d: d["surface"].update(heights_m=[[0, "x", 0], [0, 0, 0]]),
            r"heights_m\[0\]\[1\] must be a number, got 'x'",
        ),
        (
            lambda d: d["surface"].update(heights_m=[[0, 0, 0], [0, float("nan"), 0]]),
            r"heights_m\[1\]\[1\] must be finite, got nan",
        ),
        (
            lambda d: d["surface"].update(heights_m=[[0, 0, float("inf")], [0, 0, 0]]),
            r"heights_m\[0\]\[2\] must be finite, got inf",
        ),
        (
            lambda d: d["surface"].update(slopes_x=[[0.0, 0.0], [0.0, 0.0]]),
            r"slopes_x: row 0 has 2 entries, expected nu = 3",
        ),
        (lambda d: d["surface"].update(slopes_y=[[0.0] * 3]), r"surface\.slopes_y must have nv = 2 rows"),
        (
            lambda d: d["surface"].update(file="x.npz"),
            r"needs exactly one of heights_m, file, function; got \['heights_m', 'file'\]",
        ),
        (
            lambda d: d["surface"].pop("heights_m"),
            r"needs exactly one of heights_m, file, function; got none",
        ),
        (lambda d: d["surface"].update(twist=0.0), r"unknown key\(s\) surface\.twist"),
        (lambda d: d["area"].update(nu=1), r"area\.nu = 1 is below the minimum 2"),
        (lambda d: d["area"].update(nv=2.5), r"area\.nv must be an integer, got 2\.5"),
        (
            lambda d: d["area"].update(x_m=[2.0, 2.0]),
            r"area\.x_m = \[2\.0, 2\.0\]: the length 0\.0 m must be > 0",
        ),
        (
            lambda d: d["area"].update(y_m=[1.0, 0.0]),
            r"area\.y_m = \[1\.0, 0\.0\]: the length -1\.0 m must be > 0",
        ),
        (lambda d: d["area"].update(z_m=[0, 1]), r"unknown key\(s\) area\.z_m"),
        (lambda d: d.update(colour="red"), r"unknown key\(s\) colour"),
        (lambda d: d.update(frame="authors_y_up"), r"frame = 'authors_y_up' is not one of project_z_up"),
        (
            lambda d: d["surface"].update(kind="mesh"),
            r"surface\.kind = 'mesh' is not one of flat, step, plane",
        ),
        (
            lambda d: d.update(soil_inside="mud"),
            r"soil_inside = 'mud' is not a soil of .*soils\.yaml; valid: rigid_default",
        ),
        (lambda d: d.update(soil_outside="mud"), r"soil_outside = 'mud' is not a soil"),
        (
            lambda d: d.update(soil_faces=[["concrete", "concrete"]]),
            r"give exactly one of soil_inside .* or soil_faces",
        ),
        (lambda d: d.pop("soil_inside"), r"give exactly one of soil_inside"),
    ],
)
def test_bad_terrain_errors_name_file_key_and_value(edit, message):
    data = grid_data(heights_m=copy.deepcopy(H23))
    edit(data)
    with pytest.raises(SpecError, match=r"params/terrain/bad\.yaml: .*" + message):
        build(data)


@pytest.mark.parametrize(
    ("faces", "message"),
    [
        (
            [["concrete"]],
            r"soil_faces must be \(nv - 1\) = 1 rows \(along y\) of \(nu - 1\) = 2 soil names .*got \[1\]",
        ),
        ([["concrete", "concrete"], ["concrete", "concrete"]], r"soil_faces must be \(nv - 1\) = 1 rows"),
        ("concrete", r"soil_faces must be .*got 'concrete'"),
        ([["concrete", "mud"]], r"soil_faces\[0\]\[1\] = 'mud' is not a soil of .*soils\.yaml"),
        ([["concrete", 3]], r"soil_faces\[0\]\[1\] = 3 is not a soil"),
    ],
)
def test_bad_face_soil_tables(faces, message):
    data = grid_data(heights_m=H23)
    data.pop("soil_inside")
    data["soil_faces"] = faces
    with pytest.raises(SpecError, match=r"params/terrain/bad\.yaml: " + message):
        build(data)


def test_soil_missing_or_unknown_keys_in_soils_yaml():
    soils = copy.deepcopy(SOILS)
    del soils["sandy_loam"]["kphi"]
    with pytest.raises(SpecError, match=r"soils\.yaml: missing key 'sandy_loam\.kphi'"):
        build(grid_data(heights_m=H23), soils=soils)
    soils = copy.deepcopy(SOILS)
    soils["rigid_default"]["k_phi"] = 1.0
    with pytest.raises(SpecError, match=r"soils\.yaml: unknown key\(s\) rigid_default\.k_phi"):
        build(grid_data(heights_m=H23), soils=soils)


def test_analytic_surface_errors():
    base = {
        "frame": "project_z_up",
        "area": {"x_m": [0.0, 1.0], "y_m": [0.0, 1.0]},
        "soil_inside": "concrete",
        "soil_outside": "rigid_default",
    }
    with pytest.raises(SpecError, match=r"bad\.yaml: missing key 'surface\.wavelength_x_m'"):
        build(base | {"surface": {"kind": "sinusoid", "amplitude_x_m": 0.01}})
    with pytest.raises(SpecError, match=r"surface\.sharpness_1_m must be > 0, got -1\.0"):
        build(base | {"surface": {"kind": "step", "height_m": 0.1, "x_m": 0.5, "sharpness_1_m": -1.0}})
    with pytest.raises(SpecError, match=r"surface\.extent = 'everywhere' is not one of area, global"):
        build(base | {"surface": {"kind": "plane", "slope_x": 0.1, "extent": "everywhere"}})
    with pytest.raises(SpecError, match=r"unknown key\(s\) surface\.extent"):
        build(base | {"surface": {"kind": "flat", "extent": "global"}})
    with pytest.raises(
        SpecError, match=r"surface\.function\.kind = 'grid' is not one of step, plane, sinusoid"
    ):
        build(grid_data(function={"kind": "grid"}))
    with pytest.raises(SpecError, match=r"unknown key\(s\) surface\.function\.amplitude_z_m"):
        build(grid_data(function={"kind": "sinusoid", "amplitude_z_m": 0.1}))
