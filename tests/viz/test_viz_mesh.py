"""STL reader and mesh primitives."""

from __future__ import annotations

import numpy as np
import pytest
from vizfixtures import TETRA_MM, real_chassis_stl, write_binary_stl

from bunker.viz.mesh import box_mesh, cylinder_mesh, heightfield_mesh, load_chassis_mesh, vertex_normals

# Authors' (x, y up, z right) [mm] -> project (x, -z, y) [m].
TETRA_PROJECT = {(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)}


def _as_set(v: np.ndarray) -> set[tuple[float, ...]]:
    return {tuple(float(c) + 0.0 for c in row) for row in np.round(v, 9)}


def _signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6.0)


def test_binary_stl_converts_frame_and_units(tiny_stl):
    v, f = load_chassis_mesh(tiny_stl)
    assert v.shape == (4, 3) and f.shape == (4, 3) and f.dtype.kind == "i"
    assert _as_set(v) == TETRA_PROJECT
    assert _signed_volume(v, f) == pytest.approx(1.0 / 6.0)  # outward winding kept by the rotation
    v2, f2 = load_chassis_mesh(tiny_stl, deduplicate=False)
    assert v2.shape == (12, 3) and f2.shape == (4, 3)
    np.testing.assert_allclose(v2[f2], v[f])


def test_ascii_stl(tmp_path):
    lines = ["solid tetra"]
    for tri in TETRA_MM:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += [f"      vertex {a:e} {b:e} {c:e}" for a, b, c in tri]
        lines += ["    endloop", "  endfacet"]
    lines.append("endsolid tetra")
    path = tmp_path / "tetra_ascii.stl"
    path.write_text("\n".join(lines))
    v, f = load_chassis_mesh(path)
    assert _as_set(v) == TETRA_PROJECT and f.shape == (4, 3)


def test_stl_errors(tmp_path, tiny_stl):
    with pytest.raises(FileNotFoundError, match="no such file"):
        load_chassis_mesh(tmp_path / "missing.stl")
    truncated = tmp_path / "truncated.stl"
    truncated.write_bytes(tiny_stl.read_bytes()[:-7])
    with pytest.raises(ValueError, match="not a valid STL"):
        load_chassis_mesh(truncated)
    short = tmp_path / "short.stl"
    short.write_bytes(b"\x00" * 20)
    with pytest.raises(ValueError, match="not a valid STL"):
        load_chassis_mesh(short)
    empty = write_binary_stl(tmp_path / "empty.stl", np.zeros((0, 3, 3)))
    with pytest.raises(ValueError, match="no triangles"):
        load_chassis_mesh(empty)
    nan = write_binary_stl(tmp_path / "nan.stl", np.full((1, 3, 3), np.nan))
    with pytest.raises(ValueError, match="NaN"):
        load_chassis_mesh(nan)
    bad_ascii = tmp_path / "bad_ascii.stl"
    bad_ascii.write_text(
        "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n endloop\n endfacet\nendsolid"
    )
    with pytest.raises(ValueError, match="corrupt ASCII STL"):
        load_chassis_mesh(bad_ascii)


def test_real_chassis_mesh_bbox():
    path = real_chassis_stl()
    if path is None:
        pytest.skip("chassis.stl not available (set BUNKER_DATA_DIR)")
    v, f = load_chassis_mesh(path)
    lo, hi = v.min(axis=0), v.max(axis=0)
    np.testing.assert_allclose(lo, [-0.530, -0.707, -0.060], atol=1.5e-3)
    np.testing.assert_allclose(hi, [0.574, 0.132, 0.355], atol=1.5e-3)
    assert f.max() < v.shape[0]


def test_primitives_are_closed_and_outward():
    v, f, n = box_mesh(np.array([0.2, 0.4, 0.1]), np.array([0.1, 0.0, 0.0]))
    assert _signed_volume(v - [0.1, 0, 0], f) == pytest.approx(0.2 * 0.4 * 0.1)
    np.testing.assert_allclose(v.min(axis=0), [0.0, -0.2, -0.05])
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    v, f, n, stripe = cylinder_mesh(32)
    assert _signed_volume(v, f) == pytest.approx(np.pi, rel=0.01)
    assert set(np.unique(stripe)) == {0, 1} and stripe.shape == (v.shape[0],)
    xs, ys = np.linspace(0, 2, 3), np.linspace(0, 1, 2)
    for split in (False, True):
        v, f, cell = heightfield_mesh(xs, ys, np.zeros((2, 3)), split_faces=split)
        assert f.shape == (4, 3) and sorted(cell) == [0, 0, 1, 1]
        assert np.all(vertex_normals(v, f)[np.unique(f)][:, 2] > 0.99)
