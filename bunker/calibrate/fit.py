"""Fit model parameters to measurements: the objective of eq. 6, least squares, uncertainty.

Objective (docs/calibration.md; TIC is eq. 6, docs/model.md §12.2): for every experiment ``e`` and
fitted signal ``k``, on the measurement's grid (the alignment of scoring), the residuals

    r_ek,i = (s_ek,i - m_ek,i) / (||s_ek^ref|| + ||m_ek||)

over the samples where the measurement is finite, with ``s`` the simulated and ``m`` the measured
signal. The weights ``1 / (||s^ref|| + ||m||)`` are fixed during one least-squares run, with
``s^ref`` the simulation at that run's start, so ``sum_i r_ek,i^2`` is ``TIC_ek^2`` there and close to
it nearby; after a run the weights are recomputed at its optimum and the run repeated from there until
they change by less than :data:`WEIGHT_TOLERANCE` (at most :data:`MAX_OUTER` runs). The figure of merit
reported for every evaluation is the exact ``sum_ek TIC_ek^2`` (and ``rms TIC``), whatever the weights.
A joint fit over several experiments sums over all of them: every signal of every experiment counts
the same.

The optimiser is :func:`scipy.optimize.least_squares` (``trf``, bounds) on the internal coordinates
of :mod:`bunker.calibrate.parameters`; its Jacobian is a forward difference with step
:data:`FD_STEP` in those coordinates, whose columns run in parallel (:class:`Evaluator`). An optional
global start evaluates a Latin hypercube of points in the bounds (one batch) and starts from the best.

A failed evaluation (the simulation fails) gets the residuals of :data:`PENALTY_TIC` for every signal
(worse than any TIC, which is at most 1) and its reason in the history. Before that, a reduced-model
simulation whose fixed step fails runs at the finer steps of :data:`FIT_REDUCED_FALLBACKS`; the first
evaluation that needed one raises the stage's level (:class:`StepRefined`): from then on every
evaluation is at that step, the least-squares run restarts from the best point so far, evaluated
again, and the optimum's Jacobian and the TIC before and after are at that step too.

Uncertainty at the optimum (:func:`determination`): the residuals of a recording are strongly
autocorrelated (neighbouring samples share the model's error and the sensors' filtered noise), so the
covariance is the autocorrelation-robust sandwich ``cov_u = B^+ S B^+`` with ``B = J_u^T J_u`` and
``S`` the Newey-West (Bartlett kernel) long-run covariance of the scores ``g_i = J_u,i r_i``, summed
over the (experiment, signal) blocks, each with the bandwidth of Andrews' AR(1) plug-in rule from
the block's own lag-1 autocorrelation of the residuals (:func:`hac_bandwidth`). In parameter units
``cov = D cov_u D`` with ``D = diag(dp/du)`` (the delta method: ``p`` for a log-scale parameter);
standard errors are the square roots of its diagonal, the correlation matrix ``cov_ij / (se_i se_j)``.
The textbook figure for independent residuals, ``s^2 (J_u^T J_u)^+`` with ``s^2 = sum r^2 / (m - p)``,
is kept as ``standard_error_iid`` (a lower bound). A parameter the model does not read
(:func:`bunker.reduced.inputs.reads`) is not fitted by it (``free``) and reported ``not_in_model``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bunker.calibrate.evaluate import Evaluation, Evaluator
from bunker.calibrate.measured import Measurement
from bunker.calibrate.parameters import FitParameter, internal_bounds
from bunker.errors import BunkerError

__all__ = [
    "FD_STEP",
    "FIT_REDUCED_OVERRIDES",
    "CalibrationError",
    "Objective",
    "Stage",
    "FIT_REDUCED_FALLBACKS",
    "determination",
    "fit_stage",
    "hac_bandwidth",
]

FD_STEP = 1.0e-2
"""Forward-difference step in the internal coordinates: 1 % of a log-scale parameter, 1 % of the
bounds' range of a linear one. Measured on fig20 (20 s, sandy loam, reduced model with
:data:`FIT_REDUCED_OVERRIDES`): relative changes of kphi from 1e-4 to 1e-2 give the same derivative of
the signals within 10 %, 1e-6 does not (noise ~1e-5 of the signal norm); with the production settings
the signals jump by ~1 % at any step (the variable step's sequence changes), see docs/calibration.md.
Of the steps 1e-3 and 1e-2, 1e-2 fits kphi, K and phi_deg of a synthetic fig20 0-10 s recording in 47
evaluations instead of 91 (the less noisy Jacobian; benchmarks/bench_calibrate.py --stop 10), with
errors below 1e-4."""

FIT_REDUCED_OVERRIDES = (
    "reduced.step_size_s=1e-2",
    "reduced.min_step_size_s=1e-2",
    "reduced.newton.tolerance_velocity_m_s=1e-4",
    "reduced.newton.tolerance_angular_rad_s=1e-4",
)
"""Reduced-model settings of a fit (applied before the user's overrides, which may change them): a
fixed 10 ms step and Newton tolerances 1e-4 instead of 3e-2, so that the objective is smooth in the
parameters (module docstring of :data:`FD_STEP`); about twice the cost of the production settings."""

FIT_REDUCED_FALLBACKS = (
    ("reduced.step_size_s=5e-3", "reduced.min_step_size_s=5e-3"),
    ("reduced.step_size_s=2.5e-3", "reduced.min_step_size_s=2.5e-3"),
)
"""Fixed steps a reduced-model simulation of a fit is run again with, in turn, when it fails with
:data:`FIT_REDUCED_OVERRIDES` (Newton does not converge at 10 ms on a soft soil, e.g. fig20 at kphi x 0.6
with the default K): the outcome is a function of the parameter vector alone, and the history's
``note`` names the step that gave it. Applied after the user's overrides."""

FTOL = 1.0e-4
"""Relative decrease of the least-squares cost below which a run stops: the objective's noise with
:data:`FIT_REDUCED_OVERRIDES` is ~1e-5 of the signals' norm, so smaller steps chase noise."""

XTOL = 1.0e-6
"""Relative step of the internal coordinates below which a run stops."""

GTOL = 1.0e-8
"""Gradient tolerance of a run."""

X_SCALE: float | str = 1.0
"""``x_scale`` of :func:`scipy.optimize.least_squares` (the internal coordinates are of order 1)."""

PENALTY_TIC = 2.0
"""TIC given to every signal of a failed evaluation (a TIC is at most 1)."""

WEIGHT_TOLERANCE = 0.02
"""Largest relative change of the weights after which the least-squares run is not repeated."""

MAX_OUTER = 3
"""Least-squares runs with re-weighting, at most."""

RELATIVE_SE_LIMIT = 0.5
"""A parameter whose standard error exceeds this fraction of its value is poorly determined."""

CORRELATION_LIMIT = 0.95
"""Two parameters with |correlation| above this are not determined separately."""

HAC_MAX_RHO = 0.999
"""Largest lag-1 autocorrelation of the residuals the bandwidth rule is given (it diverges at 1)."""

RANK_TOLERANCE = 1.0e-8
"""Singular values of the column-scaled Jacobian below this times the largest mark a direction the data
do not determine (and a column below it times the largest column a parameter without effect)."""


class CalibrationError(BunkerError, RuntimeError):
    """A fit cannot proceed (every start fails, the optimiser fails); the message says why."""


class EvaluationLimit(Exception):
    """Internal: the fit reached its evaluation limit."""


class StepRefined(Exception):
    """Internal: an evaluation needed a finer fallback level than the evaluator's (``level``)."""

    def __init__(self, level: int):
        super().__init__(level)
        self.level = level


@dataclass
class Objective:
    """Residuals and TICs of evaluations against the measurements (module docstring).

    Args:
        measurements: one per case (fit order).
    """

    measurements: Sequence[Measurement]
    weights: list[dict[str, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.masks = [
            {c: np.isfinite(m.table[c].to_numpy(float)) for c in m.signals} for m in self.measurements
        ]
        self.values = [{c: m.table[c].to_numpy(float) for c in m.signals} for m in self.measurements]
        self.size = sum(int(k.sum()) for mk in self.masks for k in mk.values())
        self.n_signals = sum(len(m.signals) for m in self.measurements)
        if not self.weights:
            self.set_weights(None)

    def block_sizes(self) -> list[int]:
        """Residuals per (experiment, signal), in residual order (the finite measured samples)."""
        return [int(self.masks[i][c].sum()) for i, m in enumerate(self.measurements) for c in m.signals]

    def labels(self) -> list[tuple[str, str]]:
        """(experiment, signal) in residual order."""
        return [(m.experiment, c) for m in self.measurements for c in m.signals]

    def set_weights(self, ev: Evaluation | None) -> float:
        """Weights ``1 / (||s|| + ||m||)`` at the evaluation ``ev`` (None or failed: ``1 / (2 ||m||)``).

        Returns:
            The largest relative change of a weight (inf the first time).
        """
        new = []
        for i, m in enumerate(self.measurements):
            w = {}
            for c in m.signals:
                k = self.masks[i][c]
                nm = float(np.linalg.norm(self.values[i][c][k]))
                ns = float(np.linalg.norm(ev.sims[i][c][k])) if ev is not None and ev.ok else nm
                den = nm + ns
                w[c] = 1.0 / den if den > 0 else 1.0
            new.append(w)
        change = math.inf
        if self.weights:
            change = max(
                abs(new[i][c] / self.weights[i][c] - 1.0)
                for i, m in enumerate(self.measurements)
                for c in m.signals
            )
        self.weights = new
        return change

    def residual(self, ev: Evaluation) -> np.ndarray:
        """The residual vector of an evaluation (the penalty's for a failed one)."""
        if not ev.ok:
            return np.full(self.size, PENALTY_TIC * math.sqrt(self.n_signals / self.size))
        parts = []
        for i, m in enumerate(self.measurements):
            for c in m.signals:
                k = self.masks[i][c]
                parts.append((ev.sims[i][c][k] - self.values[i][c][k]) * self.weights[i][c])
        return np.concatenate(parts)

    def tics(self, ev: Evaluation) -> dict[tuple[str, str], float]:
        """TIC (eq. 6) per (experiment, signal) of an evaluation (:data:`PENALTY_TIC` when failed)."""
        from bunker.metrics import tic

        out = {}
        for i, m in enumerate(self.measurements):
            for c in m.signals:
                if not ev.ok:
                    out[(m.experiment, c)] = PENALTY_TIC
                    continue
                try:
                    out[(m.experiment, c)] = tic(ev.sims[i][c], self.values[i][c])
                except ValueError:  # both identically zero: no disagreement to measure
                    out[(m.experiment, c)] = 0.0
        return out

    def merit(self, ev: Evaluation) -> float:
        """The figure of merit ``sum TIC^2`` over every (experiment, signal)."""
        return float(sum(v * v for v in self.tics(ev).values()))


@dataclass
class Stage:
    """The result of fitting with one model (a stage of a fit).

    Attributes:
        model: ``"reduced"`` or ``"full"``.
        start: the parameter values it started from; optimum: where it ended (parameter units).
        status: ``"converged"``, ``"evaluation_limit"`` (the limit reached; ``optimum`` is the best
            evaluation so far) or ``"failed"``.
        message: the optimiser's message or the reason of the status.
        start_eval, best_eval: the evaluations at ``start`` and ``optimum``.
        jacobian: the residuals' Jacobian at the optimum in the internal coordinates (m, p), or None.
        residual: the residual vector at the optimum (with the final weights).
        evaluations: evaluations requested in the stage (cache hits included).
        outer_runs: least-squares runs (re-weighting).
        optimizer_nfev: evaluations of the objective counted by least_squares (all runs).
        free: per parameter whether the stage fitted it (False: kept at ``start``, the model does
            not read it); the Jacobian has the columns of the free ones.
        level: the fallback level of the stage's final numerics (0: as asked; k: the evaluator's
            ``fallbacks[k - 1]``); ``start_eval``, ``best_eval`` and the Jacobian are at it.
    """

    model: str
    start: np.ndarray
    optimum: np.ndarray
    status: str
    message: str
    start_eval: Evaluation
    best_eval: Evaluation
    jacobian: np.ndarray | None
    residual: np.ndarray
    evaluations: int
    outer_runs: int
    optimizer_nfev: int
    free: np.ndarray | None = None
    level: int = 0


class _Counter:
    """The stage's evaluations through the evaluator, with the history and the limit.

    A vector already evaluated in the stage is returned again without counting or recording it (the
    optimiser asks for its last point again for the Jacobian); the limit and the history count the
    distinct vectors of the stage, whether simulated or taken from the cache of an earlier run
    (a vector evaluated again at a finer fallback level counts again). An evaluation that needed a
    finer level than the evaluator's raises :class:`StepRefined` once the batch is recorded.
    """

    def __init__(self, evaluator: Evaluator, objective: Objective, model: str, limit: int | None,
                 record: Callable[[list[Evaluation], str, Objective], None]):  # fmt: skip
        self.evaluator = evaluator
        self.objective = objective
        self.model = model
        self.limit = limit
        self.record = record
        self.n = 0
        self.seen: set[tuple] = set()
        self.best: Evaluation | None = None
        self.best_merit = math.inf

    def key(self, x: np.ndarray) -> tuple:
        """The vector's key at the evaluator's current fallback level."""
        from bunker.calibrate.evaluate import vector_key

        return (self.evaluator.level, *vector_key(self.model, x))

    def refine(self, level: int) -> None:
        """Evaluate at the finer fallback ``level`` from now on (the best so far is of the old one)."""
        self.evaluator.level = level
        self.best, self.best_merit = None, math.inf

    def fits(self, xs: Sequence[np.ndarray]) -> bool:
        """Whether evaluating ``xs`` stays within the limit."""
        new = {self.key(x) for x in xs} - self.seen
        return self.limit is None or self.n + len(new) <= self.limit

    def __call__(self, xs: Sequence[np.ndarray], phase: str | Sequence[str]) -> list[Evaluation]:
        phases = [phase] * len(xs) if isinstance(phase, str) else list(phase)
        keys = [self.key(x) for x in xs]
        new = {k for k in keys if k not in self.seen}
        if self.limit is not None and self.n + len(new) > self.limit:
            raise EvaluationLimit
        evs = self.evaluator.evaluate(self.model, xs)
        fresh, done = [], set()
        for k, ev, ph in zip(keys, evs, phases, strict=True):
            if k in new and k not in done:
                fresh.append((ev, ph))
                done.add(k)
        self.seen |= new
        self.n += len(fresh)
        for ph in dict.fromkeys(ph for _, ph in fresh):
            self.record([ev for ev, q in fresh if q == ph], ph, self.objective)
        finer = max((ev.level for ev in evs if ev.ok), default=0)
        if finer > self.evaluator.level:
            raise StepRefined(finer)
        for ev, _ in fresh:
            if ev.ok:
                merit = self.objective.merit(ev)
                if merit < self.best_merit:
                    self.best, self.best_merit = ev, merit
        return evs

    def refining(self, xs: Sequence[np.ndarray], phase: str | Sequence[str]) -> list[Evaluation]:
        """:meth:`__call__`, moving to the finer level (and evaluating again) as often as needed."""
        while True:
            try:
                return self(xs, phase)
            except StepRefined as sr:
                self.refine(sr.level)


def _fd_points(u: np.ndarray, lo: np.ndarray, hi: np.ndarray, step: float) -> list[tuple[np.ndarray, float]]:
    """Forward-difference points (backward at the upper bound) and their signed steps."""
    pts = []
    for j in range(u.size):
        h = step if u[j] + step <= hi[j] else -step
        v = u.copy()
        v[j] += h
        pts.append((v, h))
    return pts


def fit_stage(
    model: str,
    params: Sequence[FitParameter],
    start: np.ndarray,
    evaluator: Evaluator,
    objective: Objective,
    record: Callable[[list[Evaluation], str, Objective], None],
    max_evaluations: int | None,
    global_starts: int = 0,
    rng: np.random.Generator | None = None,
    fd_step: float = FD_STEP,
    tolerance: float = FTOL,
    speculative: bool = False,
    free: Sequence[bool] | None = None,
) -> Stage:
    """Fit with one model from ``start`` (parameter units); see the module docstring.

    Args:
        model: ``"reduced"`` or ``"full"``.
        params: the fitted parameters; start: their start values.
        evaluator: runs the simulations; objective: the measurements and weights.
        record: called after every batch of evaluations with their phase (``start``, ``global``, ``fit``,
            ``jacobian``, ``uncertainty``) and the objective.
        max_evaluations: the stage's limit (None: none); reaching it ends the stage with status
            ``evaluation_limit`` at the best evaluation so far.
        global_starts: Latin-hypercube points evaluated with the start (0: none).
        rng: the generator of the Latin hypercube.
        fd_step: forward-difference step in the internal coordinates.
        speculative: evaluate the forward-difference points of every trial point in the same batch as
            the trial (the optimiser asks for them next unless it rejects the step): with more workers
            than one a step takes one round of the pool instead of two or more, at the cost of ``p``
            wasted evaluations per rejected step.
        tolerance: ``ftol`` of :func:`scipy.optimize.least_squares` (relative decrease of the cost
            below which a run stops; ``xtol`` and ``gtol`` are :data:`XTOL`, :data:`GTOL`).
        free: per parameter whether to fit it (None: all); the others stay at ``start`` (a parameter
            the model does not read).

    Raises:
        CalibrationError: the start and every global point fail (no weights, nothing to start
            from), or the optimiser raises.
    """
    from scipy.optimize import least_squares

    x0 = np.asarray(start, float)
    mask = np.ones(len(params), bool) if free is None else np.asarray(free, bool)
    fi = [int(j) for j in np.flatnonzero(mask)]
    if not fi:
        raise CalibrationError(f"calibrate ({model}): no parameter to fit with this model")
    lo_all, hi_all = internal_bounds(params)
    lo, hi = lo_all[fi], hi_all[fi]

    def to_x(u: np.ndarray) -> np.ndarray:
        x = x0.copy()
        for k, j in enumerate(fi):
            x[j] = params[j].from_internal(float(u[k]))
        return x

    def to_int(x: np.ndarray) -> np.ndarray:
        return np.clip(np.array([params[j].to_internal(float(x[j])) for j in fi]), lo, hi)

    count = _Counter(evaluator, objective, model, max_evaluations, record)
    starts = [x0]
    if global_starts > 0:
        from scipy.stats import qmc

        sample = qmc.LatinHypercube(d=len(fi), seed=rng if rng is not None else np.random.default_rng(0))
        starts += [to_x(lo + s * (hi - lo)) for s in sample.random(global_starts)]
    more = (
        []
        if global_starts > 0 or not speculative
        else [to_x(p) for p, _ in _fd_points(to_int(x0), lo, hi, fd_step)]
    )
    if more and not count.fits(starts + more):
        more = []
    try:
        first = count.refining(starts + more, ["start"] * len(starts) + ["jacobian"] * len(more))
        first = first[: len(starts)]
    except EvaluationLimit:
        raise CalibrationError(
            f"calibrate ({model}): the evaluation limit {max_evaluations} is below the "
            f"{len(starts)} start evaluations"
        ) from None
    start_eval = first[0]
    ok = [ev for ev in first if ev.ok]
    if not ok:
        reasons = "; ".join(sorted({ev.reason for ev in first}))
        raise CalibrationError(f"calibrate ({model}): the simulation fails at the start: {reasons}")
    objective.set_weights(start_eval if start_eval.ok else None)
    begin = min(ok, key=objective.merit)
    u = to_int(begin.x)

    def fun(v: np.ndarray) -> np.ndarray:
        xs = [to_x(v)]
        if speculative:  # the difference points of the trial in the same batch (see the Args)
            more = [to_x(p) for p, _ in _fd_points(v, lo, hi, fd_step)]
            if count.fits(xs + more):
                return objective.residual(count(xs + more, ["fit"] + ["jacobian"] * len(more))[0])
        return objective.residual(count(xs, "fit")[0])

    def jac(v: np.ndarray) -> np.ndarray:
        r0 = objective.residual(count([to_x(v)], "fit")[0])
        pts = _fd_points(v, lo, hi, fd_step)
        evs = count([to_x(p) for p, _ in pts], "jacobian")
        J = np.empty((r0.size, v.size))
        for j, ((_, h), ev) in enumerate(zip(pts, evs, strict=True)):
            J[:, j] = (objective.residual(ev) - r0) / h if ev.ok else 0.0
        return J

    status, message, nfev, runs, outer = "converged", "", 0, 0, 0
    try:
        while outer < MAX_OUTER:
            runs += 1
            try:
                res = least_squares(
                    fun, u, jac=jac, bounds=(lo, hi), method="trf", ftol=tolerance, xtol=XTOL,
                    gtol=GTOL, x_scale=X_SCALE,
                )  # fmt: skip
                outer += 1
                nfev += int(res.nfev)
                message = str(res.message)
                if res.status == 0:  # least_squares' own limit of objective evaluations (100 p)
                    u = res.x
                    status = "evaluation_limit"
                    message = f"the optimiser's own evaluation limit: {message}"
                    break
                if res.status < 0:
                    raise CalibrationError(f"calibrate ({model}): the optimiser failed: {message}")
                u = res.x
                at = count([to_x(u)], "fit")[0]
                if not at.ok or objective.set_weights(at) < WEIGHT_TOLERANCE:
                    break
            except StepRefined as sr:
                # the rest of the stage at the finer step, from the best point so far (module docstring)
                restart = count.best.x if count.best is not None else to_x(u)
                count.refine(sr.level)
                u = to_int(restart)
                at = count.refining([to_x(u)], "fit")[0]
                objective.set_weights(at if at.ok else None)
            except (EvaluationLimit, CalibrationError):
                raise
            except Exception as exc:  # noqa: BLE001 - the optimiser's failure, named
                raise CalibrationError(
                    f"calibrate ({model}): the optimiser failed: {type(exc).__name__}: {exc}"
                ) from exc
    except EvaluationLimit:
        status = "evaluation_limit"
        message = (
            f"the evaluation limit ({max_evaluations}) was reached; the optimum is the best evaluation so far"
        )
    best = count.best if count.best is not None else start_eval
    at = evaluator.evaluate(model, [to_x(u)])[0]  # evaluated already (the optimiser's last point)
    if at.ok and at.level == evaluator.level and objective.merit(at) <= count.best_merit * (1 + 1e-12):
        best = at
    x_opt = best.x.copy()
    jac_u = None
    if best.ok:
        u_opt = np.array([params[j].to_internal(float(x_opt[j])) for j in fi])
        pts = _fd_points(u_opt, lo, hi, fd_step)
        while True:  # the difference points at the optimum, all at one fallback level
            if best.level > evaluator.level:  # an optimum from before a refinement: evaluate it again
                count.refine(best.level)
            evs = evaluator.evaluate(model, [best.x] + [to_x(p) for p, _ in pts])
            finer = max((ev.level for ev in evs if ev.ok), default=0)
            if finer > evaluator.level:
                count.refine(finer)
                continue
            best = evs[0] if evs[0].ok else best
            evs = evs[1:]
            break
        fresh = [ev for ev in [best, *evs] if count.key(ev.x) not in count.seen]
        if fresh:
            record(fresh, "uncertainty", objective)
        objective.set_weights(best)
        r0 = objective.residual(best)
        J = np.empty((r0.size, len(fi)))
        for j, ((_, h), ev) in enumerate(zip(pts, evs, strict=True)):
            J[:, j] = (objective.residual(ev) - r0) / h if ev.ok else np.nan
        jac_u = J
    if evaluator.level > 0 and start_eval.level != evaluator.level:
        # the TIC before at the numerics of the TIC after
        again = evaluator.evaluate(model, [x0])[0]
        if count.key(x0) not in count.seen:
            record([again], "start", objective)
        start_eval = again
    return Stage(
        model=model,
        start=x0,
        optimum=x_opt,
        status=status,
        message=message,
        start_eval=start_eval,
        best_eval=best,
        jacobian=jac_u,
        residual=objective.residual(best),
        evaluations=count.n,
        outer_runs=runs,
        optimizer_nfev=nfev,
        free=mask,
        level=evaluator.level,
    )


def hac_bandwidth(r: np.ndarray) -> int:
    """Newey-West bandwidth of one block of residuals: Andrews' (1991) AR(1) plug-in rule.

    With the lag-1 autocorrelation ``rho`` of ``r`` (clipped to +-:data:`HAC_MAX_RHO`),
    ``alpha = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2)`` and ``L = ceil(1.1447 (alpha n)^(1/3))``, at most
    ``n - 1``: white residuals give 0 to 2 lags, a slowly varying model error a good part of the block.

    Args:
        r: the block's residuals in time order (n,).

    Returns:
        The number of lags ``L`` (>= 0).
    """
    n = int(r.size)
    if n < 2:
        return 0
    den = float(r @ r)
    rho = float(r[1:] @ r[:-1]) / den if den > 0 else 0.0
    rho = min(max(rho, -HAC_MAX_RHO), HAC_MAX_RHO)
    alpha = 4.0 * rho * rho / ((1.0 - rho) ** 2 * (1.0 + rho) ** 2)
    return int(min(n - 1, math.ceil(1.1447 * (alpha * n) ** (1.0 / 3.0))))


def hac_meat(jac: np.ndarray, residual: np.ndarray, blocks: Sequence[int]) -> tuple[np.ndarray, list[int]]:
    """Long-run covariance ``S`` of the scores ``g_i = J_i r_i`` (Newey-West, Bartlett kernel).

    ``S = sum_b [G_b^T G_b + sum_{l=1}^{L_b} (1 - l / (L_b + 1)) (G_b,l^T G_b,0 + G_b,0^T G_b,l)]`` over
    the blocks ``b`` (rows of one experiment and signal, in time order; scores of different blocks are
    taken as independent), ``G_b,l`` the block's scores shifted by ``l`` rows, ``L_b``
    :func:`hac_bandwidth` of the block's residuals.

    Args:
        jac: the residuals' Jacobian (m, p).
        residual: the residuals (m,).
        blocks: the blocks' row counts, in residual order (summing to m).

    Returns:
        ``S`` (p, p) and the bandwidth of every block.
    """
    if sum(blocks) != residual.size:
        raise ValueError(f"hac_meat: blocks {list(blocks)} do not add up to {residual.size} residuals")
    g = jac * residual[:, None]
    S = np.zeros((jac.shape[1], jac.shape[1]))
    lags = []
    start = 0
    for n in blocks:
        gb, rb = g[start : start + n], residual[start : start + n]
        start += n
        L = hac_bandwidth(rb)
        lags.append(L)
        S += gb.T @ gb
        for lag in range(1, L + 1):
            c = gb[lag:].T @ gb[:-lag]
            S += (1.0 - lag / (L + 1.0)) * (c + c.T)
    return S, lags


def determination(
    params: Sequence[FitParameter],
    x: np.ndarray,
    jac: np.ndarray | None,
    residual: np.ndarray,
    blocks: Sequence[int] | None = None,
    free: Sequence[bool] | None = None,
    model: str = "",
) -> dict[str, Any]:
    """Standard errors, correlations and the parameters the data do not determine (module docstring).

    Args:
        params: the fitted parameters.
        x: their values at the optimum (parameter units).
        jac: the residuals' Jacobian in the internal coordinates (m, number of free parameters), or None.
        residual: the residual vector at the optimum (m,).
        blocks: the row counts of the residual's (experiment, signal) blocks (None: one block).
        free: per parameter whether the stage fitted it (None: all).
        model: the stage's model (named in the ``not_in_model`` message).

    Rules, each reported by name for the parameters it flags:
    ``not_in_model`` (the model does not read it: not fitted, kept at its start),
    ``no_effect`` (its Jacobian column is below :data:`RANK_TOLERANCE` times the largest),
    ``rank`` (a singular value of the column-scaled Jacobian below :data:`RANK_TOLERANCE` times the
    largest; the parameters with a weight above 0.1 in its right singular vector),
    ``correlation`` (|correlation| > :data:`CORRELATION_LIMIT` with another parameter),
    ``relative_se`` (robust standard error > :data:`RELATIVE_SE_LIMIT` times |value|).

    Returns:
        ``standard_error`` (robust, parameter units, None where undefined), ``standard_error_iid``
        (for independent residuals), ``correlation`` (p x p, None entries where undefined; from the
        robust covariance), ``residual_variance`` (s^2), ``dof``, ``singular_values``,
        ``hac_bandwidth`` (lags per block), ``free`` and ``warnings``: one ``{"parameter", "rule",
        "message"}`` per finding.
    """
    p_all = len(params)
    mask = np.ones(p_all, bool) if free is None else np.asarray(free, bool)
    fi = [int(j) for j in np.flatnonzero(mask)]
    names_all = [q.path for q in params]
    warnings: list[dict] = []
    for j in np.flatnonzero(~mask):
        warnings.append(
            {
                "parameter": names_all[j],
                "rule": "not_in_model",
                "message": f"{names_all[j]}: the {model or 'stage'} model does not read it "
                f"(bunker.reduced.inputs); kept at its start value {float(x[j]):.6g}, not fitted",
            }
        )
    sub = determination_free([params[j] for j in fi], np.asarray(x, float)[fi], jac, residual, blocks)
    warnings += sub.pop("warnings")

    def spread(values: list | None) -> list:
        out: list = [None] * p_all
        for k, j in enumerate(fi):
            out[j] = None if values is None else values[k]
        return out

    corr = sub["correlation"]
    full_corr = None
    if corr is not None:
        full_corr = [[None] * p_all for _ in range(p_all)]
        for a, i in enumerate(fi):
            for b, j in enumerate(fi):
                full_corr[i][j] = corr[a][b]
    return {
        **sub,
        "standard_error": spread(sub["standard_error"]),
        "standard_error_iid": spread(sub["standard_error_iid"]),
        "correlation": full_corr,
        "free": [bool(v) for v in mask],
        "warnings": warnings,
    }


def determination_free(
    params: Sequence[FitParameter],
    x: np.ndarray,
    jac: np.ndarray | None,
    residual: np.ndarray,
    blocks: Sequence[int] | None = None,
) -> dict[str, Any]:
    """:func:`determination` of the parameters a stage fitted (every column of ``jac`` is one).

    Args:
        params: the parameters of the columns of ``jac``.
        x: their values at the optimum (parameter units).
        jac: the residuals' Jacobian in the internal coordinates (m, p), or None.
        residual: the residual vector at the optimum (m,).
        blocks: the row counts of the residual's blocks (None: one block).
    """
    p = len(params)
    names = [q.path for q in params]
    warnings: list[dict] = []
    out: dict[str, Any] = {
        "standard_error": [None] * p,
        "standard_error_iid": [None] * p,
        "correlation": None,
        "residual_variance": None,
        "dof": int(residual.size - p),
        "singular_values": None,
        "hac_bandwidth": None,
        "warnings": warnings,
    }

    def warn(j: int, rule: str, message: str) -> None:
        warnings.append({"parameter": names[j], "rule": rule, "message": f"{names[j]}: {message}"})

    if jac is None or not np.all(np.isfinite(jac)):
        for j in range(p):
            warn(
                j,
                "no_jacobian",
                "no Jacobian at the optimum (a difference point failed); uncertainty unknown",
            )
        return out
    s2 = float(residual @ residual) / max(residual.size - p, 1)
    out["residual_variance"] = s2
    norms = np.linalg.norm(jac, axis=0)
    big = float(norms.max()) if norms.size else 0.0
    dead = norms <= RANK_TOLERANCE * big if big > 0 else np.ones(p, bool)
    for j in np.flatnonzero(dead):
        warn(j, "no_effect", "the fitted signals do not depend on it (Jacobian column ~ 0)")
    scaled = jac / np.where(norms > 0, norms, 1.0)[None, :]
    _, sv, vt = np.linalg.svd(scaled, full_matrices=False)
    out["singular_values"] = [float(v) for v in sv]
    for k in np.flatnonzero(sv <= RANK_TOLERANCE * sv[0]):
        involved = [j for j in np.flatnonzero(np.abs(vt[k]) > 0.1) if not dead[j]]
        for j in involved:
            others = ", ".join(names[i] for i in involved if i != j) or "the others"
            warn(j, "rank", f"only a combination with {others} is determined (rank-deficient Jacobian)")
    # in the internal coordinates (columns of similar size), then to parameter units: cov_p = D cov_u D
    bread = np.linalg.pinv(jac.T @ jac)
    meat, lags = hac_meat(jac, residual, [residual.size] if blocks is None else list(blocks))
    out["hac_bandwidth"] = lags
    d = np.array([q.dp_du(float(v)) for q, v in zip(params, x, strict=True)])
    cov = (bread @ meat @ bread) * np.outer(d, d)
    cov_iid = s2 * bread * np.outer(d, d)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    se_iid = np.sqrt(np.clip(np.diag(cov_iid), 0.0, None))
    se[dead] = np.nan
    se_iid[dead] = np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, np.where(np.isfinite(se) & (se > 0), 1.0, np.nan))
    out["standard_error"] = [None if not np.isfinite(v) else float(v) for v in se]
    out["standard_error_iid"] = [None if not np.isfinite(v) else float(v) for v in se_iid]
    out["correlation"] = [[None if not np.isfinite(v) else float(v) for v in row] for row in corr]
    for i in range(p):
        for j in range(p):
            if i != j and np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_LIMIT:
                warn(i, "correlation", f"correlation {corr[i, j]:+.3f} with {names[j]} (|r| > "
                     f"{CORRELATION_LIMIT}): not determined separately")  # fmt: skip
        if np.isfinite(se[i]) and abs(x[i]) > 0 and se[i] > RELATIVE_SE_LIMIT * abs(x[i]):
            warn(i, "relative_se", f"standard error {se[i]:.3g} is {se[i] / abs(x[i]):.0%} of its value "
                 f"{x[i]:.4g} (> {RELATIVE_SE_LIMIT:.0%})")  # fmt: skip
    return out


def timer() -> Callable[[], float]:
    """Elapsed wall time since the call [s]."""
    t0 = time.perf_counter()
    return lambda: time.perf_counter() - t0
