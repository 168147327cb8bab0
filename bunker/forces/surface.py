"""Terrain elevation, normal and soil lookup (pure numba; project world frame W, z up; SI units).

The terrain (a :class:`bunker.spec.TerrainSpec`) reaches the kernels as two arrays built once by
:func:`terrain_arrays`:

``tf`` (float64, 1-D): a header of :data:`N_HEADER` floats, then the grid data.

====================  =====================================================================
index                 content
====================  =====================================================================
``H_KIND``            surface kind code: 0 flat, 1 step, 2 plane, 3 sinusoid, 4 grid
``H_XMIN..H_YMAX``    the area (x_min, x_max, y_min, y_max) [m]
``H_NU, H_NV``        vertices along x and y (>= 2); faces (nu - 1) x (nv - 1)
``H_DX, H_DY``        face size (x_max - x_min)/(nu - 1), (y_max - y_min)/(nv - 1) [m]
``H_GLOBAL``          1: the analytic function also applies outside the area; 0: z = 0 outside
``H_OFF_GRID``        offset of the vertex data (grid kind; 3 blocks of nu*nv floats: heights z [m],
                      slopes dz/dx [-], slopes dz/dy [-], each row-major (j, i) -> j*nu + i)
``H_OFF_FACE``        offset of the face soil rows ((nv-1)*(nu-1) floats, row-major (j, i) -> j*(nu-1) + i)
``H_P0..H_P0+7``      analytic function parameters (see :data:`FUNCTION_PARAMS`)
====================  =====================================================================

``soils`` (float64, (n_rows, 9)): one row per distinct face soil (first appearance, faces row-major),
then the soil outside the area as the **last** row (always its own row; ``n_rows >= 2``), columns in
:data:`bunker.spec.SOIL_KEYS` order. For the single-soil terrains row 0 is the area's soil and row 1
the outside soil, as before. :func:`query` is the one place the contact laws ask for the ground.

Faces and local coordinates (docs/model.md §9.1). Vertex (i, j) is at x_i = x_min + i dx, y_j = y_min + j dy
(i = 0..nu-1, j = 0..nv-1; heights arrays are (nv, nu), row j = one line of constant y, row 0 at
y_min). The area is the half-open box x_min < x <= x_max, y_min <= y < y_max, and face (i, j) is
x_i < x <= x_{i+1}, y_j <= y < y_{j+1} with local coordinates u = (x - x_i)/dx in (0, 1],
v = (y - y_j)/dy in [0, 1). This is the authors' rule i_a = ceil((x - OffsetX)/dx),
k_a = ceil((z - OffsetZ)/dz) (half-open (Offset, Offset + Length] in x and z) seen through the project
mapping y = -z: the authors' z-faces k_a = 1..nv-1 are project faces j = nv - 1 - k_a, vertex
k_a (1-based) is vertex j = nv - k_a, and the authors' dy/dz slope is -dz/dy here. One deviation: the
authors compute u = ((x - L - Off) mod dx)/dx, which is 0 instead of 1 exactly on a face's right edge;
here u = 1 there (the same point of the same face, so the patch stays continuous).

Elevation inside a grid face: the bicubic Hermite patch with zero twist (docs/model.md §9.1)
z = h(u)^T G h(v), h(t) = (2t^3 - 3t^2 + 1, -2t^3 + 3t^2, t^3 - 2t^2 + t, t^3 - t^2),
G = [[z00, z01, dy zy00, dy zy01], [z10, z11, dy zy10, dy zy11], [dx zx00, dx zx01, 0, 0],
[dx zx10, dx zx11, 0, 0]] with z_ab the height at vertex (i + a, j + b) and zx, zy its slopes. Patches
share the edge cubics and cross slopes, so the surface is C1 across faces. It reproduces
z = f(x) + g(y) with f, g cubic exactly (zero twist everywhere); a field with a twist (e.g. x y) is not.
Outside the area z = 0 (grid, flat, and analytic functions with ``H_GLOBAL = 0``); the soil there is
the last row.

Analytic kinds (parameters ``tf[H_P0 + k]``):

* step (Fig 21): z = h (tanh(s (x - x0)) + 1)/2; (h [m], x0 [m], s [1/m]).
* plane: z = h + gx (x - x0) + gy (y - y0); (h [m], x0 [m], y0 [m], gx [-], gy [-]).
* sinusoid: z = c + ax sin(2 pi x/lx + px) + ay sin(2 pi y/ly + py);
  (c [m], ax [m], lx [m], px [rad], ay [m], ly [m], py [rad]).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

KIND_FLAT, KIND_STEP, KIND_PLANE, KIND_SINUSOID, KIND_GRID = 0.0, 1.0, 2.0, 3.0, 4.0
KIND_CODES = {
    "flat": KIND_FLAT,
    "step": KIND_STEP,
    "plane": KIND_PLANE,
    "sinusoid": KIND_SINUSOID,
    "grid": KIND_GRID,
}
"""Surface kind name -> code in ``tf[H_KIND]``."""

FUNCTION_PARAMS = {
    "step": ("height_m", "x_m", "sharpness_1_m"),
    "plane": ("height_m", "x_m", "y_m", "slope_x", "slope_y"),
    "sinusoid": (
        "offset_m",
        "amplitude_x_m",
        "wavelength_x_m",
        "phase_x_rad",
        "amplitude_y_m",
        "wavelength_y_m",
        "phase_y_rad",
    ),
}
"""Parameter names (YAML keys, in ``tf[H_P0:]`` order) of each analytic surface kind."""

(H_KIND, H_XMIN, H_XMAX, H_YMIN, H_YMAX, H_NU, H_NV, H_DX, H_DY, H_GLOBAL, H_OFF_GRID, H_OFF_FACE, H_P0) = (
    range(13)
)
N_PARAMS = 8
N_HEADER = H_P0 + N_PARAMS


def pack(
    kind: str,
    area: tuple[float, float, float, float],
    nu: int,
    nv: int,
    face_rows: np.ndarray,
    params: tuple[float, ...] = (),
    global_function: bool = False,
    heights: np.ndarray | None = None,
    slopes_x: np.ndarray | None = None,
    slopes_y: np.ndarray | None = None,
) -> np.ndarray:
    """The ``tf`` array (layout in the module docstring).

    Args:
        kind: one of :data:`KIND_CODES`.
        area: (x_min, x_max, y_min, y_max) [m].
        nu, nv: vertices along x and y.
        face_rows: (nv - 1, nu - 1) soil row of each face.
        params: analytic function parameters (:data:`FUNCTION_PARAMS` order).
        global_function: apply the analytic function outside the area too.
        heights, slopes_x, slopes_y: (nv, nu) vertex heights [m] and slopes dz/dx, dz/dy [-] (grid kind).
    """
    grid = kind == "grid"
    ngrid = 3 * nu * nv if grid else 0
    nface = (nu - 1) * (nv - 1)
    tf = np.zeros(N_HEADER + ngrid + nface)
    tf[H_KIND] = KIND_CODES[kind]
    tf[H_XMIN], tf[H_XMAX], tf[H_YMIN], tf[H_YMAX] = area
    tf[H_NU], tf[H_NV] = nu, nv
    tf[H_DX] = (area[1] - area[0]) / (nu - 1)
    tf[H_DY] = (area[3] - area[2]) / (nv - 1)
    tf[H_GLOBAL] = 1.0 if global_function else 0.0
    tf[H_OFF_GRID] = N_HEADER
    tf[H_OFF_FACE] = N_HEADER + ngrid
    if len(params) > N_PARAMS:
        raise ValueError(f"at most {N_PARAMS} function parameters, got {len(params)}")
    tf[H_P0 : H_P0 + len(params)] = params
    if grid:
        n = nu * nv
        for b, arr in enumerate((heights, slopes_x, slopes_y)):
            a = np.asarray(arr, dtype=float)
            if a.shape != (nv, nu):
                raise ValueError(f"grid arrays must have shape (nv, nu) = {(nv, nu)}, got {a.shape}")
            tf[N_HEADER + b * n : N_HEADER + (b + 1) * n] = a.ravel()
    rows = np.asarray(face_rows)
    if rows.shape != (nv - 1, nu - 1):
        raise ValueError(f"face_rows must have shape (nv - 1, nu - 1) = {(nv - 1, nu - 1)}, got {rows.shape}")
    tf[N_HEADER + ngrid :] = rows.ravel()
    return tf


def terrain_arrays(terrain) -> tuple[np.ndarray, np.ndarray]:
    """(tf, soils) arrays of a :class:`bunker.spec.TerrainSpec` (layout in the module docstring)."""
    tf = pack(
        terrain.kind,
        terrain.area,
        terrain.nu,
        terrain.nv,
        terrain.face_soil,
        terrain.params,
        terrain.extent == "global",
        terrain.heights,
        terrain.slopes_x,
        terrain.slopes_y,
    )
    soils = np.stack([s.vector() for s in terrain.soils])
    return tf, soils


@njit(cache=True)
def in_area(x, y, tf):
    """True if (x, y) [m] lies in the area: x_min < x <= x_max and y_min <= y < y_max."""
    return tf[H_XMIN] < x <= tf[H_XMAX] and tf[H_YMIN] <= y < tf[H_YMAX]


@njit(cache=True)
def _analytic(kind, p, o, x, y, grad):
    """Analytic elevation [m] and slopes dz/dx, dz/dy [-] (slopes only if grad); parameters p[o:]."""
    z = 0.0
    zx = 0.0
    zy = 0.0
    if kind == KIND_STEP:
        th = math.tanh(p[o + 2] * (x - p[o + 1]))
        z = p[o] * 0.5 * (th + 1.0)
        if grad:
            zx = p[o] * 0.5 * p[o + 2] * (1.0 - th * th)
    elif kind == KIND_PLANE:
        z = p[o] + p[o + 3] * (x - p[o + 1]) + p[o + 4] * (y - p[o + 2])
        zx = p[o + 3]
        zy = p[o + 4]
    elif kind == KIND_SINUSOID:
        kx = 2.0 * math.pi / p[o + 2]
        ky = 2.0 * math.pi / p[o + 5]
        z = p[o] + p[o + 1] * math.sin(kx * x + p[o + 3]) + p[o + 4] * math.sin(ky * y + p[o + 6])
        if grad:
            zx = p[o + 1] * kx * math.cos(kx * x + p[o + 3])
            zy = p[o + 4] * ky * math.cos(ky * y + p[o + 6])
    return z, zx, zy


@njit(cache=True)
def _hermite(t):
    """Cubic Hermite basis (value at 0, value at 1, slope at 0, slope at 1) at t in [0, 1]."""
    t2 = t * t
    t3 = t2 * t
    return 2.0 * t3 - 3.0 * t2 + 1.0, -2.0 * t3 + 3.0 * t2, t3 - 2.0 * t2 + t, t3 - t2


@njit(cache=True)
def _hermite_d(t):
    """Derivatives d/dt of :func:`_hermite`."""
    t2 = t * t
    return 6.0 * t2 - 6.0 * t, -6.0 * t2 + 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t


@njit(cache=True)
def _patch(tf, i, j, u, v, grad):
    """Zero-twist bicubic Hermite elevation [m] (and slopes [-] if grad) in face (i, j) at (u, v)."""
    nu = int(tf[H_NU])
    n = nu * int(tf[H_NV])
    o = int(tf[H_OFF_GRID])
    dx = tf[H_DX]
    dy = tf[H_DY]
    k00 = j * nu + i
    k10 = k00 + 1
    k01 = k00 + nu
    k11 = k01 + 1
    z00, z10, z01, z11 = tf[o + k00], tf[o + k10], tf[o + k01], tf[o + k11]
    ox = o + n
    x00, x10, x01, x11 = dx * tf[ox + k00], dx * tf[ox + k10], dx * tf[ox + k01], dx * tf[ox + k11]
    oy = o + 2 * n
    y00, y10, y01, y11 = dy * tf[oy + k00], dy * tf[oy + k10], dy * tf[oy + k01], dy * tf[oy + k11]
    a0, a1, a2, a3 = _hermite(u)
    b0, b1, b2, b3 = _hermite(v)
    # z = h(u)^T G h(v); G rows (value at u=0, value at u=1, x-slope at u=0, x-slope at u=1)
    r0 = z00 * b0 + z01 * b1 + y00 * b2 + y01 * b3
    r1 = z10 * b0 + z11 * b1 + y10 * b2 + y11 * b3
    r2 = x00 * b0 + x01 * b1
    r3 = x10 * b0 + x11 * b1
    z = a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3
    zx = 0.0
    zy = 0.0
    if grad:
        da0, da1, da2, da3 = _hermite_d(u)
        db0, db1, db2, db3 = _hermite_d(v)
        zx = (da0 * r0 + da1 * r1 + da2 * r2 + da3 * r3) / dx
        s0 = z00 * db0 + z01 * db1 + y00 * db2 + y01 * db3
        s1 = z10 * db0 + z11 * db1 + y10 * db2 + y11 * db3
        s2 = x00 * db0 + x01 * db1
        s3 = x10 * db0 + x11 * db1
        zy = (a0 * s0 + a1 * s1 + a2 * s2 + a3 * s3) / dy
    return z, zx, zy


@njit(cache=True)
def _eval(x, y, tf, n_rows, grad):
    """Elevation [m], slopes dz/dx, dz/dy [-] (if grad) and soil row at (x, y) [m]."""
    kind = tf[H_KIND]
    z = 0.0
    zx = 0.0
    zy = 0.0
    row = n_rows - 1
    if in_area(x, y, tf):
        nfx = int(tf[H_NU]) - 1
        nfy = int(tf[H_NV]) - 1
        if nfx == 1 and nfy == 1 and kind != KIND_GRID:  # one face, analytic: only its soil row
            row = int(tf[int(tf[H_OFF_FACE])])
        else:
            s = (x - tf[H_XMIN]) / tf[H_DX]
            i = min(max(int(math.ceil(s)) - 1, 0), nfx - 1)
            t = (y - tf[H_YMIN]) / tf[H_DY]
            j = min(max(int(math.floor(t)), 0), nfy - 1)
            row = int(tf[int(tf[H_OFF_FACE]) + j * nfx + i])
            if kind == KIND_GRID:
                u = min(max(s - i, 0.0), 1.0)
                v = min(max(t - j, 0.0), 1.0)
                z, zx, zy = _patch(tf, i, j, u, v, grad)
        if kind != KIND_GRID and kind != KIND_FLAT:
            z, zx, zy = _analytic(kind, tf, H_P0, x, y, grad)
    elif tf[H_GLOBAL] > 0.5 and kind != KIND_GRID and kind != KIND_FLAT:
        z, zx, zy = _analytic(kind, tf, H_P0, x, y, grad)
    return z, zx, zy, row


@njit(cache=True)
def query(x, y, tf, soils):
    """Elevation [m] at the world point (x, y) [m] and the row of its soil in ``soils``.

    The hot-path lookup of the contact kernel; the soil outside the area is the last row.
    """
    z, _, _, row = _eval(x, y, tf, soils.shape[0], False)
    return z, row


@njit(cache=True)
def query_normal(x, y, tf, soils):
    """Elevation [m], unit upward normal and soil row at each point of the 1-D arrays x, y [m].

    Returns:
        z (n,) [m], normal (n, 3) (world frame, n_z > 0), row (n,) int64.
    """
    n = x.shape[0]
    z = np.empty(n)
    nrm = np.empty((n, 3))
    row = np.empty(n, dtype=np.int64)
    for k in range(n):
        zk, zx, zy, r = _eval(x[k], y[k], tf, soils.shape[0], True)
        inv = 1.0 / math.sqrt(1.0 + zx * zx + zy * zy)
        z[k] = zk
        nrm[k, 0] = 0.0 - zx * inv
        nrm[k, 1] = 0.0 - zy * inv
        nrm[k, 2] = inv
        row[k] = r
    return z, nrm, row


def _points(x, y) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return np.ascontiguousarray(xs.ravel()), np.ascontiguousarray(ys.ravel()), xs.shape


def _query(terrain, x, y):
    tf, soils = terrain_arrays(terrain)
    xs, ys, shape = _points(x, y)
    z, nrm, row = query_normal(xs, ys, tf, soils)
    return z.reshape(shape), nrm.reshape((*shape, 3)), row.reshape(shape)


def elevation(terrain, x, y) -> np.ndarray:
    """Elevation z [m] of a TerrainSpec at the world points (x, y) [m] (broadcast; that shape)."""
    return _query(terrain, x, y)[0]


def normal(terrain, x, y) -> np.ndarray:
    """Unit upward surface normal (world frame) at the points (x, y) [m]; shape (..., 3)."""
    return _query(terrain, x, y)[1]


def soil_rows(terrain, x, y) -> np.ndarray:
    """Row of ``terrain.soils`` at the points (x, y) [m] (int64, broadcast shape)."""
    return _query(terrain, x, y)[2]


def soil_at(terrain, x, y) -> np.ndarray:
    """Soil name at the points (x, y) [m] (str array, broadcast shape)."""
    names = np.array([s.name for s in terrain.soils])
    return names[soil_rows(terrain, x, y)]


def sample_function(kind: str, params: tuple[float, ...], x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An analytic surface (no area restriction) and its slopes at the points (x, y) [m].

    Used to sample a function on a grid's vertices (exact slopes).

    Returns:
        z [m], dz/dx [-], dz/dy [-], each of the broadcast shape.
    """
    p = np.zeros(N_PARAMS)
    p[: len(params)] = params
    xs, ys, shape = _points(x, y)
    code = KIND_CODES[kind]
    out = np.array([_analytic(code, p, 0, a, b, True) for a, b in zip(xs, ys, strict=True)])
    out = out.reshape((*shape, 3)) if out.size else np.zeros((*shape, 3))
    return out[..., 0], out[..., 1], out[..., 2]
