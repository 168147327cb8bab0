"""Terrain surface: bicubic Hermite faces (docs/model.md §9.1), face lookup, the Fig 21 step, the kernel
query."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numba import njit

from bunker.forces import surface as sf
from bunker.forces import terrain_contact as tc
from bunker.spec import load_terrain
from bunker.spec._reader import load_yaml
from bunker.spec.world import build_terrain

SOILS_PATH = Path(__file__).resolve().parents[2] / "params" / "terrain" / "soils.yaml"
SOILS = load_yaml(SOILS_PATH)
AREA = (-1.0, 2.0, -0.5, 1.5)  # dx = 1, dy = 0.5 with nu = 4, nv = 5


def grid_terrain(heights, slopes_x=None, slopes_y=None, area=AREA, soil_faces=None, outside="rigid_default"):
    h = np.asarray(heights, dtype=float)
    nv, nu = h.shape
    surface = {"kind": "grid", "heights_m": h.tolist()}
    if slopes_x is not None:
        surface["slopes_x"] = np.asarray(slopes_x, dtype=float).tolist()
    if slopes_y is not None:
        surface["slopes_y"] = np.asarray(slopes_y, dtype=float).tolist()
    data = {
        "frame": "project_z_up",
        "area": {"x_m": [area[0], area[1]], "y_m": [area[2], area[3]], "nu": nu, "nv": nv},
        "surface": surface,
        "soil_outside": outside,
    }
    if soil_faces is None:
        data["soil_inside"] = "sandy_loam"
    else:
        data["soil_faces"] = soil_faces
    return build_terrain("test", data, "test.yaml", SOILS, str(SOILS_PATH))


def random_grid(rng: np.random.Generator, nu: int = 4, nv: int = 5):
    return (
        rng.normal(0.0, 0.05, (nv, nu)),
        rng.normal(0.0, 0.2, (nv, nu)),
        rng.normal(0.0, 0.2, (nv, nu)),
    )


def slopes(terrain, x, y):
    n = sf.normal(terrain, x, y)
    return -n[..., 0] / n[..., 2], -n[..., 1] / n[..., 2]


def test_patch_reproduces_vertex_values_and_slopes():
    h, sx, sy = random_grid(np.random.default_rng(1))
    t = grid_terrain(h, sx, sy)
    gx, gy = np.meshgrid(t.xs, t.ys)
    # the half-open area excludes x = x_min and y = y_max: probe those vertices from just inside
    gx[:, 0] += 1e-12
    gy[-1, :] -= 1e-12
    np.testing.assert_allclose(sf.elevation(t, gx, gy), h, atol=1e-10)
    zx, zy = slopes(t, gx, gy)
    np.testing.assert_allclose(zx, sx, atol=1e-9)
    np.testing.assert_allclose(zy, sy, atol=1e-9)


def test_patches_are_c1_across_face_edges():
    h, sx, sy = random_grid(np.random.default_rng(2))
    t = grid_terrain(h, sx, sy)
    eps = 1e-12
    fd = 1e-6
    along_y = np.linspace(t.area[2], t.area[3], 23)[:-1] + 0.013
    for xe in t.xs[1:-1]:  # interior edges x = x_i: x_i belongs to the left face, x_i + eps to the right
        x = np.full_like(along_y, xe)
        left, right = sf.elevation(t, x, along_y), sf.elevation(t, x + eps, along_y)
        np.testing.assert_allclose(left, right, atol=1e-11)
        for a, b in zip(slopes(t, x, along_y), slopes(t, x + eps, along_y), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-9)
        # one-sided finite differences agree to O(fd)
        dl = (left - sf.elevation(t, x - fd, along_y)) / fd
        dr = (sf.elevation(t, x + fd, along_y) - right) / fd
        np.testing.assert_allclose(dl, dr, atol=1e-5)
    along_x = np.linspace(t.area[0], t.area[1], 19)[1:] - 0.011
    for ye in t.ys[1:-1]:  # interior edges y = y_j: y_j belongs to the upper face, y_j - eps to the lower
        y = np.full_like(along_x, ye)
        up, down = sf.elevation(t, along_x, y), sf.elevation(t, along_x, y - eps)
        np.testing.assert_allclose(up, down, atol=1e-11)
        for a, b in zip(slopes(t, along_x, y), slopes(t, along_x, y - eps), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-9)
        du = (sf.elevation(t, along_x, y + fd) - up) / fd
        dd = (down - sf.elevation(t, along_x, y - fd)) / fd
        np.testing.assert_allclose(du, dd, atol=1e-5)


def test_cubic_field_without_twist_is_reproduced_exactly():
    def f(x, y):
        return 0.02 * x**3 - 0.05 * x**2 + 0.1 * x + 0.03 * y**3 + 0.04 * y**2 - 0.2 * y + 0.1

    def fx(x, y):
        return 0.06 * x**2 - 0.1 * x + 0.1 + 0 * y

    def fy(x, y):
        return 0.09 * y**2 + 0.08 * y - 0.2 + 0 * x

    xs, ys = np.linspace(AREA[0], AREA[1], 4), np.linspace(AREA[2], AREA[3], 5)
    gx, gy = np.meshgrid(xs, ys)
    t = grid_terrain(f(gx, gy), fx(gx, gy), fy(gx, gy))
    rng = np.random.default_rng(3)
    px = rng.uniform(AREA[0], AREA[1], 400)
    py = rng.uniform(AREA[2], AREA[3], 400)
    np.testing.assert_allclose(sf.elevation(t, px, py), f(px, py), atol=1e-13)
    zx, zy = slopes(t, px, py)
    np.testing.assert_allclose(zx, fx(px, py), atol=1e-12)
    np.testing.assert_allclose(zy, fy(px, py), atol=1e-12)
    # zero twist: a field with d2z/dxdy != 0 (here x y) matches only at the vertices
    tw = grid_terrain(gx * gy, gy, gx)
    assert np.max(np.abs(sf.elevation(tw, px, py) - px * py)) > 1e-3


def test_face_lookup_is_half_open_and_outside_is_default():
    # 2 x 2 faces of four soils; the rigid default is both face (1, 1) and the outside soil (distinct rows)
    h = np.full((3, 3), 0.1)
    faces = [["sandy_loam", "concrete"], ["lete_sand", "rigid_default"]]
    t = grid_terrain(h, area=(0.0, 2.0, 0.0, 2.0), soil_faces=faces)
    assert t.soil_names == ("sandy_loam", "concrete", "lete_sand", "rigid_default", "rigid_default")
    assert t.face_soil.tolist() == [[0, 1], [2, 3]]
    x = np.array([0.5, 1.0, 1.0 + 1e-9, 1.5, 0.5, 0.5, 2.0, 0.0, 2.0 + 1e-9, 0.5, 0.5, 0.5])
    y = np.array([0.5, 0.5, 0.5, 0.5, 1.0 - 1e-9, 1.0, 1.5, 0.5, 0.5, 0.0, 2.0 - 1e-9, 2.0])
    rows = sf.soil_rows(t, x, y)
    # x = 1 (edge) -> left face; y = 1 (edge) -> upper face; x_min and y_max outside, x_max and y_min inside
    assert rows.tolist() == [0, 0, 1, 1, 0, 2, 3, 4, 4, 0, 2, 4]
    z = sf.elevation(t, x, y)
    assert np.all(z[rows != 4] == pytest.approx(0.1)) and np.all(z[rows == 4] == 0.0)
    assert sf.soil_at(t, [[0.5, 5.0]], [[1.5, 0.0]]).tolist() == [["lete_sand", "rigid_default"]]
    n = sf.normal(t, 5.0, 5.0)
    np.testing.assert_array_equal(n, [0.0, 0.0, 1.0])


def test_fig21_step_profile():
    t = load_terrain("concrete_step")
    assert (t.kind, t.area, t.params) == ("step", (-4.0, 4.0, -4.0, 4.0), (0.153, 0.3, 1.0e4))
    x = np.array([0.0, 0.2999, 0.3, 0.3001, 1.0, -4.0, 4.0, 4.5, 1.0])
    y = np.array([0.0, 0.0, 1.0, -1.0, 3.9, 0.0, 0.0, 0.0, 4.0])
    z = sf.elevation(t, x, y)
    np.testing.assert_allclose(
        z[:5],
        [0.0, 0.153 * (np.tanh(-1.0) + 1) / 2, 0.0765, 0.153 * (np.tanh(1.0) + 1) / 2, 0.153],
        atol=1e-12,
    )
    assert z[2] == pytest.approx(0.0765, abs=1e-15)
    assert z[5] == 0.0 and z[6] == pytest.approx(0.153) and z[7] == 0.0 and z[8] == 0.0  # half-open area
    assert (
        sf.soil_at(t, x, y).tolist()
        == ["concrete"] * 5 + ["rigid_default", "concrete"] + ["rigid_default"] * 2
    )
    # steepest at the edge: dz/dx = h s / 2
    zx, zy = slopes(t, 0.3, 0.0)
    assert zx == pytest.approx(0.153 * 1e4 / 2, rel=1e-9) and zy == 0.0


def test_analytic_functions_and_extent():
    base = {
        "frame": "project_z_up",
        "area": {"x_m": [0.0, 2.0], "y_m": [-1.0, 1.0]},
        "soil_inside": "concrete",
    }
    base["soil_outside"] = "rigid_default"
    sin = {"kind": "sinusoid", "offset_m": 0.01, "amplitude_x_m": 0.02, "wavelength_x_m": 0.5}
    sin |= {"amplitude_y_m": 0.03, "wavelength_y_m": 2.0, "phase_y_rad": 0.4}
    for extent in ("area", "global"):
        t = build_terrain("s", base | {"surface": sin | {"extent": extent}}, "s.yaml", SOILS, "soils.yaml")
        x, y = np.array([0.3, 3.0]), np.array([0.2, 0.2])
        want = 0.01 + 0.02 * np.sin(2 * np.pi * x / 0.5) + 0.03 * np.sin(np.pi * y + 0.4)
        if extent == "area":
            want[1] = 0.0
        np.testing.assert_allclose(sf.elevation(t, x, y), want, atol=1e-15)
        assert sf.soil_at(t, x, y).tolist() == ["concrete", "rigid_default"]
    plane = {"kind": "plane", "height_m": 0.1, "x_m": 1.0, "slope_x": 0.2, "slope_y": -0.1}
    t = build_terrain("p", base | {"surface": plane}, "p.yaml", SOILS, "soils.yaml")
    assert sf.elevation(t, 1.5, 0.5) == pytest.approx(0.1 + 0.1 - 0.05)
    n = sf.normal(t, 1.5, 0.5)
    np.testing.assert_allclose(n, np.array([-0.2, 0.1, 1.0]) / np.sqrt(1.05))


def test_grid_sampled_from_function_matches_it_at_vertices_and_closely_between():
    fn = {"kind": "sinusoid", "amplitude_x_m": 0.02, "wavelength_x_m": 1.0, "amplitude_y_m": 0.01}
    fn["wavelength_y_m"] = 2.0
    data = {
        "frame": "project_z_up",
        "area": {"x_m": [0.0, 2.0], "y_m": [0.0, 2.0], "nu": 17, "nv": 9},
        "surface": {"kind": "grid", "function": fn},
        "soil_inside": "sandy_loam",
        "soil_outside": "rigid_default",
    }
    t = build_terrain("g", data, "g.yaml", SOILS, "soils.yaml")
    assert t.grid_source == "function sinusoid; slopes exact"
    gx, gy = np.meshgrid(t.xs, t.ys)
    want, wx, wy = sf.sample_function("sinusoid", (0.0, 0.02, 1.0, 0.0, 0.01, 2.0, 0.0), gx, gy)
    np.testing.assert_allclose(t.heights, want)
    np.testing.assert_allclose(t.slopes_x, wx)
    np.testing.assert_allclose(t.slopes_y, wy)
    px = np.linspace(0.01, 1.99, 57)
    exact = 0.02 * np.sin(2 * np.pi * px) + 0.01 * np.sin(np.pi * 0.7)
    # cubic Hermite error <= h^4/384 max|f''''|: 2.0e-5 along x (h = 0.125 m), 1.0e-5 along y (h = 0.25 m)
    np.testing.assert_allclose(sf.elevation(t, px, 0.7), exact, atol=3.5e-5)


@njit(cache=False)
def _kernel_probe(x, y, tf, soils):
    z = np.empty(x.size)
    rows = np.empty(x.size, dtype=np.int64)
    for k in range(x.size):
        z[k], rows[k] = sf.query(x[k], y[k], tf, soils)
    return z, rows


@pytest.mark.parametrize("name", ["bumpy_field", "concrete_step", "sandy_loam", "washboard", "hill"])
def test_kernel_query_matches_numpy_functions(name):
    t = load_terrain(name)
    tf, soils = sf.terrain_arrays(t)
    assert soils.shape == (len(t.soils), tc.N_SOIL) and soils.shape[0] >= 2
    np.testing.assert_array_equal(soils[-1], t.soil_outside.vector())
    rng = np.random.default_rng(4)
    x0, x1, y0, y1 = t.area
    x = np.concatenate([rng.uniform(x0 - 1, x1 + 1, 300), t.xs, np.full(t.nv, x1)])
    y = np.concatenate([rng.uniform(y0 - 1, y1 + 1, 300), np.full(t.nu, y0), t.ys])
    z, rows = _kernel_probe(x, y, tf, soils)
    np.testing.assert_array_equal(z, sf.elevation(t, x, y))
    np.testing.assert_array_equal(rows, sf.soil_rows(t, x, y))
    zq, nq, rq = sf.query_normal(x, y, tf, soils)
    np.testing.assert_array_equal(zq, z)
    np.testing.assert_array_equal(rq, rows)
    np.testing.assert_allclose(np.linalg.norm(nq, axis=1), 1.0)
    assert np.all(nq[:, 2] > 0)


def test_tf_layout():
    t = load_terrain("bumpy_field")
    tf, soils = sf.terrain_arrays(t)
    assert tf[sf.H_KIND] == sf.KIND_GRID and (tf[sf.H_NU], tf[sf.H_NV]) == (7, 5)
    assert tuple(tf[sf.H_XMIN : sf.H_YMAX + 1]) == t.area and (tf[sf.H_DX], tf[sf.H_DY]) == (1.0, 1.0)
    o, n = int(tf[sf.H_OFF_GRID]), 7 * 5
    np.testing.assert_array_equal(tf[o : o + n].reshape(5, 7), t.heights)
    np.testing.assert_array_equal(tf[o + 2 * n : o + 3 * n].reshape(5, 7), t.slopes_y)
    f = int(tf[sf.H_OFF_FACE])
    assert f == o + 3 * n and tf.size == f + 24
    np.testing.assert_array_equal(tf[f:].reshape(4, 6), t.face_soil)
    assert soils.shape == (3, tc.N_SOIL) and t.soil_names == ("sandy_loam", "lete_sand", "rigid_default")
