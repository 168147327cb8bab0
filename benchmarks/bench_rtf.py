"""Real-time factor and peak memory of the full model (80 elements per track, nz = 2, grousers).

Usage:
    python benchmarks/bench_rtf.py [--experiment fig15] [--window 12] [--set section.key=value ...]

Runs the experiment for a fixed simulated window with its recorded input (commanded if the published
files are not found) and prints wall time, real-time factor, steps, Newton iterations, Jacobians, the
time spent in the contact kernel and the peak resident memory. Target of the vehicle-model issue:
RTF <= 10 on the project's 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiment", default="fig15")
    ap.add_argument("--window", type=float, default=12.0, help="simulated seconds from t = 0")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--data-dir", default=None)
    args = ap.parse_args()
    sys.exudynFast = True
    from pathlib import Path

    from bunker.published import default_data_dir
    from bunker.sim.run import run
    from bunker.spec import load_setup

    setup = load_setup(args.experiment, overrides=args.overrides)
    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    t0 = time.perf_counter()
    res = run(setup, data_dir, "auto", args.window)
    wall = time.perf_counter() - t0
    info = res.info
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    report = {
        "experiment": args.experiment,
        "window_s": args.window,
        "input": info["input_source"],
        "overrides": args.overrides,
        "wall_s": round(wall, 2),
        "solve_wall_s": round(info["wall_time_solve_s"], 2),
        "real_time_factor": round(info["real_time_factor"], 3),
        "steps": info["steps"],
        "newton_iterations": info["newton_iterations"],
        "jacobians": info["jacobians"],
        "contact_force_calls": info["contact_force_calls"],
        "contact_jacobian_calls": info["contact_jacobian_calls"],
        "peak_rss_MB": round(peak_mb, 1),
    }
    print(json.dumps(report, indent=2))
    print(f"RTF = {info['real_time_factor']:.2f} (target <= 10), peak memory {peak_mb:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
