"""The workflow's calibration steps (config ``calibration:``, ``workflow/rules/calibrate.smk``).

When the experiments of ``calibration.experiments`` have measurements, the workflow

1. fits ``calibration.fit`` on them (:func:`fit_experiments`, :func:`bunker.calibrate.calibrate`):
   ``results/calibration/fit/{fitted.yaml, calibration.json, calibration.png}``;
2. runs every fitted and held-out experiment that has a measurement twice with the calibration's model
   (:func:`simulate_calibrated`): at the defaults (``results/calibration/default/<experiment>/``) and
   with ``fitted.yaml`` (``results/calibration/fitted/<experiment>/``), each over its measurement's
   span, and scores both against the measurement (the pipeline's scoring, :func:`bunker.steps.metrics.
   score_experiment`);
3. puts the TIC before and after beside the paper's (:func:`calibration_summary`):
   ``results/calibration/summary.{csv,png}``.

:func:`check_calibration` checks the block when the workflow is parsed (called by
:func:`bunker.steps.config.check_config`), :func:`calibration_plan` says which experiments take part.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import pandas as pd

from bunker.errors import ConfigError

__all__ = [
    "CALIBRATION_DIR",
    "FIT_FILES",
    "STAGES",
    "CalibrationPlan",
    "attempt_dir",
    "calibration_plan",
    "calibration_run_inputs",
    "calibration_targets",
    "calibration_summary",
    "check_calibration",
    "fit_experiments",
    "measured_span",
    "run_model",
    "simulate_calibrated",
]

CALIBRATION_DIR = "results/calibration"
"""Where the workflow writes the calibration's outputs."""

STAGES = ("default", "fitted")
"""The two runs of each calibration experiment: at the defaults and with the fitted values."""

MODELS = ("reduced", "full", "reduced-then-full")
"""Models of the fit (``calibration.model``)."""

FIT_FILES = ("fitted.yaml", "calibration.json", "calibration.png")
"""The fit's outputs in ``results/calibration/fit/`` (rule ``calibrate``)."""

ATTEMPT_SUFFIX = "_attempt"
"""The fit runs in ``<fit dir>_attempt/`` (:func:`attempt_dir`); a failed fit leaves the fit dir as it was."""


def run_model(fit_model: str) -> str:
    """The model of the runs before and after a fit with ``fit_model``: reduced for reduced, else full."""
    if fit_model not in MODELS:
        raise ValueError(f"calibration model {fit_model!r} unknown; valid: {', '.join(MODELS)}")
    return "reduced" if fit_model == "reduced" else "full"


@dataclass(frozen=True)
class CalibrationPlan:
    """Which experiments the workflow's calibration uses, and why others are left out.

    Attributes:
        fitted: experiments fitted on (those of ``calibration.experiments`` with a measurement).
        held_out: held-out experiments with a measurement (re-simulated and scored, not fitted).
        notes: one line per experiment left out (no measurement), for the terminal and the report.
    """

    fitted: tuple[str, ...] = ()
    held_out: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def active(self) -> bool:
        """Whether the calibration runs (some fitted experiment has a measurement)."""
        return bool(self.fitted)

    @property
    def experiments(self) -> tuple[str, ...]:
        """Every experiment that is run before and after the fit: the fitted ones, then the held-out."""
        return self.fitted + self.held_out

    def role(self, experiment: str) -> str:
        """``fitted`` or ``held_out``."""
        return "fitted" if experiment in self.fitted else "held_out"


def calibration_plan(config: Mapping[str, Any], measured: Mapping[str, Any | None]) -> CalibrationPlan:
    """The experiments of a (checked) config's calibration that have measurements.

    Args:
        config: the validated workflow config.
        measured: experiment -> its measurement spec (:func:`bunker.steps.config.measured_spec`) or None.

    Returns:
        The plan; not :attr:`CalibrationPlan.active` when ``calibration.experiments`` is empty or none
        of them has a measurement (then nothing is run and the notes say why).

    Raises:
        ConfigError: some but not all of ``calibration.experiments`` have a measurement (a joint fit
            that silently left one out would answer another question), or ``input: commanded`` (the
            fit's runs take the recorded inputs where published).
    """
    cal = config.get("calibration") or {}
    fit_exps = list(cal.get("experiments") or [])
    held = list(cal.get("held_out") or [])
    if not fit_exps:
        return CalibrationPlan()
    fitted = tuple(e for e in fit_exps if measured.get(e) is not None)
    if not fitted:
        names = ", ".join(fit_exps)
        note = f"calibration: no experiment of calibration.experiments ({names}) has a measurement"
        note += "; nothing fitted"
        return CalibrationPlan((), (), (note,))
    missing = [e for e in fit_exps if e not in fitted]
    if missing:
        where = (config.get("data") or {}).get("measured_dir", "raw_data/measured")
        raise ConfigError(
            f"calibration.experiments: {missing} have no measurement (no recording in "
            f"data.measured_dir/<experiment>/ = {', '.join(f'{where}/{e}/' for e in missing)}, none in "
            f"measured); {list(fitted)} have one. A joint fit needs all: record them or remove them "
            "from calibration.experiments"
        )
    if config.get("input", "auto") == "commanded":
        raise ConfigError(
            "input: 'commanded' with the calibration of calibration.experiments "
            f"{list(fitted)}: the fit runs every experiment on its recorded sprocket speeds where they "
            "are published (bunker.calibrate), its runs before and after would not; set input: auto or "
            "calibration.experiments: []"
        )
    notes: list[str] = []
    held_ok = tuple(e for e in held if measured.get(e) is not None)
    for e in held:
        if measured.get(e) is None:
            notes.append(f"calibration: held-out {e} has no measurement, so it is not scored")
    return CalibrationPlan(fitted, held_ok, tuple(notes))


def calibration_targets(plan: CalibrationPlan, out: str = CALIBRATION_DIR) -> list[str]:
    """The workflow's calibration outputs, none when the plan is not active."""
    if not plan.active:
        return []
    return [f"{out}/fit/fitted.yaml", f"{out}/summary.csv", f"{out}/summary.png"]


def calibration_run_inputs(
    stage: str,
    experiment: str,
    params: Sequence[str],
    published: str,
    model: str,
    reduced_params: str,
    out: str = CALIBRATION_DIR,
) -> dict[str, Any]:
    """The inputs of one calibration run (rule ``calibration_run``): its parameter files, measurement,
    the published inputs, the fitted values (stage ``fitted``) and, for the reduced model, its belt path
    and settings."""
    inputs: dict[str, Any] = {
        "params": list(params),
        "measured": f"results/measured/{experiment}/measured.csv",
        "published": published,
    }
    if stage == "fitted":
        inputs["fitted"] = f"{out}/fit/fitted.yaml"
    if model == "reduced":
        inputs["belt"] = "results/reduced/belt_path.npz"
        inputs["reduced_params"] = reduced_params
    return inputs


def check_calibration(
    config: Mapping[str, Any], params_dir: Path | None = None
) -> tuple[list[str], list[str]]:
    """Check a (schema-validated) config's ``calibration:`` block against ``params/`` and the config.

    Every fitted and held-out experiment must be one of ``experiments``, the two lists disjoint, ``fit``
    not empty when there are experiments to fit, each path a number of each experiment's setup
    (:func:`bunker.spec.parameter_value`), each bounds entry one of ``fit`` with low < high, the variant
    one of ``variants``, the signals known columns; every run's setup (the overrides and the fitted
    parameters at their bounds) loads.

    Returns:
        (problems, setups checked): the problems as lines naming the key and the value, the setups as
        ``"calibration <experiment>"`` lines.
    """
    from bunker.columns import COLUMNS
    from bunker.spec import SpecError, load_setup, parameter_value

    cal = config.get("calibration") or {}
    fit_exps = list(cal.get("experiments") or [])
    held = list(cal.get("held_out") or [])
    problems: list[str] = []
    checked: list[str] = []
    if not fit_exps:
        if held:
            problems.append(f"calibration.held_out: {held} given but calibration.experiments is empty")
        return problems, checked
    exps = list(config.get("experiments", []))
    for key, names in (("experiments", fit_exps), ("held_out", held)):
        for e in names:
            if e not in exps:
                problems.append(
                    f"calibration.{key}: {e!r} is not one of experiments {exps} (its measurement is "
                    "preprocessed and scored with them)"
                )
    both = sorted(set(fit_exps) & set(held))
    if both:
        problems.append(f"calibration.held_out: {both} are also fitted on (calibration.experiments)")
    fit = list(cal.get("fit") or [])
    if not fit:
        problems.append(
            "calibration.fit: no parameter to fit (give paths such as terrain.soils.sandy_loam.kphi)"
        )
    bounds = dict(cal.get("bounds") or {})
    for path, b in bounds.items():
        if path not in fit:
            problems.append(f"calibration.bounds: {path!r} is not one of calibration.fit {fit}")
        elif not float(b[0]) < float(b[1]):
            problems.append(f"calibration.bounds.{path}: low {b[0]} must be below high {b[1]}")
    variant = cal.get("variant", "as_published")
    if variant not in config.get("variants", []):
        problems.append(f"calibration.variant: {variant!r} is not one of variants {config.get('variants')}")
    for s in cal.get("signals") or []:
        if s not in COLUMNS:
            problems.append(f"calibration.signals: unknown column {s!r}; valid: {', '.join(COLUMNS)}")
    if problems:
        return problems, checked
    from bunker.steps.config import config_overrides

    overrides = config_overrides(config) + list(cal.get("overrides") or [])
    starts: dict[str, dict[str, Any]] = {}  # path -> experiment -> its value
    for e in dict.fromkeys(fit_exps + held):
        try:
            load_setup(e, variant, overrides, params_dir)
        except SpecError as exc:
            problems.append(
                f"calibration.overrides {list(cal.get('overrides') or [])} (experiment {e}): {exc}"
            )
            continue
        values: dict[str, Any] = {}
        for p in fit:
            try:
                values[p] = parameter_value(e, p, variant, overrides, params_dir)
            except SpecError as exc:
                problems.append(f"calibration.fit: {p!r} (experiment {e}): {exc}")
        if len(values) < len(fit):
            continue
        bad = [p for p, v in values.items() if isinstance(v, bool) or not isinstance(v, (int, float))]
        if bad:
            problems.append(f"calibration.fit: {bad} of {e} are not numbers ({[values[p] for p in bad]})")
            continue
        for p, v in values.items():
            starts.setdefault(p, {})[e] = v
        problems += _bounds_problems(e, values, bounds)
        for p, (lo, hi) in bounds.items():
            for end in (lo, hi):
                try:
                    load_setup(e, variant, [*overrides, f"{p}={float(end)!r}"], params_dir)
                except SpecError as exc:
                    problems.append(f"calibration.bounds.{p}: {end} for {e}: {exc}")
        checked.append(f"calibration {e}")
    for p, by_exp in starts.items():
        fitted = {e: v for e, v in by_exp.items() if e in fit_exps}
        if len(set(fitted.values())) > 1:
            problems.append(
                f"calibration.fit: {p!r} starts at different values in the fitted experiments ({fitted}); "
                "a joint fit needs one start value (set it in calibration.overrides)"
            )
    return problems, checked


def _bounds_problems(
    experiment: str, values: Mapping[str, Any], bounds: Mapping[str, Sequence[float]]
) -> list[str]:
    """The problems of ``calibration.bounds`` with the start values of one experiment, as the fit finds
    them (:func:`bunker.calibrate.parameters.resolve_parameters`: bounds that exclude the start, a
    log-scale parameter with a bound <= 0), one line per path naming the key and the values."""
    from bunker.calibrate.parameters import resolve_parameters
    from bunker.errors import ArgumentError

    problems = []
    for p, v in values.items():
        b = {p: (float(bounds[p][0]), float(bounds[p][1]))} if p in bounds else {}
        try:
            resolve_parameters([p], {p: v}, b)
        except ArgumentError as exc:
            key = f"calibration.bounds.{p}" if p in bounds else f"calibration.fit: {p!r}"
            given = f" {list(bounds[p])}" if p in bounds else ""
            problems.append(f"{key}{given} with the start value {v!r} of {experiment}: {exc}")
    return problems


def attempt_dir(out_dir: str | Path) -> Path:
    """Where the workflow's fit runs (``<out_dir>_attempt/``): the last attempt's outputs and cache."""
    out_dir = Path(out_dir)
    return out_dir.with_name(out_dir.name + ATTEMPT_SUFFIX)


def fit_experiments(
    experiments: Sequence[str],
    measured_csvs: Sequence[str | Path],
    out_dir: str | Path,
    *,
    fit: Sequence[str],
    bounds: Mapping[str, Sequence[float]] | None = None,
    model: str = "reduced",
    variant: str | None = None,
    signals: Sequence[str] | None = None,
    overrides: Sequence[str] = (),
    data_dir: str | Path | None = None,
    workers: int | None = None,
    max_evaluations: int | None = None,
    log: IO[str] | None = None,
) -> dict[str, Any]:
    """The workflow's fit: :func:`bunker.calibrate.calibrate` on the preprocessed measurements.

    The fit runs in :func:`attempt_dir` (its outputs and ``cache.json``: a re-run resumes from it).
    Only a fit that converged replaces ``fitted.yaml``, ``calibration.json`` and ``calibration.png``
    in ``out_dir`` (as one set); a fit that fails or stops at its evaluation limit raises and leaves
    ``out_dir`` as it was.

    Args:
        experiments: the experiments fitted jointly.
        measured_csvs: their ``measured.csv``, in the same order.
        out_dir: where the fit's outputs go (``fitted.yaml``, ``calibration.json``, ``calibration.png``).
        fit: the parameter paths fitted (``calibration.fit``).
        bounds: path -> [low, high] (``calibration.bounds``; missing: the fit's defaults).
        model: ``reduced``, ``full`` or ``reduced-then-full`` (``calibration.model``).
        variant: the vehicle variant (``calibration.variant``).
        signals: the signals compared (None: those the measurements provide of the paper's TIC).
        overrides: the config's overrides, then the block's (``calibration.overrides``).
        data_dir: the published files (the recorded sprocket inputs).
        workers: processes for the evaluations (None: every core).
        max_evaluations: the fit's evaluation limit (``calibration.max_evaluations``; None: the
            default of :func:`bunker.calibrate.calibrate`).
        log: stream for a progress line per batch of evaluations (None: silent).

    Returns:
        The ``calibration.json`` content.

    Raises:
        CalibrationError: the fit stopped at its evaluation limit without converging (naming the
            limit and the attempt's record), or could not proceed (:func:`bunker.calibrate.calibrate`).
    """
    import shutil

    from bunker.atomic import atomic_dir
    from bunker.calibrate import calibrate
    from bunker.calibrate.fit import CalibrationError

    def progress(p: dict) -> None:
        print(
            f"  {p.get('model')}: {p.get('evaluations')} evaluations, best {p.get('best')}, "
            f"{float(p.get('elapsed_s', 0.0)):.1f} s",
            file=log,
            flush=True,
        )

    attempt = attempt_dir(out_dir)
    limits = {} if max_evaluations is None else {"max_evaluations": int(max_evaluations)}
    result = calibrate(
        list(experiments),
        [Path(m) for m in measured_csvs],
        list(fit),
        bounds={k: (float(v[0]), float(v[1])) for k, v in (bounds or {}).items()},
        model=model,
        signals=list(signals) if signals else None,
        out=attempt,
        variant=variant,
        overrides=list(overrides),
        data_dir=data_dir,
        workers=workers,
        progress=progress if log is not None else None,
        **limits,
    )
    doc = result.to_json()
    if result.status != "converged":
        limit = max_evaluations if max_evaluations is not None else "default"
        what = (
            f"stopped at its evaluation limit (calibration.max_evaluations = {limit}) without converging"
            if result.status == "evaluation_limit"
            else f"ended with status {result.status!r}"
        )
        message = (
            f"calibration: the fit of {list(fit)} on {list(experiments)} {what}; {out_dir} is left as it "
            f"was. This attempt's record: {attempt / 'calibration.json'}; a re-run with a higher "
            "calibration.max_evaluations resumes from its cache"
        )
        if log is not None:
            print(message, file=log, flush=True)
        raise CalibrationError(message)
    with atomic_dir(out_dir, owns=FIT_FILES) as tmp:
        for name in FIT_FILES:
            if (attempt / name).is_file():
                shutil.copy2(attempt / name, tmp / name)
    return doc


def measured_span(measured_csv: str | Path) -> float:
    """The last time of a ``measured.csv`` [s] (the calibration's runs simulate up to it)."""
    t = pd.read_csv(measured_csv, usecols=["t"])["t"].to_numpy(float)
    if t.size == 0:
        from bunker.errors import DataError

        raise DataError(f"{measured_csv}: no rows")
    return float(t[-1])


def simulate_calibrated(
    experiment: str,
    out_dir: str | Path,
    measured_csv: str | Path,
    *,
    model: str,
    variant: str | None,
    overrides: Sequence[str] = (),
    fitted_yaml: str | Path | None = None,
    data_dir: str | Path | None = None,
    input_source: str = "auto",
    belt_file: str | Path | None = None,
    log: IO[str] | None = None,
) -> dict[str, Any]:
    """One run of a calibration experiment over its measurement's span, at the defaults or fitted.

    Args:
        experiment: the experiment.
        out_dir: the run's directory (``signals.csv``, ``run.json``).
        measured_csv: its measurement (the run stops at its last time, or at the experiment's end).
        model: ``full`` or ``reduced`` (the workflow's: :func:`run_model` of the calibration's model).
        variant: the vehicle variant.
        overrides: the config's and the calibration's overrides.
        fitted_yaml: the fitted values (None: the defaults), an override file applied after
            ``overrides`` (its ``@<file>`` entry: run.json records its path and checksum).
        data_dir: the published files (:func:`bunker.steps.simulate.simulate_experiment`).
        input_source: ``auto``, ``recorded`` or ``commanded`` (the config's ``input``).
        belt_file: the reduced model's belt path (None: the user cache).
        log: stream for the run's progress (None: silent).

    Returns:
        The run's metadata (``run.json``).
    """
    from bunker.spec import load_setup
    from bunker.spec.paths import FILE_PREFIX
    from bunker.steps.simulate import simulate_experiment

    ov = list(overrides) + ([f"{FILE_PREFIX}{fitted_yaml}"] if fitted_yaml is not None else [])
    end = load_setup(experiment, variant, ov).experiment.stop_time
    return simulate_experiment(
        experiment,
        variant,
        out_dir,
        model=model,
        data_dir=data_dir,
        input_source=input_source,
        stop_time=min(float(end), measured_span(measured_csv)),
        overrides=ov,
        belt_file=belt_file,
        log=log,
    )


def calibration_summary(
    before_csvs: Sequence[str | Path],
    after_csvs: Sequence[str | Path],
    roles: Mapping[str, str],
    calibration_json: str | Path | None,
    out_csv: str | Path,
    out_png: str | Path,
) -> pd.DataFrame:
    """TIC before and after the fit per experiment and signal, beside the paper's.

    Args:
        before_csvs: ``scores.csv`` of the runs at the defaults (:func:`bunker.steps.metrics.
            score_experiment`), one per experiment.
        after_csvs: the same of the runs with the fitted values.
        roles: experiment -> ``fitted`` or ``held_out``.
        calibration_json: the fit's ``calibration.json`` (its fitted values go into the figure's
            title), or None.
        out_csv: the table (written with the figure as one set).
        out_png: its figure.

    Returns:
        Columns experiment, role, signal, paper_tic (NaN where the paper gives none), tic_before,
        tic_after, improvement (tic_before / tic_after), n, status (``ok`` or the scoring's reason).
    """
    from bunker.metrics import paper_tic_table
    from bunker.steps.metrics import output_set, write_csv
    from bunker.viz.figures import plot_metrics_table

    before = pd.concat([pd.read_csv(p) for p in before_csvs], ignore_index=True)
    after = pd.concat([pd.read_csv(p) for p in after_csvs], ignore_index=True)
    paper = paper_tic_table()
    paper_tic = {(r.figure, r.signal): float(r.tic) for r in paper.itertuples(index=False)}
    rows = []
    for b in before.itertuples(index=False):
        hit = after[(after.experiment == b.experiment) & (after.signal == b.signal)]
        a = hit.iloc[0] if len(hit) else None
        ok = b.status == "ok" and a is not None and a["status"] == "ok"
        tb = float(b.tic) if ok else float("nan")
        ta = float(a["tic"]) if ok else float("nan")
        rows.append(
            {
                "experiment": b.experiment,
                "role": roles.get(b.experiment, "fitted"),
                "signal": b.signal,
                "paper_tic": paper_tic.get((b.experiment, b.signal), float("nan")),
                "tic_before": tb,
                "tic_after": ta,
                "improvement": tb / ta if ok and ta > 0 else float("nan"),
                "n": int(a["n"]) if ok else 0,
                "status": "ok" if ok else (b.status if b.status != "ok" else "not scored after the fit"),
            }
        )
    table = pd.DataFrame(
        rows,
        columns=[
            "experiment",
            "role",
            "signal",
            "paper_tic",
            "tic_before",
            "tic_after",
            "improvement",
            "n",
            "status",
        ],
    )
    title = "TIC before and after the calibration (paper beside)"
    if calibration_json is not None and Path(calibration_json).is_file():
        fitted = _fitted_values(Path(calibration_json))
        if fitted:
            title += "\n" + ", ".join(f"{k.rsplit('.', 1)[-1]} = {v:.4g}" for k, v in fitted.items())
    shown = _display(table)
    with output_set(out_csv, out_png) as (t_csv, t_png):
        write_csv(table, t_csv)
        plot_metrics_table(shown, t_png, title=title)
    return table


def _fitted_values(path: Path) -> dict[str, float]:
    """The fitted values of a ``calibration.json`` (``{path: value}``), empty when it has none."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    best = doc.get("optimum") or doc.get("fitted") or {}
    if isinstance(best, dict) and "values" in best:
        best = best["values"]
    if isinstance(best, dict):
        return {str(k): float(v) for k, v in best.items() if isinstance(v, (int, float))}
    return {}


def _display(table: pd.DataFrame) -> pd.DataFrame:
    """The summary as shown in the figure: one row per experiment and signal, TIC with 3 decimals."""
    if table.empty:
        return pd.DataFrame({"status": ["no calibration experiment was scored"]})

    def fmt(v: float) -> str:
        return "-" if pd.isna(v) else f"{v:.3f}"

    return pd.DataFrame(
        {
            "role": table.role.str.replace("_", "-"),
            "paper TIC": [fmt(v) for v in table.paper_tic],
            "before": [fmt(v) for v in table.tic_before],
            "after": [fmt(v) for v in table.tic_after],
            "before / after": ["-" if pd.isna(v) else f"{v:.1f}x" for v in table.improvement],
        },
        index=[f"{e}: {s}" for e, s in zip(table.experiment, table.signal, strict=True)],
    )
