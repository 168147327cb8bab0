"""SceneTrajectory / TerrainSurface validation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from vizfixtures import make_scene

from bunker.viz.scene import SceneTrajectory, TerrainSurface


def _replace(scene: SceneTrajectory, **changes) -> SceneTrajectory:
    return dataclasses.replace(scene, **changes)


def test_valid_scene_is_frozen_and_read_only():
    scene = make_scene(n_t=5, n_el=7)
    assert scene.n_samples == 5 and scene.n_elements("left") == 7
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.t = np.zeros(5)
    with pytest.raises(ValueError):
        scene.elements_pos["left"][0, 0, 0] = 1.0
    with pytest.raises(KeyError, match="valid sides"):
        scene.n_elements("middle")


@pytest.mark.parametrize(
    ("field", "bad", "message"),
    [
        ("chassis_pos", np.zeros((5, 2)), r"chassis_pos: expected shape \(5, 3\), got \(5, 2\)"),
        ("chassis_quat_xyzw", np.zeros((4, 4)), r"chassis_quat_xyzw: expected shape \(5, 4\)"),
        ("chassis_quat_xyzw", np.tile([0.0, 0.0, 0.0, 2.0], (5, 1)), "must be unit"),
        ("t", np.array([0.0, 0.1, 0.1, 0.2, 0.3]), "strictly increasing"),
        ("roller_widths", np.full(7, 0.05), r"roller_widths: expected shape \(8,\)"),
        ("roller_radii", np.array([0.1] * 7 + [-0.1]), "must be > 0"),
        ("element_size", np.array([0.1, 0.1]), r"element_size: expected shape \(3,\)"),
        ("terrain", "flat", "expected a TerrainSurface"),
    ],
)
def test_bad_fields_name_field_and_shape(field, bad, message):
    scene = make_scene(n_t=5, n_el=7)
    with pytest.raises(ValueError, match=message):
        _replace(scene, **{field: bad})


def test_bad_sided_fields():
    scene = make_scene(n_t=5, n_el=7)
    with pytest.raises(ValueError, match=r"elements_pos: expected keys \['left', 'right'\]"):
        _replace(scene, elements_pos={"left": scene.elements_pos["left"]})
    bad = dict(scene.elements_quat_xyzw, right=np.zeros((5, 6, 4)))
    with pytest.raises(ValueError, match=r"elements_quat_xyzw\['right'\]: expected shape \(5, 7, 4\)"):
        _replace(scene, elements_quat_xyzw=bad)
    bad = dict(scene.rollers_pos, left=np.full((5, 8, 3), np.nan))
    with pytest.raises(ValueError, match=r"rollers_pos\['left'\]: contains NaN"):
        _replace(scene, rollers_pos=bad)


def test_missing_mesh_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="chassis_mesh_path: no such file"):
        make_scene(n_t=3, n_el=4, mesh=tmp_path / "nope.stl")


def test_terrain_validation():
    xs, ys = np.linspace(0, 1, 3), np.linspace(0, 2, 4)
    TerrainSurface(xs, ys, np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"heights: expected shape \(4, 3\), got \(3, 4\)"):
        TerrainSurface(xs, ys, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="xs: need >= 2 strictly increasing"):
        TerrainSurface(xs[::-1], ys, np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"face_soil: indices must be in \[0, 2\)"):
        TerrainSurface(xs, ys, np.zeros((4, 3)), face_soil=np.full((3, 2), 2), soil_names=("a", "b"))
    with pytest.raises(ValueError, match=r"face_soil: expected shape \(3, 2\)"):
        TerrainSurface(xs, ys, np.zeros((4, 3)), face_soil=np.zeros((2, 2), int), soil_names=("a",))
    with pytest.raises(ValueError, match=r"soil_colors: expected shape \(2, 3\)"):
        TerrainSurface(
            xs,
            ys,
            np.zeros((4, 3)),
            face_soil=np.zeros((3, 2), int),
            soil_names=("a", "b"),
            soil_colors=[[1, 2, 3]],
        )
    flat = TerrainSurface.flat((-1.0, 5.0), (-2.0, 2.0), z=0.1, soil="asphalt")
    assert flat.heights.shape == (2, 2) and flat.soil_names == ("asphalt",)
