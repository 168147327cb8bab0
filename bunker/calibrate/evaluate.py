"""Model evaluations of a fit: one simulation per experiment and parameter vector, in parallel, cached.

An evaluation runs every experiment of the fit at one parameter vector (the fitted paths as ``--set``
overrides on top of the base overrides) with the reduced or the full model, over the measurement's
span, and keeps the fitted signals on the measurement's grid (the alignment of scoring,
:func:`bunker.metrics.align_on_common_time`). A simulation that fails (a parameter value the model or
the spec rejects, Newton not converging, a non-finite state) is not an error of the fit: the
evaluation is marked failed with the reason, and the objective gives it a penalty. Before that, a
job with ``fallbacks`` (the reduced model's fixed fit step: 5 ms, then 2.5 ms, after 10 ms,
:data:`bunker.calibrate.fit.FIT_REDUCED_FALLBACKS`) runs again with each set of overrides in turn
until one succeeds; the evaluation's ``level`` says which (0: as asked) and its ``note`` why. The
evaluator's own ``level`` is where its jobs start (the fit raises it when an evaluation needed a finer
step, so that every evaluation of the rest of the stage has the same numerics); the cache is keyed by
it, so an evaluation is a function of the parameter vector and that level.

Evaluations run in a process pool of ``workers`` processes (``spawn``: nothing of the parent's state
is shared); ``workers=1`` runs them in the calling process. They are cached in memory by the model and
the parameter vector rounded to 12 significant digits, and on disk (:class:`Cache`) so that a re-run
of the same fit resumes.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import math
import multiprocessing
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Cache", "Evaluation", "Evaluator", "Job", "simulate_job"]

CACHE_FORMAT = "bunker-calibrate-cache/1"


@dataclass(frozen=True)
class Job:
    """One simulation of an evaluation (picklable: it goes to a worker process).

    Attributes:
        model: ``"reduced"`` or ``"full"``.
        experiment, variant: the experiment and vehicle variant (None: the experiment's).
        overrides: every ``--set`` string (base overrides, then the fitted values).
        params_dir: the parameter layers (``--params-dir``), or None.
        data_dir: the published files (the recorded inputs), or None.
        stop_time: simulated time [s].
        signals: the columns kept.
        fallbacks: override sets tried in turn (each after ``overrides``) when the run fails.
    """

    model: str
    experiment: str
    variant: str | None
    overrides: tuple[str, ...]
    params_dir: str | None
    data_dir: str | None
    stop_time: float
    signals: tuple[str, ...]
    fallbacks: tuple[tuple[str, ...], ...] = ()


def simulate_job(job: Job) -> tuple[dict[str, np.ndarray] | None, str, float, str, int]:
    """Run one simulation (in a worker process), then its fallbacks while it fails.

    Returns:
        (table, reason, wall time [s], note, attempt): ``t`` and the signals as arrays, or None and
        why the run failed (exception type and message; every attempt's, joined by `` | ``, when the
        fallbacks fail too); the note names the fallback that gave the table and why the settings
        before it failed (empty without a fallback); the attempt that gave the table (0: the job's
        own overrides, k: ``fallbacks[k - 1]``).
    """
    t0 = time.perf_counter()
    reasons = []
    for attempt, extra in enumerate(((), *job.fallbacks)):
        table, reason = _simulate_once(job, (*job.overrides, *extra))
        if table is not None:
            note = f"with {' '.join(extra)} ({' | '.join(reasons)})" if extra else ""
            return table, "", time.perf_counter() - t0, note, attempt
        reasons.append(f"{' '.join(extra) or 'the settings asked'}: {reason}" if job.fallbacks else reason)
    return None, " | ".join(reasons), time.perf_counter() - t0, "", 0


def _simulate_once(job: Job, overrides: tuple[str, ...]) -> tuple[dict[str, np.ndarray] | None, str]:
    """One run of ``job`` with ``overrides``: (table, "") or (None, reason)."""
    try:
        import warnings

        from bunker.spec import load_setup
        from bunker.steps.metrics import with_derived

        setup = load_setup(job.experiment, job.variant, list(overrides), job.params_dir)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a run's own warnings (e.g. no recorded input) are in its info
            if job.model == "reduced":
                from bunker.reduced import run_reduced

                res = run_reduced(setup, data_dir=job.data_dir, stop_time=job.stop_time)
            else:
                from bunker.sim.run import run

                res = run(setup, data_dir=job.data_dir, stop_time=job.stop_time)
        sim = with_derived(res.signals)
        missing = [c for c in job.signals if c not in sim]
        if missing:
            return None, f"the simulated table lacks {missing}"
        return {c: sim[c].to_numpy(dtype=float) for c in ("t", *job.signals)}, ""
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - any failure of a run is a failed evaluation with its reason
        return None, f"{type(exc).__name__}: {exc}"


def _worker_init(fast: bool) -> None:
    if fast:
        sys.exudynFast = True


@dataclass
class Evaluation:
    """The simulations of one parameter vector.

    Attributes:
        model: ``"reduced"`` or ``"full"``.
        x: parameter values (fit order, parameter units).
        ok: every simulation ran and covers the measurement grid.
        reason: why not (empty when ok).
        sims: per experiment (fit order), signal -> simulated values on the measurement grid; empty
            when not ok.
        wall_time: summed wall time of the simulations [s] (0 for a cache hit of an earlier run).
        cached: came from the cache (memory or disk) rather than a simulation of this call.
        note: how the simulations ran when not as asked (a fallback's settings, per experiment).
        level: the fallback level that gave the simulations (0: the base settings; the finest of the
            experiments').
    """

    model: str
    x: np.ndarray
    ok: bool
    reason: str
    sims: list[dict[str, np.ndarray]] = field(default_factory=list)
    wall_time: float = 0.0
    cached: bool = False
    note: str = ""
    level: int = 0


def vector_key(model: str, x: Sequence[float]) -> tuple:
    """Cache key of a parameter vector: the model and the values rounded to 12 significant digits."""
    return (model, *(float(f"{float(v):.12g}") for v in x))


def _json_list(a: np.ndarray) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(a, float)]


class Cache:
    """Evaluations by :func:`vector_key`, with their JSON form (``cache.json``).

    The file holds a ``context``: the SHA-256 of what the evaluations depend on besides the parameter
    vector (experiments, variants, base overrides, parameter paths, measurements, signals, simulated
    windows, the package version and the models' source). Entries of another context are not used.
    """

    def __init__(self, context: str):
        self.context = context
        self.entries: dict[tuple, Evaluation] = {}

    def get(self, model: str, x: Sequence[float], level: int = 0) -> Evaluation | None:
        """The evaluation of ``x`` asked for at fallback level ``level``, or None."""
        return self.entries.get((level, *vector_key(model, x)))

    def put(self, ev: Evaluation, level: int = 0) -> None:
        """Keep ``ev``, asked for at fallback level ``level``."""
        self.entries[(level, *vector_key(ev.model, ev.x))] = ev

    def to_json(self) -> dict:
        """The cache as JSON-ready data."""
        return {
            "format": CACHE_FORMAT,
            "context": self.context,
            "entries": [
                {
                    "model": ev.model,
                    "x": [float(v) for v in ev.x],
                    "ok": ev.ok,
                    "reason": ev.reason,
                    "wall_time_s": ev.wall_time,
                    "note": ev.note,
                    "asked_level": key[0],
                    "level": ev.level,
                    "sims": [{k: _json_list(v) for k, v in s.items()} for s in ev.sims],
                }
                for key, ev in self.entries.items()
            ],
        }

    def load(self, path: Path) -> str:
        """Add the entries of a cache file of the same context; returns what happened (for the report)."""
        if not path.is_file():
            return f"{path}: none"
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            return f"{path}: unreadable ({type(exc).__name__}), not used"
        if not isinstance(data, dict) or data.get("format") != CACHE_FORMAT:
            return f"{path}: not a {CACHE_FORMAT} file, not used"
        if data.get("context") != self.context:
            return f"{path}: another fit (experiments, parameters, measurements or code differ), not used"
        n = 0
        for e in data.get("entries", []):
            try:
                sims = [
                    {k: np.array([np.nan if v is None else v for v in vals], float) for k, vals in s.items()}
                    for s in e["sims"]
                ]
                ev = Evaluation(
                    str(e["model"]),
                    np.array(e["x"], float),
                    bool(e["ok"]),
                    str(e["reason"]),
                    sims,
                    0.0,
                    True,
                    str(e.get("note", "")),
                    int(e.get("level", 0)),
                )
                asked = int(e.get("asked_level", 0))
            except (KeyError, TypeError, ValueError):
                continue
            if (asked, *vector_key(ev.model, ev.x)) not in self.entries:
                self.entries[(asked, *vector_key(ev.model, ev.x))] = ev
                n += 1
        return f"{path}: {n} evaluations loaded"


def context_hash(parts: dict) -> str:
    """SHA-256 of JSON-ready ``parts`` (sorted keys)."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


@dataclass(frozen=True)
class Case:
    """One experiment of the fit and how it is simulated.

    Attributes:
        experiment, variant: the experiment and its vehicle variant (None: the experiment's).
        grid: the measurement grid [s] (the measured table's ``t``).
        signals: the fitted signals.
        stop_time: simulated time [s] (covers the grid).
    """

    experiment: str
    variant: str | None
    grid: np.ndarray
    signals: tuple[str, ...]
    stop_time: float


class Evaluator:
    """Runs the evaluations of parameter vectors for a set of cases, in a pool, through a cache.

    Args:
        cases: the experiments.
        paths: the fitted parameter paths (order of the vectors).
        base_overrides: overrides applied before the fitted values.
        params_dir, data_dir: as :class:`Job`.
        workers: processes (1: in this process).
        cache: the cache to use.
        fallbacks: override sets tried in turn when a simulation fails (:class:`Job`).

    Attributes:
        level: the fallback level the jobs start at (0: ``base_overrides`` alone; k: with
            ``fallbacks[k - 1]``, the finer ones left to try).
    """

    def __init__(
        self,
        cases: Sequence[Case],
        paths: Sequence[str],
        base_overrides: Sequence[str],
        params_dir: str | None,
        data_dir: str | None,
        workers: int,
        cache: Cache,
        fallbacks: Sequence[Sequence[str]] = (),
    ):
        self.cases = list(cases)
        self.paths = list(paths)
        self.base = tuple(base_overrides)
        self.params_dir = params_dir
        self.data_dir = data_dir
        self.workers = max(1, int(workers))
        self.cache = cache
        self.fallbacks = tuple(tuple(f) for f in fallbacks)
        self.level = 0
        self._pool: cf.ProcessPoolExecutor | None = None

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Shut the pool down (running simulations are cancelled)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def _pool_of(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            ctx = multiprocessing.get_context("spawn")
            self._pool = cf.ProcessPoolExecutor(
                self.workers,
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(bool(getattr(sys, "exudynFast", False)),),
            )
        return self._pool

    def jobs(self, model: str, x: Sequence[float]) -> list[Job]:
        """The simulations of one parameter vector."""
        from bunker.spec import format_override

        # format_override: a text that reads back as the same float (1e-05 would be a YAML 1.1 string)
        fitted = tuple(format_override(p, float(v)) for p, v in zip(self.paths, x, strict=True))
        extra = self.fallbacks[self.level - 1] if self.level > 0 else ()
        return [
            Job(
                model,
                c.experiment,
                c.variant,
                self.base + fitted + extra,
                self.params_dir,
                self.data_dir,
                c.stop_time,
                c.signals,
                self.fallbacks[self.level :],
            )
            for c in self.cases
        ]

    def _collect(self, model: str, x: np.ndarray, results: list) -> Evaluation:
        import pandas as pd

        from bunker.metrics.compare import align_on_common_time

        sims = []
        wall = float(sum(r[2] for r in results))
        note = "; ".join(f"{c.experiment}: {r[3]}" for c, r in zip(self.cases, results, strict=True) if r[3])
        level = self.level + max(r[4] for r in results)
        for case, (table, reason, *_) in zip(self.cases, results, strict=True):
            if table is None:
                return Evaluation(model, x, False, f"{case.experiment}: {reason}", [], wall)
            meas = pd.DataFrame({"t": case.grid, **{c: np.zeros_like(case.grid) for c in case.signals}})
            try:
                sa, _ = align_on_common_time(pd.DataFrame(table), meas, list(case.signals))
            except (KeyError, ValueError) as exc:
                return Evaluation(model, x, False, f"{case.experiment}: {exc}", [], wall)
            if sa.shape[0] != case.grid.size or not np.allclose(sa["t"].to_numpy(), case.grid, atol=1e-9):
                return Evaluation(
                    model,
                    x,
                    False,
                    f"{case.experiment}: the simulation does not cover the measured span",
                    [],
                    wall,
                )
            vals = {c: sa[c].to_numpy(dtype=float) for c in case.signals}
            bad = [c for c, v in vals.items() if not np.isfinite(v).all()]
            if bad:
                return Evaluation(model, x, False, f"{case.experiment}: non-finite simulated {bad}", [], wall)
            sims.append(vals)
        return Evaluation(model, x, True, "", sims, wall, note=note, level=level)

    def _run(self, jobs: list[Job]) -> list[tuple]:
        """The results of :func:`simulate_job` for ``jobs`` (in this process or the pool).

        A worker process that dies (a crash, a signal) breaks the pool: the batch is then run again
        one job at a time, each in a fresh pool, and a job that kills its worker again is a failed run
        with that reason.
        """
        if self.workers == 1:
            return [simulate_job(j) for j in jobs]
        try:
            return list(self._pool_of().map(simulate_job, jobs))
        except cf.process.BrokenProcessPool:
            self._reset()
        out = []
        for j in jobs:
            try:
                out.append(self._pool_of().submit(simulate_job, j).result())
            except cf.process.BrokenProcessPool:
                self._reset()
                out.append(
                    (None, "the worker process died during the simulation (crash or signal)", 0.0, "", 0)
                )
        return out

    def _reset(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def evaluate(self, model: str, xs: Sequence[Sequence[float]]) -> list[Evaluation]:
        """The evaluations of parameter vectors (physical values, fit order), from the cache or simulated.

        All simulations of the vectors not in the cache run as one batch in the pool.
        """
        xs = [np.asarray(x, float) for x in xs]
        out: list[Evaluation | None] = []
        todo: dict[tuple, tuple[np.ndarray, list[int]]] = {}
        for i, x in enumerate(xs):
            hit = self.cache.get(model, x, self.level)
            if hit is not None:
                out.append(
                    Evaluation(hit.model, x, hit.ok, hit.reason, hit.sims, 0.0, True, hit.note, hit.level)
                )
                continue
            out.append(None)
            todo.setdefault(vector_key(model, x), (x, []))[1].append(i)
        if todo:
            vecs = list(todo.values())
            jobs = [j for x, _ in vecs for j in self.jobs(model, x)]
            results = self._run(jobs)
            k = len(self.cases)
            for n, (x, idx) in enumerate(vecs):
                ev = self._collect(model, x, results[n * k : (n + 1) * k])
                self.cache.put(ev, self.level)
                for i in idx:
                    out[i] = ev
        return [ev for ev in out if ev is not None]
