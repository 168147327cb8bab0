"""Parse-time steps of the workflow: check the config against ``params/``, list sweeps and measurements.

Called by ``workflow/rules/common.smk`` when Snakemake reads the workflow, so that a typo fails before
anything runs, with a message naming the key and the valid choices.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from bunker.errors import ConfigError

__all__ = [
    "MEASURED_OPTIONS_FILE",
    "SWEEP_STATS",
    "InputPlan",
    "check_config",
    "config_overrides",
    "input_notice",
    "input_plans",
    "measured_spec",
    "read_config",
    "run_parameter_files",
    "runtime_minutes",
    "sinkage_experiments",
    "sweep_overrides",
    "sweep_table",
]

SWEEP_STATS = ("final", "mean", "min", "max", "absmax")
"""Statistics a sweep output may ask for (``<stat>_<column>``, e.g. ``final_yaw``, ``mean_speed``)."""

MEASURED_OPTIONS_FILE = "preprocess.yaml"
"""Name of the optional preprocessing options file in a measured-data directory."""

_NOT_RECORDINGS = {MEASURED_OPTIONS_FILE, "README.md", "README.txt", "manifest.yaml"}


def sweep_table(sweep: Mapping[str, Any]) -> pd.DataFrame:
    """The runs of a sweep: index = run id, one column per override key (values as given).

    Args:
        sweep: one entry of ``config["sweeps"]`` with ``table`` (TSV path; optional ``id`` column) or
            ``rows`` (list of ``{section.key: value}``).

    Raises:
        ConfigError: missing table file, empty table, inconsistent rows or duplicate ids.
    """
    name = sweep.get("name", "?")
    if sweep.get("table"):
        path = Path(sweep["table"])
        if not path.is_file():
            raise ConfigError(f"sweep {name!r}: table {path} not found")
        df = pd.read_csv(path, sep="\t", dtype=str, comment="#").dropna(how="all")
        where = str(path)
    else:
        rows = list(sweep.get("rows") or [])
        keys = list(rows[0]) if rows else []
        if any(set(r) != set(keys) for r in rows):
            raise ConfigError(
                f"sweep {name!r}: every row must set the same keys, got {[sorted(r) for r in rows]}"
            )
        df = pd.DataFrame([{k: r[k] for k in keys} for r in rows])
        where = "rows"
    if df.empty or df.shape[1] == 0:
        raise ConfigError(f"sweep {name!r}: {where} has no runs")
    if "id" in df.columns:
        ids = df.pop("id").astype(str).str.strip()
    else:
        ids = pd.Series([f"run{i:03d}" for i in range(len(df))])
    if ids.duplicated().any() or not ids.str.fullmatch(r"[A-Za-z0-9_.-]+").all():
        raise ConfigError(f"sweep {name!r}: run ids must be unique names of [A-Za-z0-9_.-], got {list(ids)}")
    if df.shape[1] == 0:
        raise ConfigError(f"sweep {name!r}: {where} has no parameter column")
    df.index = pd.Index(ids, name="id")
    return df


def config_overrides(config: Mapping[str, Any]) -> list[str]:
    """The overrides of every run of the workflow, in the order they apply.

    An ``@<file>`` entry for each of the config's ``override_files`` (override files,
    :func:`bunker.spec.read_override_file`, read when a run loads its setup), then the config's
    ``overrides`` strings: a string overrides a file's value of the same path.
    """
    from bunker.spec import FILE_PREFIX

    files = [f"{FILE_PREFIX}{f}" for f in config.get("override_files", []) or []]
    return files + list(config.get("overrides", []) or [])


def sweep_overrides(table: pd.DataFrame, run: str) -> list[str]:
    """The ``path=value`` overrides of one run of :func:`sweep_table` (any parameter path,
    ``terrain.soils.sandy_loam.phi_deg`` included); a sweep run applies them after the config's."""
    row = table.loc[run]
    return [f"{k}={_scalar_text(v)}" for k, v in row.items()]


def _scalar_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v).strip()


def check_config(config: Mapping[str, Any], params_dir: Path | None = None) -> list[str]:
    """Check names and overrides of a (schema-validated) workflow config against ``params/``.

    Every experiment x variant and every sweep run is loaded with :func:`bunker.spec.load_setup`, so a
    bad override key or value fails here, at parse time, with the spec loader's message.

    Returns:
        The setups loaded, one line each: ``"<experiment> x <variant>"`` for the runs,
        ``"reduced <experiment> x <variant>"``, ``"sweep <name> run <id>"`` and ``"calibration
        <experiment>"`` (:func:`bunker.steps.calibration.check_calibration`).

    Raises:
        ConfigError: listing every problem (unknown experiment, variant, signal or sweep output column,
            bad overrides, missing sweep tables), each with the valid choices.
    """
    from bunker.columns import COLUMNS, SIGNAL_COLUMNS
    from bunker.spec import SpecError, list_experiments, list_variants, load_setup, params_layers

    pdir = params_layers(params_dir)
    valid_exp = list_experiments(pdir)
    valid_var = list_variants(pdir)
    problems: list[str] = []
    checked: list[str] = []

    def exp_ok(e: str, where: str) -> bool:
        if e not in valid_exp:
            problems.append(f"{where}: unknown experiment {e!r}; valid: {', '.join(valid_exp)}")
            return False
        return True

    def var_ok(v: str | None, where: str) -> bool:
        if v is not None and v not in valid_var:
            problems.append(f"{where}: unknown vehicle variant {v!r}; valid: {', '.join(valid_var)}")
            return False
        return True

    if "reduced" in valid_var:
        from bunker.spec import find_param_file

        where = find_param_file("vehicle/reduced.yaml", pdir).path
        problems.append(
            f"{where}: a vehicle variant may not be named 'reduced' "
            "(results/reduced/ holds the reduced model's runs)"
        )
    exps = [e for e in config.get("experiments", []) if exp_ok(e, "experiments")]
    vars_ = [v for v in config.get("variants", []) if var_ok(v, "variants")]
    ref = config.get("reference_variant")
    if ref is not None and ref not in config.get("variants", []):
        problems.append(f"reference_variant: {ref!r} is not one of variants {config.get('variants')}")
    for e in config.get("measured", {}) or {}:
        exp_ok(e, "measured")
    sig = (config.get("metrics") or {}).get("signals")
    for s in sig or []:
        if s not in COLUMNS:
            problems.append(f"metrics.signals: unknown column {s!r}; valid: {', '.join(COLUMNS)}")
    from bunker.spec import read_override_file

    for f in config.get("override_files", []) or []:
        try:
            read_override_file(f)
        except SpecError as exc:
            problems.append(f"override_files: {exc}")
    overrides = config_overrides(config)
    stop = config.get("stop_time")
    _bound_stop_time(stop, "stop_time", problems)
    if not problems:
        for e in exps:
            for v in vars_:
                try:
                    load_setup(e, v, overrides, pdir)
                    checked.append(f"{e} x {v}")
                except SpecError as exc:
                    problems.append(f"experiment {e}, variant {v}, overrides {overrides}: {exc}")
    red = config.get("reduced") or {}
    for e in red.get("experiments", []) or []:
        if exp_ok(e, "reduced.experiments") and e not in config.get("experiments", []):
            problems.append(
                f"reduced.experiments: {e!r} is not one of experiments {config.get('experiments')} "
                "(the reduced runs are compared with the full ones)"
            )
    rvar = red.get("variant", "as_published")
    if var_ok(rvar, "reduced.variant") and red.get("experiments") and rvar not in config.get("variants", []):
        problems.append(f"reduced.variant: {rvar!r} is not one of variants {config.get('variants')}")
    if not problems:
        red_ov = overrides + list(red.get("overrides", []) or [])
        for e in red.get("experiments", []) or []:
            try:
                load_setup(e, rvar, red_ov, pdir)
                checked.append(f"reduced {e} x {rvar}")
            except SpecError as exc:
                problems.append(f"reduced, experiment {e}, overrides {red_ov}: {exc}")
    names = [s.get("name") for s in config.get("sweeps", [])]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        problems.append(f"sweeps: duplicate sweep name(s) {dup}")
    for sw in config.get("sweeps", []):
        where = f"sweep {sw.get('name')!r}"
        if not (exp_ok(sw.get("experiment"), where) and var_ok(sw.get("variant"), where)):
            continue
        for out in sw.get("outputs", []):
            stat, _, col = out.partition("_")
            if stat not in SWEEP_STATS or col not in SIGNAL_COLUMNS:
                problems.append(
                    f"{where}: output {out!r} must be <stat>_<column> with stat in {SWEEP_STATS} and "
                    f"column one of {', '.join(SIGNAL_COLUMNS[1:])}"
                )
        try:
            table = sweep_table(sw)
        except ConfigError as exc:
            problems.append(str(exc))
            continue
        _bound_stop_time(sw.get("stop_time"), f"{where}: stop_time", problems)
        for run in table.index:
            ov = overrides + sweep_overrides(table, run)
            try:
                load_setup(sw["experiment"], sw.get("variant"), ov, pdir)
                checked.append(f"sweep {sw['name']} run {run}")
            except SpecError as exc:
                problems.append(f"{where}, run {run}: {exc}")
    if not problems:
        from bunker.steps.calibration import check_calibration

        cal_problems, cal_checked = check_calibration(config, pdir)
        problems += cal_problems
        checked += cal_checked
    if problems:
        raise ConfigError("invalid workflow configuration:\n  - " + "\n  - ".join(problems))
    return checked


def _bound_stop_time(t: Any, where: str, problems: list[str]) -> None:
    """Add a problem when a configured stop time is above what a run accepts (:mod:`bunker.limits`).

    An experiment file's own ``stop_time_s`` (or an override of it) is bounded by its reader.
    """
    from bunker.errors import ArgumentError
    from bunker.limits import check_stop_time

    if t is not None:
        try:
            check_stop_time(t, where)
        except ArgumentError as exc:
            problems.append(str(exc))


def measured_spec(config: Mapping[str, Any], experiment: str) -> dict[str, Any] | None:
    """The measurement recordings of an experiment, or None when it has none.

    Sources are those declared in ``config["measured"][experiment]``, else every file or ROS 2 bag
    directory in ``<data.measured_dir>/<experiment>/`` (hidden files, ``*.yaml``, ``*.md`` and
    ``*.units.yaml`` sidecars excluded); options are the declared ones, else that directory's
    ``preprocess.yaml`` if present.

    Returns:
        ``{"sources": [str, ...], "options": str | dict | None}`` or None.
    """
    declared = (config.get("measured") or {}).get(experiment)
    if declared:
        return {"sources": [str(s) for s in declared["sources"]], "options": declared.get("options")}
    root = Path((config.get("data") or {}).get("measured_dir", "raw_data/measured")) / experiment
    if not root.is_dir():
        return None
    sources = sorted(
        str(p)
        for p in root.iterdir()
        if not p.name.startswith(".")
        and p.name not in _NOT_RECORDINGS
        and p.suffix.lower() not in (".yaml", ".yml", ".md", ".json")
    )
    if not sources:
        return None
    opts = root / MEASURED_OPTIONS_FILE
    return {"sources": sources, "options": str(opts) if opts.is_file() else None}


def runtime_minutes(experiment: str, stop_time: float | None, seconds_per_second: float = 30.0) -> int:
    """Wall-time budget of one run [min] for cluster schedulers: ``seconds_per_second`` x simulated time.

    With the default (30 s of wall time per simulated second, 3-6 times the typical cost) plus 5 min
    for start-up, rounded up.
    """
    from bunker.spec import load_setup

    t = stop_time if stop_time is not None else load_setup(experiment).experiment.stop_time
    return int(math.ceil(5.0 + seconds_per_second * float(t) / 60.0))


@functools.cache
def _run_parameter_files(
    experiment: str, variant: str | None, overrides: tuple[str, ...], params_dir: str | None
) -> tuple[str, ...]:
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, list(overrides), params_dir)
    files = [str(p) for p in setup.files]
    files += [str(f.path) for f in setup.override_files if str(f.path) not in files]
    return tuple(files)


def run_parameter_files(
    experiment: str,
    variant: str | None,
    overrides: Sequence[str] = (),
    params_dir: Path | str | None = None,
) -> list[str]:
    """Every parameter file a run reads, after its overrides: a workflow job's inputs.

    The overrides may name other files than the experiment's own (``experiment.terrain=concrete_step``,
    ``vehicle.track.layout_file=...``, ``experiment.solver=reference``): the list follows them, so an
    edit of the file a run really reads reruns it, and an edit of the one it no longer reads does not.
    The override files (``@<file>`` entries) are listed too.

    Args:
        experiment: the experiment's name.
        variant: the vehicle variant (None: the experiment's).
        overrides: ``path=value`` and ``@<file>`` entries, in the order the run applies them.
        params_dir: user parameter directories over the packaged defaults (None: the packaged ones).

    Returns:
        The files' paths (the setup's files, sorted, then the override files in order).

    Raises:
        SpecError: an override or a file the setup rejects (naming the file, key and value).
    """
    pdir = None if params_dir is None else str(params_dir)
    return list(_run_parameter_files(experiment, variant, tuple(overrides), pdir))


def sinkage_experiments(experiments: list[str], params_dir: Path | None = None) -> list[str]:
    """The experiments (of ``experiments``) with a grouser-sinkage figure (``report.sinkage_plot``)."""
    from bunker.spec.experiment import load_experiment

    return [e for e in experiments if load_experiment(e, params_dir).report.sinkage_plot]


def read_config(
    path: str | Path | None,
    configfiles: Sequence[str | Path] = (),
    values: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The workflow config, read with the project's YAML reader (:func:`bunker.yamlio.read_yaml`).

    The Snakefile reads its config with this before Snakemake's ``configfile:`` does, so that a syntax
    error names the file and the line (Snakemake's own message names neither) and ``2e-3`` is a number
    (YAML 1.1 reads it as a string). The layers are merged as Snakemake merges them: the workflow's
    file, then every ``--configfile``, then the ``--config`` values; mappings are merged key by key,
    anything else is replaced.

    Args:
        path: the workflow's config file (``config/config.yaml``), or None for none
            (``--replace-workflow-config``); it may be missing when ``configfiles`` are given.
        configfiles: the ``--configfile`` files, in order (Snakemake has read these already: a syntax
            error in one of them is Snakemake's message, before the Snakefile runs).
        values: the ``--config key=value`` values (already parsed by Snakemake).

    Returns:
        The merged config (not yet validated against the schema).

    Raises:
        ConfigError: a file is missing, is not valid YAML (naming the file, line and column) or does
            not hold a mapping.
    """
    from bunker.spec._reader import deep_merge
    from bunker.yamlio import YamlError, read_yaml

    merged: dict[str, Any] = {}
    if path is not None and configfiles and not Path(path).is_file():
        path = None  # as Snakemake: the workflow's file may be missing when --configfile gives one
    files = ([path] if path is not None else []) + list(configfiles)
    for f in files:
        f = Path(f)
        if not f.is_file():
            raise ConfigError(f"{f}: config file not found")
        try:
            doc = read_yaml(f)
        except YamlError as exc:
            raise ConfigError(str(exc)) from None
        if doc is None:
            doc = {}
        if not isinstance(doc, dict):
            raise ConfigError(f"{f}: a config file holds a mapping of keys, got {type(doc).__name__}")
        merged = deep_merge(merged, doc)
    return deep_merge(merged, dict(values or {}))


@dataclass(frozen=True)
class InputPlan:
    """Which sprocket input an experiment's runs use, and why.

    Attributes:
        experiment: the experiment's name.
        input: ``"recorded"`` (the published sprocket speeds), ``"commanded"`` (its commanded (V, omega)
            profile), ``"download"`` (recorded if the download at run time succeeds, else commanded;
            with ``input: recorded`` the run fails instead) or ``"missing"`` (``input: recorded`` and the
            recording is unavailable: the run stops with an error).
        reason: why, naming the file, the directory looked in and the config key.
        published: whether the authors published a recording of the experiment (fig21: no).
    """

    experiment: str
    input: str
    reason: str
    published: bool = True


def input_plans(
    config: Mapping[str, Any],
    published: str | Path = "results/published",
    params_dir: Path | None = None,
) -> list[InputPlan]:
    """The input every experiment of the workflow (runs, reduced runs and sweeps) will run on.

    The runs read the recordings in ``results/published`` only; the ``published_inputs`` job puts them
    there and, for those it could not provide, says why in its ``inputs.json`` (it does not run again
    while that file exists). Before it has run, a recording is looked for where that job will copy it from
    (``data.published_dir``, else :func:`bunker.published.default_data_dir`); one not found there is
    downloaded at run time when ``data.download`` is true.

    Args:
        config: the (validated) workflow config.
        published: the pipeline's directory of published inputs (``results/published``).
        params_dir: the parameter directory of the experiments (None: the packaged one).

    Returns:
        One plan per experiment, in the order the config names them.
    """
    import json

    from bunker.published import default_data_dir
    from bunker.spec.experiment import load_experiment

    names = list(config.get("experiments", []))
    names += list((config.get("reduced") or {}).get("experiments", []) or [])
    names += [s.get("experiment") for s in config.get("sweeps", []) or []]
    mode = config.get("input", "auto")
    data = config.get("data") or {}
    src = Path(data["published_dir"]) if data.get("published_dir") else default_data_dir()
    done = Path(published) / "inputs.json"
    try:
        provided = json.loads(done.read_text()) if done.is_file() else None
    except (OSError, ValueError):  # damaged: the files in ``published`` still say what the runs read
        provided = None
    plans = []
    for name in dict.fromkeys(n for n in names if n):
        rec = load_experiment(name, params_dir).recorded_file
        if rec is None:
            plans.append(InputPlan(name, "commanded", "no recording of it was published", published=False))
            continue
        if mode == "commanded":
            plans.append(InputPlan(name, "commanded", "config input: commanded"))
            continue
        if (Path(published) / rec).is_file():
            plan, why = "recorded", f"{rec} in {published}"
        elif provided is not None:
            notes = [n for n in provided.get("notes", []) if n.startswith(f"{rec} ")]
            why = f"{notes[0] if notes else rec + ' unavailable'} (says {done}; delete it to look again)"
            plan = "commanded"
        elif (src / rec).is_file():
            plan, why = "recorded", f"{rec} found in {src}"
        elif data.get("download", True):
            plan, why = "download", f"{rec} not in {src}; to be downloaded at run time (data.download: true)"
        else:
            plan, why = "commanded", f"{rec} not in {src} and data.download is false"
        if mode == "recorded" and plan == "commanded":
            plan, why = "missing", why + "; with input: recorded the run stops with an error"
        plans.append(InputPlan(name, plan, why))
    return plans


def input_notice(plans: Sequence[InputPlan]) -> list[str]:
    """Lines for the terminal and the report saying which experiments run on commanded inputs and why.

    Args:
        plans: from :func:`input_plans`.

    Returns:
        No lines when every experiment with a published recording runs on it; else a ``WARNING``
        line naming the experiments that run (or may run) on their commanded profiles, then one line per
        experiment that is not run on its recording, with the reason.
    """
    off = [p for p in plans if p.published and p.input != "recorded"]
    if not off:
        return []
    sure = [p.experiment for p in off if p.input == "commanded"]
    maybe = [p.experiment for p in off if p.input == "download"]
    fail = [p.experiment for p in off if p.input == "missing"]
    parts = []
    if sure:
        parts.append(
            f"{', '.join(sure)} run on their commanded (V, omega) profiles instead of the sprocket speeds "
            "recorded on the robot, so their results are not the paper's"
        )
    if maybe:
        parts.append(
            f"{', '.join(maybe)} run on their commanded profiles if the download of their recordings fails"
        )
    if fail:
        parts.append(
            f"{', '.join(fail)} stop with an error (input: recorded, and the recording is unavailable)"
        )
    advice = (
        ""
        if all(p.reason == "config input: commanded" for p in off)
        else "; the published files are given with BUNKER_DATA_DIR, data.published_dir or `bunker fetch-data`"
    )
    lines = ["WARNING: " + "; ".join(parts) + advice + ":"]
    lines += [f"  {p.experiment}: {p.input}: {p.reason}" for p in plans if p.input != "recorded"]
    return lines
