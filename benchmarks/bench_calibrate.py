"""What a calibration costs: 3 soil constants fitted to a 20 s sandy-loam recording (issue 13, item 5).

    python benchmarks/bench_calibrate.py [--stop 20] [--workers 2] [--global-starts 0] [--out DIR]
        [--data-dir DIR] [--json OUT]

A synthetic recording: the reduced model (with the fit's settings, ``bunker.calibrate.FIT_REDUCED_OVERRIDES``)
runs fig20 (outdoor step steering on sandy loam, the published sprocket speeds) for ``--stop`` seconds
with three soil constants moved from the paper's (kphi 1.128e6 -> 1.4e6 N/m^(n+2), K 0.025 -> 0.032 m,
phi 20 -> 23 deg); its yaw, vx, vy, speed and yaw rate are the "measured.csv". Then
``bunker.calibrate.calibrate`` fits those three from the paper's values with ``--workers`` processes.
Goal: under 2 minutes on the 2-core machine.

Prints the fit's wall time (from the call to its return: the worker processes' start, the
measurement's reading, every evaluation, the outputs; the belt path and the compiled core are warm from
the synthetic run), the evaluations (simulated and from the cache), the recovered values and their
relative errors, the TIC before and after, the CPU count and the 1-minute load average before and
after, and the CPU time of this process and of the worker processes (a machine shared with other
jobs stretches the wall time, not the CPU time). ``--json OUT`` writes them
(``benchmarks/figures.py measure calibrate``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

TRUTH = {
    "terrain.soils.sandy_loam.kphi": 1.4e6,
    "terrain.soils.sandy_loam.K": 0.032,
    "terrain.soils.sandy_loam.phi_deg": 23.0,
}
SIGNALS = ["yaw", "vx", "vy", "speed", "yaw_rate"]


def _measured(path: Path, stop: float, data_dir: Path | None) -> None:
    from bunker.calibrate import FIT_REDUCED_OVERRIDES
    from bunker.reduced import run_reduced
    from bunker.spec import load_setup

    setup = load_setup("fig20", overrides=[*FIT_REDUCED_OVERRIDES, *(f"{k}={v!r}" for k, v in TRUTH.items())])
    res = run_reduced(setup, data_dir=data_dir, stop_time=stop)
    if res.info["input_source"] != "recorded":
        sys.exit(
            f"bench_calibrate: fig20's recorded input not found ({res.info['input_description']}); --data-dir"
        )
    res.signals[["t", *SIGNALS]].to_csv(path, index=False, float_format="%.12g")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=20.0, help="recording length [s] (default 20)")
    ap.add_argument("--workers", type=int, default=2, help="processes of the fit (default 2)")
    ap.add_argument("--global-starts", type=int, default=0, help="Latin-hypercube starts (default 0)")
    ap.add_argument("--out", default=None, help="the fit's output directory (default: a temporary one)")
    ap.add_argument("--data-dir", default=None, help="the published files (default $BUNKER_DATA_DIR)")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args(argv)

    from bunker.calibrate import calibrate
    from bunker.published import default_data_dir

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    with tempfile.TemporaryDirectory(prefix="bench_calibrate_") as tmp:
        meas = Path(tmp) / "measured.csv"
        _measured(meas, args.stop, data_dir)
        out = Path(args.out) if args.out else Path(tmp) / "fit"
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        cpu0 = time.process_time()
        kids0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_kids0 = kids0.ru_utime + kids0.ru_stime
        res = calibrate(
            ["fig20"],
            [meas],
            list(TRUTH),
            signals=SIGNALS,
            data_dir=data_dir,
            out=out,
            workers=args.workers,
            global_starts=args.global_starts,
        )
        wall = time.perf_counter() - t0
        cpu_parent = time.process_time() - cpu0
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_workers = kids.ru_utime + kids.ru_stime - cpu_kids0
        load1 = os.getloadavg()[0]
    errors = {k: res.optimum[k] / v - 1.0 for k, v in TRUTH.items()}
    report = {
        "wall_time_s": wall,
        "cpu_time_parent_s": cpu_parent,
        "cpu_time_workers_s": cpu_workers,
        "status": res.status,
        "evaluations": len(res.history),
        "simulated": sum(1 for h in res.history if not h["cached"]),
        "failed": sum(1 for h in res.history if h["status"] != "ok"),
        "truth": TRUTH,
        "start": {p.path: p.start for p in res.parameters},
        "optimum": res.optimum,
        "relative_error": errors,
        "sum_tic2_before": res.tic_before["reduced"]["sum_tic2"],
        "sum_tic2_after": res.tic_after["reduced"]["sum_tic2"],
        "stop_time_s": args.stop,
        "workers": args.workers,
        "cpu_count": os.cpu_count(),
        "load_1min_before": load0,
        "load_1min_after": load1,
    }
    print(
        f"calibrate fig20 0-{args.stop:g} s, 3 parameters, reduced model, {args.workers} workers: "
        f"{wall:.1f} s wall ({res.status}; {report['evaluations']} evaluations, "
        f"{report['simulated']} simulated, {report['failed']} failed)"
    )
    for k, v in TRUTH.items():
        print(
            f"  {k}: start {report['start'][k]:.6g} -> {res.optimum[k]:.6g} (truth {v:.6g}, {errors[k]:+.2e})"
        )
    print(f"  sum TIC^2 {report['sum_tic2_before']:.3g} -> {report['sum_tic2_after']:.3g}")
    print(f"  CPU time: {cpu_parent:.1f} s this process, {cpu_workers:.1f} s the worker processes")
    print(f"  {os.cpu_count()} CPUs, load (1 min) {load0:.2f} before, {load1:.2f} after")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
