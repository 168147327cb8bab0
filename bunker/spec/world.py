"""Terrain, solver and experiment specifications (project frame, SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker.spec._reader import Section, SpecError

SOIL_KEYS = ("mu", "kc", "kphi", "kv", "n", "c", "tanphi", "K", "gamma_s")
"""Order of the soil parameter vector used by the force laws (MODEL.md §9.2)."""


@dataclass(frozen=True)
class SoilSpec:
    """Soil parameters at a contact point (MODEL.md §9.2; units as the authors' code).

    Attributes:
        name: soil set name.
        mu: friction cap [-]; kc [N/m^(n+1)]; kphi [N/m^(n+2)]; kv [Pa s/m]; n [-]; c [Pa];
        tanphi: tangent of the internal friction angle [-]; K: Janosi shear modulus [m]; gamma_s [N/m^3].
    """

    name: str
    mu: float
    kc: float
    kphi: float
    kv: float
    n: float
    c: float
    tanphi: float
    K: float
    gamma_s: float

    def vector(self) -> np.ndarray:
        """The parameters in SOIL_KEYS order."""
        return np.array([getattr(self, k) for k in SOIL_KEYS])


@dataclass(frozen=True)
class TerrainSpec:
    """A terrain: elevation z = f(x, y) and soil per point (project world frame, z up).

    Attributes:
        name: terrain name; source: file.
        kind: "flat" or "step".
        area: (x_min, x_max, y_min, y_max) [m] of the soil area.
        soil_inside, soil_outside: soils in and outside the area.
        step_height, step_x, step_sharpness: step surface (kind "step"): z = h (tanh(s (x - x0)) + 1)/2
            inside the area [m, m, 1/m].
    """

    name: str
    source: str
    description: str
    kind: str
    area: tuple[float, float, float, float]
    soil_inside: SoilSpec
    soil_outside: SoilSpec
    step_height: float = 0.0
    step_x: float = 0.0
    step_sharpness: float = 1.0


@dataclass(frozen=True)
class SolverSpec:
    """Time-integration settings (Exudyn implicit solver).

    Attributes:
        integrator: "generalized_alpha" or "trapezoidal_index2".
        spectral_radius: rho_inf of generalized-alpha [-].
        step_size: [s]; minimum_step_size: [s]; adaptive_step: reduce the step on Newton failure.
        relative_tolerance, absolute_tolerance: Newton tolerances.
        modified_newton, contractivity, max_modified_iterations, max_iterations: Newton controls.
        threads: Exudyn threads; exudyn_fast: use the AVX2 module without range checks.
        reuse_pattern: let the sparse LU reuse the analysed pattern of the previous factorisation.
    """

    source: str
    integrator: str
    spectral_radius: float
    step_size: float
    minimum_step_size: float
    adaptive_step: bool
    relative_tolerance: float
    absolute_tolerance: float
    modified_newton: bool
    contractivity: float
    max_modified_iterations: int
    max_iterations: int
    threads: int
    exudyn_fast: bool
    reuse_pattern: bool


@dataclass(frozen=True)
class CommandedInputs:
    """Commanded profiles: piecewise-linear breakpoints (t [s], value); equal times make a step.

    Exactly one of (V, omega) or (sprocket_right, sprocket_left) is given.

    Attributes:
        V: forward speed [m/s]; omega: yaw rate [rad/s]; sprocket_right/left: [rad/s], positive forward.
        wheel_radius, track_base: firmware mapping omega_R,L = (V +- omega B/2)/r [m].
    """

    V: np.ndarray | None
    omega: np.ndarray | None
    sprocket_right: np.ndarray | None
    sprocket_left: np.ndarray | None
    wheel_radius: float
    track_base: float


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: vehicle, terrain, solver, initial pose, inputs and output settings.

    Attributes:
        name, description, source: identification.
        vehicle, terrain, solver: the names of their parameter files.
        start_rp: initial world position of the reference point RP [m] (project frame).
        yaw: initial yaw about world z [rad].
        stop_time: [s]; output_interval: [s].
        recorded_file: name of the recorded sprocket-speed file, or None.
        commanded: the commanded profile (always present, the fallback when the file is absent).
        files: every parameter file the experiment reads (for workflow dependencies).
    """

    name: str
    description: str
    source: str
    vehicle: str
    terrain: str
    solver: str
    start_rp: np.ndarray
    yaw: float
    stop_time: float
    output_interval: float
    recorded_file: str | None
    commanded: CommandedInputs


def build_soil(name: str, data: dict, source: str) -> SoilSpec:
    s = Section(data, source, name)
    n = s.float("n", positive=True, max=3.0)
    soil = SoilSpec(
        name=name,
        mu=s.float("mu", min=0.0, max=5.0),
        kc=s.float("kc", min=0.0),
        kphi=s.float("kphi", min=0.0),
        kv=s.float("kv", min=0.0),
        n=n,
        c=s.float("c", min=0.0),
        tanphi=math.tan(math.radians(s.float("phi_deg", min=0.0, max=89.0))),
        K=s.float("K", positive=True),
        gamma_s=s.float("gamma_s", min=0.0),
    )
    s.done()
    if soil.kc <= 0 and soil.kphi <= 0:
        raise SpecError(f"{source}: {name}: kc and kphi cannot both be zero (no bearing capacity)")
    return soil


def build_terrain(name: str, data: dict, source: str, soils: dict, soils_source: str) -> TerrainSpec:
    t = Section(data, source)
    t.str("frame", choices=("project_z_up",))
    desc = t.str("description", "")
    surf = t.section("surface")
    kind = surf.str("kind", choices=("flat", "step"))
    step = {}
    if kind == "step":
        step = dict(
            step_height=surf.float("height_m", min=-2.0, max=2.0),
            step_x=surf.float("x_m"),
            step_sharpness=surf.float("sharpness_1_m", positive=True),
        )
    surf.done()
    area = t.section("area")
    xr = area.vector("x_m", 2)
    yr = area.vector("y_m", 2)
    area.done()
    if not (xr[0] < xr[1] and yr[0] < yr[1]):
        raise SpecError(f"{source}: area ranges must be increasing, got x_m = {list(xr)}, y_m = {list(yr)}")

    def soil(key: str) -> SoilSpec:
        sname = t.str(key)
        if sname not in soils:
            raise SpecError(f"{source}: {key} = {sname!r} is not a soil of {soils_source}; valid: {', '.join(soils)}")
        return build_soil(sname, soils[sname], soils_source)

    spec = TerrainSpec(
        name=name,
        source=source,
        description=desc,
        kind=kind,
        area=(xr[0], xr[1], yr[0], yr[1]),
        soil_inside=soil("soil_inside"),
        soil_outside=soil("soil_outside"),
        **step,
    )
    t.done()
    return spec


def build_solver(data: dict, source: str) -> SolverSpec:
    s = Section(data, source)
    nw = s.section("newton")
    spec = SolverSpec(
        source=source,
        integrator=s.str("integrator", choices=("generalized_alpha", "trapezoidal_index2")),
        spectral_radius=s.float("spectral_radius", min=0.0, max=1.0),
        step_size=s.float("step_size_s", positive=True, max=0.01),
        minimum_step_size=s.float("minimum_step_size_s", positive=True),
        adaptive_step=s.bool("adaptive_step"),
        relative_tolerance=nw.float("relative_tolerance", positive=True, max=1.0),
        absolute_tolerance=nw.float("absolute_tolerance", positive=True),
        modified_newton=nw.bool("modified_newton"),
        contractivity=nw.float("contractivity", positive=True, max=1.0),
        max_modified_iterations=nw.int("max_modified_iterations", min=1, max=1000),
        max_iterations=nw.int("max_iterations", min=1, max=1000),
        threads=s.int("threads", min=1, max=64),
        exudyn_fast=s.bool("exudyn_fast"),
        reuse_pattern=s.bool("reuse_pattern"),
    )
    nw.done()
    s.done()
    if spec.minimum_step_size > spec.step_size:
        raise SpecError(f"{source}: minimum_step_size_s {spec.minimum_step_size} > step_size_s {spec.step_size}")
    return spec


def _breakpoints(sec: Section, key: str) -> np.ndarray | None:
    if not sec.has(key):
        sec.raw(key, None)
        return None
    raw = sec.raw(key)
    if not isinstance(raw, list) or len(raw) < 1:
        raise SpecError(f"{sec.source}: {sec._name(key)} must be a list of [t, value] pairs, got {raw!r}")
    arr = []
    for i, pair in enumerate(raw):
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or any(isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) for v in pair)
        ):
            raise SpecError(f"{sec.source}: {sec._name(key)}[{i}] must be a [t, value] pair of numbers, got {pair!r}")
        arr.append((float(pair[0]), float(pair[1])))
    a = np.array(arr)
    if np.any(np.diff(a[:, 0]) < 0):
        raise SpecError(f"{sec.source}: {sec._name(key)}: times must be non-decreasing, got {a[:, 0].tolist()}")
    return a


def build_experiment(data: dict, source: str, firmware: dict, firmware_source: str) -> ExperimentSpec:
    from bunker.conventions import from_authors, yaw_from_authors

    e = Section(data, source)
    frame = e.str("frame", choices=("authors_y_up", "project_z_up"))
    start = np.array(e.vector("start_rp_m", 3))
    yaw = e.float("yaw_rad")
    if frame == "authors_y_up":
        start = from_authors(start)
        yaw = yaw_from_authors(yaw)
    inputs = e.section("inputs")
    rec = inputs.section("recorded", None) if inputs.has("recorded") else None
    if not inputs.has("recorded"):
        inputs.raw("recorded", None)
    recorded_file = None
    if rec is not None:
        recorded_file = rec.str("file")
        rec.done()
    cm = inputs.section("commanded")
    fw = Section(firmware, firmware_source)
    commanded = CommandedInputs(
        V=_breakpoints(cm, "V_m_s"),
        omega=_breakpoints(cm, "omega_rad_s"),
        sprocket_right=_breakpoints(cm, "sprocket_right_rad_s"),
        sprocket_left=_breakpoints(cm, "sprocket_left_rad_s"),
        wheel_radius=fw.float("wheel_radius_m", positive=True),
        track_base=fw.float("track_base_m", positive=True),
    )
    fw.done()
    cm.done()
    inputs.done()
    vw = commanded.V is not None and commanded.omega is not None
    sp = commanded.sprocket_right is not None and commanded.sprocket_left is not None
    if vw == sp or (commanded.V is None) != (commanded.omega is None):
        raise SpecError(
            f"{source}: inputs.commanded must give either V_m_s and omega_rad_s, or sprocket_right_rad_s and "
            "sprocket_left_rad_s"
        )
    spec = ExperimentSpec(
        name=e.str("name"),
        description=e.str("description", ""),
        source=source,
        vehicle=e.str("vehicle"),
        terrain=e.str("terrain"),
        solver=e.str("solver"),
        start_rp=start,
        yaw=yaw,
        stop_time=e.float("stop_time_s", positive=True, max=3600.0),
        output_interval=e.float("output_interval_s", positive=True, max=1.0),
        recorded_file=recorded_file,
        commanded=commanded,
    )
    e.done()
    if Path(source).stem != spec.name:
        raise SpecError(f"{source}: name {spec.name!r} does not match the file name {Path(source).stem!r}")
    return spec
