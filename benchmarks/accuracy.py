"""Accuracy of the production solver settings against a tight reference run.

Usage:
    python benchmarks/accuracy.py [--experiment fig15] [--window 8] [--reference reference]
        [--set section.key=value ...]   # applied to the production run only (the lever under test)

Runs the experiment twice on the same input, with ``params/solver/default.yaml`` (plus the overrides)
and with ``params/solver/<reference>.yaml``, and prints Theil's inequality coefficient (TIC, paper
eq. 6) between the two for yaw, yaw rate, vx, vy and speed, with the wall times. A speed-up lever is
acceptable when every TIC stays below 0.01.
"""

from __future__ import annotations

import argparse
import json
import sys

SIGNALS = ("yaw", "yaw_rate", "vx", "vy", "speed")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiment", default="fig15")
    ap.add_argument("--window", type=float, default=8.0)
    ap.add_argument("--reference", default="reference", help="solver file name for the reference run")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--data-dir", default=None)
    args = ap.parse_args()
    sys.exudynFast = True
    from pathlib import Path

    from bunker.metrics import tic
    from bunker.published import default_data_dir
    from bunker.sim.run import run
    from bunker.spec import load_setup

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    prod = run(load_setup(args.experiment, overrides=args.overrides), data_dir, "auto", args.window)
    ref_over = [f"experiment.solver={args.reference}"]
    ref = run(load_setup(args.experiment, overrides=ref_over), data_dir, "auto", args.window)
    a, b = prod.signals, ref.signals
    out = {
        "experiment": args.experiment,
        "window_s": args.window,
        "overrides": args.overrides,
        "reference": args.reference,
        "rtf_production": round(prod.info["real_time_factor"], 3),
        "rtf_reference": round(ref.info["real_time_factor"], 3),
        "tic": {c: float(tic(a[c].to_numpy(), b[c].to_numpy())) for c in SIGNALS},
    }
    print(json.dumps(out, indent=2))
    worst = max(out["tic"].values())
    print(f"worst TIC {worst:.2e} ({'PASS' if worst < 0.01 else 'FAIL'}: < 0.01)")
    return 0 if worst < 0.01 else 1


if __name__ == "__main__":
    sys.exit(main())
