"""Typed, validated parameters loaded from ``params/`` (YAML).

Public entry points: :func:`load_setup` (an experiment with its vehicle, terrain and solver),
:func:`load_vehicle`, :func:`load_terrain`, :func:`load_solver`, :func:`experiment_files`.

Every file is looked up through the parameter layers of :mod:`bunker.spec.layers`: the user directories
(the ``params_dir`` argument of each loader, or ``$BUNKER_PARAMS_DIR``) over the packaged defaults, file by
file. A ``params_dir`` that holds a full copy of the defaults (``init_params_dir``) therefore behaves as it
did when it replaced them; one that holds a single file adds or replaces just that file.
:func:`params_layers`, :func:`init_params_dir` and :func:`catalog` are the entry points for the CLI's
``--params-dir``, ``init`` and ``describe``; :attr:`Setup.sources` and :meth:`Setup.params_info` say which
files a setup read and which layer each came from.
Overrides are ``"<path>=value"`` strings with a parameter path of :mod:`bunker.spec.paths`: a section
(``experiment``, ``firmware``, ``vehicle`` with ``vehicle.track_layout``, ``terrain`` with
``terrain.soils.<soil>``, ``solver``, ``reduced``, ``sensors.<sensor>``) and the dotted key in its file,
list entries as ``key[i]`` (``terrain.soils.sandy_loam.phi_deg=25``, ``vehicle.chassis.com_m[1]=0.13``).
An unknown path is an error naming the file it would address, the valid keys and the close matches. An
``"@<file>"`` entry is an override file (:func:`read_override_file`), expanded in its place.
:func:`parameter_paths` lists every number of an experiment's setup with its path, :func:`parameter_value`
reads one (docs/parameters.md).
"""

from __future__ import annotations

import copy
import difflib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bunker.spec._reader import SpecError, apply_override, deep_merge, load_yaml
from bunker.spec.layers import (
    ENV_VAR,
    Layers,
    ParamFile,
    ParamsDirArg,
    ParamsLayer,
    catalog,
    find_named,
    find_param_file,
    init_params_dir,
    names_by_layer,
    packaged_params_dir,
    params_layers,
    source_of,
)
from bunker.spec.parameters import Parameter, parameter_paths, parameter_value
from bunker.spec.paths import (
    FILE_PREFIX,
    SECTIONS,
    OverrideFile,
    expand_overrides,
    format_override,
    parse_override,
    read_override_file,
    split_sections,
    write_override_file,
)
from bunker.spec.sensors import BUILDERS as SENSOR_BUILDERS
from bunker.spec.sensors import SENSOR_FILES, SensorsSpec
from bunker.spec.vehicle import SIDES, VehicleSpec, build_vehicle
from bunker.spec.world import (
    SOIL_KEYS,
    ExperimentSpec,
    ReducedSpec,
    SoilSpec,
    SolverSpec,
    TerrainSpec,
    build_experiment,
    build_reduced,
    build_soil,
    build_solver,
    build_terrain,
)

__all__ = [
    "ENV_VAR",
    "SIDES",
    "SECTIONS",
    "SENSOR_FILES",
    "SOIL_KEYS",
    "ExperimentSpec",
    "FILE_PREFIX",
    "OverrideFile",
    "Parameter",
    "ParamFile",
    "ParamsLayer",
    "ReducedSpec",
    "SensorsSpec",
    "Setup",
    "SoilSpec",
    "SolverSpec",
    "SpecError",
    "TerrainSpec",
    "VehicleSpec",
    "catalog",
    "default_params_dir",
    "experiment_files",
    "experiment_sources",
    "expand_overrides",
    "find_param_file",
    "format_override",
    "init_params_dir",
    "list_experiments",
    "list_variants",
    "load_reduced",
    "load_sensors",
    "load_setup",
    "load_solver",
    "load_terrain",
    "load_vehicle",
    "packaged_params_dir",
    "parameter_paths",
    "parameter_value",
    "params_layers",
    "parse_override",
    "read_override_file",
    "write_override_file",
]


def default_params_dir() -> Path:
    """The packaged default parameter directory (:func:`bunker.spec.layers.packaged_params_dir`).

    User directories (``params_dir`` arguments, ``$BUNKER_PARAMS_DIR``) are layered over it by
    :func:`params_layers`; look files up with :func:`find_param_file`, not by joining paths to this.
    """
    return packaged_params_dir()


def _split_overrides(overrides: Sequence[str]) -> dict[str, list[tuple[str, object]]]:
    """``"section.key=value"`` strings grouped by section (:func:`bunker.spec.paths.split_sections`)."""
    return split_sections(overrides)


def _apply(data: dict, items: list[tuple[str, object]], source: str, prefix: str = "") -> dict:
    data = copy.deepcopy(data)
    for key, value in items:
        apply_override(data, key, value, source, prefix)
    return data


def _partition(items: Sequence[tuple[str, Any]], sub: str) -> tuple[list, list]:
    """(items of the sub-file ``sub`` with ``sub.`` removed, the others), each in order."""
    inner, rest = [], []
    for key, value in items:
        head, _, tail = key.partition(".")
        if head != sub:
            rest.append((key, value))
        elif not tail:
            raise SpecError(
                f"override {key!r} names a whole parameter file; set one of its keys ({sub}.<key>)"
            )
        else:
            inner.append((tail, value))
    return inner, rest


def _vehicle_chain(layers: Layers, variant: str) -> list[tuple[ParamFile, dict]]:
    """A variant's file and its ``base`` chain (each looked up through the layers), with their data."""
    top = find_named("vehicle", variant, layers)
    chain = [(top, load_yaml(top.path))]
    seen = {top.path}
    while chain[-1][1].get("base"):
        base = str(chain[-1][1]["base"])
        try:
            bfile = find_param_file(f"vehicle/{base}", layers)
        except SpecError as exc:
            raise SpecError(f"{chain[-1][0].path}: base file {base!r}: {exc}") from None
        if bfile.path in seen:
            raise SpecError(f"{chain[-1][0].path}: circular 'base' chain at {bfile.path}")
        seen.add(bfile.path)
        chain.append((bfile, load_yaml(bfile.path)))
    return chain


def _layout_file(layers: Layers, data: dict, source: Path) -> ParamFile:
    layout_name = data.get("track", {}).get("layout_file")
    if not isinstance(layout_name, str):
        raise SpecError(f"{source}: track.layout_file must name a file in a parameter layer's vehicle/")
    try:
        return find_param_file(f"vehicle/{layout_name}", layers)
    except SpecError as exc:
        raise SpecError(f"{source}: track.layout_file {layout_name!r}: {exc}") from None


def _vehicle_data(
    layers: Layers, variant: str, items: Sequence[tuple[str, Any]]
) -> tuple[dict, Path, dict, ParamFile, list[tuple[ParamFile, dict]]]:
    """The vehicle's merged data and its layout file's data, each with its overrides applied.

    Returns:
        (vehicle data, top file, layout data, layout file, the chain).
    """
    chain = _vehicle_chain(layers, variant)
    data: dict = {}
    for _, d in reversed(chain):
        data = deep_merge(data, d)
    layout_items, items = _partition(items, "track_layout")
    top = chain[0][0].path
    data = _apply(data, list(items), f"{top} (override)", "vehicle.")
    layout = _layout_file(layers, data, top)
    ldata = _apply(load_yaml(layout.path), layout_items, f"{layout.path} (override)", "vehicle.track_layout.")
    return data, top, ldata, layout, chain


def load_vehicle(
    variant: str = "as_published",
    params_dir: ParamsDirArg = None,
    overrides: Sequence[str] | Sequence[tuple[str, Any]] = (),
) -> VehicleSpec:
    """Load a vehicle variant (``vehicle/<variant>.yaml`` merged onto its ``base`` chain).

    Args:
        variant: the variant's name.
        params_dir: user parameter directories over the packaged defaults (:func:`params_layers`).
        overrides: ``"vehicle.key=value"`` strings or (dotted key, value) pairs; ``track_layout.<key>``
            addresses the vehicle's track layout file (``track.layout_file``).
    """
    layers = params_layers(params_dir)
    items = (
        _split_overrides(overrides)["vehicle"] if overrides and isinstance(overrides[0], str) else overrides
    )
    data, top, ldata, layout, _ = _vehicle_data(layers, variant, list(items))
    return build_vehicle(data, str(top), ldata, str(layout.path))


def list_variants(params_dir: ParamsDirArg = None) -> list[str]:
    """Names of the vehicle variants in every layer (``vehicle/*.yaml`` except track layouts)."""
    return list(names_by_layer("vehicle", params_dir))


def _terrain_data(
    layers: Layers, name: str, items: Sequence[tuple[str, Any]]
) -> tuple[dict, Path, dict, Path, list[str]]:
    """A terrain file's data and the soil table, each with its overrides applied.

    Returns:
        (terrain data, its file, soils data, the soils file, the names of the soils overridden).
    """
    path = find_named("terrain", name, layers).path
    soils_path = find_param_file("terrain/soils.yaml", layers).path
    soil_items, items = _partition(items, "soils")
    data = _apply(load_yaml(path), list(items), f"{path} (override)", "terrain.")
    soils = _apply(load_yaml(soils_path), soil_items, f"{soils_path} (override)", "terrain.soils.")
    changed = list(dict.fromkeys(k.split(".", 1)[0] for k, _ in soil_items))
    return data, path, soils, soils_path, changed


def load_terrain(
    name: str, params_dir: ParamsDirArg = None, overrides: Sequence[tuple[str, Any]] = ()
) -> TerrainSpec:
    """Load ``terrain/<name>.yaml`` (soils from ``terrain/soils.yaml``, each from its topmost layer).

    Args:
        name: the terrain.
        params_dir: user parameter directories over the packaged defaults (:func:`params_layers`).
        overrides: (dotted key, value) pairs of the terrain file; ``soils.<soil>.<key>`` sets a constant
            of ``terrain/soils.yaml``'s soil ``<soil>`` wherever the terrain uses it. Every soil
            overridden is validated (ranges of docs/model.md §9.2), used by this terrain or not.

    Raises:
        SpecError: unknown terrain, key or soil (naming the valid ones), a value out of range.
    """
    layers = params_layers(params_dir)
    data, path, soils, soils_path, changed = _terrain_data(layers, name, overrides)
    for soil in changed:
        build_soil(soil, soils[soil], f"{soils_path} (override)")
    return build_terrain(name, data, str(path), soils, str(soils_path))


def load_solver(
    name: str = "default", params_dir: ParamsDirArg = None, overrides: Sequence[tuple[str, Any]] = ()
) -> SolverSpec:
    """Load ``solver/<name>.yaml``."""
    path = find_named("solver", name, params_dir).path
    return build_solver(_apply(load_yaml(path), list(overrides), f"{path} (override)", "solver."), str(path))


def load_reduced(
    name: str = "default", params_dir: ParamsDirArg = None, overrides: Sequence[tuple[str, Any]] = ()
) -> ReducedSpec:
    """Load ``reduced/<name>.yaml`` (settings of the reduced mode, :mod:`bunker.reduced`)."""
    path = find_named("reduced", name, params_dir).path
    return build_reduced(
        _apply(load_yaml(path), list(overrides), f"{path} (override)", "reduced."), str(path)
    )


def load_sensors(
    params_dir: ParamsDirArg = None, overrides: Sequence[tuple[str, Any]] = ()
) -> tuple[SensorsSpec, tuple[ParamFile, ...]]:
    """Load ``sensors/{imu,gnss,mocap,encoders}.yaml`` (each from its topmost layer).

    Args:
        params_dir: user parameter directories over the packaged defaults (:func:`params_layers`).
        overrides: (``"<file>.<dotted key>"``, value) pairs, e.g. ``("imu.rate_hz", 200)``.

    Returns:
        The spec and the files read (in :data:`SENSOR_FILES` order).

    Raises:
        SpecError: an unknown sensor file or key, a negative noise figure, a bad rate; naming the file,
            the key and the value.
    """
    layers = params_layers(params_dir)
    data = _sensor_data(layers, overrides)
    specs = {name: SENSOR_BUILDERS[name](d, str(f.path)) for name, (d, f) in data.items()}
    return SensorsSpec(**specs), tuple(f for _, f in data.values())


def _sensor_data(layers: Layers, overrides: Sequence[tuple[str, Any]]) -> dict[str, tuple[dict, ParamFile]]:
    """Each sensor file's data with its overrides applied, and the file, in :data:`SENSOR_FILES` order."""
    by_file: dict[str, list[tuple[str, Any]]] = {name: [] for name in SENSOR_FILES}
    for key, value in overrides:
        name, _, rest = key.partition(".")
        if name not in by_file or not rest:
            close = difflib.get_close_matches(name, SENSOR_FILES, n=2)
            hint = f" (close matches: {', '.join(close)})" if close else ""
            raise SpecError(
                f"override sensors.{key}: unknown sensor {name!r}; valid: {', '.join(SENSOR_FILES)} "
                f"(sensors.<sensor>.<key>=value; files params/sensors/<sensor>.yaml){hint}"
            )
        by_file[name].append((rest, value))
    out = {}
    for name in SENSOR_FILES:
        f = find_param_file(f"sensors/{name}.yaml", layers)
        out[name] = (_apply(load_yaml(f.path), by_file[name], f"{f.path} (override)", f"sensors.{name}."), f)
    return out


def list_experiments(params_dir: ParamsDirArg = None) -> list[str]:
    """Names of the experiments in every layer (``experiments/*.yaml``), sorted."""
    return list(names_by_layer("experiments", params_dir))


@dataclass(frozen=True)
class Setup:
    """An experiment with everything it needs, validated.

    Attributes:
        experiment, vehicle, terrain, solver: the specs.
        reduced: settings of the reduced mode (``reduced/default.yaml``); not part of ``files``,
            which lists what the full model reads.
        files: every parameter file read (sorted), for provenance and workflow dependencies.
        overrides: the ``"path=value"`` strings applied, in order (an override file's entries expanded
            in its place, :func:`bunker.spec.paths.expand_overrides`); loading them again gives the
            same setup.
        sources: ``files`` with the layer each came from (same order), see :class:`ParamFile`.
        reduced_source: the reduced-mode settings file and its layer (None without ``reduced``).
        layers: the parameter layers the setup was loaded from, topmost first; pass them as
            ``params_dir`` to load a related setup from the same files.
        sensors: the sensor models (``sensors/*.yaml``, :mod:`bunker.sensors`); like ``reduced`` not part
            of ``files`` (the signals do not depend on them, the sensor readings do).
        sensor_sources: the sensor files and their layers.
        override_files: the override files read (``@<file>`` entries of the overrides), with their
            SHA-256 and values, in order.
    """

    experiment: ExperimentSpec
    vehicle: VehicleSpec
    terrain: TerrainSpec
    solver: SolverSpec
    files: tuple[Path, ...]
    overrides: tuple[str, ...]
    reduced: ReducedSpec | None = None
    sources: tuple[ParamFile, ...] = ()
    reduced_source: ParamFile | None = None
    layers: tuple[ParamsLayer, ...] = ()
    sensors: SensorsSpec | None = None
    sensor_sources: tuple[ParamFile, ...] = ()
    override_files: tuple[OverrideFile, ...] = ()

    def params_info(self, model: str = "full") -> dict:
        """Which parameter files a run of this setup reads and where each came from (JSON-ready).

        Args:
            model: ``"full"`` (the files of :attr:`files`) or ``"reduced"`` (those and the reduced-mode
                settings file).

        Returns:
            ``{"layers": [{"origin", "path"}, ...], "files": [{"file", "layer", "path"}, ...]}``, layers
            topmost first; a file's ``layer`` is the origin of the layer it was read from.
        """
        if model not in ("full", "reduced"):
            raise ValueError(f"params_info: model must be 'full' or 'reduced', got {model!r}")
        files = list(self.sources)
        if model == "reduced" and self.reduced_source is not None:
            files.append(self.reduced_source)
        return {
            "layers": [layer.as_dict() for layer in self.layers],
            "files": [f.as_dict() for f in sorted(files, key=lambda f: f.name)],
        }


def experiment_sources(
    name: str, variant: str | None = None, params_dir: ParamsDirArg = None
) -> list[ParamFile]:
    """Every parameter file an experiment reads, with the layer each comes from (sorted by path).

    Its own file, the vehicle chain and layout, terrain (and its grid files), soils, solver and
    firmware files, as the experiment's file names them (a loaded :class:`Setup`'s ``sources`` follow
    its overrides: ``experiment.terrain=...`` lists that terrain's file).
    """
    layers = params_layers(params_dir)
    epath = find_named("experiments", name, layers)
    data = load_yaml(epath.path)
    veh = variant or data.get("vehicle", "as_published")
    _, _, _, layout, chain = _vehicle_data(layers, str(veh), ())
    terrain = load_terrain(str(data.get("terrain")), layers)
    return _sources(layers, epath, chain, layout, terrain, str(data.get("solver")))


def _sources(
    layers: Layers,
    experiment: ParamFile,
    chain: list[tuple[ParamFile, dict]],
    layout: ParamFile,
    terrain: TerrainSpec,
    solver: str,
) -> list[ParamFile]:
    """The files of a setup (sorted by path): experiment, vehicle chain, layout, terrain and its grid files,
    soils, solver, firmware."""
    files = {
        experiment,
        *(f for f, _ in chain),
        layout,
        find_named("terrain", terrain.name, layers),
        find_param_file("terrain/soils.yaml", layers),
        find_named("solver", solver, layers),
        find_param_file("firmware.yaml", layers),
    }
    files |= {source_of(f, layers) for f in terrain.files}  # grid array files
    return sorted(files, key=lambda f: f.path)


def experiment_files(name: str, variant: str | None = None, params_dir: ParamsDirArg = None) -> list[Path]:
    """Every parameter file an experiment reads (sorted): the paths of :func:`experiment_sources`."""
    return [f.path for f in experiment_sources(name, variant, params_dir)]


def _experiment_data(
    layers: Layers, name: str, ov: dict[str, list[tuple[str, Any]]]
) -> tuple[dict, Path, dict, Path]:
    """The experiment file's and the firmware file's data with their overrides applied, and the files."""
    epath = find_named("experiments", name, layers).path
    edata = _apply(load_yaml(epath), ov["experiment"], f"{epath} (override)", "experiment.")
    fw_path = find_param_file("firmware.yaml", layers).path
    fw = _apply(load_yaml(fw_path), ov["firmware"], f"{fw_path} (override)", "firmware.")
    return edata, epath, fw, fw_path


def load_setup(
    name: str,
    variant: str | None = None,
    overrides: list[str] | tuple[str, ...] = (),
    params_dir: ParamsDirArg = None,
) -> Setup:
    """Load an experiment by name, with an optional vehicle variant and ``--set`` overrides.

    Args:
        name: the experiment (``experiments/<name>.yaml`` of any layer).
        variant: vehicle variant (default: the experiment's).
        overrides: ``"path=value"`` strings with a parameter path of :mod:`bunker.spec.paths`
            (``"terrain.soils.sandy_loam.phi_deg=25"``) and ``"@<file>"`` entries, each an override file
            (:func:`read_override_file`) standing for its overrides in its place. Applied in order: a
            later override of the same path wins.
        params_dir: user parameter directories over the packaged defaults (:func:`params_layers`;
            None: ``$BUNKER_PARAMS_DIR``).

    Raises:
        SpecError: unknown experiment/variant/terrain/solver (listing the valid names of every layer),
            a missing or invalid user directory, malformed files, unknown paths (naming the file they
            would address, the valid keys and close matches), values that are not numbers where the
            file has one, or out-of-range values; the message names the file, key and value.
    """
    layers = params_layers(params_dir)
    expanded, files = expand_overrides(list(overrides))
    ov = _split_overrides(expanded)
    edata, epath, fw, fw_path = _experiment_data(layers, name, ov)
    exp = build_experiment(edata, str(epath), fw, str(fw_path))
    vdata, vtop, ldata, layout, chain = _vehicle_data(layers, variant or exp.vehicle, ov["vehicle"])
    veh = build_vehicle(vdata, str(vtop), ldata, str(layout.path))
    ter = load_terrain(exp.terrain, layers, ov["terrain"])
    sol = load_solver(exp.solver, layers, [*exp.solver_overrides, *ov["solver"]])  # --set wins
    # the files as the overrides name them (experiment.terrain, vehicle.track.layout_file, ...)
    sources = tuple(_sources(layers, source_of(epath, layers), chain, layout, ter, exp.solver))
    red_file = find_named("reduced", "default", layers)
    red = load_reduced("default", layers, ov["reduced"])
    sensors, sensor_files = load_sensors(layers, ov["sensors"])
    return Setup(
        exp,
        veh,
        ter,
        sol,
        tuple(f.path for f in sources),
        expanded,
        red,
        sources=sources,
        reduced_source=red_file,
        layers=layers,
        sensors=sensors,
        sensor_sources=sensor_files,
        override_files=files,
    )
