"""Triangle meshes for the 3-D view: the authors' chassis STL and simple primitives (numpy only).

Every function returns ``(vertices (V, 3) float64 [m], triangles (F, 3) int64)``, counter-clockwise
(outward) winding, in the frame stated in its docstring.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from bunker.conventions import from_authors

MM_TO_M = 1e-3
"""The authors' STL is in millimetres."""

_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])
_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_ASCII_VERTEX = re.compile(rb"vertex" + 3 * (rb"\s+(" + _FLOAT.encode() + rb")"))


def _read_stl_triangles(path: Path) -> np.ndarray:
    """Raw triangle corners (F, 3, 3) float64, in the file's units and frame."""
    if not path.is_file():
        raise FileNotFoundError(f"chassis mesh: no such file: {path}")
    data = path.read_bytes()
    if len(data) >= 84:
        n = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if len(data) == 84 + 50 * n:
            if n == 0:
                raise ValueError(f"chassis mesh {path}: binary STL with no triangles")
            rec = np.frombuffer(data, dtype=_STL_RECORD, count=n, offset=84)
            return rec["v"].astype(float)
    if data.lstrip()[:5].lower() == b"solid":
        corners = np.array(_ASCII_VERTEX.findall(data), dtype=float)
        n_facets = len(re.findall(rb"\bfacet\s+normal\b", data))
        if corners.size == 0 or corners.shape[0] != 3 * n_facets:
            raise ValueError(
                f"chassis mesh {path}: corrupt ASCII STL ({n_facets} facets but {corners.shape[0]} vertices)"
            )
        return corners.reshape(-1, 3, 3)
    expected = 84 + 50 * n if len(data) >= 84 else "at least 84"
    raise ValueError(
        f"chassis mesh {path}: not a valid STL file (binary STL needs {expected} bytes for its "
        f"triangle count, the file has {len(data)}; it does not start with 'solid' either)"
    )


def load_chassis_mesh(path: str | Path, *, deduplicate: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Read the authors' chassis STL (binary or ASCII) into the project chassis frame C, in metres.

    The file is in millimetres, in the authors' chassis frame (x forward, y up, z right, origin at the
    left-track attachment point); it is converted once here with ``(x, y, z)_C = (x_a, -z_a, y_a)``
    and mm -> m (:func:`bunker.conventions.from_authors`, a proper rotation, so windings are kept).

    Args:
        path: the STL file.
        deduplicate: merge bit-identical corners into shared vertices (STL stores 3 per triangle).

    Returns:
        vertices (V, 3) [m] in frame C, and triangles (F, 3) int64 indices into them.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is not a readable STL, has no triangles or non-finite coordinates.
    """
    path = Path(path)
    tri = _read_stl_triangles(path)
    if not np.all(np.isfinite(tri)):
        raise ValueError(f"chassis mesh {path}: corrupt STL (NaN or infinite vertex coordinates)")
    corners = tri.reshape(-1, 3)
    if deduplicate:
        corners, inverse = np.unique(corners, axis=0, return_inverse=True)
        triangles = inverse.reshape(-1, 3).astype(np.int64)
    else:
        triangles = np.arange(corners.shape[0], dtype=np.int64).reshape(-1, 3)
    return from_authors(corners * MM_TO_M), triangles


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3) of a triangle mesh (zero for unused vertices)."""
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(triangles, dtype=np.int64)
    face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, f[:, k], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0.0)


def box_mesh(size: np.ndarray, center: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An axis-aligned box of ``size`` (3,) [m] centred at ``center`` (3,) [m], flat-shaded.

    Returns vertices (24, 3), triangles (12, 3) and vertex normals (24, 3).
    """
    half = 0.5 * np.asarray(size, dtype=float)
    c = np.asarray(center, dtype=float)
    verts, normals, tris = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            w = np.cross(n, u)
            base = len(verts)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                verts.append(c + half * (n + a * u + b * w))
                normals.append(n)
            tris += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(verts), np.array(tris, dtype=np.int64), np.array(normals)


def cylinder_mesh(segments: int = 24) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A unit cylinder (radius 1, width 1) centred at the origin with its axis along y.

    Scale it by (r, w, r) per instance. Returns vertices, triangles, vertex normals and an int array
    ``stripe`` (V,) in {0, 1} alternating around the rim, so that a spinning roller is visible when
    the two stripe values get different colours.
    """
    ang = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.cos(ang), np.zeros(segments), np.sin(ang)], axis=1)
    verts, normals, tris, stripe = [], [], [], []
    # Side: each segment has its own 4 vertices so stripes stay sharp.
    for k in range(segments):
        k1 = (k + 1) % segments
        base = len(verts)
        for idx, y in ((k, -0.5), (k1, -0.5), (k1, 0.5), (k, 0.5)):
            verts.append(ring[idx] + np.array([0.0, y, 0.0]))
            normals.append(ring[idx])
            stripe.append(k % 2)
        # Outward winding: (k, -) -> (k, +) -> (k1, +) with the ring turning about -y.
        tris += [[base, base + 3, base + 2], [base, base + 2, base + 1]]
    # Caps.
    for y, n_y in ((-0.5, -1.0), (0.5, 1.0)):
        centre = len(verts)
        verts.append(np.array([0.0, y, 0.0]))
        normals.append(np.array([0.0, n_y, 0.0]))
        stripe.append(0)
        for k in range(segments):
            verts.append(ring[k] + np.array([0.0, y, 0.0]))
            normals.append(np.array([0.0, n_y, 0.0]))
            stripe.append(k % 2)
        for k in range(segments):
            a, b = centre + 1 + k, centre + 1 + (k + 1) % segments
            tris.append([centre, b, a] if n_y > 0 else [centre, a, b])
    return np.array(verts), np.array(tris, dtype=np.int64), np.array(normals), np.array(stripe)


def heightfield_mesh(
    xs: np.ndarray, ys: np.ndarray, heights: np.ndarray, *, split_faces: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles of a height grid ``heights[i, j] = z(xs[j], ys[i])`` (world frame), facing up.

    Returns vertices, triangles and ``cell`` (F,) = flat index ``i * (nx - 1) + j`` of each
    triangle's grid cell. With ``split_faces`` every cell gets its own 4 vertices (for per-cell
    colours); otherwise grid vertices are shared.
    """
    nx, ny = xs.size, ys.size
    gx, gy = np.meshgrid(xs, ys)
    grid = np.stack([gx, gy, heights], axis=-1)
    i, j = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    cell = i * (nx - 1) + j
    if split_faces:
        corners = np.stack([grid[i, j], grid[i, j + 1], grid[i + 1, j + 1], grid[i + 1, j]], axis=1)
        verts = corners.reshape(-1, 3)
        base = 4 * np.arange(cell.size)
        q = np.stack([base, base + 1, base + 2, base + 3], axis=1)
    else:
        verts = grid.reshape(-1, 3)
        q = np.stack([i * nx + j, i * nx + j + 1, (i + 1) * nx + j + 1, (i + 1) * nx + j], axis=1)
    tris = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=0).astype(np.int64)
    return verts, tris, np.concatenate([cell, cell])
