"""Terrain, solver and experiment specifications (project frame, SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker.forces import soil_laws
from bunker.limits import MAX_STOP_TIME_S
from bunker.spec._reader import Section, SpecError

SOIL_KEYS = soil_laws.PARAMETERS
"""Order of the soil parameter vector used by the force laws (docs/model.md §9.2; defined once in
:mod:`bunker.forces.soil_laws`)."""


@dataclass(frozen=True)
class SoilSpec:
    """Soil parameters at a contact point (docs/model.md §9.2; units as the authors' code).

    Attributes:
        name: soil set name.
        mu: friction cap [-]; kc [N/m^(n+1)]; kphi [N/m^(n+2)]; kv [Pa s/m]; n [-]; c [Pa];
        tanphi: tangent of the internal friction angle [-]; K: Janosi shear modulus [m]; gamma_s [N/m^3].
        law: the soil law (YAML ``law``, :data:`bunker.forces.soil_laws.LAW_NAMES`; default the authors'
            ``bekker_rubber``).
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
    law: str = soil_laws.DEFAULT_LAW

    def vector(self) -> np.ndarray:
        """The kernel's soil-table row: the parameters in SOIL_KEYS order, then the law's code
        (:data:`bunker.forces.soil_laws.COLUMNS`)."""
        return np.array([*(getattr(self, k) for k in SOIL_KEYS), soil_laws.law_code(self.law)], dtype=float)


@dataclass(frozen=True)
class TerrainSpec:
    """A terrain: elevation z = f(x, y) and soil per point (project world frame W, z up; SI units).

    The rectangular area is meshed into (nu - 1) x (nv - 1) faces (docs/model.md §9.1); vertex (i, j) is at
    x_i = x_min + i (x_max - x_min)/(nu - 1), y_j = y_min + j (y_max - y_min)/(nv - 1). Face (i, j) is
    x_i < x <= x_{i+1}, y_j <= y < y_{j+1} (the authors' half-open (Offset, Offset + Length] in x and z
    seen through y = -z); see :mod:`bunker.forces.surface` for the evaluation.

    Attributes:
        name: terrain name; source: file; description: free text.
        kind: "flat" (z = 0), "step" (Fig 21), "plane", "sinusoid" (analytic, see
            :data:`bunker.forces.surface.FUNCTION_PARAMS`) or "grid" (bicubic Hermite patches, zero twist).
        area: (x_min, x_max, y_min, y_max) [m].
        nu, nv: vertices along x and y (>= 2).
        soils: the distinct soils of the faces (first appearance, faces row-major), then the soil outside
            the area as the last entry (always its own entry).
        face_soil: (nv - 1, nu - 1) int array, index into ``soils`` of face (i, j) at ``[j, i]``.
        params: analytic function parameters in FUNCTION_PARAMS[kind] order [m, 1/m, rad, -]; () otherwise.
        extent: "area" (the function inside the area, z = 0 outside) or "global" (everywhere; soils still
            per face and outside); always "area" for flat and grid.
        heights, slopes_x, slopes_y: grid kind: (nv, nu) vertex heights z [m] and slopes dz/dx, dz/dy [-]
            (``[j, i]`` at (x_i, y_j)); None otherwise.
        grid_source: how the grid was given ("inline", "file <name>", "function <kind>") and, for each
            slope, "given", "central differences" or "exact"; "" for analytic kinds.
        files: data files read besides the YAML (grid arrays).
    """

    name: str
    source: str
    description: str
    kind: str
    area: tuple[float, float, float, float]
    nu: int
    nv: int
    soils: tuple[SoilSpec, ...]
    face_soil: np.ndarray
    params: tuple[float, ...] = ()
    extent: str = "area"
    heights: np.ndarray | None = None
    slopes_x: np.ndarray | None = None
    slopes_y: np.ndarray | None = None
    grid_source: str = ""
    files: tuple[str, ...] = ()

    @property
    def soil_outside(self) -> SoilSpec:
        """The soil outside the area."""
        return self.soils[-1]

    @property
    def soil_inside(self) -> SoilSpec:
        """The area's soil (of its first face (0, 0) when the faces differ; see ``face_soil``)."""
        return self.soils[int(self.face_soil[0, 0])]

    @property
    def soil_names(self) -> tuple[str, ...]:
        """Names of ``soils`` (row order of the kernel's soil table)."""
        return tuple(s.name for s in self.soils)

    @property
    def xs(self) -> np.ndarray:
        """Vertex x coordinates x_i [m], shape (nu,)."""
        return np.linspace(self.area[0], self.area[1], self.nu)

    @property
    def ys(self) -> np.ndarray:
        """Vertex y coordinates y_j [m], shape (nv,)."""
        return np.linspace(self.area[2], self.area[3], self.nv)

    def _step(self, k: int) -> float | None:
        return self.params[k] if self.kind == "step" else None

    @property
    def step_height(self) -> float | None:
        """Step height h [m] (kind "step"; None otherwise)."""
        return self._step(0)

    @property
    def step_x(self) -> float | None:
        """Step edge position x0 [m] (kind "step"; None otherwise)."""
        return self._step(1)

    @property
    def step_sharpness(self) -> float | None:
        """Step sharpness s [1/m] (kind "step"; None otherwise)."""
        return self._step(2)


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
        jacobian_update_per_step: modified Newton starts every step with a fresh Jacobian.
        connectors: "exudyn" (one Exudyn connector per bushing, chain and cart stop) or "kernel" (all
            in one compiled object with an exact Jacobian, :mod:`bunker.model.connectors`).
        settle_time: pre-roll of the settled start: simulated time at zero input before t = 0 [s]
            (docs/model.md §11.1).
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
    jacobian_update_per_step: bool
    settle_time: float
    connectors: str = "exudyn"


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
        sinkage_sensor: 0-based index of the track element whose grouser sinkage is recorded (both
            tracks; ``signals.csv`` columns ``sinkage_grouser13_left/right`` for the paper's element 13),
            on the published layout of :data:`SENSOR_LAYOUT_ELEMENTS` elements whatever the simulated
            ``vehicle.track.n_elements``: a run maps it to the element carrying the same piece of the
            belt (:func:`bunker.sim.run.sinkage_element`, docs/model.md §6.7).
        report: how the report shows the run (figure layout, sinkage plot, the paper's TIC values).
        initial_state: how a run starts (:data:`INITIAL_STATES`): ``settled`` (default: in static
            equilibrium on its terrain at the start pose, from a pre-roll at zero input,
            :mod:`bunker.sim.settle`, docs/model.md §11.1) or ``layout`` (the initial layout, released
            1.5 mm above the ground, docs/model.md §11).
        solver_overrides: (key, value) pairs of the solver file this experiment changes (its
            ``solver_overrides`` mapping, e.g. ``step_size_s`` for the step climb), applied before the
            ``solver.`` overrides of a run, which win (docs/model.md §14.14).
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
    sinkage_sensor: int
    report: ReportSpec
    initial_state: str = "settled"
    solver_overrides: tuple = ()


SENSOR_LAYOUT_ELEMENTS = 80
"""Elements per track of the published layout, on which ``sinkage_sensor_element`` counts (docs/model.md
§6.7)."""

INITIAL_STATES = ("settled", "layout")
"""Valid ``initial_state`` of an experiment: ``settled`` (static equilibrium on the terrain at the start
pose, docs/model.md §11.1) or ``layout`` (the initial layout of docs/model.md §11)."""

PANEL_SETS = ("standard", "step")
"""Valid ``report.panels`` of an experiment file: ``standard`` = the trajectory seen from above and the
yaw, vx, vy, speed and yaw-rate panels (paper Figs 15, 16, 18, 20); ``step`` = the path seen from the
side and the pitch-rate, pitch and longitudinal-acceleration panels (Fig 21). :mod:`bunker.viz.panels`
defines the panels of each set."""


@dataclass(frozen=True)
class PaperTic:
    """One TIC value the paper publishes for an experiment.

    Attributes:
        signal: the ``signals.csv`` column it compares (``long_accel`` is the simulation's ``imu_ax``).
        label: the quantity as the paper's caption names it.
        value: the TIC [-] (paper eq. 6).
    """

    signal: str
    label: str
    value: float


@dataclass(frozen=True)
class ReportSpec:
    """How the report shows an experiment (the ``report`` section of its file; every key optional).

    Attributes:
        figure: the paper figure the experiment reproduces (shown in the figure's title), or None.
        panels: the time-series panel set, one of :data:`PANEL_SETS` (default ``standard``).
        sinkage_plot: whether the run also gets the grouser-sinkage figure (paper Fig 19).
        description: one line for the table of the paper's TIC values ("" when it has none).
        paper_tic: the TIC values the paper publishes for this experiment (empty: none), in file order.
    """

    figure: int | None = None
    panels: str = "standard"
    sinkage_plot: bool = False
    description: str = ""
    paper_tic: tuple[PaperTic, ...] = ()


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
        law=s.str("law", soil_laws.DEFAULT_LAW, choices=soil_laws.LAW_NAMES),
    )
    s.done()
    if soil.kc <= 0 and soil.kphi <= 0:
        raise SpecError(f"{source}: {name}: kc and kphi cannot both be zero (no bearing capacity)")
    return soil


SURFACE_KINDS = ("flat", "step", "plane", "sinusoid", "grid")
"""Valid ``surface.kind`` values of a terrain file."""

_GRID_ARRAYS = ("heights_m", "slopes_x", "slopes_y")
_MAX_VERTICES = 1_000_000


def _function_params(sec: Section, kind: str) -> tuple[float, ...]:
    """Parameters of an analytic surface in FUNCTION_PARAMS[kind] order."""
    if kind == "step":
        return (
            sec.float("height_m", min=-2.0, max=2.0),
            sec.float("x_m"),
            sec.float("sharpness_1_m", positive=True),
        )
    if kind == "plane":
        return (
            sec.float("height_m", 0.0, min=-100.0, max=100.0),
            sec.float("x_m", 0.0),
            sec.float("y_m", 0.0),
            sec.float("slope_x", 0.0, min=-2.0, max=2.0),
            sec.float("slope_y", 0.0, min=-2.0, max=2.0),
        )
    out = [sec.float("offset_m", 0.0, min=-100.0, max=100.0)]
    for ax in ("x", "y"):
        amp = sec.float(f"amplitude_{ax}_m", 0.0, min=-2.0, max=2.0)
        wl = sec.float(f"wavelength_{ax}_m", ... if amp != 0.0 else 1.0, positive=True)
        out += [amp, wl, sec.float(f"phase_{ax}_rad", 0.0)]
    return tuple(out)


def _grid_array(value, where: str, shape: tuple[int, int]) -> np.ndarray:
    """A (nv, nu) array of finite numbers from a nested YAML list or a loaded array."""
    nv, nu = shape
    if isinstance(value, np.ndarray):
        a = value
        if a.dtype.kind not in "fiu":
            raise SpecError(f"{where} must hold numbers, got dtype {a.dtype}")
    else:
        if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
            raise SpecError(
                f"{where} must be a list of {nv} rows (along y) of {nu} numbers (along x), got {value!r}"
            )
        if len(value) != nv:
            raise SpecError(f"{where} must have nv = {nv} rows (along y), got {len(value)}")
        for j, r in enumerate(value):
            if len(r) != nu:
                raise SpecError(f"{where}: row {j} has {len(r)} entries, expected nu = {nu} (along x)")
            for i, v in enumerate(r):
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise SpecError(f"{where}[{j}][{i}] must be a number, got {v!r}")
        a = np.array(value, dtype=float)
    if a.ndim != 2 or a.shape != (nv, nu):
        raise SpecError(f"{where} must have shape (nv, nu) = ({nv}, {nu}) (rows along y), got {a.shape}")
    a = a.astype(float)
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        j, i = bad[0]
        raise SpecError(f"{where}[{j}][{i}] must be finite, got {float(a[j, i])!r}")
    return a


def _grid_file(surf: Section, shape: tuple[int, int]) -> tuple[dict[str, np.ndarray], Path]:
    """Arrays of a grid file next to the terrain YAML.

    ``.npz``: heights_m and optionally slopes_x, slopes_y; ``.csv``: heights only (nv rows of nu values).
    """
    fname = surf.str("file")
    where = f"{surf.source}: {surf._name('file')}"
    rel = Path(fname)
    if rel.is_absolute() or ".." in rel.parts or rel.suffix not in (".npz", ".csv"):
        raise SpecError(f"{where} = {fname!r} must be a .npz or .csv file name relative to the terrain file")
    path = Path(surf.source).parent / rel
    if not path.is_file():
        raise SpecError(f"{where} = {fname!r}: file {path} not found")
    try:
        if rel.suffix == ".npz":
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: np.asarray(npz[k]) for k in npz.files}
        else:
            arrays = {"heights_m": np.loadtxt(path, delimiter=",", comments="#", ndmin=2)}
    except (ValueError, OSError) as exc:
        raise SpecError(f"{where}: cannot read {path} ({exc})") from None
    unknown = sorted(set(arrays) - set(_GRID_ARRAYS))
    if unknown or "heights_m" not in arrays:
        raise SpecError(
            f"{where}: {path} must hold the array heights_m and optionally slopes_x, slopes_y; "
            f"got {sorted(arrays)}"
        )
    return {k: _grid_array(v, f"{path}: {k}", shape) for k, v in arrays.items()}, path


def _central_slopes(h: np.ndarray, dx: float, dy: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex slopes dz/dx, dz/dy [-] by central differences (one-sided first order at the area's edges)."""
    return np.gradient(h, dx, axis=1), np.gradient(h, dy, axis=0)


def _grid(surf: Section, area: tuple[float, ...], nu: int, nv: int) -> dict:
    """Heights and slopes of a grid surface from exactly one of heights_m, file, function."""
    given = [k for k in ("heights_m", "file", "function") if surf.has(k)]
    if len(given) != 1:
        raise SpecError(
            f"{surf.source}: {surf._name('')} (kind grid) needs exactly one of heights_m, file, function; "
            f"got {given or 'none'}"
        )
    xs = np.linspace(area[0], area[1], nu)
    ys = np.linspace(area[2], area[3], nv)
    files: tuple[str, ...] = ()
    if given[0] == "function":
        fs = surf.section("function")
        fkind = fs.str("kind", choices=("step", "plane", "sinusoid"))
        params = _function_params(fs, fkind)
        fs.done()
        from bunker.forces.surface import sample_function

        gx, gy = np.meshgrid(xs, ys)
        h, sx, sy = sample_function(fkind, params, gx, gy)
        return dict(
            heights=h, slopes_x=sx, slopes_y=sy, grid_source=f"function {fkind}; slopes exact", files=()
        )
    if given[0] == "file":
        arrays, path = _grid_file(surf, (nv, nu))
        files = (str(path),)
        origin = f"file {path.name}"
    else:
        arrays = {
            "heights_m": _grid_array(
                surf.raw("heights_m"), f"{surf.source}: {surf._name('heights_m')}", (nv, nu)
            )
        }
        for k in ("slopes_x", "slopes_y"):
            if surf.has(k):
                arrays[k] = _grid_array(surf.raw(k), f"{surf.source}: {surf._name(k)}", (nv, nu))
        origin = "inline"
    h = arrays["heights_m"]
    cx, cy = _central_slopes(h, (area[1] - area[0]) / (nu - 1), (area[3] - area[2]) / (nv - 1))
    sx = arrays.get("slopes_x", cx)
    sy = arrays.get("slopes_y", cy)
    how = [f"{k} {'given' if k in arrays else 'central differences'}" for k in ("slopes_x", "slopes_y")]
    return dict(heights=h, slopes_x=sx, slopes_y=sy, grid_source=f"{origin}; {', '.join(how)}", files=files)


def _face_soils(t: Section, nu: int, nv: int, soils: dict, soils_source: str):
    """(soils tuple, face_soil rows) from soil_inside or soil_faces, and soil_outside (last row)."""
    cache: dict[str, SoilSpec] = {}

    def soil(sname, where: str) -> SoilSpec:
        if not isinstance(sname, str) or sname not in soils:
            raise SpecError(
                f"{t.source}: {where} = {sname!r} is not a soil of {soils_source}; valid: {', '.join(soils)}"
            )
        if sname not in cache:
            cache[sname] = build_soil(sname, soils[sname], soils_source)
        return cache[sname]

    if t.has("soil_inside") == t.has("soil_faces"):
        raise SpecError(f"{t.source}: give exactly one of soil_inside (every face) or soil_faces (per face)")
    nfy, nfx = nv - 1, nu - 1
    if t.has("soil_inside"):
        names = [[t.str("soil_inside")] * nfx for _ in range(nfy)]
        wheres = [["soil_inside"] * nfx for _ in range(nfy)]
    else:
        names = t.raw("soil_faces")
        shape_ok = (
            isinstance(names, list)
            and len(names) == nfy
            and all(isinstance(r, list) and len(r) == nfx for r in names)
        )
        if not shape_ok:
            got = [len(r) if isinstance(r, list) else r for r in names] if isinstance(names, list) else names
            raise SpecError(
                f"{t.source}: soil_faces must be (nv - 1) = {nfy} rows (along y) of (nu - 1) = {nfx} "
                f"soil names (along x); got {got!r} (row lengths)"
            )
        wheres = [[f"soil_faces[{j}][{i}]" for i in range(nfx)] for j in range(nfy)]
    order: list[SoilSpec] = []
    rows = np.zeros((nfy, nfx), dtype=np.int64)
    for j in range(nfy):
        for i in range(nfx):
            s = soil(names[j][i], wheres[j][i])
            if s not in order:
                order.append(s)
            rows[j, i] = order.index(s)
    order.append(soil(t.str("soil_outside"), "soil_outside"))
    return tuple(order), rows


def build_terrain(name: str, data: dict, source: str, soils: dict, soils_source: str) -> TerrainSpec:
    """Validate a terrain file (format in ``params/terrain/README.md``) into a :class:`TerrainSpec`.

    Raises:
        SpecError: naming the file, key and value (unknown keys, bad shapes, non-finite heights,
            unknown soils, soils missing keys in soils.yaml, nu/nv < 2, non-positive lengths).
    """
    t = Section(data, source)
    t.str("frame", choices=("project_z_up",))
    desc = t.str("description", "")
    area_s = t.section("area")
    xr = area_s.vector("x_m", 2)
    yr = area_s.vector("y_m", 2)
    nu = area_s.int("nu", 2, min=2, max=_MAX_VERTICES)
    nv = area_s.int("nv", 2, min=2, max=_MAX_VERTICES)
    area_s.done()
    for key, r in (("x_m", xr), ("y_m", yr)):
        if not r[1] > r[0]:
            raise SpecError(
                f"{source}: area.{key} = {list(r)}: the length {r[1] - r[0]!r} m must be > 0 "
                "(give [min, max])"
            )
    if nu * nv > _MAX_VERTICES:
        raise SpecError(f"{source}: area.nu * area.nv = {nu * nv} vertices, at most {_MAX_VERTICES}")
    area = (xr[0], xr[1], yr[0], yr[1])
    surf = t.section("surface")
    kind = surf.str("kind", choices=SURFACE_KINDS)
    extra: dict = {}
    if kind in ("step", "plane", "sinusoid"):
        extra["params"] = _function_params(surf, kind)
        extra["extent"] = surf.str("extent", "area", choices=("area", "global"))
    elif kind == "grid":
        extra = _grid(surf, area, nu, nv)
        for k in ("heights", "slopes_x", "slopes_y"):
            extra[k] = np.ascontiguousarray(extra[k], dtype=float)
            extra[k].setflags(write=False)
    surf.done()
    soil_set, rows = _face_soils(t, nu, nv, soils, soils_source)
    rows.setflags(write=False)
    t.done()
    return TerrainSpec(
        name=name,
        source=source,
        description=desc,
        kind=kind,
        area=area,
        nu=nu,
        nv=nv,
        soils=soil_set,
        face_soil=rows,
        **extra,
    )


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
        jacobian_update_per_step=nw.bool("jacobian_update_per_step"),
        settle_time=s.float("settle_time_s", positive=True, max=10.0),
        connectors=s.str("connectors", "exudyn", choices=("exudyn", "kernel")),
    )
    nw.done()
    s.done()
    if spec.minimum_step_size > spec.step_size:
        raise SpecError(
            f"{source}: minimum_step_size_s {spec.minimum_step_size} > step_size_s {spec.step_size}"
        )
    return spec


@dataclass(frozen=True)
class ReducedSpec:
    """Integration settings of the reduced mode (``params/reduced/<name>.yaml``, :mod:`bunker.reduced`).

    Attributes:
        source: the file.
        step_size: largest implicit-Euler step [s] (the first step, and the step when the error allows).
        min_step_size: smallest step [s]: step_size / 2^k, >= the terrain law's rate delay; equal to
            step_size for a fixed step.
        error_velocity, error_angular: tolerances of the local error estimate per step [m/s], [rad/s].
        max_iterations: Newton iterations per step before the run fails.
        iterations_before_refresh: Newton iterations with one iteration matrix before it is refreshed.
        tolerance_velocity, tolerance_angular: accept when the Newton correction is below both
            [m/s], [rad/s].
        fd_velocity, fd_angular: forward-difference steps of the 6 x 6 iteration matrix [m/s], [rad/s].
        belt_path: "settled" (the full model's loaded track shape at rest) or "layout" (the initial one).
        settle_time: simulated rest time of the settling run [s].
        settle_experiment: the experiment whose set-up (floor, start pose, rest phase) the settling
            run uses.
        broyden: rank-one (Broyden) updates of the iteration matrix between Newton iterations.
        start_settle_time: pre-roll of the settled start at zero input [s] (docs/model.md §11.1).
        start_tolerance_velocity, start_tolerance_angular: Newton tolerances of that pre-roll [m/s],
            [rad/s] (tighter than the run's: they converge to the equilibrium instead of a limit cycle).
    """

    source: str
    step_size: float
    min_step_size: float
    error_velocity: float
    error_angular: float
    max_iterations: int
    iterations_before_refresh: int
    tolerance_velocity: float
    tolerance_angular: float
    fd_velocity: float
    fd_angular: float
    belt_path: str
    settle_time: float
    broyden: bool
    settle_experiment: str
    start_settle_time: float
    start_tolerance_velocity: float
    start_tolerance_angular: float


def build_reduced(data: dict, source: str) -> ReducedSpec:
    s = Section(data, source)
    nw = s.section("newton")
    er = s.section("error_tolerance")
    st = s.section("settled_start")
    spec = ReducedSpec(
        source=source,
        step_size=s.float("step_size_s", positive=True, max=0.02),
        min_step_size=s.float("min_step_size_s", positive=True, max=0.02),
        error_velocity=er.float("velocity_m_s", positive=True, max=1.0),
        error_angular=er.float("angular_rad_s", positive=True, max=1.0),
        max_iterations=nw.int("max_iterations", min=1, max=1000),
        iterations_before_refresh=nw.int("iterations_before_refresh", min=1, max=1000),
        tolerance_velocity=nw.float("tolerance_velocity_m_s", positive=True, max=1.0),
        tolerance_angular=nw.float("tolerance_angular_rad_s", positive=True, max=1.0),
        fd_velocity=nw.float("fd_velocity_m_s", positive=True, max=0.1),
        fd_angular=nw.float("fd_angular_rad_s", positive=True, max=0.1),
        belt_path=s.str("belt_path", choices=("settled", "layout")),
        settle_time=s.float("settle_time_s", positive=True, max=4.0),
        broyden=nw.bool("broyden"),
        settle_experiment=s.str("settle_experiment"),
        start_settle_time=st.float("time_s", positive=True, max=10.0),
        start_tolerance_velocity=st.float("newton_tolerance_velocity_m_s", positive=True, max=1.0),
        start_tolerance_angular=st.float("newton_tolerance_angular_rad_s", positive=True, max=1.0),
    )
    ratio = spec.step_size / spec.min_step_size
    levels = round(math.log2(ratio)) if ratio >= 1 else -1
    if levels < 0 or abs(ratio - 2.0**levels) > 1e-9 * ratio:
        raise SpecError(
            f"{source}: min_step_size_s = {spec.min_step_size} must be step_size_s = {spec.step_size} "
            "divided by a power of 2 (1, 2, 4, ...)"
        )
    nw.done()
    er.done()
    st.done()
    s.done()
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
            or any(
                isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) for v in pair
            )
        ):
            raise SpecError(
                f"{sec.source}: {sec._name(key)}[{i}] must be a [t, value] pair of numbers, got {pair!r}"
            )
        arr.append((float(pair[0]), float(pair[1])))
    a = np.array(arr)
    if np.any(np.diff(a[:, 0]) < 0):
        raise SpecError(
            f"{sec.source}: {sec._name(key)}: times must be non-decreasing, got {a[:, 0].tolist()}"
        )
    return a


def _solver_overrides(e: Section, source: str) -> tuple:
    """The optional ``solver_overrides`` mapping of an experiment file as (key, value) pairs.

    Raises:
        SpecError: not a mapping of solver keys to numbers, booleans or strings.
    """
    raw = e.raw("solver_overrides", {})
    if not isinstance(raw, dict) or not all(
        isinstance(k, str) and isinstance(v, int | float | bool | str) for k, v in raw.items()
    ):
        raise SpecError(
            f"{source}: solver_overrides must map keys of the solver file (e.g. step_size_s) to values, "
            f"got {raw!r}"
        )
    return tuple(raw.items())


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
    report = _report(e, source)
    spec = ExperimentSpec(
        name=e.str("name"),
        description=e.str("description", ""),
        source=source,
        vehicle=e.str("vehicle"),
        terrain=e.str("terrain"),
        solver=e.str("solver"),
        start_rp=start,
        yaw=yaw,
        stop_time=e.float("stop_time_s", positive=True, max=MAX_STOP_TIME_S),
        output_interval=e.float("output_interval_s", positive=True, max=1.0),
        recorded_file=recorded_file,
        commanded=commanded,
        sinkage_sensor=e.int("sinkage_sensor_element", min=0),
        report=report,
        initial_state=e.str("initial_state", "settled", choices=INITIAL_STATES),
        solver_overrides=_solver_overrides(e, source),
    )
    e.done()
    if Path(source).stem != spec.name:
        raise SpecError(f"{source}: name {spec.name!r} does not match the file name {Path(source).stem!r}")
    return spec


def _report(e: Section, source: str) -> ReportSpec:
    """The optional ``report`` section of an experiment file (:class:`ReportSpec`)."""
    from bunker.columns import COLUMNS

    if not e.has("report"):
        return ReportSpec()
    r = e.section("report")
    figure = r.raw("figure", None)
    if figure is not None:
        figure = r.int("figure", min=1)
    tics = []
    if r.has("paper_tic"):
        table = r.section("paper_tic")
        for signal in list(table.data):
            if signal not in COLUMNS:
                raise SpecError(
                    f"{source}: report.paper_tic.{signal}: unknown signal; valid: {', '.join(COLUMNS)}"
                )
            one = table.section(signal)
            tics.append(PaperTic(signal, one.str("label"), one.float("value", min=0.0, max=1.0)))
            one.done()
        table.done()
    spec = ReportSpec(
        figure=figure,
        panels=r.str("panels", "standard", choices=PANEL_SETS),
        sinkage_plot=r.bool("sinkage_plot", False),
        description=r.str("description", ""),
        paper_tic=tuple(tics),
    )
    r.done()
    return spec
