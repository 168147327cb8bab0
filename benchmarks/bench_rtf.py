"""Real-time factor, solver statistics, time split and peak memory of the full model (issue 5).

Usage:
    python benchmarks/bench_rtf.py                      # fig15 0-39 s and fig20 0-37.5 s (full runs)
    python benchmarks/bench_rtf.py --quick              # the same two experiments, 6 s windows
    python benchmarks/bench_rtf.py --experiment fig15 --window 8 [--experiment fig20 --window 6]
        [--variant corrected] [--set section.key=value ...] [--exudyn-timers] [--json OUT.json]

Each run is a fresh subprocess (one at a time, so timings stay comparable and the peak resident memory
is the run's own) on the experiment's recorded input (commanded if the published files are not found).
Per run it prints wall time, real-time factor, steps, Newton iterations and Jacobians (also per step),
the unknowns (ODE2 and algebraic), contact-kernel calls, the time split of ``run.json``
(``time_split_s``: force laws, Exudyn residual, Jacobian, factorisation, Python overhead, other;
:func:`bunker.sim.run.time_split`), the peak memory and the ceiling the split implies (issue 15): the
RTF the sparse LU alone costs (its time per step over h), and with Exudyn's Jacobian and the compiled
kernels added (:func:`ceiling`).

Exudyn's own timers exist only in its standard module: ``--exudyn-timers`` runs with
``solver.exudyn_fast=false`` to fill the residual / Jacobian / factorisation columns (the fast module
reports everything inside Exudyn as "other", and no ceiling is printed).

``--window`` given once applies to every experiment; given as often as ``--experiment``, pairwise.
Without it: fig15 39 s, fig20 37.5 s, other experiments 12 s. ``--set`` applies to every run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_RUNS = (("fig15", 39.0), ("fig20", 37.5))
DEFAULT_WINDOW_S = 12.0
QUICK_WINDOW_S = 6.0
SPLIT = ("force_laws", "exudyn_residual", "jacobian", "factorisation", "python_overhead", "other")


def _child(args) -> int:
    """One run in this process; the report goes to ``args.child_out`` (JSON)."""
    from bunker.spec import load_setup

    setup = load_setup(args.experiment[0], args.variant, overrides=args.overrides)
    if setup.solver.exudyn_fast:
        sys.exudynFast = True
    with contextlib.redirect_stdout(sys.stderr):  # exudyn announces its module on stdout
        import exudyn  # noqa: F401

    from bunker.published import default_data_dir, recorded_input_path, verify_published
    from bunker.sim.run import prepare, simulate

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    window = args.window[0]
    t0 = time.perf_counter()
    rec = recorded_input_path(setup.experiment, data_dir, "auto")  # as bunker.sim.run.run does
    if rec is not None:
        verify_published(rec)
    built, sin, _, t_end = prepare(setup, data_dir, "auto", window)
    res = simulate(built, setup, sin, t_end, wall0=t0)
    wall = time.perf_counter() - t0
    info = res.info
    steps = max(info["steps"], 1)
    sizes = built.mbs.systemData
    report = {
        "experiment": args.experiment[0],
        "variant": info["variant"],
        "window_s": window,
        "input": info["input_source"],
        "overrides": args.overrides,
        "exudyn_module": info["versions"]["exudyn_module"],
        "wall_s": round(wall, 2),
        "solve_wall_s": round(info["wall_time_solve_s"], 2),
        "real_time_factor": round(info["real_time_factor"], 3),
        "solve_cpu_s": round(info["cpu_time_solve_s"], 2),
        "cpu_real_time_factor": round(info["cpu_time_solve_s"] / window, 3),
        "steps": info["steps"],
        "unknowns": {"ode2": sizes.ODE2Size(), "ae": sizes.AEsize()},
        "newton_iterations": info["newton_iterations"],
        "jacobians": info["jacobians"],
        "newton_per_step": round(info["newton_iterations"] / steps, 3),
        "jacobians_per_step": round(info["jacobians"] / steps, 3),
        "contact_force_calls": info["contact_force_calls"],
        "contact_jacobian_calls": info["contact_jacobian_calls"],
        "time_split_s": {k: (None if v is None else round(v, 3)) for k, v in info["time_split_s"].items()},
        "peak_rss_MB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
    }
    Path(args.child_out).write_text(json.dumps(report))
    return 0


def ceiling(r: dict) -> dict | None:
    """The real-time factors the measured time split implies as lower bounds (issue 15).

    ``lu``: the sparse LU factorisations and back-substitutions alone, per simulated second (the LU
    time per step over h at one factorisation per step); ``lu_jacobian``: those plus Exudyn's system
    Jacobian and the compiled kernels (residuals and Jacobians), the work that stays whatever the Python
    side costs. Each by wall time and, scaled by the run's CPU/wall ratio of the solve, by CPU time
    (the figure to compare under load). None without Exudyn's timers (the fast module).

    Args:
        r: a run's report (the child's JSON).
    """
    sp = r["time_split_s"]
    if sp.get("factorisation") is None:
        return None
    w, wall = r["window_s"], r["solve_wall_s"]
    cpu_per_wall = r["solve_cpu_s"] / wall if wall > 0 else 1.0
    jacobians = max(r["jacobians"], 1)
    lu = sp["factorisation"]
    rest = lu + sp["jacobian"] + sp["force_laws"]
    return {
        "lu_ms_per_factorisation": round(1e3 * lu / jacobians, 3),
        "rtf_bound_lu": round(lu / w, 3),
        "rtf_bound_lu_cpu": round(cpu_per_wall * lu / w, 3),
        "rtf_bound_lu_jacobian": round(rest / w, 3),
        "rtf_bound_lu_jacobian_cpu": round(cpu_per_wall * rest / w, 3),
    }


def _runs(args) -> list[tuple[str, float]]:
    if not args.experiment:
        if args.window:
            raise SystemExit("--window needs --experiment (or use --quick)")
        w = QUICK_WINDOW_S if args.quick else None
        return [(e, w or d) for e, d in DEFAULT_RUNS]
    defaults = dict(DEFAULT_RUNS)
    if not args.window:
        w = [QUICK_WINDOW_S if args.quick else defaults.get(e, DEFAULT_WINDOW_S) for e in args.experiment]
    elif len(args.window) == 1:
        w = args.window * len(args.experiment)
    elif len(args.window) == len(args.experiment):
        w = args.window
    else:
        raise SystemExit("give --window once, or once per --experiment")
    return list(zip(args.experiment, w, strict=True))


def _one(exp: str, window: float, args) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report.json"
        cmd = [sys.executable, __file__, "--child-out", str(out), "--experiment", exp]
        cmd += ["--window", str(window)]
        for o in args.overrides:
            cmd += ["--set", o]
        if args.data_dir:
            cmd += ["--data-dir", args.data_dir]
        if args.variant:
            cmd += ["--variant", args.variant]
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        proc = subprocess.run(cmd, env=env)
        if proc.returncode != 0:
            return dict(experiment=exp, window_s=window, overrides=args.overrides, error=proc.returncode)
        report = json.loads(out.read_text())
        bound = ceiling(report)
        if bound is not None:
            report["ceiling"] = bound
        return report


def _fmt_split(r: dict) -> str:
    sp, wall = r["time_split_s"], r["solve_wall_s"]
    parts = []
    for k in SPLIT:
        v = sp.get(k)
        parts.append(f"{k} {'-' if v is None else f'{v:.1f} s ({100 * v / wall:.0f} %)'}")
    return ", ".join(parts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiment", action="append", default=[], help="repeatable (default fig15, fig20)")
    ap.add_argument("--window", type=float, action="append", default=[], help="simulated seconds from t = 0")
    ap.add_argument("--quick", action="store_true", help=f"{QUICK_WINDOW_S:g} s windows")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--variant", default=None, help="vehicle variant (default: the experiment's)")
    ap.add_argument("--exudyn-timers", action="store_true", help="standard Exudyn module: full time split")
    ap.add_argument("--data-dir", default=None)
    ap.add_argument("--json", default=None, help="also write the reports (list) to this file")
    ap.add_argument("--child-out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.exudyn_timers:
        args.overrides = [*args.overrides, "solver.exudyn_fast=false"]
    if args.child_out:
        return _child(args)
    reports = []
    for exp, window in _runs(args):
        r = _one(exp, window, args)
        reports.append(r)
        print(json.dumps(r, indent=2), flush=True)
    print()
    for r in reports:
        variant = f" ({r['variant']})" if r.get("variant") else ""
        head = f"{r['experiment']}{variant} 0-{r['window_s']:g} s"
        if "error" in r:
            print(f"{head}: FAILED (exit {r['error']})")
            continue
        print(
            f"{head}: RTF {r['real_time_factor']:.2f} (by CPU time {r['cpu_real_time_factor']:.2f}), "
            f"{r['steps']} steps, "
            f"{r['newton_per_step']:.2f} Newton it/step, {r['jacobians_per_step']:.2f} Jacobians/step, "
            f"{r['unknowns']['ode2'] + r['unknowns']['ae']} unknowns, peak memory {r['peak_rss_MB']:.0f} MB\n"
            f"    {_fmt_split(r)}"
        )
        c = r.get("ceiling")
        if c is None:
            print("    ceiling: run with --exudyn-timers for the LU's share and the RTF bound it implies")
        else:
            print(
                f"    ceiling: LU {c['lu_ms_per_factorisation']:.2f} ms per factorisation -> RTF >= "
                f"{c['rtf_bound_lu']:.2f} from the LU alone (by CPU time {c['rtf_bound_lu_cpu']:.2f}); "
                f"with Exudyn's Jacobian and the kernels RTF >= {c['rtf_bound_lu_jacobian']:.2f} "
                f"(by CPU time {c['rtf_bound_lu_jacobian_cpu']:.2f})"
            )
    if args.json:
        Path(args.json).write_text(json.dumps(reports, indent=2) + "\n")
    return 1 if any("error" in r for r in reports) else 0


if __name__ == "__main__":
    sys.exit(main())
