"""What the 3-D view shows: a validated, frozen record of a run's geometry over time.

The simulator fills a :class:`SceneTrajectory` (it never imports :mod:`bunker.viz.rerun_log`); the
visualisation layer reads it. All positions are in the project world frame W (right-handed, **z up**,
metres) and all orientations are unit quaternions in **(x, y, z, w)** order that rotate body-frame
components into world components (``v_W = R(q) v_body``). See :mod:`bunker.conventions`.

Frames of the bodies:

* chassis frame C: x forward, y left, z up; origin at the attachment point of the **left** track
  suspension (the authors' chassis ``frame_a``);
* track element frame E: x along the track (direction of increasing element index), y lateral (= C's
  y), z the inner normal (towards the rollers); origin at the element's x = 0 end, on the mid-thickness
  line, laterally centred; the element's box of size ``element_size`` is centred at
  ``(l/2, 0, 0)`` in E;
* roller frame R: origin at the roller centre (on the rotation axis, at the middle of its width),
  y = rotation axis (parallel to C's y), x and z spin with the roller.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SIDES: tuple[str, str] = ("left", "right")
"""Track sides, in the order they are drawn."""

_QUAT_NORM_TOL = 1e-2
"""Allowed deviation of a quaternion's norm from 1 (catches (w, x, y, z) mix-ups only partly)."""


def _array(name: str, value: object, shape: tuple[int | None, ...], *, dtype: type = float) -> np.ndarray:
    """Convert to a read-only array of the given shape (``None`` = any length) or raise ValueError."""
    try:
        arr = np.array(value, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot convert to a {dtype.__name__} array ({exc})") from None
    want = (
        "(" + ", ".join("*" if n is None else str(n) for n in shape) + ("," if len(shape) == 1 else "") + ")"
    )
    if arr.ndim != len(shape) or any(n is not None and n != s for n, s in zip(shape, arr.shape, strict=True)):
        raise ValueError(f"{name}: expected shape {want}, got {arr.shape}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    arr.setflags(write=False)
    return arr


def _unit_quats(name: str, q: np.ndarray) -> None:
    norms = np.linalg.norm(q, axis=-1)
    bad = np.abs(norms - 1.0) > _QUAT_NORM_TOL
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"{name}: quaternions must be unit (x, y, z, w); norm {norms[idx]:.4g} at index {idx}"
        )


def _positive(name: str, a: np.ndarray) -> None:
    if np.any(a <= 0.0):
        raise ValueError(f"{name}: all values must be > 0, got {a.tolist()}")


def _sided(name: str, value: object) -> dict[str, object]:
    if not isinstance(value, Mapping):
        raise ValueError(f"{name}: expected a dict with keys {list(SIDES)}, got {type(value).__name__}")
    if set(value) != set(SIDES):
        raise ValueError(f"{name}: expected keys {list(SIDES)}, got {sorted(map(str, value))}")
    return dict(value)


@dataclass(frozen=True)
class TerrainSurface:
    """A terrain height field z = h(x, y), drawn as a static triangle mesh.

    Attributes:
        xs: grid x coordinates, world frame W [m], shape (nx,), strictly increasing, nx >= 2.
        ys: grid y coordinates, world frame W [m], shape (ny,), strictly increasing, ny >= 2.
        heights: surface height z (up) at ``(xs[j], ys[i])`` = ``heights[i, j]`` [m], shape (ny, nx).
        face_soil: optional soil index of each grid cell ``[i, j]`` (between ys[i..i+1], xs[j..j+1]),
            shape (ny-1, nx-1), integers in ``[0, len(soil_names))``; ``None`` = a single soil.
        soil_names: names of the soils indexed by ``face_soil`` (e.g. ``("asphalt", "clay")``).
        soil_colors: RGB colour of each soil, shape (len(soil_names), 3), integers 0..255.
    """

    xs: np.ndarray
    ys: np.ndarray
    heights: np.ndarray
    face_soil: np.ndarray | None = None
    soil_names: tuple[str, ...] = ()
    soil_colors: np.ndarray | None = None

    def __post_init__(self) -> None:
        xs = _array("TerrainSurface.xs", self.xs, (None,))
        ys = _array("TerrainSurface.ys", self.ys, (None,))
        for name, g in (("xs", xs), ("ys", ys)):
            if g.size < 2 or np.any(np.diff(g) <= 0.0):
                raise ValueError(f"TerrainSurface.{name}: need >= 2 strictly increasing values, got {g.size}")
        heights = _array("TerrainSurface.heights", self.heights, (ys.size, xs.size))
        object.__setattr__(self, "xs", xs)
        object.__setattr__(self, "ys", ys)
        object.__setattr__(self, "heights", heights)
        names = tuple(str(n) for n in self.soil_names)
        object.__setattr__(self, "soil_names", names)
        if self.face_soil is None:
            if self.soil_colors is not None and len(names) > 1:
                raise ValueError("TerrainSurface: several soils need face_soil to say where each one is")
        else:
            if not names:
                raise ValueError("TerrainSurface.face_soil: given without soil_names")
            fs = np.asarray(self.face_soil)
            if fs.dtype.kind not in "iu":
                raise ValueError(f"TerrainSurface.face_soil: expected integers, got dtype {fs.dtype}")
            fs = _array("TerrainSurface.face_soil", fs, (ys.size - 1, xs.size - 1), dtype=np.int64)
            if fs.min() < 0 or fs.max() >= len(names):
                raise ValueError(
                    f"TerrainSurface.face_soil: indices must be in [0, {len(names)}), "
                    f"got [{fs.min()}, {fs.max()}]"
                )
            object.__setattr__(self, "face_soil", fs)
        if self.soil_colors is not None:
            cols = _array("TerrainSurface.soil_colors", self.soil_colors, (len(names), 3))
            if np.any(cols < 0) or np.any(cols > 255):
                raise ValueError("TerrainSurface.soil_colors: RGB values must be in 0..255")
            cols = cols.astype(np.uint8)
            cols.setflags(write=False)
            object.__setattr__(self, "soil_colors", cols)

    @classmethod
    def flat(
        cls, x_range: tuple[float, float], y_range: tuple[float, float], z: float = 0.0, soil: str = ""
    ) -> TerrainSurface:
        """A flat rectangle ``x_range`` x ``y_range`` [m] at height ``z`` [m] (world frame)."""
        return cls(
            xs=np.array(x_range, dtype=float),
            ys=np.array(y_range, dtype=float),
            heights=np.full((2, 2), float(z)),
            soil_names=(soil,) if soil else (),
        )


@dataclass(frozen=True)
class SceneTrajectory:
    """Poses of every drawn body over time, in the world frame W (z up), filled by the simulator.

    T samples; N elements per track; R rollers per side (R = 8 for the Bunker Pro). Quaternions are
    (x, y, z, w), unit, body -> world. Array fields are copied and made read-only.

    Attributes:
        t: sample times [s], shape (T,), strictly increasing.
        chassis_pos: position of the chassis frame origin C (left-track attachment point) in W [m],
            shape (T, 3).
        chassis_quat_xyzw: orientation of the chassis frame C in W, shape (T, 4).
        elements_pos: per side (``"left"``, ``"right"``), origins of the track element frames E in W [m],
            shape (T, N, 3); element k is the k-th element of the track.
        elements_quat_xyzw: per side, orientations of the element frames E in W, shape (T, N, 4).
        rollers_pos: per side, roller centres (frame R origins) in W [m], shape (T, R, 3).
        rollers_quat_xyzw: per side, orientations of the roller frames R in W, shape (T, R, 4).
        roller_radii: roller radii [m], shape (R,), the same on both sides.
        roller_widths: roller widths along their axis (R's y) [m], shape (R,).
        element_size: element box (length along E x, width along E y, thickness along E z) [m],
            shape (3,); the Bunker Pro's is (0.027835, 0.15, 0.012).
        terrain: the ground surface.
        chassis_mesh_path: optional path of the authors' ``chassis.stl`` (binary or ASCII STL, mm,
            authors' chassis frame, y up); converted to metres and frame C when loaded
            (:func:`bunker.viz.rerun_log.load_chassis_mesh`). ``None`` draws a box instead.
    """

    t: np.ndarray
    chassis_pos: np.ndarray
    chassis_quat_xyzw: np.ndarray
    elements_pos: dict[str, np.ndarray]
    elements_quat_xyzw: dict[str, np.ndarray]
    rollers_pos: dict[str, np.ndarray]
    rollers_quat_xyzw: dict[str, np.ndarray]
    roller_radii: np.ndarray
    roller_widths: np.ndarray
    element_size: np.ndarray
    terrain: TerrainSurface
    chassis_mesh_path: Path | None = field(default=None)

    def __post_init__(self) -> None:
        t = _array("SceneTrajectory.t", self.t, (None,))
        if t.size < 1 or np.any(np.diff(t) <= 0.0):
            raise ValueError(f"SceneTrajectory.t: need >= 1 strictly increasing times, got shape {t.shape}")
        n_t = t.size
        object.__setattr__(self, "t", t)
        cp = _array("SceneTrajectory.chassis_pos", self.chassis_pos, (n_t, 3))
        cq = _array("SceneTrajectory.chassis_quat_xyzw", self.chassis_quat_xyzw, (n_t, 4))
        _unit_quats("SceneTrajectory.chassis_quat_xyzw", cq)
        object.__setattr__(self, "chassis_pos", cp)
        object.__setattr__(self, "chassis_quat_xyzw", cq)

        radii = _array("SceneTrajectory.roller_radii", self.roller_radii, (None,))
        n_r = radii.size
        widths = _array("SceneTrajectory.roller_widths", self.roller_widths, (n_r,))
        size = _array("SceneTrajectory.element_size", self.element_size, (3,))
        for name, a in (("roller_radii", radii), ("roller_widths", widths), ("element_size", size)):
            _positive(f"SceneTrajectory.{name}", a)
        object.__setattr__(self, "roller_radii", radii)
        object.__setattr__(self, "roller_widths", widths)
        object.__setattr__(self, "element_size", size)

        ep = _sided("SceneTrajectory.elements_pos", self.elements_pos)
        eq = _sided("SceneTrajectory.elements_quat_xyzw", self.elements_quat_xyzw)
        rp = _sided("SceneTrajectory.rollers_pos", self.rollers_pos)
        rq = _sided("SceneTrajectory.rollers_quat_xyzw", self.rollers_quat_xyzw)
        for side in SIDES:
            pos = _array(f"SceneTrajectory.elements_pos[{side!r}]", ep[side], (n_t, None, 3))
            n_e = pos.shape[1]
            if n_e < 1:
                raise ValueError(f"SceneTrajectory.elements_pos[{side!r}]: no elements (shape {pos.shape})")
            quat = _array(f"SceneTrajectory.elements_quat_xyzw[{side!r}]", eq[side], (n_t, n_e, 4))
            _unit_quats(f"SceneTrajectory.elements_quat_xyzw[{side!r}]", quat)
            ep[side], eq[side] = pos, quat
            pos = _array(f"SceneTrajectory.rollers_pos[{side!r}]", rp[side], (n_t, n_r, 3))
            quat = _array(f"SceneTrajectory.rollers_quat_xyzw[{side!r}]", rq[side], (n_t, n_r, 4))
            _unit_quats(f"SceneTrajectory.rollers_quat_xyzw[{side!r}]", quat)
            rp[side], rq[side] = pos, quat
        object.__setattr__(self, "elements_pos", ep)
        object.__setattr__(self, "elements_quat_xyzw", eq)
        object.__setattr__(self, "rollers_pos", rp)
        object.__setattr__(self, "rollers_quat_xyzw", rq)

        if not isinstance(self.terrain, TerrainSurface):
            raise ValueError(
                f"SceneTrajectory.terrain: expected a TerrainSurface, got {type(self.terrain).__name__}"
            )
        if self.chassis_mesh_path is not None:
            path = Path(self.chassis_mesh_path)
            if not path.is_file():
                raise FileNotFoundError(f"SceneTrajectory.chassis_mesh_path: no such file: {path}")
            object.__setattr__(self, "chassis_mesh_path", path)

    @property
    def n_samples(self) -> int:
        """Number of samples T."""
        return int(self.t.size)

    def n_elements(self, side: str) -> int:
        """Number of track elements N on ``side`` (``"left"`` or ``"right"``)."""
        if side not in SIDES:
            raise KeyError(f"unknown side {side!r}; valid sides: {', '.join(SIDES)}")
        return int(self.elements_pos[side].shape[1])
