"""Reduced mode (rigid-track body model): speed, numerical accuracy and TIC against the full model.

Usage:
    python benchmarks/bench_reduced.py [--experiment fig15 --experiment fig20]
        [--full-dir results/as_published] [--stop-time S] [--set section.key=value ...] [--json OUT]
    python benchmarks/bench_reduced.py --horizon 0.5 [--experiment fig20]

For each experiment it runs the reduced model with its production settings (params/reduced/default.yaml)
and prints wall time, real-time factor (solve only; the numba load/compile is reported apart), steps,
Newton iterations, residual evaluations and iteration-matrix refreshes. It then runs the same model at
tight settings (h = 1 ms, Newton tolerances 1e-7) and prints the TIC of the production run against it
(numerical error), and, when ``<full-dir>/<experiment>/signals.csv`` exists (``snakemake`` writes it),
the TIC against the full model (model error). TIC signals: yaw, yaw rate, vx, vy, speed (issue 5).
Target: >= 100x faster than real time (RTF <= 0.01) on this 2-core machine.

``--horizon H`` measures a controller's loop instead: the experiment in calls of H seconds, each
continuing from the last one's ``result.state``; it prints the wall time per call, the loop's speed
against real time and the TIC of the joined signals against one call over the whole time.

``--residual N`` measures the compiled core's cost per Newton residual instead (the place to profile
the per-element contact): it runs the experiment to ``--stop-time`` (default 10 s) and evaluates the
residual at the state reached (step h = ``reduced.step_size_s``) N times in a compiled loop, 7 repeats,
and prints the CPU time per residual (``time.process_time``: less sensitive to a busy second core than
wall time) and the elements in contact.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

SIGNALS = ("yaw", "yaw_rate", "vx", "vy", "speed")
TIGHT = [
    "reduced.step_size_s=1e-3",
    "reduced.min_step_size_s=1e-3",
    "reduced.newton.tolerance_velocity_m_s=1e-7",
    "reduced.newton.tolerance_angular_rad_s=1e-7",
]


def tics(a, b) -> dict[str, float]:
    """TIC of every issue-5 signal of a against b on their common output grid."""
    from bunker.metrics.tic import tic

    n = min(len(a), len(b))
    return {s: float(tic(a[s].to_numpy()[:n], b[s].to_numpy()[:n])) for s in SIGNALS}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiment", action="append", default=None, help="repeatable (default fig15, fig20)")
    ap.add_argument("--full-dir", default="results/as_published", help="full-model results (per experiment)")
    ap.add_argument("--stop-time", type=float, default=None)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--data-dir", default=None)
    ap.add_argument("--json", default=None, help="also write the report to this file")
    ap.add_argument(
        "--horizon",
        type=float,
        default=None,
        help="instead: a controller's loop, calls of this many seconds each continuing from the last "
        "one's state (initial_state) over the experiment's recorded input; prints the wall time per call",
    )
    ap.add_argument(
        "--residual",
        type=int,
        default=None,
        metavar="N",
        help="instead: the CPU time of one Newton residual at the state reached at --stop-time "
        "(default 10 s), from N evaluations in a compiled loop",
    )
    args = ap.parse_args()
    if args.horizon is not None:
        return horizon_loop(args)
    if args.residual is not None:
        return residual_cost(args)

    import pandas as pd

    from bunker.published import default_data_dir
    from bunker.reduced import run_reduced
    from bunker.spec import load_setup

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    report = []
    for exp in args.experiment or ["fig15", "fig20"]:
        setup = load_setup(exp, overrides=args.overrides)
        res = run_reduced(setup, data_dir, "auto", args.stop_time)
        tight_setup = load_setup(exp, overrides=[*args.overrides, *TIGHT])
        tight = run_reduced(tight_setup, data_dir, "auto", args.stop_time)
        i = res.info
        row = {
            "experiment": exp,
            "input": i["input_source"],
            "stop_time_s": i["stop_time_s"],
            "step_size_s": i["step_size_s"],
            "solve_wall_s": round(i["wall_time_solve_s"], 4),
            "compile_or_load_s": round(i["wall_time_compile_s"], 2),
            "real_time_factor": round(i["real_time_factor"], 5),
            "times_faster_than_real_time": round(1.0 / i["real_time_factor"], 1),
            "min_step_size_s": i["min_step_size_s"],
            "steps": i["steps"],
            "mean_step_size_s": round(i["mean_step_size_s"], 5),
            "rejected_steps": i["rejected_steps"],
            "halved_after_newton_failure": i["halved_after_newton_failure"],
            "halved_after_slow_newton": i["halved_after_slow_newton"],
            "newton_iterations": i["newton_iterations"],
            "residual_evaluations": i["residual_evaluations"],
            "iteration_matrices": i["jacobians"],
            "tic_vs_tight": {k: float(f"{v:.3g}") for k, v in tics(res.signals, tight.signals).items()},
            "tight_real_time_factor": round(tight.info["real_time_factor"], 4),
        }
        full_path = Path(args.full_dir) / exp / "signals.csv"
        if full_path.is_file():
            full = pd.read_csv(full_path)
            run_json = full_path.with_name("run.json")
            full_info = json.loads(run_json.read_text()) if run_json.is_file() else {}
            if full_info.get("input_source") not in (None, i["input_source"]):
                row["tic_vs_full"] = f"not compared: full model input {full_info.get('input_source')}"
            else:
                row["tic_vs_full"] = {k: float(f"{v:.3g}") for k, v in tics(res.signals, full).items()}
                row["full_real_time_factor"] = full_info.get("real_time_factor")
        else:
            row["tic_vs_full"] = f"no full-model result at {full_path}"
        report.append(row)
        print(json.dumps(row, indent=2), flush=True)
    worst = max(r["real_time_factor"] for r in report)
    print(f"reduced mode: slowest RTF {worst:.4f} ({1 / worst:.0f}x faster than real time; target >= 100x)")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


def horizon_loop(args) -> int:
    """Receding-horizon use: the experiment in calls of ``--horizon`` s, each from the last state, against
    one call over the same time (same model, so the TIC is numerical only)."""
    import time

    import numpy as np
    import pandas as pd

    from bunker.published import default_data_dir
    from bunker.reduced import run_reduced
    from bunker.sim.inputs import SprocketInput, select_input
    from bunker.spec import load_setup

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    report = []
    for exp in args.experiment or ["fig15", "fig20"]:
        setup = load_setup(exp, overrides=args.overrides)
        sin = select_input(setup.experiment, data_dir)
        t_end = float(args.stop_time or setup.experiment.stop_time)
        h = float(args.horizon)
        n_calls = int(round(t_end / h))
        one = run_reduced(setup, data_dir, "auto", n_calls * h)  # also loads / compiles everything
        state, parts, walls = None, [], []
        for k in range(n_calls):
            t0 = k * h
            plan = SprocketInput(sin.source, sin.description, sin.t - t0, sin.right, sin.left)
            w0 = time.perf_counter()
            res = run_reduced(setup, data_dir, "auto", h, sprocket_input=plan, initial_state=state)
            walls.append(time.perf_counter() - w0)
            state = res.state
            parts.append(res.signals if k == 0 else res.signals.iloc[1:])

        joined = pd.concat(parts, ignore_index=True)
        walls = np.array(walls)
        row = {
            "experiment": exp,
            "input": one.info["input_source"],
            "horizon_s": h,
            "calls": n_calls,
            "wall_per_call_ms": {"mean": round(1e3 * walls.mean(), 2), "max": round(1e3 * walls.max(), 2)},
            "loop_times_faster_than_real_time": round(n_calls * h / walls.sum(), 1),
            "one_call_times_faster_than_real_time": round(1.0 / one.info["real_time_factor"], 1),
            "tic_loop_vs_one_call": {k: float(f"{v:.3g}") for k, v in tics(joined, one.signals).items()},
        }
        report.append(row)
        print(json.dumps(row, indent=2), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


def residual_cost(args) -> int:
    """CPU time per residual of the reduced model's compiled core at the state of a run's end."""
    import time

    import numpy as np
    from numba import njit

    from bunker.conventions import GRAVITY_W
    from bunker.forces import track_element as te
    from bunker.model import adapter as ad
    from bunker.published import default_data_dir
    from bunker.reduced import model as rm
    from bunker.reduced import run_reduced
    from bunker.reduced.belt import belt_path
    from bunker.reduced.run import _model_consts
    from bunker.spec import SIDES, load_setup

    @njit
    def evaluate(n, nu, step, body, model, committed, trial, sc, res):
        for _ in range(n):
            rm._residual(nu, step, body, model, committed, trial, sc, res)

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    t_end = 10.0 if args.stop_time is None else args.stop_time
    report = []
    for exp in args.experiment or ["fig15", "fig20"]:
        setup = load_setup(exp, overrides=args.overrides)
        st = run_reduced(setup, data_dir, "auto", t_end).state
        rv, P = _model_consts(setup, belt_path(setup, None))
        h = float(setup.reduced.step_size)
        model = P._replace(law=ad._effective_consts(P.law, h))
        ne = setup.vehicle.track.n
        committed = te.PointStates(*(np.array(a, float) for a in st.contact), np.zeros((2 * ne, 4)))
        trial = te.point_states(2 * ne)
        # belt speeds at the end: the motor speeds (SIDES order) through the drive to the belt coordinate
        belt_speed = rv.belt_sign * rv.sprocket_radius * rv.drive_ratio * np.asarray(st.motor_speed, float)
        step = rm.Step(h, st.nu.copy(), st.r.copy(), st.R.copy(), st.belt.copy(), belt_speed)
        body = rm.Body(float(rv.mass), np.ascontiguousarray(rv.inertia), np.asarray(GRAVITY_W, float))
        inputs = (st.nu.copy(), step, body, model, committed, trial, rm.scratch(), np.zeros(6))
        evaluate(1, *inputs)  # compile
        per_call = []
        for _ in range(7):
            t0 = time.process_time()
            evaluate(args.residual, *inputs)
            per_call.append((time.process_time() - t0) / args.residual)
        in_contact = np.any(trial.pressure > 0.0, axis=1).reshape(len(SIDES), ne).sum(axis=1)
        row = {
            "experiment": exp,
            "state_at_s": t_end,
            "residual_cpu_us": {
                "min": round(1e6 * min(per_call), 2),
                "median": round(1e6 * np.median(per_call), 2),
            },
            "elements": 2 * ne,
            "elements_in_contact": dict(zip(SIDES, (int(c) for c in in_contact), strict=True)),
        }
        report.append(row)
        print(json.dumps(row, indent=2), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
