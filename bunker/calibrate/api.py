"""``calibrate(...)``: fit parameters of one or several experiments to measurements, write the results.

Steps: read the measurements (:mod:`bunker.calibrate.measured`), resolve the fitted parameters
(:mod:`bunker.calibrate.parameters`, start values from :func:`bunker.spec.parameter_value`), fit with
the reduced or the full model, or with the reduced model first and a few full-model evaluations after
(``reduced-then-full``) (:mod:`bunker.calibrate.fit`), and write the output set
(:mod:`bunker.calibrate.outputs`). The CLI ``bunker calibrate`` is a thin layer over :func:`calibrate`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bunker.calibrate.evaluate import Cache, Case, Evaluation, Evaluator, context_hash
from bunker.calibrate.fit import (
    FD_STEP,
    FIT_REDUCED_FALLBACKS,
    FIT_REDUCED_OVERRIDES,
    Objective,
    Stage,
    determination,
    fit_stage,
    timer,
)
from bunker.calibrate.measured import Measurement, load_measurement
from bunker.calibrate.parameters import FitParameter, parse_bounds, resolve_parameters
from bunker.errors import ArgumentError

__all__ = ["MODELS", "CalibrationResult", "calibrate"]

MODELS = ("reduced", "full", "reduced-then-full")
"""Choices of ``model``."""

DEFAULT_MAX_EVALUATIONS = 200
"""Evaluations of the reduced (or the only) stage, at most (cache hits included)."""

MODEL_DEPENDENT_LIMIT = 2.0
"""``reduced-then-full``: a parameter whose two optima differ by more than this many combined robust
standard errors (``sqrt(se_reduced^2 + se_full^2)``) is flagged ``model_dependent``."""

DEFAULT_FULL_EVALUATIONS = None
"""Full-model evaluations of ``reduced-then-full``: None = 2 (p + 1) + 1 for p parameters (a start,
one Jacobian and one step, twice)."""


@dataclass
class CalibrationResult:
    """What a fit found (``calibration.json`` is :meth:`to_json`).

    Attributes:
        parameters: the fitted parameters (start, bounds, scale).
        optimum: path -> fitted value (parameter units): that of the last stage.
        stages: one :class:`Stage` per model run (``reduced-then-full``: two).
        status: the last stage's status (``converged`` or ``evaluation_limit``).
        history: one record per evaluation (phase, values, status and reason, figure of merit, TICs).
        tic_before, tic_after: per (experiment, signal) TIC at the start and at the optimum, each model.
        uncertainty: :func:`bunker.calibrate.fit.determination` of each stage.
        warnings: messages (evaluation limit, parameters the data do not determine, cache).
        comparison: ``reduced-then-full``: how far the two optima are apart; else None.
        measurements: the measurements fitted.
        settings: model, signals, overrides, workers, limits and the other choices of the fit.
        wall_time: wall time of the whole fit [s].
        out: the output directory written, or None.
    """

    parameters: list[FitParameter]
    optimum: dict[str, float]
    stages: list[Stage]
    status: str
    history: list[dict]
    tic_before: dict[str, dict]
    tic_after: dict[str, dict]
    uncertainty: dict[str, dict]
    warnings: list[str]
    comparison: dict | None
    measurements: list[Measurement]
    settings: dict[str, Any]
    wall_time: float
    out: Path | None = None
    objectives: dict[str, Objective] = field(default_factory=dict, repr=False)

    def to_json(self) -> dict:
        """The ``calibration.json`` content."""
        from bunker.calibrate.outputs import result_json

        return result_json(self)


def _start_values(
    experiments: Sequence[str], paths: Sequence[str], variant, overrides, params_dir
) -> dict[str, object]:
    """path -> the setup's value, the same in every experiment (a shared parameter has one start)."""
    from bunker.spec import parameter_value

    out: dict[str, object] = {}
    for path in paths:
        values = {e: parameter_value(e, path, variant, list(overrides), params_dir) for e in experiments}
        first = values[experiments[0]]
        diff = {e: v for e, v in values.items() if v != first}
        if diff:
            raise ArgumentError(
                f"--fit {path}: its start value differs between the experiments ({values}); a jointly "
                "fitted parameter needs one value (set it with --set)"
            )
        out[path] = first
    return out


def _check_paths(experiments, params: Sequence[FitParameter], variant, overrides, params_dir) -> None:
    """Every experiment loads with the fitted paths set to their bounds (range checks before the fit)."""
    from bunker.spec import SpecError, format_override, load_setup

    for e in experiments:
        for bound in ("lower", "upper"):
            sets = [format_override(p.path, float(getattr(p, bound))) for p in params]
            try:
                load_setup(e, variant, [*overrides, *sets], params_dir)
            except SpecError as exc:
                raise ArgumentError(f"{e}: the {bound} bounds {sets} are not accepted: {exc}") from None


def calibrate(
    experiments: Sequence[str],
    measured: Sequence[str | Path],
    fit: Sequence[str],
    *,
    bounds: Sequence[str] | Mapping[str, tuple[float, float]] | None = None,
    scale: Mapping[str, str] | None = None,
    model: str = "reduced",
    signals: Sequence[str] | None = None,
    out: str | Path | None = None,
    variant: str | None = None,
    overrides: Sequence[str] = (),
    params_dir: str | Path | None = None,
    data_dir: str | Path | None = None,
    workers: int | None = None,
    max_evaluations: int = DEFAULT_MAX_EVALUATIONS,
    full_evaluations: int | None = DEFAULT_FULL_EVALUATIONS,
    global_starts: int = 0,
    seed: int = 0,
    fit_settings: bool = True,
    fd_step: float = FD_STEP,
    speculative: bool | None = None,
    progress: Callable[[dict], None] | None = None,
    figure: bool = True,
) -> CalibrationResult:
    """Fit parameters so that the model's signals match the measurements (docs/calibration.md).

    Args:
        experiments: the experiments (names of ``params/experiments``), fitted jointly.
        measured: one measurement per experiment (same order): a ``measured.csv`` (``t`` and any
            signal columns), a directory holding one, or a directory of recordings (preprocessed as
            the pipeline does). The simulated window is 0 to the measurement's last time.
        fit: parameter paths to fit (``terrain.soils.sandy_loam.kphi``), each once.
        bounds: ``path=lo:hi`` strings or path -> (lo, hi); default: see
            :mod:`bunker.calibrate.parameters`.
        scale: path -> ``"log"`` / ``"linear"`` against the default rule.
        model: ``"reduced"``, ``"full"`` or ``"reduced-then-full"``.
        signals: signals to fit (signals.csv columns); None: the experiment's scored signals that the
            measurement has.
        out: output directory (``fitted.yaml``, ``calibration.json``, ``calibration.png``,
            ``cache.json``), written as a whole at the end; None: nothing written.
        variant: the vehicle variant, as :func:`bunker.spec.load_setup`.
        overrides: strings ``path=value`` or ``@file``, as :func:`bunker.spec.load_setup`, applied to
            every evaluation before the fitted values.
        params_dir: the parameter layers, as :func:`bunker.spec.load_setup`.
        data_dir: the published files (recorded inputs), as :func:`bunker.sim.run.run`; None: as
            ``bunker simulate``, ``$BUNKER_DATA_DIR`` or ``raw_data/published``
            (:func:`bunker.published.default_data_dir`); without the recording a run uses the
            commanded profile.
        workers: processes for the evaluations (default ``os.cpu_count()``; 1: this process).
        max_evaluations: evaluations of the reduced (or only) stage, cache hits included (and
            besides them the ``p`` difference points at the optimum for the uncertainty, unless
            already evaluated).
        full_evaluations: full-model evaluations of ``reduced-then-full`` (None: ``2 (p + 1) + 1``).
        global_starts: Latin-hypercube points evaluated with the start (0: start from the setup's
            values only).
        seed: seed of the Latin hypercube's generator.
        fit_settings: apply :data:`bunker.calibrate.fit.FIT_REDUCED_OVERRIDES` to the reduced model.
        fd_step: forward-difference step in the internal coordinates.
        speculative: evaluate each trial point's difference points with it
            (:func:`bunker.calibrate.fit.fit_stage`); None: when ``workers > 1``.
        progress: called after every batch of evaluations with ``{"model", "evaluations",
            "simulated", "best", "best_rms_tic", "elapsed_s"}`` (evaluations of the whole fit, of them
            simulated rather than cached; the best ``sum TIC^2`` and rms TIC of the current model;
            elapsed wall time [s]).
        figure: write ``calibration.png``.

    Returns:
        The :class:`CalibrationResult` (``result.out`` the directory written).

    Raises:
        ArgumentError: a bad choice (model, workers, limits), experiments and measurements that do not
            pair up, an unknown or non-numeric parameter, bounds that exclude the start.
        SpecError: an unknown path, or values the parameter files reject (naming file and key).
        DataError: a measurement that cannot be read or lacks the signals.
        CalibrationError: the start fails in every experiment's simulation, or the optimiser fails;
            the history so far is in ``<out>.partial.json`` and ``out`` is left as it was.
    """
    from bunker.calibrate import outputs

    elapsed = timer()
    experiments = list(experiments)
    measured = list(measured)
    if model not in MODELS:
        raise ArgumentError(f"--model {model!r}: choose one of {', '.join(MODELS)}")
    if not experiments:
        raise ArgumentError("calibrate: no experiment (give --experiment at least once)")
    if len(measured) != len(experiments):
        raise ArgumentError(
            f"calibrate: {len(experiments)} experiment(s) {experiments} but {len(measured)} measurement(s); "
            "give one --measured per --experiment, in the same order"
        )
    if len(set(experiments)) != len(experiments):
        raise ArgumentError(f"calibrate: an experiment is given twice: {experiments}")
    workers = os.cpu_count() or 1 if workers is None else int(workers)
    if workers < 1:
        raise ArgumentError(f"--workers {workers}: must be at least 1")
    for name, v in (("max_evaluations", max_evaluations), ("global_starts", global_starts)):
        if int(v) != v or v < (1 if name == "max_evaluations" else 0):
            raise ArgumentError(
                f"{name} = {v!r}: must be an integer >= {1 if name == 'max_evaluations' else 0}"
            )
    if not (math.isfinite(fd_step) and 0 < fd_step < 0.5):
        raise ArgumentError(f"fd_step = {fd_step!r}: must lie in (0, 0.5)")
    out_dir = None if out is None else Path(out)
    if out_dir is not None:
        from bunker.atomic import check_output_dir

        check_output_dir(out_dir, outputs.OUT_FILES, "--out")
    params_dir_s = None if params_dir is None else str(params_dir)
    if data_dir is None:  # as bunker simulate: $BUNKER_DATA_DIR or the checkout's raw_data/published
        from bunker.published import default_data_dir

        data_dir = default_data_dir()
    data_dir_s = str(data_dir)
    from bunker.spec import expand_overrides

    # override files (@file) read once: their values enter the cache key and every evaluation
    user_overrides = list(expand_overrides([str(o) for o in overrides])[0])

    meas = [load_measurement(e, m, signals) for e, m in zip(experiments, measured, strict=True)]
    paths = [str(p) for p in fit]
    starts = _start_values(experiments, paths, variant, user_overrides, params_dir_s)
    params = resolve_parameters(paths, starts, parse_bounds(bounds), scale)
    _check_paths(experiments, params, variant, user_overrides, params_dir_s)

    stage_models = ["reduced", "full"] if model == "reduced-then-full" else [model]
    free = {m: _free(params, m) for m in stage_models}
    if not free[stage_models[0]].any():
        raise ArgumentError(
            f"calibrate: the reduced model reads none of {paths} (bunker.reduced.inputs.NOT_READ); "
            "fit them with --model full"
        )
    p = len(params)
    budgets = {stage_models[0]: int(max_evaluations)}
    if model == "reduced-then-full":
        budgets["full"] = int(full_evaluations) if full_evaluations is not None else 2 * (p + 1) + 1
    settings = {
        "experiments": experiments,
        "measured": [str(m) for m in measured],
        "model": model,
        "variant": variant,
        "signals": {m.experiment: list(m.signals) for m in meas},
        "overrides": user_overrides,
        "fit_settings": list(FIT_REDUCED_OVERRIDES) if fit_settings else [],
        "fit_fallbacks": [list(f) for f in FIT_REDUCED_FALLBACKS] if fit_settings else [],
        "free": {m: [q.path for q, f in zip(params, free[m], strict=True) if f] for m in stage_models},
        "params_dir": params_dir_s,
        "data_dir": data_dir_s,
        "workers": workers,
        "max_evaluations": budgets,
        "global_starts": int(global_starts),
        "seed": int(seed),
        "fd_step": fd_step,
        "dt_s": meas[0].dt,
    }
    import bunker
    from bunker.sim.settle import code_digest

    context = context_hash(
        {
            "settings": {
                k: v for k, v in settings.items() if k not in ("workers", "max_evaluations", "measured")
            },
            "paths": paths,
            "measurements": [m.sha256 for m in meas],
            "version": bunker.__version__,
            "code": {m: code_digest(m) for m in ("reduced", "full")},
        }
    )
    cache = Cache(context)
    warnings: list[str] = [
        f"{m} model: {q.path}: the {m} model does not read it; kept at its start value {q.start:.6g} "
        "and not fitted" + (" (the full stage fits it)" if len(stage_models) == 2 else "")
        + " (rule not_in_model)"
        for m in stage_models
        for q, f in zip(params, free[m], strict=True)
        if not f
    ]  # fmt: skip
    cache_notes = []
    partial = None if out_dir is None else outputs.partial_path(out_dir)
    if out_dir is not None:
        cache_notes.append(cache.load(out_dir / "cache.json"))
        cache_notes.append(cache.load(partial))
    history: list[dict] = []
    checkpoint = outputs.Checkpoint(partial, history, cache, settings)

    def record(evs: list[Evaluation], phase: str, objective: Objective) -> None:
        for ev in evs:
            history.append(outputs.history_row(len(history), ev, phase, params, objective, elapsed()))
        checkpoint.maybe_write()
        if progress is not None and history:
            model_now = history[-1]["model"]
            ok = [h for h in history if h["status"] == "ok" and h["model"] == model_now]
            best = min((h["merit"] for h in ok), default=math.nan)
            progress(
                {
                    "model": model_now,
                    "evaluations": len(history),
                    "simulated": sum(1 for h in history if not h["cached"]),
                    "best": best,
                    "best_rms_tic": math.sqrt(best / max(1, sum(len(m.signals) for m in meas)))
                    if ok
                    else math.nan,
                    "elapsed_s": elapsed(),
                }
            )

    rng = np.random.default_rng(seed)
    stages: list[Stage] = []
    objectives: dict[str, Objective] = {}
    uncertainty: dict[str, dict] = {}
    tic_before: dict[str, dict] = {}
    tic_after: dict[str, dict] = {}
    try:
        start = np.array([q.start for q in params])
        for stage_model in stage_models:
            fit_reduced = fit_settings and stage_model == "reduced"
            base = [*FIT_REDUCED_OVERRIDES] if fit_reduced else []
            base += user_overrides
            fallbacks = FIT_REDUCED_FALLBACKS if fit_reduced else ()
            cases = [
                Case(m.experiment, variant, m.table["t"].to_numpy(float), m.signals, _stop_time(m))
                for m in meas
            ]
            objective = Objective(meas)
            with Evaluator(cases, paths, base, params_dir_s, data_dir_s, workers, cache, fallbacks) as ev:
                stage = fit_stage(
                    stage_model, params, start, ev, objective, record, budgets[stage_model],
                    global_starts=int(global_starts) if not stages else 0, rng=rng, fd_step=fd_step,
                    speculative=workers > 1 if speculative is None else bool(speculative),
                    free=free[stage_model],
                )  # fmt: skip
            stages.append(stage)
            objectives[stage_model] = objective
            uncertainty[stage_model] = determination(
                params, stage.optimum, stage.jacobian, stage.residual, objective.block_sizes(),
                free[stage_model], stage_model,
            )  # fmt: skip
            tic_before[stage_model] = _tic_table(objective, stage.start_eval)
            tic_after[stage_model] = _tic_table(objective, stage.best_eval)
            if stage.status == "evaluation_limit" and not (stage_model == "full" and len(stage_models) == 2):
                warnings.append(f"{stage_model} model: {stage.message}")
            for w in uncertainty[stage_model]["warnings"]:
                if w["rule"] == "not_in_model":  # reported before the fit
                    continue
                warnings.append(f"{stage_model} model: {w['message']} (rule {w['rule']})")
            start = stage.optimum.copy()
    except BaseException as exc:
        checkpoint.write(error=f"{type(exc).__name__}: {exc}")
        raise
    last = stages[-1]
    comparison = _compare(params, stages, uncertainty, objectives) if len(stages) == 2 else None
    if comparison is not None:
        for row in comparison["parameters"]:
            if row["model_dependent"]:
                warnings.append(
                    f"{row['path']}: the reduced and the full model's optima differ by "
                    f"{row['difference_in_se']:.1f} combined standard errors (> {MODEL_DEPENDENT_LIMIT:g}): "
                    "the reduced model's value carries its own difference to the full model "
                    "(rule model_dependent)"
                )
    result = CalibrationResult(
        parameters=params,
        optimum={q.path: float(v) for q, v in zip(params, last.optimum, strict=True)},
        stages=stages,
        status=last.status if len(stages) == 1 else stages[0].status,
        history=history,
        tic_before=tic_before,
        tic_after=tic_after,
        uncertainty=uncertainty,
        warnings=warnings,
        comparison=comparison,
        measurements=meas,
        settings={**settings, "cache": [n for n in cache_notes if n]},
        wall_time=elapsed(),
        objectives=objectives,
    )
    if out_dir is not None:
        try:
            outputs.write_outputs(result, out_dir, cache, figure=figure)
        except BaseException as exc:
            checkpoint.write(error=f"{type(exc).__name__}: {exc}")
            raise
        checkpoint.remove()
        result.out = out_dir
    return result


def _free(params: Sequence[FitParameter], model: str) -> np.ndarray:
    """Per parameter whether ``model`` reads it (the full model reads every path; the reduced model
    all but :data:`bunker.reduced.inputs.NOT_READ`)."""
    from bunker.reduced.inputs import reads

    return np.array([model != "reduced" or reads(q.path) for q in params], bool)


def _stop_time(m: Measurement) -> float:
    """Simulated time [s] covering the measurement grid (its last time, rounded up to the 0.02 s grid)."""
    return float(math.ceil(m.t_end / m.dt - 1e-9) * m.dt)


def _tic_table(objective: Objective, ev: Evaluation) -> dict:
    """``{experiment: {signal: TIC}}`` of an evaluation, and the figure of merit."""
    out: dict[str, Any] = {}
    for (e, c), v in objective.tics(ev).items():
        out.setdefault(e, {})[c] = v
    return {"tic": out, "sum_tic2": objective.merit(ev), "ok": ev.ok, "reason": ev.reason}


def _compare(
    params: Sequence[FitParameter],
    stages: Sequence[Stage],
    unc: Mapping[str, dict],
    objectives: Mapping[str, Objective],
) -> dict:
    """How far the full model's optimum is from the reduced model's (``reduced-then-full``).

    Per parameter the two optima, their difference, relative, in units of the reduced fit's robust
    standard error and of both fits' combined one (``sqrt(se_r^2 + se_f^2)``), and ``model_dependent``:
    more than :data:`MODEL_DEPENDENT_LIMIT` combined standard errors apart (never for a parameter the
    reduced model does not read: its reduced value is the start); the full model's figure of merit at
    both optima.
    """
    red, full = stages
    se = unc["reduced"]["standard_error"]
    se_f = unc["full"]["standard_error"]
    free_r = unc["reduced"].get("free") or [True] * len(params)
    rows = []
    for j, q in enumerate(params):
        a, b = float(red.optimum[j]), float(full.optimum[j])
        both = math.hypot(se[j], se_f[j]) if se[j] is not None and se_f[j] is not None else None
        in_se = (b - a) / both if both else None
        dependent = bool(free_r[j] and in_se is not None and abs(in_se) > MODEL_DEPENDENT_LIMIT)
        rows.append(
            {
                "path": q.path,
                "reduced": a,
                "full": b,
                "difference": b - a,
                "relative_difference": (b - a) / a if a != 0 else None,
                "difference_in_reduced_se": (b - a) / se[j] if se[j] else None,
                "difference_in_se": in_se,
                "fitted_by_reduced": bool(free_r[j]),
                "model_dependent": dependent,
            }
        )
    obj = objectives["full"]
    return {
        "parameters": rows,
        "full_sum_tic2_at_reduced_optimum": obj.merit(full.start_eval) if full.start_eval.ok else None,
        "full_sum_tic2_at_full_optimum": obj.merit(full.best_eval) if full.best_eval.ok else None,
        "reduced_sum_tic2_at_reduced_optimum": objectives["reduced"].merit(red.best_eval),
        "full_status": full.status,
        "full_evaluations": full.evaluations,
    }
