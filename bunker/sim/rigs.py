"""Test rigs on the whole vehicle: drawbar pull, static sinkage and steady turning, beside closed-form theory.

A rig is an experiment (STYLE.md): its numbers (settle time, windows, default slips and speeds) live in
``params/rigs/<rig>.yaml`` (:func:`load_rig`); the vehicle, solver and sprocket-speed input form come from
the rig's ``base_experiment`` (``fig21``: both sprockets commanded in rad/s), whose terrain, start pose,
stop time and inputs the rig replaces through ordinary ``--set``-style overrides. Every run starts with
the vehicle at rest ``initial_clearance_m`` above the ground (the experiments' 1.5 mm: measured at the
grouser tips, or at the rubber when the grousers are off) and settles for ``settle_s`` before anything
moves. This module simulates and computes; it writes no files and prints nothing (see
:mod:`bunker.rigs_cli`).

Frames and units: project world frame W (z up), chassis C (x forward, y left, z up), SI units. Speeds of the
sprockets in rad/s relative to the chassis, positive forward. r = sprocket contact radius + track
thickness / 2 (the element centre line, 0.086 m); B = track gauge (0.574 m); both from the vehicle spec.

Rigs:

* :func:`run_drawbar`: the chassis is held by an ``ObjectJointGeneric`` between the ground and a hitch
  point of the chassis (x, y of the vehicle's CoM, ``hitch_height_m`` above the ground: at ground level the
  pull makes no load transfer, as Wong's formula assumes). The joint prescribes the hitch's forward position
  x(t) = integral of v(t) (index-3 position constraint with its rate), holds the lateral position and the
  yaw, and leaves heave, pitch and roll free. Both sprockets turn at omega; v = (1 - i) omega r, with both
  ramped together so the slip is i during the ramp. The drawbar pull DP is the joint's reaction along the
  initial chassis x (the force the vehicle exerts on the hitch), averaged over ``window_s`` after
  ``transient_s``. Each slip is its own run. Theory: :func:`wong_tractive_effort`.
* :func:`run_sinkage`: the vehicle at rest; per-point soil sinkage dZ and pressure P from the contact
  kernel, averaged over ``window_s`` after ``settle_s``. Theory: :func:`bekker_sinkage`.
* :func:`run_turning`: fixed sprocket speeds (ramped from rest); window means of the yaw rate, forward and
  lateral velocity of the reference point RP. Theory: :func:`kinematic_turn`.

Contact measures (drawbar and sinkage; documented choices):

* an element is *in contact* when any of its contact points carries pressure P > 0;
* contact length L of a track = horizontal extent along chassis x of its elements in contact (centre of the
  first to centre of the last, plus one element length); with grousers the elements between grousers may
  carry no load, the extent still spans them. L is the mean of both tracks, A = 2 b L (b = track width);
* element sinkage = soil sinkage of its deepest point (the grouser tip when it carries a grouser), the
  track-averaged sinkage is its mean over the elements in contact of both tracks;
* mean pressure = W / (n_contact l_e b): the weight over the nominal footprint of the elements in contact
  (the bearing area of the loaded points, sum of A_f and A_g of the points with P > 0, is reported too).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.conventions import G_N, rot_y
from bunker.spec import Setup, find_param_file, load_setup
from bunker.spec._reader import Section, SpecError, apply_override, load_yaml

RIGS = ("drawbar", "sinkage", "turning")
"""Rig names (``params/rigs/<name>.yaml``)."""


class RigError(ValueError):
    """A rig argument or parameter is invalid (the message names it, its value and what is allowed)."""


# ---------------------------------------------------------------------------------------------------------
# Rig parameters
# ---------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RigSpec:
    """Parameters of one rig (``params/rigs/<rig>.yaml``; project frame, SI units).

    Attributes:
        rig: rig name; source: file.
        base_experiment: experiment whose vehicle, solver and sprocket-speed input form are used.
        terrain: default terrain name.
        start_xy: initial world (x, y) of the reference point RP [m]; yaw: initial yaw [rad].
        initial_clearance: height of the lowest track point above the ground at t = 0 [m].
        settle_s: time at rest before any motion [s].
        ramp_s: duration of the speed ramp [s] (drawbar, turning; 0 for sinkage).
        transient_s: wait after the ramp before averaging [s] (drawbar, turning; 0 for sinkage).
        window_s: averaging window [s].
        max_relief: largest elevation range allowed under the vehicle's path [m] (drawbar, sinkage).
        sprocket_speed: both sprockets [rad/s] (drawbar).
        slips: default slips [-] (drawbar).
        hitch_height: hitch height above the ground [m] (drawbar).
        sprocket_speeds: default (right, left) [rad/s] (turning).
    """

    rig: str
    source: str
    base_experiment: str
    terrain: str
    start_xy: tuple[float, float]
    yaw: float
    initial_clearance: float
    settle_s: float
    window_s: float
    ramp_s: float = 0.0
    transient_s: float = 0.0
    max_relief: float = math.inf
    sprocket_speed: float = 0.0
    slips: tuple[float, ...] = ()
    hitch_height: float = 0.0
    sprocket_speeds: tuple[float, float] = (0.0, 0.0)

    def as_dict(self) -> dict:
        """The parameters as a JSON-ready dict."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else (None if v == math.inf else v)
        return out


def check_slips(slips) -> tuple[float, ...]:
    """Validate slips: a non-empty list of numbers with 0 < i <= 1.

    Raises:
        RigError: naming the offending value.
    """
    out = []
    for s in slips:
        if isinstance(s, bool) or not isinstance(s, int | float) or not math.isfinite(float(s)):
            raise RigError(f"slip {s!r} is not a finite number")
        if not 0.0 < float(s) <= 1.0:
            raise RigError(f"slip {s!r} is outside (0, 1] (slip i = 1 - v / (omega r), as a fraction)")
        out.append(float(s))
    if not out:
        raise RigError("at least one slip is needed")
    return tuple(out)


def load_rig(name: str, overrides=(), params_dir: Path | None = None) -> RigSpec:
    """Load and validate ``params/rigs/<name>.yaml``.

    Args:
        name: one of :data:`RIGS`.
        overrides: ``"key=value"`` strings (dotted keys of the rig file, e.g. ``settle_s=0.8``), or
            (key, value) pairs.
        params_dir: user parameter directories over the packaged defaults (:func:`bunker.spec.params_layers`).

    Raises:
        SpecError: unknown rig, missing file, unknown or missing key, value out of range; the message
            names the file, the key and the value.
    """
    from bunker.spec._reader import parse_scalar

    if name not in RIGS:
        raise SpecError(f"unknown rig {name!r}; valid: {', '.join(RIGS)}")
    path = find_param_file(f"rigs/{name}.yaml", params_dir).path
    data = copy.deepcopy(load_yaml(path))
    for item in overrides:
        if isinstance(item, str):
            if "=" not in item:
                raise SpecError(f"rig override {item!r} must have the form rig.key=value")
            key, value = item.split("=", 1)
            item = (key.strip(), parse_scalar(value.strip()))
        apply_override(data, item[0], item[1], f"{path} (override)")
    s = Section(data, path)
    rig = s.str("rig", choices=RIGS)
    if rig != name:
        raise SpecError(f"{path}: rig = {rig!r} does not match the file name {name!r}")
    common = dict(
        rig=rig,
        source=str(path),
        base_experiment=s.str("base_experiment"),
        terrain=s.str("terrain"),
        start_xy=s.vector("start_xy_m", 2),
        yaw=s.float("yaw_rad", min=-math.pi, max=math.pi),
        initial_clearance=s.float("initial_clearance_m", min=0.0, max=0.05),
        settle_s=s.float("settle_s", positive=True, max=60.0),
        window_s=s.float("window_s", positive=True, max=600.0),
    )
    if rig in ("drawbar", "turning"):
        common["ramp_s"] = s.float("ramp_s", positive=True, max=60.0)
        common["transient_s"] = s.float("transient_s", min=0.0, max=600.0)
    if rig in ("drawbar", "sinkage"):
        common["max_relief"] = s.float("max_relief_m", positive=True)
    if rig == "drawbar":
        common["sprocket_speed"] = s.float("sprocket_speed_rad_s", positive=True, max=100.0)
        raw = s.raw("slips")
        if not isinstance(raw, list):
            raise SpecError(f"{path}: slips must be a list of numbers in (0, 1], got {raw!r}")
        try:
            common["slips"] = check_slips(raw)
        except RigError as exc:
            raise SpecError(f"{path}: slips: {exc}") from None
        common["hitch_height"] = s.float("hitch_height_m", min=-0.2, max=1.0)
    if rig == "turning":
        sp = s.vector("sprocket_speeds_rad_s", 2)
        for v in sp:
            if abs(v) > 100.0:
                raise SpecError(f"{path}: sprocket_speeds_rad_s = {list(sp)}: |speed| must be <= 100 rad/s")
        common["sprocket_speeds"] = sp
    s.done()
    return RigSpec(**common)


# ---------------------------------------------------------------------------------------------------------
# Closed-form theory (pure functions)
# ---------------------------------------------------------------------------------------------------------


def wong_tractive_effort(
    slip: float,
    weight: float,
    area: float,
    length: float,
    c: float,
    tanphi: float,
    K: float,
    mu: float | None = None,
) -> float:
    """Tractive effort of a track with uniform pressure (Wong, Theory of Ground Vehicles, eq. 2.56) [N].

    F = F_max [1 - K/(i L) (1 - exp(-i L/K))] with F_max = A c + W tan(phi), capped at mu W when mu is
    given (the model's shear law is min(mu P, c + P tan(phi)), integrated over a uniform pressure).

    Args:
        slip: i [-] (> 0); weight: W [N]; area: A = 2 b L [m^2]; length: L [m]; c: cohesion [Pa];
        tanphi: tan of the internal friction angle [-]; K: shear deformation modulus [m];
        mu: friction cap [-] or None.
    """
    f_max = area * c + weight * tanphi
    if mu is not None:
        f_max = min(f_max, mu * weight)
    if slip <= 0.0:
        return 0.0
    x = slip * length / K
    return f_max * (1.0 - (1.0 - math.exp(-x)) / x)


def bekker_sinkage(pressure: float, kc: float, kphi: float, n: float, b: float) -> float:
    """Bekker's static sinkage of a plate of width b, z0 = (p / (kc/b + kphi))^(1/n) [m].

    Args:
        pressure: p [Pa]; kc [N/m^(n+1)]; kphi [N/m^(n+2)]; n [-]; b: plate width [m] (the model uses the
            full track width, MODEL.md §13.7).
    """
    k = kc / b + kphi
    return (max(pressure, 0.0) / k) ** (1.0 / n)


def kinematic_turn(
    omega_right: float, omega_left: float, r: float, gauge: float
) -> tuple[float, float, float]:
    """No-slip skid-steer kinematics: (V [m/s], yaw rate [rad/s], turning radius R = V / yaw rate [m]).

    V = r (omega_R + omega_L)/2, yaw rate = r (omega_R - omega_L)/B; R = inf for straight driving.
    """
    v = r * (omega_right + omega_left) / 2.0
    w = r * (omega_right - omega_left) / gauge
    return v, w, (v / w if w != 0.0 else math.inf)


# ---------------------------------------------------------------------------------------------------------
# Set-up shared by the rigs
# ---------------------------------------------------------------------------------------------------------


def pitch_radius(setup: Setup) -> float:
    """Sprocket pitch radius r = sprocket contact radius + track thickness / 2 [m] (0.086 m)."""
    v = setup.vehicle
    return float(v.rollers[0].radius + v.track.thickness / 2.0)


def lowest_point_height(vehicle) -> float:
    """Height (chassis z, relative to the track attachment A) of the lowest contact point at t = 0 [m].

    The contact points of every element in its initial layout (MODEL.md §8.1): the base point at (cm1, -h/2)
    and, on elements with a grouser, the tip at (cm2, -h/2 - h_g), element axes (x along, z inner normal).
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


def _terrain_under(setup: Setup, xy, yaw, x_range, rig: str, max_relief: float | None):
    """Ground height (max) under a region and the one soil there; errors for relief or mixed soils."""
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
    ground, soil = _terrain_under(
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


def _ramp(t0: float, t1: float, value: float, t_end: float) -> list[tuple[float, float]]:
    return [(0.0, 0.0), (t0, 0.0), (t1, value), (t_end + 1.0, value)]


@dataclass
class _ContactProbe:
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


def _window(df: pd.DataFrame, t0: float, t1: float) -> pd.DataFrame:
    w = df[(df.t >= t0 - 1e-9) & (df.t <= t1 + 1e-9)]
    if len(w) < 2:
        raise RigError(
            f"averaging window [{t0:g}, {t1:g}] s holds {len(w)} output samples; lengthen window_s"
        )
    return w


def _soil_dict(soil) -> dict:
    from bunker.spec import SOIL_KEYS

    return {"name": soil.name, **{k: float(getattr(soil, k)) for k in SOIL_KEYS}}


# ---------------------------------------------------------------------------------------------------------
# Drawbar pull
# ---------------------------------------------------------------------------------------------------------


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


def _simulate(setup: Setup, data_dir, add_items=None, extra=None, progress: Progress | None = None, label=""):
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


def _add_hitch(model, setup: Setup, rig: RigSpec, ground_z: float, v: float, t_start: float, t_ramp: float):
    """The drawbar constraint: ground <-> chassis hitch, x(t) prescribed, lateral and yaw held."""
    import exudyn as exu
    from exudyn.itemInterface import MarkerBodyRigid, ObjectGround, ObjectJointGeneric

    from bunker.model.build import mass_properties

    mbs = model.mbs
    mass, com = mass_properties(model)
    hitch = np.array([com[0], com[1], ground_z + rig.hitch_height])
    ground = mbs.AddObject(ObjectGround())
    m0 = mbs.AddMarker(
        MarkerBodyRigid(bodyNumber=ground, localPosition=list(hitch), visualization={"show": False})
    )
    local = model.R0.T @ (hitch - model.origin0)
    m1 = mbs.AddMarker(
        MarkerBodyRigid(bodyNumber=model.chassis, localPosition=list(local), visualization={"show": False})
    )

    def x_of(t: float) -> tuple[float, float]:
        if t <= t_start:
            return 0.0, 0.0
        s = t - t_start
        if s <= t_ramp:
            return 0.5 * v * s * s / t_ramp, v * s / t_ramp
        return 0.5 * v * t_ramp + v * (s - t_ramp), v

    def offset(mbs_, t, item, p):
        return [x_of(t)[0], 0.0, 0.0, 0.0, 0.0, 0.0]

    def offset_t(mbs_, t, item, p):
        return [x_of(t)[1], 0.0, 0.0, 0.0, 0.0, 0.0]

    joint = mbs.AddObject(
        ObjectJointGeneric(
            name="drawbar_hitch",
            markerNumbers=[m0, m1],
            constrainedAxes=[1, 1, 0, 0, 0, 1],  # x (prescribed), y, yaw held; heave, roll, pitch free
            rotationMarker0=model.R0.tolist(),  # joint axes = initial chassis axes
            offsetUserFunction=offset,
            offsetUserFunction_t=offset_t,
        )
    )
    return {"joint": joint, "mass": float(mass), "hitch": hitch, "x_of": x_of, "ovt": exu.OutputVariableType}


def run_drawbar(
    rig: RigSpec,
    terrain: str | None = None,
    grousers: bool = True,
    slips=None,
    overrides=(),
    data_dir: Path | None = None,
    progress: Progress | None = None,
) -> RigResult:
    """Drawbar pull per weight at prescribed slips beside Wong's uniform-pressure tractive effort.

    Args:
        rig: ``load_rig("drawbar")``.
        terrain: terrain name (None: the rig's).
        grousers: with (True) or without the grousers.
        slips: slips i [-] (None: the rig's).
        overrides: ``section.key=value`` strings for the setup (vehicle, terrain, solver, experiment).
        data_dir: published-data directory (unused by the commanded inputs; passed through).
        progress: progress(label, t, t_end, wall).

    Returns:
        RigResult: summary {"slip", "dp_over_w", "wong_over_w", "grousers", ...}, series (all runs), table
        (one row per slip).
    """
    slips = check_slips(rig.slips if slips is None else slips)
    omega = rig.sprocket_speed
    t0, t1 = rig.settle_s, rig.settle_s + rig.ramp_s
    w0 = t1 + rig.transient_s
    t_end = w0 + rig.window_s
    wall0 = time.perf_counter()
    speeds = (_ramp(t0, t1, omega, t_end), _ramp(t0, t1, omega, t_end))
    setup, sinfo = rig_setup(rig, terrain, grousers, t_end, speeds, overrides)
    r = pitch_radius(setup)
    # the footprint's path at the smallest slip must be level and of one soil
    travel = (1.0 - min(slips)) * omega * r * (t_end - t0)
    _terrain_under(setup, rig.start_xy, rig.yaw, (-0.7, 0.7 + travel), "drawbar", rig.max_relief)
    rows, series = [], []
    for i in slips:
        v = (1.0 - i) * omega * r
        run_wall = time.perf_counter()
        probe_box: dict = {}

        def add(model, v=v):
            return _add_hitch(model, setup, rig, sinfo["ground_z_m"], v, t0, rig.ramp_s)

        def extra(model, h, probe_box=probe_box):
            probe = _ContactProbe(model, setup)
            probe_box["probe"] = probe
            ovt = h["ovt"]

            def sample(mbs, t):
                F = np.asarray(mbs.GetObjectOutput(h["joint"], ovt.ForceLocal))
                return {
                    "dp_n": float(F[0]),
                    "lateral_force_n": float(F[1]),
                    "v_hitch": h["x_of"](t)[1],
                    **probe.stats(mbs),
                }

            probe_box["h"] = h
            return sample

        _model, res = _simulate(setup, data_dir, add, extra, progress, label=f"slip {i:g}")
        h = probe_box["h"]
        weight = h["mass"] * G_N
        s = res.signals
        df = res.extra.copy()
        for c in ("v_forward", "sprocket_right", "sprocket_left", "pitch", "z"):
            df[c] = np.interp(df.t, s.t, s[c])
        df["dp_over_w"] = df.dp_n / weight
        df.insert(0, "slip", i)
        series.append(df)
        w = _window(df, w0, t_end)
        L = float(w.contact_length_m.mean())
        soil = sinfo["soil"]
        A = 2.0 * setup.vehicle.track.width * L
        omega_meas = float(0.5 * (w.sprocket_right.mean() + w.sprocket_left.mean()))
        wong = wong_tractive_effort(i, weight, A, L, soil.c, soil.tanphi, soil.K, soil.mu)
        rows.append(
            {
                "slip": i,
                "slip_measured": 1.0 - v / (omega_meas * r),
                "v_hitch_m_s": v,
                "sprocket_speed_rad_s": omega_meas,
                "dp_n": float(w.dp_n.mean()),
                "dp_over_w": float(w.dp_n.mean() / weight),
                "dp_std_over_w": float(w.dp_n.std() / weight),
                "wong_over_w": wong / weight,
                "soil_limit_over_w": (A * soil.c + weight * soil.tanphi) / weight,
                "contact_length_m": L,
                "contact_area_m2": A,
                "n_contact": float(w.n_contact.mean()),
                "mean_sinkage_m": float(w.mean_sinkage_m.mean()),
                "pitch_rad": float(w.pitch.mean()),
                "weight_n": weight,
                "wall_time_s": time.perf_counter() - run_wall,
                "real_time_factor": res.info["real_time_factor"],
            }
        )
    table = pd.DataFrame(rows)
    soil = sinfo["soil"]
    summary = {
        "rig": "drawbar",
        "terrain": setup.terrain.name,
        "soil": _soil_dict(soil),
        "grousers": bool(grousers),
        "slip": table.slip.tolist(),
        "dp_over_w": table.dp_over_w.tolist(),
        "wong_over_w": table.wong_over_w.tolist(),
        "dp_std_over_w": table.dp_std_over_w.tolist(),
        "slip_measured": table.slip_measured.tolist(),
        "soil_limit_over_w": table.soil_limit_over_w.tolist(),
        "contact_length_m": table.contact_length_m.tolist(),
        "weight_n": float(table.weight_n.iloc[0]),
        "sprocket_speed_rad_s": omega,
        "pitch_radius_m": r,
        "contact_transit_s": float(table.contact_length_m.mean() / (omega * r)),
        "window_s": [w0, t_end],
        "hitch": "ObjectJointGeneric: hitch x prescribed (x = integral of v), lateral and yaw held; heave, "
        f"pitch, roll free; hitch at the vehicle CoM (x, y), {rig.hitch_height:g} m above the ground",
        "definitions": {
            "slip": "commanded slip i = 1 - v / (omega r); v the prescribed hitch speed, r the pitch radius",
            "slip_measured": "1 - v / (omega_measured r), omega_measured the window mean of both sprockets",
            "dp_over_w": "window mean of the hitch reaction along the initial chassis x over W = m g_n",
            "wong_over_w": "(A c + W tan phi)(1 - K/(i L)(1 - exp(-i L/K))) / W, A = 2 b L, the limit capped "
            "at mu W as the model's shear law min(mu P, c + P tan phi); L the window-mean contact length",
            "contact_length_m": "per track the chassis-x extent of the elements with P > 0 plus one element "
            "length; mean of both tracks",
        },
        "rig_parameters": rig.as_dict(),
        "wall_time_s": time.perf_counter() - wall0,
    }
    info = {"overrides": sinfo["overrides"], "parameter_files": [str(p) for p in setup.files]}
    return RigResult("drawbar", summary, pd.concat(series, ignore_index=True), table, info)


# ---------------------------------------------------------------------------------------------------------
# Static sinkage
# ---------------------------------------------------------------------------------------------------------


def run_sinkage(
    rig: RigSpec,
    terrain: str | None = None,
    grousers: bool = True,
    overrides=(),
    data_dir: Path | None = None,
    progress: Progress | None = None,
) -> RigResult:
    """Sinkage of the vehicle at rest beside Bekker's z0 for the model's mean pressure.

    Returns:
        RigResult: summary {"mean_sinkage_m", "bekker_sinkage_m", "mean_pressure_pa", ...}, series (time
        series of the contact statistics), table (per element, window means).
    """
    t_end = rig.settle_s + rig.window_s
    wall0 = time.perf_counter()
    zero = [(0.0, 0.0), (t_end + 1.0, 0.0)]
    setup, sinfo = rig_setup(rig, terrain, grousers, t_end, (zero, zero), overrides)
    w0 = rig.settle_s
    acc = {"P": [], "dZ": [], "t": []}
    box: dict = {}

    def extra(model, _h):
        probe = _ContactProbe(model, setup)
        box["probe"] = probe

        def sample(mbs, t):
            if t >= w0 - 1e-9:
                acc["t"].append(t)
                acc["P"].append(np.array(model.kernel.P_c))
                acc["dZ"].append(np.array(model.kernel.dZ_c))
                box["x"] = probe.element_x(mbs)
            return probe.stats(mbs)

        return sample

    model, res = _simulate(setup, data_dir, None, extra, progress, label="sinkage")
    from bunker.model.build import mass_properties

    mass = mass_properties(model)[0]
    weight = mass * G_N
    df = res.extra.copy()
    for c in ("z", "pitch", "roll"):
        df[c] = np.interp(df.t, res.signals.t, res.signals[c])
    w = _window(df, w0, t_end)
    probe = box["probe"]
    tr = setup.vehicle.track
    P = np.mean(acc["P"], axis=0)
    dZ = np.mean(acc["dZ"], axis=0)
    loaded = np.mean([p > 0 for p in acc["P"]], axis=0)  # fraction of the window each point is loaded
    act = (np.array(acc["P"]) > 0).any(axis=2).mean(axis=0)  # per element
    has = probe.has
    deep = np.where(has[:, None], dZ, dZ * np.array([1.0, 1.0, 0.0, 0.0])).max(axis=1)
    ne = tr.n
    table = pd.DataFrame(
        {
            "side": np.repeat(["left", "right"], ne),
            "element": np.tile(np.arange(1, ne + 1), 2),
            "x_chassis_m": box["x"],
            "has_grouser": has,
            "contact_fraction": act,
            "sinkage_m": deep,
            "base_sinkage_m": dZ[:, :2].mean(axis=1),
            "grouser_sinkage_m": np.where(has, dZ[:, 2:].mean(axis=1), np.nan),
            "base_pressure_pa": P[:, :2].mean(axis=1),
            "grouser_pressure_pa": np.where(has, P[:, 2:].mean(axis=1), np.nan),
            "loaded_points": loaded.sum(axis=1),
        }
    )
    n_contact = float(w.n_contact.mean())
    area = n_contact * tr.element_length * tr.width
    Ps = np.array(acc["P"])
    dZs = np.array(acc["dZ"])

    def loaded_mean(cols):
        on = Ps[:, :, cols] > 0
        return float(dZs[:, :, cols][on].mean()) if on.any() else None

    p_mean = weight / area
    soil = sinfo["soil"]
    z_b = bekker_sinkage(p_mean, soil.kc, soil.kphi, soil.n, tr.width)
    bearing = float(w.bearing_area_m2.mean())
    z_bear = bekker_sinkage(weight / bearing, soil.kc, soil.kphi, soil.n, tr.width)
    summary = {
        "rig": "sinkage",
        "terrain": setup.terrain.name,
        "soil": _soil_dict(soil),
        "grousers": bool(grousers),
        "mean_sinkage_m": float(w.mean_sinkage_m.mean()),
        "bekker_sinkage_m": z_b,
        "mean_pressure_pa": p_mean,
        "max_sinkage_m": float(w.max_sinkage_m.mean()),
        "mean_base_sinkage_m": loaded_mean([0, 1]),
        "mean_grouser_tip_sinkage_m": loaded_mean([2, 3]),
        "n_elements_in_contact": n_contact,
        "contact_area_m2": area,
        "contact_length_m": float(w.contact_length_m.mean()),
        "bearing_area_m2": bearing,
        "bearing_pressure_pa": weight / bearing,
        "bekker_sinkage_bearing_area_m": z_bear,
        "supported_load_n": float(w.supported_load_n.mean()),
        "weight_n": weight,
        "mass_kg": mass,
        "k_eq_pa_m_n": soil.kc / tr.width + soil.kphi,
        "definitions": {
            "mean_sinkage_m": "mean over the elements in contact (any point with P > 0) of the soil sinkage "
            "of their deepest point (grouser tip if the element carries one), window mean",
            "mean_pressure_pa": "weight / (elements in contact x element length x track width)",
            "bekker_sinkage_m": "(p / (kc/b + kphi))^(1/n) with p = mean_pressure_pa, b = track width",
            "bekker_sinkage_bearing_area_m": "the same for p = weight / bearing area (loaded points' areas)",
            "mean_base_sinkage_m / mean_grouser_tip_sinkage_m": "mean soil sinkage of the loaded base "
            "(rubber) points / grouser-tip points over the window (None: no such point loaded)",
        },
        "window_s": [w0, t_end],
        "rig_parameters": rig.as_dict(),
        "wall_time_s": time.perf_counter() - wall0,
        "real_time_factor": res.info["real_time_factor"],
    }
    info = {"overrides": sinfo["overrides"], "parameter_files": [str(p) for p in setup.files]}
    return RigResult("sinkage", summary, df, table, info)


# ---------------------------------------------------------------------------------------------------------
# Steady turning
# ---------------------------------------------------------------------------------------------------------


def _circle_fit(x: np.ndarray, y: np.ndarray) -> float:
    """Radius of the least-squares circle through points (Kasa fit) [m]; nan if degenerate."""
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx * cx + cy * cy
    return float(math.sqrt(r2)) if r2 > 0 else math.nan


def run_turning(
    rig: RigSpec,
    terrain: str | None = None,
    sprocket_speeds: tuple[float, float] | None = None,
    overrides=(),
    data_dir: Path | None = None,
    progress: Progress | None = None,
) -> RigResult:
    """Steady turning at fixed sprocket speeds beside the no-slip kinematics.

    Args:
        sprocket_speeds: (right, left) [rad/s], positive forward (None: the rig's).

    Returns:
        RigResult: summary {"yaw_rate", "no_slip_yaw_rate", "radius_m", "side_slip_m_s", ...}, series
        (signals with the lateral velocity).
    """
    wr, wl = rig.sprocket_speeds if sprocket_speeds is None else sprocket_speeds
    for name, v in (("right", wr), ("left", wl)):
        if not (isinstance(v, int | float) and math.isfinite(v) and abs(v) <= 100.0):
            raise RigError(
                f"sprocket speed {name} = {v!r}: must be a finite number with |speed| <= 100 rad/s"
            )
    t0, t1 = rig.settle_s, rig.settle_s + rig.ramp_s
    w0 = t1 + rig.transient_s
    t_end = w0 + rig.window_s
    wall0 = time.perf_counter()
    speeds = (_ramp(t0, t1, wr, t_end), _ramp(t0, t1, wl, t_end))
    setup, sinfo = rig_setup(rig, terrain, True, t_end, speeds, overrides, check_level=False)
    _model, res = _simulate(setup, data_dir, None, None, progress, label="turning")
    s = res.signals.copy()
    s["v_lateral"] = -np.sin(s.yaw) * s.vx + np.cos(s.yaw) * s.vy
    w = _window(s, w0, t_end)
    r = pitch_radius(setup)
    gauge = setup.vehicle.chassis.track_gauge
    v_kin, w_kin, r_kin = kinematic_turn(wr, wl, r, gauge)
    yaw_rate = float(w.yaw_rate.mean())
    v_fwd = float(w.v_forward.mean())
    v_lat = float(w.v_lateral.mean())
    radius = v_fwd / yaw_rate if abs(yaw_rate) > 1e-9 else math.inf
    wr_m, wl_m = float(w.sprocket_right.mean()), float(w.sprocket_left.mean())

    def track_slip(omega, sign):
        vt = omega * r
        return 1.0 - (v_fwd + sign * yaw_rate * gauge / 2.0) / vt if abs(vt) > 1e-9 else math.nan

    def finite(x):
        return x if math.isfinite(x) else None

    summary = {
        "rig": "turning",
        "terrain": setup.terrain.name,
        "sprocket_speeds_rad_s": [wr, wl],
        "yaw_rate": yaw_rate,
        "no_slip_yaw_rate": w_kin,
        "yaw_rate_ratio": yaw_rate / w_kin if w_kin else None,
        "radius_m": finite(radius),
        "no_slip_radius_m": finite(r_kin),
        "radius_circle_fit_m": _circle_fit(w.x.to_numpy(), w.y.to_numpy())
        if abs(yaw_rate) * rig.window_s > 0.5
        else None,
        "side_slip_m_s": v_lat,
        "side_slip_angle_rad": math.atan2(v_lat, v_fwd) if abs(v_fwd) > 1e-6 else None,
        "forward_speed_m_s": v_fwd,
        "no_slip_speed_m_s": v_kin,
        "sprocket_speeds_measured_rad_s": [wr_m, wl_m],
        "track_slip_right": finite(track_slip(wr_m, 1.0)),
        "track_slip_left": finite(track_slip(wl_m, -1.0)),
        "yaw_rate_std": float(w.yaw_rate.std()),
        "pitch_radius_m": r,
        "track_gauge_m": gauge,
        "definitions": {
            "yaw_rate": "window mean of the chassis yaw rate [rad/s]",
            "radius_m": "window-mean forward speed of RP / window-mean yaw rate [m]",
            "side_slip_m_s": "window mean of the RP velocity along the chassis y (left) axis [m/s]",
            "track_slip_right/left": "1 - (V +- yaw_rate B/2) / (omega_measured r)",
        },
        "window_s": [w0, t_end],
        "rig_parameters": rig.as_dict(),
        "wall_time_s": time.perf_counter() - wall0,
        "real_time_factor": res.info["real_time_factor"],
    }
    cols = [
        "t",
        "x",
        "y",
        "z",
        "yaw",
        "yaw_rate",
        "v_forward",
        "v_lateral",
        "pitch",
        "roll",
        "sprocket_ref_right",
        "sprocket_ref_left",
        "sprocket_right",
        "sprocket_left",
    ]
    info = {"overrides": sinfo["overrides"], "parameter_files": [str(p) for p in setup.files]}
    return RigResult("turning", summary, s[cols], None, info)
