"""The reproduction workflow's steps as one-call functions (``workflow/scripts/*.py`` call these).

Each function reads and writes files only through its arguments, so that it can be used and tested
without Snakemake. The workflow (``Snakefile``, ``workflow/rules/*.smk``) only wires them together:

========================  =====================================================================
step                      function
========================  =====================================================================
parse time                :func:`check_config`, :func:`measured_spec`, :func:`sweep_table`,
                          :func:`runtime_minutes`
inputs                    :func:`provide_published`
preprocess                :func:`preprocess_experiment`
simulate                  :func:`simulate_experiment`
metrics                   :func:`score_experiment`, :func:`summarise`, :func:`compare_variants`
visualize                 :func:`visualize_experiment`, :func:`record_experiment`
sweeps                    :func:`sweep_summary`
reduced mode              :func:`reduced_belt_path`, :func:`simulate_reduced`, :func:`compare_reduced`
========================  =====================================================================

Result layout (relative to the working directory): ``results/published/`` (verified copies of the
published inputs and ``inputs.json``), ``results/measured/<experiment>/measured.csv``,
``results/<variant>/<experiment>/{signals.csv, run.json, scene.npz, scores.csv, figure.png,
sinkage.png, <experiment>_<variant>.rrd}``, ``results/metrics/`` and ``results/sweeps/<name>/``;
the reduced mode writes ``results/reduced/{belt_path.npz, <experiment>/signals.csv, run.json}`` and
``results/metrics/reduced_vs_full.{csv,png}``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

__all__ = [
    "ConfigError",
    "SWEEP_STATS",
    "check_config",
    "compare_reduced",
    "compare_variants",
    "measured_spec",
    "paper_signals",
    "preprocess_experiment",
    "provide_published",
    "record_experiment",
    "reduced_belt_path",
    "runtime_minutes",
    "score_experiment",
    "simulate_experiment",
    "simulate_reduced",
    "summarise",
    "sweep_summary",
    "sweep_table",
    "visualize_experiment",
]

SWEEP_STATS = ("final", "mean", "min", "max", "absmax")
"""Statistics a sweep output may ask for (``<stat>_<column>``, e.g. ``final_yaw``, ``mean_speed``)."""

DEFAULT_SIGNALS = ("yaw", "vx", "vy", "speed", "yaw_rate")
"""Signals scored for an experiment without published TIC values."""

MEASURED_OPTIONS_FILE = "preprocess.yaml"
"""Name of the optional preprocessing options file in a measured-data directory."""

_NOT_RECORDINGS = {MEASURED_OPTIONS_FILE, "README.md", "README.txt", "manifest.yaml"}


class ConfigError(ValueError):
    """The workflow configuration names something that does not exist or is inconsistent."""


# --------------------------------------------------------------------------------------------------
# small helpers


def _atomic_text(path: Path, text: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _write_csv(df: pd.DataFrame, path: Path) -> Path:
    return _atomic_text(Path(path), df.to_csv(index=False, float_format="%.6g"))


def _read_table(path: str | Path | None) -> pd.DataFrame | None:
    return None if path is None else pd.read_csv(path)


def paper_signals(experiment: str) -> list[str]:
    """Signals with a TIC published for ``experiment`` (a paper figure key), else :data:`DEFAULT_SIGNALS`."""
    from bunker.metrics import paper_tic_table

    paper = paper_tic_table()
    sig = paper.loc[paper["figure"] == experiment, "signal"].tolist()
    return sig or list(DEFAULT_SIGNALS)


def _with_derived(sim: pd.DataFrame) -> pd.DataFrame:
    """Simulated table plus the derived columns the paper compares (``long_accel`` = ``imu_ax``)."""
    sim = sim.copy()
    if "long_accel" not in sim and "imu_ax" in sim:
        sim["long_accel"] = sim["imu_ax"]
    return sim


# --------------------------------------------------------------------------------------------------
# parse time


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


def sweep_overrides(table: pd.DataFrame, run: str) -> list[str]:
    """The ``section.key=value`` overrides of one run of :func:`sweep_table`."""
    row = table.loc[run]
    return [f"{k}={_scalar_text(v)}" for k, v in row.items()]


def _scalar_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v).strip()


def check_config(config: Mapping[str, Any], params_dir: Path | None = None) -> None:
    """Check names and overrides of a (schema-validated) workflow config against ``params/``.

    Every experiment x variant and every sweep run is loaded with :func:`bunker.spec.load_setup`, so a
    bad override key or value fails here, at parse time, with the spec loader's message.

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
    overrides = list(config.get("overrides", []))
    if not problems:
        for e in exps:
            for v in vars_:
                try:
                    load_setup(e, v, overrides, pdir)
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
        for run in table.index:
            ov = overrides + sweep_overrides(table, run)
            try:
                load_setup(sw["experiment"], sw.get("variant"), ov, pdir)
            except SpecError as exc:
                problems.append(f"{where}, run {run}: {exc}")
    if problems:
        raise ConfigError("invalid workflow configuration:\n  - " + "\n  - ".join(problems))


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


# --------------------------------------------------------------------------------------------------
# inputs


def provide_published(
    dest: str | Path,
    source_dir: str | Path | None = None,
    download: bool = True,
    timeout: float = 30.0,
) -> dict[str, Any]:
    """Make the authors' published files available in ``dest`` (verified) and write ``dest/inputs.json``.

    Each file of ``raw_data/manifest.yaml`` is kept if ``dest`` already has it with the right SHA-256,
    else copied from ``source_dir`` (default :func:`bunker.published.default_data_dir`) when that has a
    valid copy, else downloaded (if ``download``) and verified. A file that none of these provides is
    not an error: ``inputs.json`` records it as unavailable (and why), and the experiments then run on
    their commanded profiles.

    Returns:
        The content of ``inputs.json``: ``files`` (name -> ``{"available", "origin", "experiment",
        "kind"}``), ``source`` (``copied from <dir>``, ``downloaded``, ``partial`` or ``unavailable``),
        ``directory`` and ``notes``.
    """
    from bunker.published import default_data_dir, published_entries, verify_file

    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    src = Path(source_dir) if source_dir else default_data_dir()
    notes: list[str] = []
    files: dict[str, dict[str, Any]] = {}
    for e in published_entries():
        name = Path(e.file).name
        origin, why = _provide_file(
            dest / name, src / name, e.source, e.sha256, download, timeout, verify_file
        )
        if why:
            notes.append(why)
        files[name] = {
            "available": origin is not None,
            "origin": origin,
            "kind": e.kind,
            "experiment": e.experiment,
        }
    origins = {f["origin"] for f in files.values()}
    if None in origins:
        source = "partial" if len(origins) > 1 else "unavailable"
        notes.append("experiments whose recording is unavailable run on their commanded profiles")
    elif origins == {"downloaded"}:
        source = "downloaded"
    elif origins <= {"copied", "kept"}:
        source = f"copied from {src}"
    else:
        source = f"copied from {src} and downloaded"
    from bunker.version import provenance

    info = {"source": source, "directory": str(dest), "files": files, "notes": notes, "bunker": provenance()}
    _atomic_text(dest / "inputs.json", json.dumps(info, indent=2) + "\n")
    return info


def _provide_file(target, src, url, sha256, download, timeout, verify) -> tuple[str | None, str]:
    """(origin, note) of one published file: "kept", "copied", "downloaded" or None (unavailable)."""
    import urllib.request

    if target.is_file():
        try:
            verify(target, sha256)
            return "kept", ""
        except ValueError:
            target.unlink()
    attempts = [("copied", lambda: src.read_bytes())] if src.is_file() else []
    if download:
        attempts.append(("downloaded", lambda: urllib.request.urlopen(url, timeout=timeout).read()))  # noqa: S310
    notes = [] if src.is_file() else [f"{src} not found"]
    for origin, read in attempts:
        tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        try:
            tmp.write_bytes(read())
            verify(tmp, sha256)
            os.replace(tmp, target)
            return origin, ""
        except (OSError, ValueError) as exc:
            notes.append(f"{'copy' if origin == 'copied' else 'download'} failed: {exc}")
        finally:
            tmp.unlink(missing_ok=True)
    if not download:
        notes.append("download disabled (data.download: false)")
    return None, f"{target.name} unavailable: " + "; ".join(notes)


# --------------------------------------------------------------------------------------------------
# preprocess


def preprocess_experiment(
    sources: Sequence[str | Path], out_dir: str | Path, options: str | Path | Mapping | None = None
) -> dict[str, Any]:
    """Run :func:`bunker.data.preprocess.preprocess` on an experiment's recordings.

    Args:
        sources: recordings (files or ROS 2 bag directories).
        out_dir: directory for ``measured.csv`` and ``preprocess.json``.
        options: a preprocess YAML path, a mapping of options, or None for the defaults.

    Returns:
        The content of ``preprocess.json``.
    """
    from bunker.data.preprocess import load_options, options_from_dict, preprocess

    if options is None:
        opt = None
    elif isinstance(options, Mapping):
        opt = options_from_dict(dict(options), where="config measured options")
    else:
        opt = load_options(options)
    return preprocess([Path(s) for s in sources], Path(out_dir), opt)


# --------------------------------------------------------------------------------------------------
# simulate


def simulate_experiment(
    experiment: str,
    variant: str | None,
    out_dir: str | Path,
    *,
    data_dir: str | Path | None = None,
    input_source: str = "auto",
    stop_time: float | None = None,
    overrides: Sequence[str] = (),
    scene: bool = False,
    log: IO[str] | None = None,
) -> dict[str, Any]:
    """Simulate one experiment and write ``out_dir/signals.csv``, ``run.json`` (and ``scene.npz``).

    Args:
        experiment: experiment name (``params/experiments/<name>.yaml``).
        variant: vehicle variant, or None for the experiment's.
        out_dir: output directory (written atomically by :func:`bunker.sim.output.write_result`).
        data_dir: directory of the published recordings (None: commanded inputs only).
        input_source: ``auto``, ``recorded`` or ``commanded``.
        stop_time: simulated time [s]; None = the experiment's.
        overrides: ``section.key=value`` strings.
        scene: also record the body poses (``scene.npz``, for the Rerun recording).
        log: stream for progress lines (None: silent).

    Returns:
        The run metadata (content of ``run.json``).
    """
    from bunker.cli import _use_fast_exudyn
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, list(overrides))
    _use_fast_exudyn(setup.solver.exudyn_fast)
    from bunker.sim.output import write_result
    from bunker.sim.run import run

    def progress(t: float, t_end: float, wall: float) -> None:
        print(f"t = {t:7.3f} / {t_end:g} s   wall {wall:7.1f} s", file=log, flush=True)

    res = run(
        setup,
        Path(data_dir) if data_dir is not None else None,
        input_source,
        stop_time,
        record_scene=scene,
        progress=progress if log is not None else None,
    )
    write_result(res, Path(out_dir))
    if log is not None:
        i = res.info
        print(
            f"{experiment} ({setup.vehicle.variant}): {i['stop_time_s']:g} s in {i['wall_time_s']:.1f} s, "
            f"input {i['input_source']} ({i['input_description']})",
            file=log,
            flush=True,
        )
    return res.info


# --------------------------------------------------------------------------------------------------
# metrics


def score_experiment(
    signals_csv: str | Path,
    out_csv: str | Path,
    experiment: str,
    variant: str = "",
    measured_csv: str | Path | None = None,
    signals: Sequence[str] | None = None,
    dt: float = 0.02,
) -> pd.DataFrame:
    """TIC, RMSE and bias per signal of one run against its measurement (``scores.csv``).

    Without a measurement (``measured_csv`` None) every row says "no measurement"; when the two do not
    overlap in time every row says "no common time". ``long_accel`` of the simulation is ``imu_ax``.

    Args:
        signals_csv: the run's ``signals.csv``.
        out_csv: output table.
        experiment, variant: written into each row.
        measured_csv: ``measured.csv`` of :func:`preprocess_experiment`, or None.
        signals: signals to score; None = :func:`paper_signals` of the experiment.
        dt: common time base [s].

    Returns:
        Columns experiment, variant, signal, unit, tic, rmse, bias, n, status.
    """
    from bunker.metrics import score_table

    sim = _with_derived(pd.read_csv(signals_csv))
    cols = list(signals) if signals else paper_signals(experiment)
    meas = _read_table(measured_csv)
    if meas is None:
        meas = pd.DataFrame({"t": pd.Series(dtype=float)})
    try:
        table = score_table(sim, meas, cols, experiment, dt)
    except ValueError as exc:
        if "no common time" not in str(exc) and "no grid point" not in str(exc):
            raise
        table = score_table(sim, pd.DataFrame({"t": pd.Series(dtype=float)}), cols, experiment, dt)
        table["status"] = "no common time"
    table.insert(1, "variant", variant)
    _write_csv(table, Path(out_csv))
    return table


def summarise(
    score_csvs: Iterable[str | Path],
    run_jsons: Iterable[str | Path],
    out_scores_csv: str | Path,
    out_summary_csv: str | Path,
    out_runs_csv: str | Path,
    out_png: str | Path,
    measured: Mapping[str, bool] | None = None,
) -> pd.DataFrame:
    """Collect the runs' scores into the summary beside the paper's TIC, and list the runs' inputs.

    Writes ``out_scores_csv`` (every score row of every run), ``out_summary_csv``
    (:func:`bunker.metrics.summary_table` per variant: one row per published TIC with the project's TIC
    or "no measurement"), ``out_runs_csv`` (per run: input source, whether a measurement was scored,
    simulated and wall time) and ``out_png`` (the summary as a table figure).

    Args:
        score_csvs: ``scores.csv`` of :func:`score_experiment`.
        run_jsons: ``run.json`` of the same runs (any order).
        measured: experiment -> whether a measurement exists (for the runs table).

    Returns:
        The summary table (columns variant, figure, experiment, signal, paper_label, paper_tic,
        project_tic, project_n, status).
    """
    from bunker.metrics import EXPERIMENTS, summary_table
    from bunker.viz.figures import plot_metrics_table

    scores = pd.concat([pd.read_csv(p) for p in score_csvs], ignore_index=True)
    scores["variant"] = scores["variant"].fillna("").astype(str)
    _write_csv(scores, Path(out_scores_csv))
    parts = []
    for variant, group in scores.groupby("variant", sort=False):
        exps = [e for e in dict.fromkeys(group["experiment"]) if e in EXPERIMENTS]
        if not exps:
            continue
        part = summary_table(group, exps)
        part.insert(0, "variant", variant)
        parts.append(part)
    cols = ["variant", "figure", "experiment", "signal", "paper_label", "paper_tic", "project_tic"]
    summary = (
        pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=[*cols, "project_n", "status"])
    )
    _write_csv(summary, Path(out_summary_csv))

    runs = []
    for p in run_jsons:
        info = json.loads(Path(p).read_text())
        exp = info.get("experiment", "")
        runs.append(
            {
                "experiment": exp,
                "variant": info.get("variant", ""),
                "input_source": info.get("input_source", ""),
                "input_description": info.get("input_description", ""),
                "measurement": "yes" if (measured or {}).get(exp) else "no measurement",
                "stop_time_s": info.get("stop_time_s"),
                "wall_time_s": info.get("wall_time_s"),
                "real_time_factor": info.get("real_time_factor"),
                "overrides": " ".join(info.get("overrides", [])),
            }
        )
    _write_csv(pd.DataFrame(runs), Path(out_runs_csv))

    if summary.empty:
        shown = pd.DataFrame({"status": ["no experiment with a published TIC"]})
    else:
        shown = _summary_display(summary)
    plot_metrics_table(shown, out_png, title="TIC: paper vs project (per variant)")
    return summary


def _summary_display(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per published TIC in paper order (label: signal): figure, paper TIC, one column per variant."""
    rows: dict[tuple[str, str], dict[str, Any]] = {}
    for r in summary.itertuples(index=False):
        row = rows.setdefault((r.figure, r.signal), {"figure": r.figure, "paper TIC": r.paper_tic})
        row[str(r.variant)] = _fmt_tic(r.project_tic)
    return pd.DataFrame(list(rows.values()), index=[sig for _, sig in rows])


def _fmt_tic(v: Any) -> str:
    try:
        return f"{float(v):.3f}"
    except (TypeError, ValueError):
        return str(v)


def compare_variants(
    runs: Iterable[tuple[str, str, str | Path]],
    reference: str,
    out_csv: str | Path,
    out_png: str | Path | None = None,
    signals: Sequence[str] | None = None,
    dt: float = 0.02,
) -> pd.DataFrame:
    """TIC (and RMSE, bias) between each variant and the reference variant, per experiment and signal.

    Args:
        runs: ``(experiment, variant, signals_csv)`` of every run.
        reference: the variant the others are compared with (the "measured" side of eq. 6).
        out_csv: output table; out_png: optional table figure of the TIC.
        signals: signals compared; None = :func:`paper_signals` per experiment.

    Returns:
        Columns experiment, variant, reference, signal, tic, rmse, bias, n, status; ``status`` explains
        NaN rows (e.g. both series identically zero). Empty when there is only one variant.
    """
    from bunker.metrics import variant_tic

    tables: dict[tuple[str, str], pd.DataFrame] = {}
    for exp, var, path in runs:
        tables[(exp, var)] = _with_derived(pd.read_csv(path))
    rows = []
    for (exp, var), df in tables.items():
        if var == reference or (exp, reference) not in tables:
            continue
        ref = tables[(exp, reference)]
        for c in list(signals) if signals else paper_signals(exp):
            row = {"experiment": exp, "variant": var, "reference": reference, "signal": c}
            try:
                r = variant_tic(df, ref, [c], dt).iloc[0]
                row.update(tic=r["tic"], rmse=r["rmse"], bias=r["bias"], n=int(r["n"]), status="ok")
            except (KeyError, ValueError) as exc:
                row.update(tic=np.nan, rmse=np.nan, bias=np.nan, n=0, status=str(exc))
            rows.append(row)
    cols = ["experiment", "variant", "reference", "signal", "tic", "rmse", "bias", "n", "status"]
    out = pd.DataFrame(rows, columns=cols)
    _write_csv(out, Path(out_csv))
    if out_png is not None:
        from bunker.viz.figures import plot_metrics_table

        if out.empty:
            shown = pd.DataFrame({"status": [f"one variant only ({reference}): nothing to compare"]})
        else:
            rows: dict[tuple[str, str], dict[str, Any]] = {}
            for r in out.itertuples(index=False):
                rows.setdefault((r.experiment, r.signal), {"experiment": r.experiment})[r.variant] = r.tic
            shown = pd.DataFrame(list(rows.values()), index=[sig for _, sig in rows])
        plot_metrics_table(shown, out_png, title=f"TIC between variants and {reference}")
    return out


# --------------------------------------------------------------------------------------------------
# visualize


def _tic_by_signal(scores_csv: str | Path | None) -> dict[str, float] | None:
    if scores_csv is None:
        return None
    s = pd.read_csv(scores_csv)
    ok = s[s["status"] == "ok"]
    return {str(r.signal): float(r.tic) for r in ok.itertuples()} or None


def visualize_experiment(
    signals_csv: str | Path,
    experiment: str,
    out_png: str | Path | None,
    measured_csv: str | Path | None = None,
    scores_csv: str | Path | None = None,
    sinkage_png: str | Path | None = None,
) -> list[Path]:
    """The paper-style figure of a run and/or its grouser-sinkage figure (paper Fig 19).

    Args:
        signals_csv: the run's ``signals.csv``; measured_csv: its ``measured.csv`` or None.
        experiment: experiment name (picks the paper figure's layout).
        out_png: the main figure, or None; sinkage_png: the sinkage figure (fig18/fig20), or None.
        scores_csv: ``scores.csv``; the TIC of scored signals is shown in the panel titles.

    Returns:
        The written paths.
    """
    from bunker.viz.figures import plot_experiment, plot_sinkage

    sig = pd.read_csv(signals_csv)
    meas = _read_table(measured_csv)
    out = []
    if out_png is not None:
        out.append(plot_experiment(sig, meas, experiment, out_png, tic=_tic_by_signal(scores_csv)))
    if sinkage_png is not None:
        out.append(plot_sinkage(sig, experiment, sinkage_png, measured=meas))
    return out


def record_experiment(
    signals_csv: str | Path,
    scene_npz: str | Path | None,
    experiment: str,
    variant: str | None,
    out_rrd: str | Path,
    measured_csv: str | Path | None = None,
    chassis_mesh: str | Path | None = None,
    overrides: Sequence[str] = (),
    model: str = "full",
) -> Path:
    """The Rerun recording of a run: 3-D scene (with the chassis mesh when available) and signals.

    Args:
        signals_csv, scene_npz: the run's ``signals.csv`` and ``scene.npz`` (None: signals only).
        experiment, variant, overrides: as simulated (the vehicle and terrain geometry are reloaded).
        out_rrd: output ``.rrd``; its recording is named ``<experiment>_<variant>`` (``..._reduced``
            and its own recording id for ``model="reduced"``).
        measured_csv: ``measured.csv`` or None.
        chassis_mesh: the authors' ``chassis.stl``; None or a missing file draws a box.
    """
    from bunker.spec import load_setup
    from bunker.viz.from_result import load_scene_npz, scene_trajectory
    from bunker.viz.rerun_log import write_rrd

    setup = load_setup(experiment, variant, list(overrides))
    mesh = Path(chassis_mesh) if chassis_mesh is not None and Path(chassis_mesh).is_file() else None
    scene = None
    if scene_npz is not None:
        scene = scene_trajectory(load_scene_npz(scene_npz), setup.vehicle, setup.terrain, mesh)
    name = f"{experiment}_{setup.vehicle.variant}"
    rid = None
    if model == "reduced":
        from bunker.viz.rerun_log import recording_id_for

        name += "_reduced"
        rid = recording_id_for(f"{experiment}_reduced")
    elif model != "full":
        raise ValueError(f"record_experiment: model {model!r} unknown; valid: full, reduced")
    return write_rrd(
        out_rrd, name, pd.read_csv(signals_csv), scene, _read_table(measured_csv), recording_id=rid
    )


# --------------------------------------------------------------------------------------------------
# sweeps


def _stat(values: np.ndarray, stat: str) -> float:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return float("nan")
    return float(
        {"final": v[-1], "mean": v.mean(), "min": v.min(), "max": v.max(), "absmax": np.abs(v).max()}[stat]
    )


def sweep_summary(
    sweep: Mapping[str, Any],
    signals_csvs: Sequence[str | Path],
    out_csv: str | Path,
    out_png: str | Path,
) -> pd.DataFrame:
    """Chosen outputs of every sweep run against the swept parameters (table and plot).

    Args:
        sweep: the sweep's config entry (``name``, ``experiment``, ``table`` or ``rows``, ``outputs``:
            ``<stat>_<column>`` names with stat in :data:`SWEEP_STATS`, e.g. ``final_yaw``).
        signals_csvs: ``signals.csv`` of the runs, in the order of :func:`sweep_table`.
        out_csv: one row per run: id, the parameters, the outputs.
        out_png: one panel per output against the first swept parameter (one line per combination of
            the other parameters); a categorical axis when that parameter is not numeric.

    Returns:
        The written table.
    """
    table = sweep_table(sweep)
    outputs = list(sweep["outputs"])
    if len(signals_csvs) != len(table):
        raise ValueError(
            f"sweep {sweep.get('name')!r}: {len(table)} runs but {len(signals_csvs)} signal tables"
        )
    title = f"sweep {sweep.get('name', '')}: {sweep.get('experiment', '')}"
    rows = []
    for run, path in zip(table.index, signals_csvs, strict=True):
        sig = pd.read_csv(path)
        row: dict[str, Any] = {"id": run, **table.loc[run].to_dict()}
        for out in outputs:
            stat, _, col = out.partition("_")
            if stat not in SWEEP_STATS or col not in sig:
                raise KeyError(
                    f"sweep output {out!r}: need <stat>_<column>, stat in {SWEEP_STATS}, a signals.csv column"
                )
            row[out] = _stat(sig[col].to_numpy(dtype=float), stat)
        rows.append(row)
    df = pd.DataFrame(rows)
    _write_csv(df, Path(out_csv))
    _plot_sweep(df, list(table.columns), list(outputs), Path(out_png), title)
    return df


def _plot_sweep(df: pd.DataFrame, params: list[str], outputs: list[str], out_png: Path, title: str) -> None:
    import matplotlib.style as mpl_style
    from matplotlib.figure import Figure

    x_name = params[0]
    x_num = pd.to_numeric(df[x_name], errors="coerce")
    numeric = bool(x_num.notna().all())
    others = params[1:]
    groups = df.groupby(others, sort=False) if others else [((), df)]
    with mpl_style.context("default"):
        fig = Figure(figsize=(4.2 * len(outputs), 3.6))
        axes = np.atleast_1d(fig.subplots(1, len(outputs)))
        for ax, out in zip(axes, outputs, strict=True):
            for key, g in groups:
                key = key if isinstance(key, tuple) else (key,)
                label = ", ".join(f"{k}={v}" for k, v in zip(others, key, strict=True)) or None
                x = pd.to_numeric(g[x_name]) if numeric else g[x_name].astype(str)
                order = np.argsort(x.to_numpy()) if numeric else np.arange(len(g))
                ax.plot(np.asarray(x)[order], g[out].to_numpy()[order], marker="o", label=label)
            ax.set_xlabel(x_name, fontsize=8)
            ax.set_ylabel(out)
            ax.grid(True, linewidth=0.4, alpha=0.6)
            if others:
                ax.legend(fontsize=7)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        out_png.parent.mkdir(parents=True, exist_ok=True)
        tmp = out_png.with_name(f".{out_png.name}.{os.getpid()}.tmp")
        try:
            fig.savefig(tmp, format="png", dpi=110, metadata={"Software": None})
            os.replace(tmp, out_png)
        finally:
            tmp.unlink(missing_ok=True)


# --------------------------------------------------------------------------------------------------
# reduced mode

REDUCED_SIGNALS = ("yaw", "yaw_rate", "vx", "vy", "speed", "v_forward", "z", "pitch", "roll")
"""Signals compared between the reduced and the full model (issue 5: yaw, yaw rate, vx, vy, speed)."""


def reduced_belt_path(variant: str | None, out_file: str | Path, overrides: Sequence[str] = ()) -> Path:
    """Settle the full model at rest and write the reduced model's belt path (:mod:`bunker.reduced.belt`).

    The file is written atomically; an existing file with the same cache key is kept as it is.
    """
    from bunker.reduced.belt import SETTLE_EXPERIMENT, belt_path
    from bunker.spec import load_setup

    setup = load_setup(SETTLE_EXPERIMENT, variant, list(overrides))
    if setup.reduced.belt_path == "layout":
        # nothing to settle; still write the file so that the workflow has one input
        from bunker.reduced.belt import layout_path, save

        return save(layout_path(setup.vehicle), Path(out_file), "layout")
    belt_path(setup, Path(out_file))
    return Path(out_file)


def simulate_reduced(
    experiment: str,
    variant: str | None,
    out_dir: str | Path,
    *,
    data_dir: str | Path | None = None,
    input_source: str = "auto",
    stop_time: float | None = None,
    overrides: Sequence[str] = (),
    belt_file: str | Path | None = None,
    record_scene: bool = False,
    log: IO[str] | None = None,
) -> dict[str, Any]:
    """Run the reduced model and write ``out_dir/signals.csv`` and ``run.json`` (atomically), and
    ``scene.npz`` with ``record_scene``.

    Args:
        belt_file: the belt path written by :func:`reduced_belt_path` (None: the user cache).
        Others as :func:`simulate_experiment`.
    """
    from bunker.reduced import run_reduced
    from bunker.sim.output import write_result
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, list(overrides))
    res = run_reduced(
        setup,
        Path(data_dir) if data_dir is not None else None,
        input_source,
        stop_time,
        belt_file=Path(belt_file) if belt_file is not None else None,
        record_scene=record_scene,
    )
    write_result(res, Path(out_dir))
    if log is not None:
        i = res.info
        print(
            f"{experiment} (reduced, {setup.vehicle.variant}): {i['stop_time_s']:g} s in "
            f"{i['wall_time_solve_s']:.2f} s (RTF {i['real_time_factor']:.4f}), input {i['input_source']}",
            file=log,
            flush=True,
        )
    return res.info


def compare_reduced(
    runs: Iterable[tuple[str, str | Path, str | Path, str | Path, str | Path]],
    out_csv: str | Path,
    out_png: str | Path | None = None,
    signals: Sequence[str] = REDUCED_SIGNALS,
    dt: float = 0.02,
) -> pd.DataFrame:
    """TIC of the reduced model against the full model, per experiment and signal, with both speeds.

    Args:
        runs: ``(experiment, full signals.csv, full run.json, reduced signals.csv, reduced run.json)``.
        out_csv: the table; out_png: yaw rate and forward speed of both models over time, per experiment.

    Returns:
        Columns experiment, signal, tic, rmse, bias, n, status, rtf_full, rtf_reduced, speed_up.
    """
    from bunker.metrics import variant_tic

    rows = []
    traces = []
    for exp, full_csv, full_json, red_csv, red_json in runs:
        full = _with_derived(pd.read_csv(full_csv))
        red = _with_derived(pd.read_csv(red_csv))
        rtf_f = float(json.loads(Path(full_json).read_text())["real_time_factor"])
        rtf_r = float(json.loads(Path(red_json).read_text())["real_time_factor"])
        traces.append((exp, full, red))
        for c in signals:
            row = {"experiment": exp, "signal": c}
            try:
                r = variant_tic(red, full, [c], dt).iloc[0]
                row.update(tic=r["tic"], rmse=r["rmse"], bias=r["bias"], n=int(r["n"]), status="ok")
            except (KeyError, ValueError) as exc:
                row.update(tic=np.nan, rmse=np.nan, bias=np.nan, n=0, status=str(exc))
            row.update(rtf_full=rtf_f, rtf_reduced=rtf_r, speed_up=rtf_f / rtf_r if rtf_r > 0 else np.nan)
            rows.append(row)
    cols = [
        "experiment",
        "signal",
        "tic",
        "rmse",
        "bias",
        "n",
        "status",
        "rtf_full",
        "rtf_reduced",
        "speed_up",
    ]
    out = pd.DataFrame(rows, columns=cols)
    _write_csv(out, Path(out_csv))
    if out_png is not None:
        from bunker.viz.figures import plot_reduced_vs_full

        plot_reduced_vs_full(traces, out, Path(out_png))
    return out
