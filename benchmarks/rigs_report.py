"""Full-length test-rig runs (issue 3 part 3) and one table of their results with wall times.

Usage:
    python benchmarks/rigs_report.py --out DIR [--only drawbar_off,turning_fig15] [--set section.key=value]

Runs, each with the rig parameters of ``params/rigs/*.yaml`` (each into ``DIR/<case>``, via ``bunker rig``):

* ``drawbar_off`` / ``drawbar_on``: drawbar pull on sandy loam at the default slips, grousers off / on;
* ``sinkage_off`` / ``sinkage_on``: static sinkage on sandy loam, grousers off / on;
* ``turning_fig15``: fig15's steady sprocket speeds (right 9.8776, left 1.6988 rad/s) on linoleum;
* ``turning_fig18``: fig18's pivot turn (right 4.0402, left -3.9902 rad/s) on sandy loam.

Prints the comparison of every case and writes ``DIR/report.json`` (summaries and wall times). Expect
about 10-20 minutes on the project's 2-core machine (each drawbar slip is one 3.8 s run).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

CASES = {
    "drawbar_off": ["drawbar", "--terrain", "sandy_loam", "--no-grousers"],
    "drawbar_on": ["drawbar", "--terrain", "sandy_loam"],
    "sinkage_off": ["sinkage", "--terrain", "sandy_loam", "--no-grousers"],
    "sinkage_on": ["sinkage", "--terrain", "sandy_loam"],
    "turning_fig15": ["turning", "--terrain", "linoleum", "--sprocket-speeds", "9.8776,1.6988"],
    "turning_fig18": ["turning", "--terrain", "sandy_loam", "--sprocket-speeds", "4.0402,-3.9902"],
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output directory (one sub-directory per case)")
    ap.add_argument(
        "--only", default=",".join(CASES), help=f"comma-separated cases (default: all of {list(CASES)})"
    )
    ap.add_argument("--set", dest="overrides", action="append", default=[], help="passed to every case")
    args = ap.parse_args()
    cases = [c.strip() for c in args.only.split(",") if c.strip()]
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        ap.error(f"unknown case(s) {unknown}; valid: {', '.join(CASES)}")
    sys.exudynFast = True
    from bunker.rigs_cli import main as rig_main

    out = Path(args.out)
    report = {}
    for case in cases:
        extra = [x for o in args.overrides for x in ("--set", o)]
        t0 = time.perf_counter()
        rc = rig_main(["rig", *CASES[case], *extra, "--quiet", "--out", str(out / case)])
        wall = time.perf_counter() - t0
        summary = json.loads((out / case / "summary.json").read_text()) if rc == 0 else None
        report[case] = {
            "command": ["bunker", "rig", *CASES[case]],
            "exit_code": rc,
            "wall_time_s": wall,
            "summary": summary,
        }
        print(f"[{case}] exit {rc}, wall {wall:.1f} s", flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"report -> {out / 'report.json'}")
    return 0 if all(r["exit_code"] == 0 for r in report.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
