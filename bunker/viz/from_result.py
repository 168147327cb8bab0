"""The simulator's scene arrays -> :class:`~bunker.viz.scene.SceneTrajectory` (and the terrain surface).

:func:`bunker.sim.run.run` returns, with ``record_scene=True``, a dict of poses (and
:func:`bunker.sim.output.write_result` stores it flattened as ``scene.npz``): ``t`` [s], ``chassis_pos``
(T, 3) [m] and ``chassis_quat_xyzw`` (T, 4) of the chassis frame C, and per side (``"left"``,
``"right"``) ``elements_pos`` (T, N, 3) / ``elements_quat_xyzw`` (T, N, 4) of the element frames E
(origin at the element's x = 0 end) and ``rollers_pos`` (T, R, 3) / ``rollers_quat_xyzw`` (T, R, 4) of
the roller centres, all in the world frame W (z up). These are exactly the frames of
:class:`~bunker.viz.scene.SceneTrajectory`; the sizes of the drawn bodies come from the vehicle spec and
the ground from the terrain spec.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from bunker.spec import TerrainSpec, VehicleSpec
from bunker.viz.scene import SIDES, SceneTrajectory, TerrainSurface

__all__ = ["load_scene_npz", "scene_trajectory", "terrain_surface"]

_PER_SIDE = ("elements_pos", "elements_quat_xyzw", "rollers_pos", "rollers_quat_xyzw")
_STEP_HALF_WIDTH = 2e-3
"""Half width [m] of the band sampled densely around a terrain step edge."""


def load_scene_npz(path: str | Path) -> dict:
    """Read a ``scene.npz`` written by :func:`bunker.sim.output.write_result` back into the scene dict.

    Returns:
        ``{"t", "chassis_pos", "chassis_quat_xyzw", "elements_pos": {side: ...}, ...}`` as returned by
        :func:`bunker.sim.run.run`.

    Raises:
        FileNotFoundError: no such file.
        ValueError: an array is missing (the message names the file and the key).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"scene file not found: {path}")
    with np.load(path) as data:
        flat = {k: np.asarray(data[k]) for k in data.files}
    out: dict = {}
    for key in ("t", "chassis_pos", "chassis_quat_xyzw"):
        if key not in flat:
            raise ValueError(f"{path}: array {key!r} missing; arrays present: {sorted(flat)}")
        out[key] = flat[key]
    for key in _PER_SIDE:
        out[key] = {}
        for side in SIDES:
            name = f"{key}__{side}"
            if name not in flat:
                raise ValueError(f"{path}: array {name!r} missing; arrays present: {sorted(flat)}")
            out[key][side] = flat[name]
    return out


def _soil_grid(xs: np.ndarray, ys: np.ndarray, area: tuple[float, float, float, float]) -> np.ndarray:
    """0 for cells inside the soil area, 1 outside; shape (ny - 1, nx - 1)."""
    cx = 0.5 * (xs[1:] + xs[:-1])
    cy = 0.5 * (ys[1:] + ys[:-1])
    inside_x = (cx > area[0]) & (cx <= area[1])
    inside_y = (cy >= area[2]) & (cy < area[3])
    return np.where(inside_y[:, None] & inside_x[None, :], 0, 1).astype(np.int64)


def terrain_surface(terrain: TerrainSpec, margin: float = 1.0) -> TerrainSurface:
    """The terrain's height field over its soil area plus ``margin`` [m] on every side (world frame).

    Flat terrains are a few rectangles; a step terrain (``kind == "step"``) is sampled densely across
    the edge at ``step_x`` so that the tanh step stays sharp. Cells inside the area carry the inside
    soil, the margin the outside soil (one soil when both are the same).

    Args:
        terrain: the terrain spec (:func:`bunker.spec.load_terrain`).
        margin: width of the border drawn around the area [m], >= 0.
    """
    from bunker.forces.surface import elevation

    if not margin >= 0:
        raise ValueError(f"margin must be >= 0 m, got {margin}")
    x0, x1, y0, y1 = terrain.area
    xs = [x0 - margin, x0, x1, x1 + margin]
    ys = [y0 - margin, y0, y1, y1 + margin]
    if terrain.kind == "step" and x0 < terrain.step_x < x1:
        xs += list(terrain.step_x + np.linspace(-_STEP_HALF_WIDTH, _STEP_HALF_WIDTH, 9))
    per_face = getattr(terrain, "face_soil", None)
    if terrain.kind not in ("flat", "step") or (per_face is not None and np.unique(per_face).size > 1):
        # grids, analytic surfaces and per-face soils: sample every ~5 cm (at most 160 per axis)
        xs += list(np.linspace(x0, x1, int(min(160, max(2, (x1 - x0) / 0.05)))))
        ys += list(np.linspace(y0, y1, int(min(160, max(2, (y1 - y0) / 0.05)))))
        return _sampled_surface(terrain, np.unique(np.asarray(xs, float)), np.unique(np.asarray(ys, float)))
    xs_a = np.unique(np.asarray(xs, dtype=float))
    ys_a = np.unique(np.asarray(ys, dtype=float))
    gx, gy = np.meshgrid(xs_a, ys_a)
    heights = elevation(terrain, gx, gy)
    inside, outside = terrain.soil_inside.name, terrain.soil_outside.name
    if inside == outside:
        return TerrainSurface(xs=xs_a, ys=ys_a, heights=heights, soil_names=(inside,))
    return TerrainSurface(
        xs=xs_a,
        ys=ys_a,
        heights=heights,
        face_soil=_soil_grid(xs_a, ys_a, terrain.area),
        soil_names=(inside, outside),
    )


def _sampled_surface(terrain: TerrainSpec, xs: np.ndarray, ys: np.ndarray) -> TerrainSurface:
    """Height field and per-cell soil of any terrain sampled on the grid (xs, ys) [m]."""
    from bunker.forces.surface import elevation, soil_at

    gx, gy = np.meshgrid(xs, ys)
    heights = elevation(terrain, gx, gy)
    cx, cy = np.meshgrid(0.5 * (xs[1:] + xs[:-1]), 0.5 * (ys[1:] + ys[:-1]))
    names = np.asarray(soil_at(terrain, cx, cy))
    uniq = tuple(dict.fromkeys(names.ravel().tolist()))
    if len(uniq) == 1:
        return TerrainSurface(xs=xs, ys=ys, heights=heights, soil_names=uniq)
    index = {n: i for i, n in enumerate(uniq)}
    face = np.vectorize(index.__getitem__)(names).astype(int)
    return TerrainSurface(xs=xs, ys=ys, heights=heights, face_soil=face, soil_names=uniq)


def scene_trajectory(
    scene: Mapping,
    vehicle: VehicleSpec,
    terrain: TerrainSpec,
    chassis_mesh_path: str | Path | None = None,
) -> SceneTrajectory:
    """Build the :class:`SceneTrajectory` of a run from its scene arrays and specs.

    Args:
        scene: the scene dict of :class:`bunker.sim.run.Result` or :func:`load_scene_npz`.
        vehicle: the vehicle spec of the run (roller radii and widths, element size).
        terrain: the terrain spec of the run (drawn with :func:`terrain_surface`).
        chassis_mesh_path: the authors' ``chassis.stl`` (mm, authors' frame), or None for a box.

    Samples with a non-increasing time (none are expected) are dropped so that ``t`` is strictly
    increasing. Raises ValueError (from :class:`SceneTrajectory`) on inconsistent shapes.
    """
    missing = [k for k in ("t", "chassis_pos", "chassis_quat_xyzw", *_PER_SIDE) if k not in scene]
    if missing:
        raise ValueError(f"scene: missing key(s) {missing}; keys present: {sorted(scene)}")
    t = np.asarray(scene["t"], dtype=float)
    keep = np.concatenate([[True], t[1:] > np.maximum.accumulate(t)[:-1]]) if t.size else np.zeros(0, bool)

    def sided(key: str) -> dict[str, np.ndarray]:
        return {s: np.asarray(scene[key][s])[keep] for s in SIDES}

    rollers = vehicle.rollers
    tr = vehicle.track
    return SceneTrajectory(
        t=t[keep],
        chassis_pos=np.asarray(scene["chassis_pos"])[keep],
        chassis_quat_xyzw=np.asarray(scene["chassis_quat_xyzw"])[keep],
        elements_pos=sided("elements_pos"),
        elements_quat_xyzw=sided("elements_quat_xyzw"),
        rollers_pos=sided("rollers_pos"),
        rollers_quat_xyzw=sided("rollers_quat_xyzw"),
        roller_radii=np.array([r.radius for r in rollers]),
        roller_widths=np.array([r.length for r in rollers]),
        element_size=np.array([tr.element_length, tr.width, tr.thickness]),
        terrain=terrain_surface(terrain),
        chassis_mesh_path=Path(chassis_mesh_path) if chassis_mesh_path is not None else None,
    )
