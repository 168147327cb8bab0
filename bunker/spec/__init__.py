"""Typed, validated parameters loaded from ``params/`` (YAML).

Public entry points: :func:`load_setup` (an experiment with its vehicle, terrain and solver),
:func:`load_vehicle`, :func:`load_terrain`, :func:`load_solver`, :func:`experiment_files`.
Overrides are ``"section.dotted.key=value"`` strings with section one of ``vehicle``, ``terrain``,
``solver``, ``experiment``, ``reduced`` (the reduced mode's settings); an unknown key is an error
naming the key and the valid ones.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from pathlib import Path

from bunker.spec._reader import SpecError, apply_override, deep_merge, load_yaml, parse_scalar
from bunker.spec.vehicle import SIDES, VehicleSpec, build_vehicle, vehicle_files
from bunker.spec.world import (
    SOIL_KEYS,
    ExperimentSpec,
    ReducedSpec,
    SoilSpec,
    SolverSpec,
    TerrainSpec,
    build_experiment,
    build_reduced,
    build_solver,
    build_terrain,
)

__all__ = [
    "SIDES",
    "SOIL_KEYS",
    "ExperimentSpec",
    "ReducedSpec",
    "Setup",
    "SoilSpec",
    "SolverSpec",
    "SpecError",
    "TerrainSpec",
    "VehicleSpec",
    "default_params_dir",
    "experiment_files",
    "list_experiments",
    "load_reduced",
    "load_setup",
    "load_solver",
    "load_terrain",
    "load_vehicle",
]

SECTIONS = ("vehicle", "terrain", "solver", "experiment", "reduced")


def default_params_dir() -> Path:
    """``$BUNKER_PARAMS_DIR`` or the repository's ``params/`` directory."""
    env = os.environ.get("BUNKER_PARAMS_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "params"


def _split_overrides(overrides: list[str] | tuple[str, ...]) -> dict[str, list[tuple[str, object]]]:
    out: dict[str, list[tuple[str, object]]] = {s: [] for s in SECTIONS}
    for item in overrides:
        if "=" not in item:
            raise SpecError(f"override {item!r} must have the form section.key=value")
        key, value = item.split("=", 1)
        section, _, rest = key.strip().partition(".")
        if section not in SECTIONS or not rest:
            raise SpecError(
                f"override {item!r}: the key must start with one of {', '.join(SECTIONS)} and a dot"
            )
        out[section].append((rest, parse_scalar(value.strip())))
    return out


def _apply(data: dict, items: list[tuple[str, object]], source: str) -> dict:
    data = copy.deepcopy(data)
    for key, value in items:
        apply_override(data, key, value, source)
    return data


def load_vehicle(variant: str = "as_published", params_dir: Path | None = None, overrides=()) -> VehicleSpec:
    """Load a vehicle variant (``params/vehicle/<variant>.yaml`` merged onto its ``base`` chain)."""
    pdir = Path(params_dir or default_params_dir())
    files = vehicle_files(pdir, variant)
    data: dict = {}
    for f in reversed(files):
        data = deep_merge(data, load_yaml(f))
    items = (
        _split_overrides(overrides)["vehicle"] if overrides and isinstance(overrides[0], str) else overrides
    )
    data = _apply(data, list(items), f"{files[0]} (override)")
    layout_name = data.get("track", {}).get("layout_file")
    if not isinstance(layout_name, str):
        raise SpecError(f"{files[0]}: track.layout_file must name a file in {pdir / 'vehicle'}")
    layout_path = pdir / "vehicle" / layout_name
    return build_vehicle(data, str(files[0]), load_yaml(layout_path), str(layout_path))


def _named_file(pdir: Path, kind: str, name: str) -> Path:
    path = pdir / kind / f"{name}.yaml"
    if not path.is_file():
        valid = sorted(p.stem for p in (pdir / kind).glob("*.yaml") if p.stem != "soils")
        raise SpecError(f"unknown {kind.rstrip('s')} {name!r} ({path} not found); valid: {', '.join(valid)}")
    return path


def load_terrain(name: str, params_dir: Path | None = None, overrides=()) -> TerrainSpec:
    """Load ``params/terrain/<name>.yaml`` (soils from ``params/terrain/soils.yaml``)."""
    pdir = Path(params_dir or default_params_dir())
    path = _named_file(pdir, "terrain", name)
    soils_path = pdir / "terrain" / "soils.yaml"
    data = _apply(load_yaml(path), list(overrides), f"{path} (override)")
    return build_terrain(name, data, str(path), load_yaml(soils_path), str(soils_path))


def load_solver(name: str = "default", params_dir: Path | None = None, overrides=()) -> SolverSpec:
    """Load ``params/solver/<name>.yaml``."""
    pdir = Path(params_dir or default_params_dir())
    path = _named_file(pdir, "solver", name)
    return build_solver(_apply(load_yaml(path), list(overrides), f"{path} (override)"), str(path))


def load_reduced(name: str = "default", params_dir: Path | None = None, overrides=()) -> ReducedSpec:
    """Load ``params/reduced/<name>.yaml`` (settings of the reduced mode, :mod:`bunker.reduced`)."""
    pdir = Path(params_dir or default_params_dir())
    path = _named_file(pdir, "reduced", name)
    return build_reduced(_apply(load_yaml(path), list(overrides), f"{path} (override)"), str(path))


def list_experiments(params_dir: Path | None = None) -> list[str]:
    """Names of the experiments in ``params/experiments``."""
    pdir = Path(params_dir or default_params_dir())
    return sorted(p.stem for p in (pdir / "experiments").glob("*.yaml"))


@dataclass(frozen=True)
class Setup:
    """An experiment with everything it needs, validated.

    Attributes:
        experiment, vehicle, terrain, solver: the specs.
        reduced: settings of the reduced mode (``params/reduced/default.yaml``); not part of ``files``,
            which lists what the full model reads.
        files: every parameter file read (sorted), for provenance and workflow dependencies.
        overrides: the override strings applied.
    """

    experiment: ExperimentSpec
    vehicle: VehicleSpec
    terrain: TerrainSpec
    solver: SolverSpec
    files: tuple[Path, ...]
    overrides: tuple[str, ...]
    reduced: ReducedSpec | None = None


def experiment_files(name: str, variant: str | None = None, params_dir: Path | None = None) -> list[Path]:
    """Every parameter file an experiment reads.

    Its own file, the vehicle chain and layout, terrain, soils, solver and firmware files.
    """
    pdir = Path(params_dir or default_params_dir())
    epath = _named_file(pdir, "experiments", name)
    data = load_yaml(epath)
    veh = variant or data.get("vehicle", "as_published")
    vfiles = vehicle_files(pdir, str(veh))
    vdata: dict = {}
    for f in reversed(vfiles):
        vdata = deep_merge(vdata, load_yaml(f))
    layout = pdir / "vehicle" / str(vdata.get("track", {}).get("layout_file", ""))
    files = {
        epath,
        *vfiles,
        layout,
        _named_file(pdir, "terrain", str(data.get("terrain"))),
        pdir / "terrain" / "soils.yaml",
        _named_file(pdir, "solver", str(data.get("solver"))),
        pdir / "firmware.yaml",
    }
    terrain_name = str(data.get("terrain"))
    files |= {Path(f) for f in load_terrain(terrain_name, pdir).files}  # grid array files
    return sorted(files)


def load_setup(
    name: str,
    variant: str | None = None,
    overrides: list[str] | tuple[str, ...] = (),
    params_dir: Path | None = None,
) -> Setup:
    """Load an experiment by name, with an optional vehicle variant and ``--set`` overrides.

    Raises:
        SpecError: unknown experiment/variant/terrain/solver, malformed files, unknown keys or
            out-of-range values; the message names the file, key and value.
    """
    pdir = Path(params_dir or default_params_dir())
    try:
        epath = _named_file(pdir, "experiments", name)
    except SpecError:
        raise SpecError(f"unknown experiment {name!r}; valid: {', '.join(list_experiments(pdir))}") from None
    ov = _split_overrides(list(overrides))
    edata = _apply(load_yaml(epath), ov["experiment"], f"{epath} (override)")
    fw_path = pdir / "firmware.yaml"
    exp = build_experiment(edata, str(epath), load_yaml(fw_path), str(fw_path))
    veh = load_vehicle(variant or exp.vehicle, pdir, ov["vehicle"])
    ter = load_terrain(exp.terrain, pdir, ov["terrain"])
    sol = load_solver(exp.solver, pdir, ov["solver"])
    files = tuple(experiment_files(name, variant, pdir))
    red = load_reduced("default", pdir, ov["reduced"])
    return Setup(exp, veh, ter, sol, files, tuple(overrides), red)
