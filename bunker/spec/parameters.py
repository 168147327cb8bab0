"""Every number of an experiment's setup by its path: :func:`parameter_paths`, :func:`parameter_value`.

The paths are those of :mod:`bunker.spec.paths` (``terrain.soils.sandy_loam.phi_deg``); the values are
the files' (units in the keys), with an override list applied as :func:`bunker.spec.load_setup` applies
it. The calibration reads its start values here and writes its results as an override file
(:func:`bunker.spec.paths.write_override_file`).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from bunker.spec._reader import SpecError, get_value, load_yaml
from bunker.spec.layers import Layers, ParamFile, ParamsDirArg, find_named, params_layers, source_of
from bunker.spec.paths import SECTIONS, expand_overrides, numeric_leaves, parse_override, split_sections

if TYPE_CHECKING:
    from bunker.spec import Setup

__all__ = ["Parameter", "parameter_paths", "parameter_value"]


@dataclass(frozen=True)
class Parameter:
    """One number of the parameter files that a path addresses (:func:`parameter_paths`).

    Attributes:
        path: the parameter path (``terrain.soils.sandy_loam.phi_deg``, :mod:`bunker.spec.paths`).
        value: its value as the file gives it, overrides applied (units in the key, as the file).
        file: the file it is in, relative to its parameter layer (``terrain/soils.yaml``).
        in_use: False for a soil the experiment's terrain does not use (setting it changes nothing).
    """

    path: str
    value: int | float
    file: str
    in_use: bool = True


def _raw_setup(
    name: str, variant: str | None, overrides: Sequence[str], layers: Layers
) -> tuple[dict[str, tuple[Any, ParamFile]], tuple[str, ...], list[tuple[ParamFile, dict]]]:
    """Every file of an experiment's setup as data with the overrides applied, by path prefix.

    Returns:
        ({prefix: (data, file)} for the prefixes ``experiment``, ``firmware``, ``vehicle``,
        ``vehicle.track_layout``, ``terrain``, ``terrain.soils``, ``solver``, ``reduced`` and
        ``sensors.<sensor>``; the names of the soils the terrain uses; the vehicle's ``base`` chain as
        (file, its own data), the variant's file first).
    """
    from bunker.spec import _apply, _experiment_data, _sensor_data, _terrain_data, _vehicle_data, load_terrain

    expanded, _ = expand_overrides(list(overrides))
    ov = split_sections(expanded)
    edata, epath, fw, fw_path = _experiment_data(layers, name, ov)
    veh = variant or str(edata.get("vehicle"))
    vdata, vtop, ldata, layout, chain = _vehicle_data(layers, veh, ov["vehicle"])
    tdata, tpath, soils, soils_path, _ = _terrain_data(layers, str(edata.get("terrain")), ov["terrain"])
    spath = find_named("solver", str(edata.get("solver")), layers).path
    rpath = find_named("reduced", "default", layers).path
    out: dict[str, tuple[Any, ParamFile]] = {
        "experiment": (edata, source_of(epath, layers)),
        "firmware": (fw, source_of(fw_path, layers)),
        "vehicle": (vdata, source_of(vtop, layers)),
        "vehicle.track_layout": (ldata, layout),
        "terrain": (tdata, source_of(tpath, layers)),
        "terrain.soils": (soils, source_of(soils_path, layers)),
        "solver": (
            _apply(
                load_yaml(spath),
                [*(edata.get("solver_overrides") or {}).items(), *ov["solver"]],  # as load_setup
                f"{spath} (override)",
                "solver.",
            ),
            source_of(spath, layers),
        ),
        "reduced": (
            _apply(load_yaml(rpath), ov["reduced"], f"{rpath} (override)", "reduced."),
            source_of(rpath, layers),
        ),
    }
    for sname, (d, f) in _sensor_data(layers, ov["sensors"]).items():
        out[f"sensors.{sname}"] = (d, f)
    used = load_terrain(str(edata.get("terrain")), layers, ov["terrain"]).soil_names
    return out, used, [(source_of(f.path, layers), d) for f, d in chain]


def _defining_file(chain: list[tuple[ParamFile, dict]], key: str) -> ParamFile:
    """The first file of a vehicle's ``base`` chain (the variant's own first) that gives ``key``."""
    for f, d in chain:
        try:
            get_value(d, key, str(f.path))
        except SpecError:
            continue
        return f
    return chain[0][0]


def _layers_of(setup_or_name: Setup | str, params_dir: ParamsDirArg) -> Layers:
    from bunker.spec import Setup

    if isinstance(setup_or_name, Setup) and params_dir is None and setup_or_name.layers:
        return setup_or_name.layers
    return params_layers(params_dir)


def _setup_args(
    setup_or_name: Setup | str, variant: str | None, overrides: Sequence[str]
) -> tuple[str, str | None, list[str]]:
    from bunker.spec import Setup

    if isinstance(setup_or_name, Setup):
        if variant is not None or overrides:
            raise SpecError("parameter paths of a Setup: give its variant and overrides when loading it")
        s = setup_or_name
        return s.experiment.name, s.vehicle.variant, list(s.overrides)
    if not isinstance(setup_or_name, str):
        raise SpecError(f"expected an experiment name or a Setup, got {type(setup_or_name).__name__}")
    return setup_or_name, variant, list(overrides)


def parameter_paths(
    experiment: Setup | str,
    variant: str | None = None,
    overrides: Sequence[str] = (),
    params_dir: ParamsDirArg = None,
) -> list[Parameter]:
    """Every number an experiment's setup reads, with its path (the ``--set`` / ``--fit`` syntax).

    Args:
        experiment: an experiment name, or a loaded :class:`Setup` (then its variant, overrides and
            layers are used).
        variant: vehicle variant (default: the experiment's).
        overrides: overrides applied first (as :func:`load_setup`'s), so the values are theirs.
        params_dir: parameter layers (:func:`params_layers`).

    Returns:
        The numbers in file order, grouped by section (experiment, firmware, vehicle, its track layout,
        terrain, soils, solver, reduced, sensors); list entries indexed (``com_m[1]``). Every soil of
        ``terrain/soils.yaml`` is listed, those the terrain does not use with ``in_use`` False. Not
        listed: rig files (``rig.<key>``, ``bunker rig`` only) and grid arrays in CSV/NPZ files.

    Raises:
        SpecError: as :func:`load_setup`.
    """
    name, variant, overrides = _setup_args(experiment, variant, overrides)
    raw, used, chain = _raw_setup(name, variant, overrides, _layers_of(experiment, params_dir))
    out = []
    for prefix, (data, f) in raw.items():
        for path, value in numeric_leaves(data, prefix):
            if prefix == "terrain.soils":
                soil = path.split(".")[2].split("[")[0]
                out.append(Parameter(path, value, f.name, soil in used))
            elif prefix == "vehicle":
                out.append(Parameter(path, value, _defining_file(chain, path.split(".", 1)[1]).name))
            else:
                out.append(Parameter(path, value, f.name))
    return out


def parameter_value(
    experiment: Setup | str,
    path: str,
    variant: str | None = None,
    overrides: Sequence[str] = (),
    params_dir: ParamsDirArg = None,
) -> Any:
    """The current value of a parameter path for an experiment (overrides applied).

    Args:
        experiment: an experiment name, or a loaded :class:`Setup` (its variant, overrides, layers).
        path: a parameter path (``terrain.soils.sandy_loam.phi_deg``, ``vehicle.chassis.com_m[1]``).
        variant: the vehicle variant, as :func:`parameter_paths`.
        overrides: the override strings, as :func:`parameter_paths`.
        params_dir: the parameter layers, as :func:`parameter_paths`.

    Returns:
        The value as the file gives it (a number for the paths of :func:`parameter_paths`; a list or a
        string for paths that address one).

    Raises:
        SpecError: an unknown path (naming the file it would address, the valid keys and close
            matches), or the errors of :func:`load_setup`.
    """
    name, variant, overrides = _setup_args(experiment, variant, overrides)
    parse_override(f"{path}=0")
    section = str(path).split(".", 1)[0]
    if section not in SECTIONS:
        split_sections([f"{path}=0"])  # the error naming the valid sections
    raw, _, _ = _raw_setup(name, variant, overrides, _layers_of(experiment, params_dir))
    prefixes = sorted((p for p in raw if path.startswith(p + ".")), key=len, reverse=True)
    if not prefixes:
        sensors = [p for p in raw if p.startswith("sensors.")]
        raise SpecError(
            f"parameter {path!r}: sensors.<sensor>.<key> with <sensor> one of "
            f"{', '.join(p.split('.', 1)[1] for p in sensors)}"
        )
    prefix = prefixes[0]
    data, f = raw[prefix]
    return copy.deepcopy(get_value(data, path[len(prefix) + 1 :], str(f.path), prefix + "."))
