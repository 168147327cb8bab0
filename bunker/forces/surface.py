"""Terrain elevation and soil lookup for contact points (pure numba; project world frame, z up).

The terrain is passed to the kernels as two arrays built by :func:`terrain_arrays`:
``tf`` (floats: kind, area, step parameters) and ``soils`` (2 x 9: soil inside and outside the area,
columns in :data:`bunker.spec.SOIL_KEYS` order). :func:`query` is the one place the contact laws ask
for the ground, so richer terrains (grids) extend it without touching the laws.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

KIND_FLAT = 0.0
KIND_STEP = 1.0
TF_KIND, TF_XMIN, TF_XMAX, TF_YMIN, TF_YMAX, TF_STEP_H, TF_STEP_X, TF_STEP_S = range(8)
N_TF = 8


def terrain_arrays(terrain) -> tuple[np.ndarray, np.ndarray]:
    """(tf, soils) arrays of a :class:`bunker.spec.TerrainSpec`."""
    tf = np.zeros(N_TF)
    tf[TF_KIND] = {"flat": KIND_FLAT, "step": KIND_STEP}[terrain.kind]
    tf[TF_XMIN], tf[TF_XMAX], tf[TF_YMIN], tf[TF_YMAX] = terrain.area
    tf[TF_STEP_H] = terrain.step_height
    tf[TF_STEP_X] = terrain.step_x
    tf[TF_STEP_S] = terrain.step_sharpness
    soils = np.stack([terrain.soil_inside.vector(), terrain.soil_outside.vector()])
    return tf, soils


@njit(cache=True)
def in_area(x, y, tf):
    """True if (x, y) lies in the soil area (half-open box as in the authors' Surface_base) [m]."""
    return tf[TF_XMIN] < x <= tf[TF_XMAX] and tf[TF_YMIN] <= y < tf[TF_YMAX]


@njit(cache=True)
def query(x, y, tf, soils):
    """Elevation [m] at (x, y) and the index of the soil row (0 inside the area, 1 outside)."""
    inside = in_area(x, y, tf)
    z = 0.0
    if inside and tf[TF_KIND] == KIND_STEP:
        z = tf[TF_STEP_H] * 0.5 * (math.tanh(tf[TF_STEP_S] * (x - tf[TF_STEP_X])) + 1.0)
    return z, (0 if inside else 1)


def elevation(terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Vectorised elevation of a TerrainSpec at points (x, y) [m] (for tests and visualisation)."""
    tf, soils = terrain_arrays(terrain)
    xs, ys = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    out = np.empty(xs.shape)
    for i, (a, b) in enumerate(zip(xs.ravel(), ys.ravel(), strict=True)):
        out.ravel()[i] = query(a, b, tf, soils)[0]
    return out
