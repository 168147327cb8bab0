"""Log a run (3-D scene + compared signals) to an explicit Rerun ``RecordingStream``.

Entity layout (world frame z up, timeline ``time`` = duration since the start, s):

* ``world``: view coordinates (right-handed, z up);
* ``world/terrain``: static terrain mesh (soil names as class labels);
* ``world/chassis``: chassis frame C pose over time; ``world/chassis/mesh``: static chassis mesh;
* ``world/tracks/{left,right}/elements``: one static box mesh, instanced once per element per time;
* ``world/tracks/{left,right}/rollers``: one static unit-cylinder mesh, instanced per roller;
* ``world/trajectory/{sim,measured}``: static line strip of the reference point RP (``x, y, z``);
* ``signals/<name>/{sim,measured}``: scalar series, one per column, overlaid in the same plot; derived
  panels of the paper figures (``pitch_nose_up``, ``long_accel`` from ``imu_ax``) get their own name.

Everything time-varying is sent with ``send_columns``. Nothing here is called from ``bunker.sim`` or
``bunker.metrics``; the caller owns the stream (no global recording).
"""

from __future__ import annotations

import contextlib
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import rerun as rr
import rerun.blueprint as rrb

from bunker.atomic import atomic_path
from bunker.spec.world import ReportSpec
from bunker.viz.mesh import box_mesh, cylinder_mesh, heightfield_mesh, load_chassis_mesh, vertex_normals
from bunker.viz.panels import (
    MEASURED_COLOR,
    SIM_COLOR,
    Experiment,
    Panel,
    all_panels,
    check_measured,
    check_signals,
    report_of,
)
from bunker.viz.scene import SIDES, SceneTrajectory, TerrainSurface

__all__ = [
    "APPLICATION_ID",
    "TIMELINE",
    "default_blueprint",
    "load_chassis_mesh",
    "log_run",
    "recording_id_for",
    "write_rrd",
]

APPLICATION_ID = "bunker"
"""Rerun application id of every bunker recording."""
TIMELINE = "time"
"""Name of the (duration) timeline, seconds since the start of the run."""

_RECORDING_NAMESPACE = uuid.UUID("6f1d0c52-3b0e-5c7e-9a51-1b2f0d5e6a10")
_CHASSIS_COLOR = (120, 130, 145)
_ELEMENT_COLOR = (45, 45, 48)
_ROLLER_COLORS = ((170, 170, 175), (90, 90, 95))
_SOIL_PALETTE = ((150, 120, 90), (110, 140, 80), (120, 120, 120), (180, 160, 110), (90, 90, 70))


def recording_id_for(experiment: str) -> str:
    """Deterministic Rerun recording id of an experiment: a UUID5 of its name."""
    return str(uuid.uuid5(_RECORDING_NAMESPACE, f"bunker/experiment/{experiment}"))


# --------------------------------------------------------------------------------------------------
# Preparation (all validation and file reading happens before anything is logged)


@dataclass(frozen=True)
class _Prepared:
    experiment: str
    signals: pd.DataFrame
    measured: pd.DataFrame | None
    scene: SceneTrajectory | None
    chassis_mesh: tuple[np.ndarray, np.ndarray] | None
    panels: tuple[Panel, ...]
    report: ReportSpec


def _prepare(
    signals: object, scene: object, measured: object, experiment: str, layout: Experiment | None = None
) -> _Prepared:
    if not isinstance(experiment, str) or not experiment:
        raise ValueError(f"experiment: expected a non-empty name, got {experiment!r}")
    report = report_of(experiment if layout is None else layout)
    sig = check_signals(signals, report)
    meas = check_measured(measured)
    if scene is not None and not isinstance(scene, SceneTrajectory):
        raise ValueError(f"scene: expected a SceneTrajectory or None, got {type(scene).__name__}")
    mesh = None
    if scene is not None and scene.chassis_mesh_path is not None:
        mesh = load_chassis_mesh(scene.chassis_mesh_path)
    return _Prepared(experiment, sig, meas, scene, mesh, all_panels(report), report)


# --------------------------------------------------------------------------------------------------
# Logging


def _time(t: np.ndarray) -> list[rr.TimeColumn]:
    return [rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))]


def _log_terrain(rec: rr.RecordingStream, terrain: TerrainSurface) -> None:
    names = terrain.soil_names
    colors = terrain.soil_colors
    if colors is None:
        colors = np.array([_SOIL_PALETTE[k % len(_SOIL_PALETTE)] for k in range(max(len(names), 1))])
    split = terrain.face_soil is not None and len(names) > 1
    verts, tris, cell = heightfield_mesh(terrain.xs, terrain.ys, terrain.heights, split_faces=split)
    if terrain.face_soil is not None:
        soil_of_tri = terrain.face_soil.ravel()[cell]
    else:
        soil_of_tri = np.zeros(tris.shape[0], dtype=np.int64)
    soil_of_vertex = np.zeros(verts.shape[0], dtype=np.int64)
    soil_of_vertex[tris.ravel()] = np.repeat(soil_of_tri, 3)
    entity = "world/terrain"
    if names:
        rec.log(
            entity,
            rr.AnnotationContext([(k, n, tuple(int(c) for c in colors[k])) for k, n in enumerate(names)]),
            static=True,
        )
    rec.log(
        entity,
        rr.Mesh3D(
            vertex_positions=verts,
            triangle_indices=tris,
            vertex_normals=vertex_normals(verts, tris),
            vertex_colors=np.asarray(colors, dtype=np.uint8)[soil_of_vertex],
            class_ids=soil_of_vertex if names else None,
        ),
        static=True,
    )


def _log_scene(
    rec: rr.RecordingStream, scene: SceneTrajectory, chassis_mesh: tuple[np.ndarray, np.ndarray] | None
) -> None:
    index = _time(scene.t)
    n_t = scene.n_samples
    rec.send_columns(
        "world/chassis",
        indexes=index,
        columns=rr.Transform3D.columns(translation=scene.chassis_pos, quaternion=scene.chassis_quat_xyzw),
    )
    rec.log("world/chassis", rr.TransformAxes3D(0.25), static=True)
    if chassis_mesh is not None:
        verts, tris = chassis_mesh
        rec.log(
            "world/chassis/mesh",
            rr.Mesh3D(
                vertex_positions=verts,
                triangle_indices=tris,
                vertex_normals=vertex_normals(verts, tris),
                albedo_factor=_CHASSIS_COLOR,
            ),
            static=True,
        )

    size = scene.element_size
    e_verts, e_tris, e_normals = box_mesh(size, np.array([0.5 * size[0], 0.0, 0.0]))
    c_verts, c_tris, c_normals, stripe = cylinder_mesh()
    roller_colors = np.array(_ROLLER_COLORS, dtype=np.uint8)[stripe]
    roller_scales = np.stack([scene.roller_radii, scene.roller_widths, scene.roller_radii], axis=1)
    for side in SIDES:
        entity = f"world/tracks/{side}/elements"
        n_e = scene.n_elements(side)
        rec.log(
            entity,
            rr.Mesh3D(
                vertex_positions=e_verts,
                triangle_indices=e_tris,
                vertex_normals=e_normals,
                albedo_factor=_ELEMENT_COLOR,
            ),
            static=True,
        )
        rec.send_columns(
            entity,
            indexes=index,
            columns=rr.InstancePoses3D.columns(
                translations=scene.elements_pos[side].reshape(-1, 3),
                quaternions=scene.elements_quat_xyzw[side].reshape(-1, 4),
            ).partition(lengths=np.full(n_t, n_e)),
        )
        entity = f"world/tracks/{side}/rollers"
        n_r = scene.roller_radii.size
        rec.log(
            entity,
            rr.Mesh3D(
                vertex_positions=c_verts,
                triangle_indices=c_tris,
                vertex_normals=c_normals,
                vertex_colors=roller_colors,
            ),
            static=True,
        )
        rec.send_columns(
            entity,
            indexes=index,
            columns=rr.InstancePoses3D.columns(
                translations=scene.rollers_pos[side].reshape(-1, 3),
                quaternions=scene.rollers_quat_xyzw[side].reshape(-1, 4),
                scales=np.tile(roller_scales, (n_t, 1)),
            ).partition(lengths=np.full(n_t, n_r)),
        )
    _log_terrain(rec, scene.terrain)


def _xyz(table: pd.DataFrame) -> np.ndarray | None:
    if "x" not in table.columns or "y" not in table.columns:
        return None
    cols = [pd.to_numeric(table[c], errors="coerce").to_numpy(dtype=float) for c in ("x", "y")]
    z = pd.to_numeric(table["z"], errors="coerce").to_numpy(dtype=float) if "z" in table.columns else None
    pts = np.stack([cols[0], cols[1], np.zeros_like(cols[0]) if z is None else z], axis=1)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    return pts if pts.shape[0] >= 2 else None


def _log_trajectories(rec: rr.RecordingStream, prep: _Prepared) -> list[np.ndarray]:
    out = []
    for source, table, color in (
        ("sim", prep.signals, SIM_COLOR),
        ("measured", prep.measured, MEASURED_COLOR),
    ):
        pts = None if table is None else _xyz(table)
        if pts is None:
            continue
        out.append(pts)
        entity = f"world/trajectory/{source}"
        rec.log(entity, rr.LineStrips3D([pts], colors=[color], radii=[0.01]), static=True)
        rec.log(
            f"{entity}/ends",
            rr.Points3D(pts[[0, -1]], colors=[color], radii=[0.04], labels=["start", "end"]),
            static=True,
        )
    return out


def _log_series(
    rec: rr.RecordingStream, entity: str, t: np.ndarray, values: np.ndarray, source: str, label: str
) -> None:
    ok = np.isfinite(values)
    if not np.any(ok):
        return
    color = SIM_COLOR if source == "sim" else MEASURED_COLOR
    name = "simulation" if source == "sim" else "measurement"
    rec.log(entity, rr.SeriesLines(colors=[color], names=[f"{name}: {label}"], widths=[1.5]), static=True)
    rec.send_columns(entity, indexes=_time(t[ok]), columns=rr.Scalars.columns(scalars=values[ok]))


def _log_signals(rec: rr.RecordingStream, prep: _Prepared) -> None:
    for source, table in (("sim", prep.signals), ("measured", prep.measured)):
        if table is None:
            continue
        t = pd.to_numeric(table["t"], errors="coerce").to_numpy(dtype=float)
        logged = set()
        for col in table.columns:
            if col == "t" or not pd.api.types.is_numeric_dtype(table[col]):
                continue
            values = table[col].to_numpy(dtype=float)
            _log_series(rec, f"signals/{col}/{source}", t, values, source, str(col))
            logged.add(col)
        for p in prep.panels:
            if p.key in logged:
                continue
            values = p.values(table)
            if values is not None:
                _log_series(rec, f"signals/{p.key}/{source}", t, values, source, p.key)


def default_blueprint(
    experiment: Experiment,
    signals: pd.DataFrame | None = None,
    measured: pd.DataFrame | None = None,
) -> rrb.Blueprint:
    """The paper-figure layout: 3-D scene and top-view trajectory (panel a) beside the time series.

    Args:
        experiment: the experiment (name, spec or ``report`` section, :mod:`bunker.viz.panels`): its
            ``report.panels`` and ``report.sinkage_plot`` pick the time-series views.
        signals, measured: optional tables, used to aim the top view at the trajectories.
    """
    panels = all_panels(experiment)
    pts = [p for p in (None if t is None else _xyz(t) for t in (signals, measured)) if p is not None]
    if pts:
        allp = np.concatenate(pts)
        lo, hi = allp[:, :2].min(axis=0), allp[:, :2].max(axis=0)
        centre = 0.5 * (lo + hi)
        height = 1.2 * float(max(hi - lo)) + 2.0
    else:
        centre, height = np.zeros(2), 10.0
    top = rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        position=(float(centre[0]), float(centre[1]), height),
        look_target=(float(centre[0]), float(centre[1]), 0.0),
        eye_up=(0.0, 1.0, 0.0),
    )
    views = [
        rrb.TimeSeriesView(
            name=f"({p.letter}) {p.label}" if p.letter else p.label,
            origin=f"/signals/{p.key}",
            plot_legend=rrb.PlotLegend(visible=True),
        )
        for p in panels
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(name=f"3D scene: {experiment}", origin="/world"),
                rrb.Spatial3DView(
                    name="(a) trajectory, top view [m]",
                    origin="/world",
                    contents=["+ /world/trajectory/**", "+ /world/chassis"],
                    eye_controls=top,
                    line_grid=rrb.LineGrid3D(visible=True, spacing=1.0),
                ),
            ),
            rrb.Grid(*views, grid_columns=2),
            column_shares=[1.0, 1.4],
        ),
        collapse_panels=False,
    )


def _emit(rec: rr.RecordingStream, prep: _Prepared) -> None:
    rec.send_recording_name(prep.experiment)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if prep.scene is not None:
        _log_scene(rec, prep.scene, prep.chassis_mesh)
    _log_trajectories(rec, prep)
    _log_signals(rec, prep)
    rec.send_blueprint(default_blueprint(prep.report, prep.signals, prep.measured), make_default=True)


def log_run(
    rec: rr.RecordingStream,
    signals: pd.DataFrame,
    scene: SceneTrajectory | None,
    measured: pd.DataFrame | None,
    experiment: str,
    layout: Experiment | None = None,
) -> None:
    """Log one run to ``rec``: 3-D scene (if given), trajectories, signals and the default blueprint.

    Args:
        rec: the stream to log to (the caller creates it and its sink; no global recording is used).
        signals: simulated table, columns of :data:`bunker.columns.SIGNAL_COLUMNS` (``t`` in s).
        scene: body poses over time, or None for signals only.
        measured: measured table in the same column dictionary (any subset with ``t``), or None.
        experiment: the recording's name; unless ``layout`` is given, also the experiment
            (``params/experiments/<name>.yaml``) whose ``report`` section picks the panels.
        layout: the experiment whose panels are shown (name, spec or ``report`` section), when the
            recording's name is not an experiment's (e.g. ``fig15_as_published``).

    Raises:
        ValueError: a table lacks a needed column, ``t`` is not non-decreasing, or a wrong type.
        FileNotFoundError: the scene's chassis mesh file is missing.

    Inputs are validated and the mesh read before anything is logged.
    """
    if not isinstance(rec, rr.RecordingStream):
        raise ValueError(f"rec: expected a rerun.RecordingStream, got {type(rec).__name__}")
    _emit(rec, _prepare(signals, scene, measured, experiment, layout))


def write_rrd(
    path: str | Path,
    experiment: str,
    signals: pd.DataFrame,
    scene: SceneTrajectory | None = None,
    measured: pd.DataFrame | None = None,
    recording_id: str | None = None,
    layout: Experiment | None = None,
) -> Path:
    """Write a run to an ``.rrd`` file (atomically: a temporary file beside ``path``, then renamed).

    Args:
        path: output file [``.rrd``]; its directory is created if needed.
        experiment: the recording name (and, unless ``layout`` is given, the experiment).
        signals, scene, measured, layout: as for :func:`log_run`.
        recording_id: Rerun recording id; default :func:`recording_id_for` ``(experiment)``.

    Returns:
        The written path. On bad input nothing is written.
    """
    path = Path(path)
    prep = _prepare(signals, scene, measured, experiment, layout)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id or recording_id_for(experiment))
    with atomic_path(path) as tmp:
        try:
            rec.save(tmp)
            _emit(rec, prep)
            rec.flush()
        finally:
            with contextlib.suppress(Exception):
                rec.disconnect()
    return path
