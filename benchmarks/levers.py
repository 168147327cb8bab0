"""Speed levers of issue 5, one at a time: real-time factor, Newton work and accuracy against the reference.

Usage:
    python benchmarks/levers.py [--lever NAME ...] [--window fig15=8 --window fig20=6] [--out DIR]
        [--base-set section.key=value ...] [--variant corrected] [--json OUT.json]
    python benchmarks/levers.py --list

Every lever is a set of ``--set`` overrides on the production settings (``params/solver/default.yaml``
at the default physics); ``--base-set`` changes that base for every lever, e.g.
``--base-set solver.newton.relative_tolerance=1e-3`` for the settings before issue 5. Each run is a
fresh subprocess, one at a time. The reference is ``params/solver/reference.yaml`` at the DEFAULT
physics (neither the lever's nor the base overrides are applied to it), run once per experiment and
window and kept in ``--out`` (reused by later calls). Per lever and experiment the table gives RTF,
Newton iterations and Jacobians per step, the time split and the worst TIC over yaw, yaw rate, vx, vy
and speed (the issue's acceptance: worst TIC < 0.01). ``--variant`` runs every lever and the reference
with that vehicle variant (its reference is cached apart from the default variant's).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

SIGNALS = ("yaw", "yaw_rate", "vx", "vy", "speed")
DEFAULT_WINDOWS = {"fig15": 8.0, "fig20": 6.0}
REFERENCE = ["experiment.solver=reference"]
LEVERS: dict[str, list[str]] = {
    "production": [],
    "threads=2": ["solver.threads=2"],
    "h=3ms": ["solver.step_size_s=3e-3"],
    "h=4ms": ["solver.step_size_s=4e-3"],
    "rtol=1e-3": ["solver.newton.relative_tolerance=1e-3"],
    "rtol=3e-3": ["solver.newton.relative_tolerance=3e-3"],
    "rtol=1e-2": ["solver.newton.relative_tolerance=1e-2"],
    "rtol=3e-2": ["solver.newton.relative_tolerance=3e-2"],
    "h=3ms+rtol=3e-3": ["solver.step_size_s=3e-3", "solver.newton.relative_tolerance=3e-3"],
    "h=3ms+rtol=1e-2": ["solver.step_size_s=3e-3", "solver.newton.relative_tolerance=1e-2"],
    "jacobian_reuse": ["solver.newton.jacobian_update_per_step=false"],
    "exudyn_fast=off": ["solver.exudyn_fast=false"],
    "bushing_k=30": ["vehicle.track.bushing.stiffening_factor=30"],
    "bushing_k=10": ["vehicle.track.bushing.stiffening_factor=10"],
    # K_n = pi/4 E* L_c with 1/E* = (1-nu_r^2)/E_r + (1-nu_a^2)/E_a: halving E_r halves every roller
    # contact stiffness (normal, lateral, alignment) to 0.5001 and, at the fixed ratio, the dampings
    "roller_K/2": ["vehicle.roller_contact.E_rubber_Pa=5e6"],
    # issue 15: the bushings, chains and cart stops in the compiled connector kernel, then the levers it
    # opens (no Python user function left inside Exudyn's loops but the two GenericODE2 callbacks)
    "connectors=kernel": ["solver.connectors=kernel"],
    "connectors=kernel+threads=2": ["solver.connectors=kernel", "solver.threads=2"],
    "connectors=kernel+h=3ms": ["solver.connectors=kernel", "solver.step_size_s=3e-3"],
    "connectors=kernel+h=4ms": ["solver.connectors=kernel", "solver.step_size_s=4e-3"],
    # issue 15 lever 4: the corrected variant's Newton failures (run with --variant corrected)
    "rho=0.3": ["solver.spectral_radius=0.3"],
    "terrain_chord=1e-3": ["vehicle.terrain_contact.jacobian_velocity_chord_m_s=1e-3"],
    "reuse_pattern=off": ["solver.reuse_pattern=false"],
}


def _child(
    exp: str, window: float, prefix: str, overrides: list[str], data_dir: str | None, variant: str | None
) -> int:
    from bunker.spec import load_setup

    setup = load_setup(exp, variant, overrides=overrides)
    if setup.solver.exudyn_fast:
        sys.exudynFast = True
    with contextlib.redirect_stdout(sys.stderr):  # exudyn announces its module on stdout
        import exudyn  # noqa: F401

    from bunker.published import default_data_dir
    from bunker.sim.run import run

    res = run(setup, Path(data_dir) if data_dir else default_data_dir(), "auto", window)
    res.signals.to_csv(f"{prefix}.csv", index=False, float_format="%.10g")
    Path(f"{prefix}.json").write_text(json.dumps(res.info, indent=2))
    return 0


def _run(
    exp: str,
    window: float,
    prefix: Path,
    overrides: list[str],
    data_dir: str | None,
    timeout: float | None,
    variant: str | None = None,
) -> dict:
    cmd = [sys.executable, __file__, "--child", exp, str(window), str(prefix)]
    for o in overrides:
        cmd += ["--set", o]
    if data_dir:
        cmd += ["--data-dir", data_dir]
    if variant:
        cmd += ["--variant", variant]
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"stopped after {timeout:g} s"}
    if proc.returncode != 0:
        return {"error": f"exit {proc.returncode} after {time.perf_counter() - t0:.0f} s"}
    return json.loads(Path(f"{prefix}.json").read_text())


def _row(name: str, overrides: list[str], exp: str, window: float, info: dict, ref_csv: Path) -> dict:
    import pandas as pd

    from bunker.metrics import tic

    row = {"lever": name, "overrides": overrides, "experiment": exp, "window_s": window}
    if "error" in info:
        return {**row, "error": info["error"]}
    steps = max(info["steps"], 1)
    a = pd.read_csv(info["_signals"])
    b = pd.read_csv(ref_csv)
    tics = {c: float(tic(a[c].to_numpy(), b[c].to_numpy())) for c in SIGNALS}
    split = info["time_split_s"]
    return {
        **row,
        "rtf": round(info["real_time_factor"], 3),
        "rtf_cpu": round(info.get("cpu_time_solve_s", float("nan")) / window, 3),
        "steps": info["steps"],
        "newton_per_step": round(info["newton_iterations"] / steps, 3),
        "jacobians_per_step": round(info["jacobians"] / steps, 3),
        "time_split_s": {k: (None if v is None else round(v, 2)) for k, v in split.items()},
        "tic": tics,
        "worst_tic": max(tics.values()),
        "worst_signal": max(tics, key=tics.get),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lever", action="append", default=[], choices=list(LEVERS), help="repeatable")
    ap.add_argument("--window", action="append", default=[], help="EXPERIMENT=SECONDS, repeatable")
    ap.add_argument("--out", default="/tmp/bunker_levers", help="runs and cached reference runs")
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    ap.add_argument("--data-dir", default=None)
    ap.add_argument("--variant", default=None, help="vehicle variant of every run and the reference")
    ap.add_argument("--base-set", action="append", default=[], help="k=v for every lever, not the reference")
    ap.add_argument("--timeout", type=float, default=900.0, help="wall seconds per run before it is stopped")
    ap.add_argument("--list", action="store_true", help="print the levers and their overrides")
    ap.add_argument("--child", nargs=3, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--set", dest="overrides", action="append", default=[], help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        exp, window, prefix = args.child
        return _child(exp, float(window), prefix, args.overrides, args.data_dir, args.variant)
    if args.list:
        for name, ov in LEVERS.items():
            print(f"{name:16s} {' '.join(ov) or '(production settings)'}")
        return 0
    windows = dict(DEFAULT_WINDOWS)
    if args.window:
        windows = {}
        for w in args.window:
            exp, _, sec = w.partition("=")
            windows[exp] = float(sec)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for exp, window in windows.items():
        tag = f"_{args.variant}" if args.variant else ""
        ref = out / f"reference{tag}_{exp}_{window:g}s"
        if not Path(f"{ref}.csv").is_file():
            info = _run(exp, window, ref, REFERENCE, args.data_dir, None, args.variant)
            if "error" in info:
                print(f"reference {exp}: {info['error']}", file=sys.stderr)
                return 1
        for name in args.lever or list(LEVERS):
            prefix = out / f"{name.replace('/', '_')}{tag}_{exp}_{window:g}s"
            overrides = [*args.base_set, *LEVERS[name]]
            info = _run(exp, window, prefix, overrides, args.data_dir, args.timeout, args.variant)
            info["_signals"] = f"{prefix}.csv"
            row = _row(name, overrides, exp, window, info, Path(f"{ref}.csv"))
            rows.append(row)
            print(json.dumps(row), flush=True)
    print()
    print("| lever | experiment | RTF | Newton it / step | Jacobians / step | worst TIC (signal) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        if "error" in r:
            print(f"| {r['lever']} | {r['experiment']} {r['window_s']:g} s | failed: {r['error']} | | | |")
            continue
        print(
            f"| {r['lever']} | {r['experiment']} {r['window_s']:g} s | {r['rtf']:.2f} | "
            f"{r['newton_per_step']:.2f} | {r['jacobians_per_step']:.2f} | "
            f"{r['worst_tic']:.1e} ({r['worst_signal']}) |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 1 if any("error" in r for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
