"""Set-up and measurement shared by the test rigs (:mod:`bunker.sim.rigs`).

The rig's :class:`~bunker.spec.Setup` (the base experiment on the rig's terrain, at rest
``initial_clearance_m`` above the ground, with the rig's sprocket-speed inputs), the checks that the
ground under the vehicle's path is level and of one soil, the contact statistics of the committed kernel
state (:class:`ContactProbe`; the measures are defined in :mod:`bunker.sim.rigs`), averaging windows and
the run itself (:func:`simulate_rig`). Frames and units: project world frame W (z up), chassis C (x
forward, y left, z up), SI units. Computes only: writes no files and prints nothing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from bunker.conventions import rot_y
from bunker.sim.rig_spec import RigError, RigSpec
from bunker.spec import Setup, load_setup


def pitch_radius(setup: Setup) -> float:
    """Sprocket pitch radius r = sprocket contact radius + track thickness / 2 [m] (0.086 m)."""
    v = setup.vehicle
    return float(v.rollers[0].radius + v.track.thickness / 2.0)


def lowest_point_height(vehicle) -> float:
    """Height (chassis z, relative to the track attachment A) of the lowest contact point at t = 0 [m].

    The contact points of every element in its initial layout (docs/model.md §8.1): the base point at
    (cm1, -h/2) and, on elements with a grouser, the tip at (cm2, -h/2 - h_g), element axes (x along,
    z inner normal).
    """
    tr = vehicle.track
    low = math.inf
    for i in range(tr.n):
        R = rot_y(tr.layout_pitch[i])
        pts = [(tr.grouser_cm1[i], -tr.thickness / 2)]
        if tr.grouser_has[i]:
            pts.append((tr.grouser_cm2[i], -tr.thickness / 2 - tr.grouser_height))
        for px, pz in pts:
            low = min(low, tr.layout_xz[i, 1] + float((R @ np.array([px, 0.0, pz]))[2]))
    return low


def _footprint(
    xy: tuple[float, float], yaw: float, x_range: tuple[float, float], half_width: float, step=0.02
):
    """World (x, y) points of a chassis-aligned rectangle around the RP position (x forward, y left)."""
    xs = np.arange(x_range[0], x_range[1] + step / 2, step)
    ys = np.arange(-half_width, half_width + step / 2, step)
    X, Y = np.meshgrid(xs, ys)
    c, s = math.cos(yaw), math.sin(yaw)
    return xy[0] + c * X - s * Y, xy[1] + s * X + c * Y


def terrain_under(setup: Setup, xy, yaw, x_range, rig: str, max_relief: float | None):
    """Ground height (max) under a region and the one soil there; errors for relief or mixed soils.

    Args:
        setup: the setup whose terrain and vehicle (gauge, track width) are used.
        xy: world (x, y) of RP [m]; yaw: heading [rad].
        x_range: chassis-x range swept by the footprint [m].
        rig: rig name (in errors).
        max_relief: largest elevation range allowed [m]; None: no level or one-soil check.

    Returns:
        (highest ground z [m], the soil (SoilSpec) there).

    Raises:
        RigError: the ground is not level or has several soils.
    """
    from bunker.forces import surface

    ter = setup.terrain
    half = setup.vehicle.chassis.track_gauge / 2 + setup.vehicle.track.width / 2
    X, Y = _footprint(xy, yaw, x_range, half)
    z = surface.elevation(ter, X, Y)
    if max_relief is not None and float(np.ptp(z)) > max_relief:
        raise RigError(
            f"{rig} rig: terrain {ter.name!r} is not level under the vehicle's path (elevation range "
            f"{np.ptp(z):.4g} m > max_relief_m = {max_relief:g} m); the theory it is compared with assumes "
            "level ground: choose another terrain or start_xy_m"
        )
    rows = np.unique(surface.soil_rows(ter, X, Y))
    soils = [ter.soils[int(k)] for k in rows]
    if max_relief is not None and len({s.name for s in soils}) > 1:
        raise RigError(
            f"{rig} rig: terrain {ter.name!r} has several soils under the vehicle's path "
            f"({', '.join(sorted({s.name for s in soils}))}); the comparison needs one soil"
        )
    return float(np.max(z)), soils[0]


def _profile(t_points: list[tuple[float, float]]) -> str:
    return "[" + ", ".join(f"[{t:.9g}, {v:.9g}]" for t, v in t_points) + "]"


def rig_setup(
    rig: RigSpec,
    terrain: str | None,
    grousers: bool,
    stop_time: float,
    speeds: tuple[list[tuple[float, float]], list[tuple[float, float]]],
    overrides=(),
    path_x: tuple[float, float] = (-0.7, 0.7),
    check_level: bool = True,
) -> tuple[Setup, dict]:
    """The rig's Setup: base experiment with the rig's terrain, start pose, stop time and inputs.

    Args:
        rig: rig parameters.
        terrain: terrain name (None: the rig's default).
        grousers: False removes the grousers (``vehicle.track.grousers.count=0``); the start height is
            then computed for the rubber surface.
        stop_time: [s].
        speeds: (right, left) sprocket-speed breakpoints [(t [s], rad/s)].
        overrides: user ``section.key=value`` strings, applied after the rig's own (they win).
        path_x: chassis-x range swept by the footprint (level/soil check and start height) [m].
        check_level: require a level terrain with one soil under path_x.

    Returns:
        (setup, info) with info: ground height, soil (SoilSpec), start RP [m], the override list.
    """
    ter = terrain or rig.terrain
    veh_over = [] if grousers else ["vehicle.track.grousers.count=0"]
    base = [f"experiment.terrain={ter}", f"experiment.yaw_rad={rig.yaw!r}", "experiment.frame=project_z_up"]
    user = list(overrides)
    # a first load gives the vehicle (grousers, layout) and terrain for the start height
    probe = load_setup(rig.base_experiment, None, [*base, *veh_over, *user])
    ground, soil = terrain_under(
        probe, rig.start_xy, rig.yaw, path_x, rig.rig, rig.max_relief if check_level else None
    )
    v = probe.vehicle
    z_rp = ground + rig.initial_clearance + v.chassis.reference_point[2] - lowest_point_height(v)
    start = [float(rig.start_xy[0]), float(rig.start_xy[1]), float(z_rp)]
    over = [
        *base,
        f"experiment.start_rp_m=[{start[0]!r}, {start[1]!r}, {start[2]!r}]",
        f"experiment.stop_time_s={stop_time!r}",
        f"experiment.inputs.commanded.sprocket_right_rad_s={_profile(speeds[0])}",
        f"experiment.inputs.commanded.sprocket_left_rad_s={_profile(speeds[1])}",
        *veh_over,
        *user,
    ]
    setup = load_setup(rig.base_experiment, None, over)
    if setup.experiment.commanded.sprocket_right is None:
        raise RigError(
            f"{rig.source}: base_experiment {rig.base_experiment!r} does not command sprocket speeds "
            "(inputs.commanded.sprocket_right_rad_s / sprocket_left_rad_s); the rigs need one that does "
            "(fig21)"
        )
    return setup, {"ground_z_m": ground, "soil": soil, "start_rp_m": start, "overrides": over}


def ramp(t0: float, t1: float, value: float, t_end: float) -> list[tuple[float, float]]:
    """Breakpoints (t [s], value) of 0 until t0, a linear ramp to value at t1, held past t_end."""
    return [(0.0, 0.0), (t0, 0.0), (t1, value), (t_end + 1.0, value)]


@dataclass
class ContactProbe:
    """Contact statistics of the committed kernel state (both tracks) and element positions."""

    model: object
    setup: Setup

    def __post_init__(self):
        tr = self.setup.vehicle.track
        self.ne = tr.n
        self.le = tr.element_length
        self.b = tr.width
        ag = tr.grouser_lg * tr.width / 2.0
        af = tr.element_length * tr.width / 2.0 - ag
        self.area = np.tile(np.stack([af, af, ag, ag], axis=1), (2, 1))  # (2 ne, 4), kernel side order
        self.has = np.tile(tr.grouser_has, 2)
        self.side_names = ("left", "right")  # kernel side order = SIDES

    def element_x(self, mbs) -> np.ndarray:
        """Chassis-x of every element centre (2 ne,), kernel order [m]."""
        import exudyn as exu

        ovt = exu.OutputVariableType
        m = self.model
        R = np.asarray(
            mbs.GetObjectOutputBody(m.chassis, ovt.RotationMatrix, localPosition=[0, 0, 0])
        ).reshape(3, 3)
        o = np.asarray(mbs.GetObjectOutputBody(m.chassis, ovt.Position, localPosition=[0, 0, 0]))
        xs = []
        for s in self.side_names:
            for b in m.sides[s].elements:
                p = np.asarray(
                    mbs.GetObjectOutputBody(b, ovt.Position, localPosition=[self.le / 2, 0.0, 0.0])
                )
                xs.append(float((p - o) @ R[:, 0]))
        return np.array(xs)

    def stats(self, mbs) -> dict:
        """Contact count, length, footprint/bearing area, mean sinkage, supported load (committed state)."""
        k = self.model.kernel
        P = np.asarray(k.P_c)
        dZ = np.asarray(k.dZ_c)
        loaded = P > 0.0
        act = loaded.any(axis=1)
        x = self.element_x(mbs)
        lengths = []
        for s in range(2):
            a = act[s * self.ne : (s + 1) * self.ne]
            xs = x[s * self.ne : (s + 1) * self.ne][a]
            lengths.append(float(xs.max() - xs.min() + self.le) if xs.size else 0.0)
        sink = np.where(self.has[:, None], dZ, dZ * np.array([1.0, 1.0, 0.0, 0.0])).max(axis=1)
        return {
            "n_contact": int(act.sum()),
            "contact_length_left_m": lengths[0],
            "contact_length_right_m": lengths[1],
            "contact_length_m": 0.5 * (lengths[0] + lengths[1]),
            "footprint_area_m2": float(act.sum() * self.le * self.b),
            "bearing_area_m2": float((self.area * loaded).sum()),
            "mean_sinkage_m": float(sink[act].mean()) if act.any() else 0.0,
            "max_sinkage_m": float(sink.max()),
            "supported_load_n": float((P * self.area).sum()),
        }


def window(df: pd.DataFrame, t0: float, t1: float) -> pd.DataFrame:
    """The rows of df with t0 <= t <= t1 [s] (1e-9 s slack).

    Raises:
        RigError: fewer than two samples in the window.
    """
    w = df[(df.t >= t0 - 1e-9) & (df.t <= t1 + 1e-9)]
    if len(w) < 2:
        raise RigError(
            f"averaging window [{t0:g}, {t1:g}] s holds {len(w)} output samples; lengthen window_s"
        )
    return w


def soil_dict(soil) -> dict:
    """A soil's name and parameters (``SOIL_KEYS``, SI units) as a JSON-ready dict."""
    from bunker.spec import SOIL_KEYS

    return {"name": soil.name, **{k: float(getattr(soil, k)) for k in SOIL_KEYS}}


@dataclass
class RigResult:
    """Outcome of a rig.

    Attributes:
        rig: rig name.
        summary: the comparison (the content of summary.json; JSON-ready).
        series: raw time series of every run (DataFrame, column ``t`` [s]).
        table: one row per run or per element (drawbar: per slip; sinkage: per element; turning: None).
        info: metadata (wall times, setup overrides, parameter files).
    """

    rig: str
    summary: dict
    series: pd.DataFrame
    table: pd.DataFrame | None = None
    info: dict = field(default_factory=dict)


Progress = Callable[[str, float, float, float], None]
"""progress(label, t_sim [s], t_end [s], wall [s])."""


def simulate_rig(
    setup: Setup, data_dir, add_items=None, extra=None, progress: Progress | None = None, label: str = ""
):
    """Build the setup's model, add the rig's items, run it on its commanded inputs.

    Args:
        setup: the rig's setup (:func:`rig_setup`).
        data_dir: published-data directory (passed through to :func:`bunker.sim.run.prepare`).
        add_items: add_items(model) -> handles, called before ``Assemble`` (e.g. the drawbar hitch), or None.
        extra: extra(model, handles) -> sample(mbs, t) -> dict, the extra columns sampled at every output
            step (``Result.extra``), or None.
        progress: progress(label, t, t_end, wall), or None; label: its first argument.

    Returns:
        (model, Result).
    """
    from bunker.sim.run import prepare, simulate

    wall0 = time.perf_counter()
    model, sin, _drives, t_end = prepare(
        setup, data_dir, "commanded", setup.experiment.stop_time, assemble=False
    )
    handles = add_items(model) if add_items is not None else None
    model.mbs.Assemble()
    sample = extra(model, handles) if extra is not None else None
    prog = None if progress is None else (lambda t, te, w: progress(label, t, te, w))
    res = simulate(model, setup, sin, t_end, progress=prog, extra_sample=sample, wall0=wall0)
    return model, res
