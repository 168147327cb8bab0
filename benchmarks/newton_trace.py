"""Newton's work step by step, the residual by coordinate group and the iteration matrix (issue 15 lever 4).

Usage:
    python benchmarks/newton_trace.py --experiment fig16 --window 12 [--variant corrected]
        [--set section.key=value ...] [--trace 6.0:6.1] [--jacobian-at 6.0] [--json OUT.json]

One batch run of the full model (the production runner's :class:`bunker.sim.run.Integration`) with a
post-step hook that records, for every step, its size and the Newton iterations and Jacobians it took.
The summary gives the distribution of iterations per step, the steps Exudyn's adaptive control
reduced, and it/step, Jacobians/step per second of simulated time.

``--trace T0:T1``: between T0 and T1 a pre-Newton-residual hook reads the system residual of every Newton
iteration (Exudyn scales the ODE2 rows by beta h^2 after taking the norm: undone here) and splits its
2-norm by coordinate group (element positions, element Euler parameters, rollers, links, chassis,
algebraic rows); per iteration the contraction ||r_k|| / ||r_k-1|| of the whole residual and of each
group shows which coordinates Newton converges slowly on.

``--jacobian-at T``: at the first step end at or after T the Newton iteration matrix (Exudyn's scaled
form: ODE2 rows M (1-alpha_m)/(1-alpha_f) + beta h^2 K + gamma h D, the constraints as Exudyn scales them)
is formed and analysed densely: per coordinate group the median |diagonal| and row 2-norm, the 2-norm
condition number before and after row-and-column equilibration (Ruiz), and the coordinate groups of
the weakest directions; ``--save-jacobian`` keeps the matrix for ``lu_scaling.py``. The hooks' Python
time is in the run's CPU time: the timings here are not comparable with ``bench_rtf.py``'s.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from pathlib import Path

import numpy as np

GROUPS = (
    "element_pos",
    "element_rot",
    "roller_pos",
    "roller_rot",
    "link_pos",
    "link_rot",
    "link_ae",
    "chassis",
    "ae",
)
"""Coordinate groups: ODE2 positions and Euler parameters of the track elements, rollers and link
stand-ins, the chassis' seven; ``link_ae``: each stand-in's Euler-parameter constraint and the five
multipliers of its revolute joint to its parent (the unknowns a link carries of its own); ``ae``: the
other algebraic rows (Euler-parameter constraints, revolute joints of the rollers)."""


def coordinate_groups(model) -> np.ndarray:
    """The :data:`GROUPS` index of every system coordinate (ODE2 first, then the algebraic ones).

    Args:
        model: the assembled :class:`bunker.model.build.BuiltModel`.

    Returns:
        (n_ode2 + n_ae,) int array of indices into :data:`GROUPS`.
    """
    mbs = model.mbs
    n2 = mbs.systemData.ODE2Size()
    nae = mbs.systemData.AEsize()
    g = np.full(n2 + nae, GROUPS.index("ae"), dtype=int)

    def mark(nodes, name):
        for n in nodes:
            i = mbs.GetNodeODE2Index(n)
            g[i : i + 3] = GROUPS.index(f"{name}_pos")
            g[i + 3 : i + 7] = GROUPS.index(f"{name}_rot")

    for side_name, side in model.sides.items():
        mark(side.element_nodes, "element")
        mark(side.roller_nodes, "roller")
        link_nodes = [mbs.GetObject(b)["nodeNumber"] for b in side.links.values()]
        mark(link_nodes, "link")
        for n in link_nodes:
            g[n2 + np.asarray(mbs.systemData.GetNodeLTGAE(n), dtype=int)] = GROUPS.index("link_ae")
        for name in side.links:
            joint = mbs.GetObjectNumber(f"{side_name}_{name}_joint")
            g[n2 + np.asarray(mbs.systemData.GetObjectLTGAE(joint), dtype=int)] = GROUPS.index("link_ae")
    i = mbs.GetNodeODE2Index(model.chassis_node)
    g[i : i + 7] = GROUPS.index("chassis")
    return g


def coordinate_bodies(model) -> list[str]:
    """The body each ODE2 coordinate belongs to (``left_element_12``, ``right_sprocket``, ``chassis``, ...;
    element numbers 0-based in the track's index order) and ``ae`` for the algebraic rows."""
    mbs = model.mbs
    n2 = mbs.systemData.ODE2Size()
    names = ["ae"] * (n2 + mbs.systemData.AEsize())

    def mark(node, name):
        i = mbs.GetNodeODE2Index(node)
        names[i : i + 7] = [name] * 7

    for side_name, side in model.sides.items():
        for k, n in enumerate(side.element_nodes):
            mark(n, f"{side_name}_element_{k}")
        for r, n in zip(model.vehicle.rollers, side.roller_nodes, strict=True):
            mark(n, f"{side_name}_{r.name}")
        for name, b in side.links.items():
            mark(mbs.GetObject(b)["nodeNumber"], f"{side_name}_{name}")
    mark(model.chassis_node, "chassis")
    return names


def group_norms(r: np.ndarray, groups: np.ndarray) -> dict[str, float]:
    """2-norm of ``r`` over each coordinate group."""
    return {name: float(np.linalg.norm(r[groups == k])) for k, name in enumerate(GROUPS)}


def ruiz(J: np.ndarray, sweeps: int = 20) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row and column equilibration of J (Ruiz): D_r J D_c with every row's and column's max-norm ~1.

    Returns:
        The scaled matrix, the row factors and the column factors.
    """
    A = J.copy()
    dr = np.ones(J.shape[0])
    dc = np.ones(J.shape[1])
    for _ in range(sweeps):
        r = np.sqrt(np.max(np.abs(A), axis=1))
        c = np.sqrt(np.max(np.abs(A), axis=0))
        r[r == 0] = 1.0
        c[c == 0] = 1.0
        A /= r[:, None]
        A /= c[None, :]
        dr /= r
        dc /= c
    return A, dr, dc


def analyse_jacobian(J: np.ndarray, groups: np.ndarray) -> dict:
    """Scaling and conditioning of the iteration matrix by coordinate group (see the module docstring)."""
    out: dict = {"n": int(J.shape[0]), "nnz": int(np.count_nonzero(J))}
    diag = np.abs(np.diag(J))
    rows = np.linalg.norm(J, axis=1)
    out["groups"] = {}
    for k, name in enumerate(GROUPS):
        m = groups == k
        if not np.any(m):
            continue
        out["groups"][name] = {
            "n": int(m.sum()),
            "median_abs_diagonal": float(np.median(diag[m])),
            "min_abs_diagonal": float(np.min(diag[m])),
            "median_row_norm": float(np.median(rows[m])),
        }
    s = np.linalg.svd(J, compute_uv=False)
    out["cond_2"] = float(s[0] / s[-1])
    out["sigma_max"], out["sigma_min"] = float(s[0]), float(s[-1])
    A, dr, dc = ruiz(J)
    u, sa, vt = np.linalg.svd(A)
    out["cond_2_equilibrated"] = float(sa[0] / sa[-1])
    # which groups the weakest directions of the equilibrated matrix live in (right singular vectors)
    weak = {}
    for j in range(1, 6):
        v = vt[-j] ** 2
        weak[f"sigma_{j}_from_min"] = {
            "sigma": float(sa[-j]),
            "share": {GROUPS[k]: round(float(v[groups == k].sum()), 3) for k in range(len(GROUPS))},
        }
    out["weakest_directions_equilibrated"] = weak
    out["row_scale_median_by_group"] = {
        GROUPS[k]: float(np.median(dr[groups == k])) for k in range(len(GROUPS)) if np.any(groups == k)
    }
    return out


class Tracer:
    """The post-step and pre-Newton hooks around a :class:`bunker.sim.run.Integration`."""

    def __init__(
        self,
        integ,
        trace: tuple[float, float] | None,
        jacobian_at: float | None,
        save_jacobian: Path | None = None,
    ):
        self.integ = integ
        self.save_jacobian = save_jacobian
        self.trace = trace
        self.jacobian_at = jacobian_at
        self.steps: list[tuple[float, float, int, int, float]] = []  # t, h, Newton it, Jacobians, CPU [s]
        self.iterations: list[dict] = []
        self.jacobian: dict | None = None
        self._jac_prev = 0
        self._groups = coordinate_groups(integ.model)
        self._bodies = coordinate_bodies(integ.model)
        self._n2 = integ.model.mbs.systemData.ODE2Size()
        inner = integ._post_step

        def post(mbs, t):
            ok = inner(mbs, t)
            self._after_step(mbs, t)
            return ok

        integ.model.mbs.SetPostStepUserFunction(post)
        if trace is not None:
            integ.model.mbs.SetPreNewtonResidualUserFunction(self._pre_newton)

    def _after_step(self, mbs, t: float) -> None:
        it = self.integ.solver.it
        jac = int(it.newtonJacobiCount)
        if t == 0.0 or (self.steps and t == self.steps[-1][0]):
            return  # the solver's call at its start time, or a repeated one
        if self.trace is not None and self.trace[0] <= t <= self.trace[1]:
            self._record_residual(t, int(it.newtonSteps) + 1)  # the converged iterate's residual
        cpu = time.process_time()
        self.steps.append(
            (float(t), float(it.currentStepSize), int(it.newtonSteps), jac - self._jac_prev, cpu)
        )
        self._jac_prev = jac
        if self.jacobian_at is not None and self.jacobian is None and t >= self.jacobian_at:
            s = self.integ.solver
            s.ComputeNewtonJacobian(mbs, self.integ.ss)
            J = np.asarray(s.GetSystemJacobian())
            if self.save_jacobian is not None:
                i, j = np.nonzero(J)
                np.savez_compressed(
                    self.save_jacobian, rows=i, cols=j, values=J[i, j], n=J.shape[0], groups=self._groups,
                    group_names=np.array(GROUPS), t=t, h=float(it.currentStepSize),
                )  # fmt: skip
            t0 = time.perf_counter()
            self.jacobian = {
                "t": float(t),
                "h": float(it.currentStepSize),
                **analyse_jacobian(J, self._groups),
            }
            self.jacobian["analysis_s"] = round(time.perf_counter() - t0, 1)

    def _pre_newton(self, mbs, t, newton_it, disc_it) -> None:
        t0, t1 = self.trace
        if t0 <= t <= t1 and newton_it > 0:  # the residual of iterate newton_it - 1
            self._record_residual(t, newton_it)

    def _record_residual(self, t: float, index: int) -> None:
        """Append the system residual's group norms as iteration ``index`` (1: the predictor's)."""
        s = self.integ.solver
        r = np.array(s.GetSystemResidual())
        h = float(s.it.currentStepSize)
        r[: self._n2] /= s.newmarkBeta * h * h  # the norm Exudyn tests is taken before this scaling
        k = int(np.argmax(np.abs(r)))
        self.iterations.append(
            {
                "t": float(t),
                "it": index,
                "norm": float(np.linalg.norm(r)),
                **group_norms(r, self._groups),
                "largest": {"body": self._bodies[k], "coordinate": k, "value": float(r[k])},
            }
        )


def summarise(steps: list[tuple[float, float, int, int, float]], h_nominal: float) -> dict:
    """Per-step statistics: iterations histogram, reduced steps; it/step, Jacobians/step and the CPU
    time per simulated second (``cpu_rtf``, from the process time at each step's end) per second."""
    a = np.array(steps, dtype=float).reshape(-1, 5)
    t, h, nit, njac, cpu = a.T
    dcpu = np.diff(cpu, prepend=cpu[0] if len(cpu) else 0.0)
    reduced = h < 0.999 * h_nominal
    hist = {int(k): int(v) for k, v in zip(*np.unique(nit.astype(int), return_counts=True), strict=True)}
    per_s = []
    for s0 in np.arange(0.0, float(t.max()) if len(t) else 0.0, 1.0):
        m = (t > s0) & (t <= s0 + 1.0)
        if np.any(m):
            per_s.append(
                {
                    "t": f"{s0:g}-{s0 + 1:g}",
                    "steps": int(m.sum()),
                    "newton_per_step": round(float(nit[m].mean()), 2),
                    "jacobians_per_step": round(float(njac[m].mean()), 3),
                    "reduced_steps": int(reduced[m].sum()),
                    "cpu_rtf": round(float(dcpu[m].sum()), 2),
                }
            )
    return {
        "steps": len(t),
        "newton_per_step": round(float(nit.mean()), 3),
        "jacobians_per_step": round(float(njac.mean()), 3),
        "iterations_histogram": hist,
        "reduced_steps": int(reduced.sum()),
        "smallest_step_s": float(h.min()),
        "per_second": per_s,
    }


def contraction(iterations: list[dict]) -> dict:
    """Median contraction ||r_k|| / ||r_k-1|| of the whole residual and of each group over the trace."""
    out: dict[str, list[float]] = {k: [] for k in ("norm", *GROUPS)}
    for prev, cur in zip(iterations, iterations[1:], strict=False):
        if cur["t"] != prev["t"] or cur["it"] != prev["it"] + 1:
            continue
        for k in out:
            if prev[k] > 0:
                out[k].append(cur[k] / prev[k])
    first = [r for r in iterations if r["it"] == 1]
    share = {g: float(np.median([r[g] / r["norm"] for r in first])) for g in GROUPS} if first else {}
    return {
        "iterations_traced": len(iterations),
        "median_contraction": {k: (float(np.median(v)) if v else None) for k, v in out.items()},
        "first_residual_share": share,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiment", default="fig16")
    ap.add_argument("--window", type=float, default=12.0, help="simulated seconds from t = 0")
    ap.add_argument("--variant", default=None, help="vehicle variant (default: the experiment's)")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--trace", default=None, help="T0:T1, per-iteration residuals in this interval [s]")
    ap.add_argument("--jacobian-at", type=float, default=None, help="analyse the iteration matrix here [s]")
    ap.add_argument("--save-jacobian", default=None, help="also keep that matrix here (.npz, sparse)")
    ap.add_argument("--data-dir", default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    from bunker.sim.exudyn_module import select_exudyn
    from bunker.spec import load_setup

    setup = load_setup(args.experiment, args.variant, args.overrides)
    select_exudyn(setup.solver.exudyn_fast)
    from bunker.published import default_data_dir
    from bunker.sim.run import Integration, prepare

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    trace = tuple(float(x) for x in args.trace.split(":")) if args.trace else None
    model, sin, _, t_end = prepare(setup, data_dir, "auto", args.window)
    integ = Integration(model, setup, t_end)
    save = Path(args.save_jacobian) if args.save_jacobian else None
    tracer = Tracer(integ, trace, args.jacobian_at, save)
    with contextlib.redirect_stdout(sys.stderr):
        integ.solve_all()
    res = integ.result(sin)
    report = {
        "experiment": args.experiment,
        "variant": setup.vehicle.variant,
        "window_s": args.window,
        "overrides": args.overrides,
        "solve_cpu_s": round(integ.cpu_solve, 2),
        "cpu_real_time_factor": round(integ.cpu_solve / args.window, 3),
        "unknowns": {"ode2": model.mbs.systemData.ODE2Size(), "ae": model.mbs.systemData.AEsize()},
        **summarise(tracer.steps, setup.solver.step_size),
        "time_split_s": {
            k: (None if v is None else round(v, 2)) for k, v in res.info["time_split_s"].items()
        },
    }
    if trace is not None:
        report["trace"] = {"window": list(trace), **contraction(tracer.iterations)}
    if tracer.jacobian is not None:
        report["jacobian"] = tracer.jacobian
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")
        if trace is not None:
            Path(args.json).with_suffix(".iterations.json").write_text(json.dumps(tracer.iterations) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
