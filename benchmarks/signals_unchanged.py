"""Are the signals unchanged by a refactor? Record every experiment's signals, then compare two records.

    python benchmarks/signals_unchanged.py record DIR [--full-stop 2.0]   # at the old commit
    python benchmarks/signals_unchanged.py record DIR2                    # at the new commit
    python benchmarks/signals_unchanged.py compare DIR DIR2               # per run and column

``record`` runs the full model on the first ``--full-stop`` seconds of every experiment (fig21 to
``--fig21-stop``, past the step's edge) and the reduced model on the whole of every experiment, on the
published inputs (``--data-dir``, default ``$BUNKER_DATA_DIR``, ``raw_data/published`` or
``../shared/raw_data/published``), and writes ``<experiment>_<model>.csv``. ``compare`` prints, per
run, the number of columns that are byte-identical, the worst TIC over the columns and the column
where it is, and exits 1 when a run's worst TIC is 1e-6 or more (or a file or column is missing).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
EXPERIMENTS = ("fig15", "fig16", "fig18", "fig20", "fig21")
LIMIT = 1e-6


def _data_dir(arg: str | None) -> Path:
    published = [REPO / "raw_data" / "published", REPO.parent / "shared" / "raw_data" / "published"]
    for c in (arg, os.environ.get("BUNKER_DATA_DIR"), *published):
        if c and (Path(c) / "Fig_15_speeds.mat").is_file():
            return Path(c)
    sys.exit("published data not found: pass --data-dir")


def record(out: Path, data_dir: Path, full_stop: float, fig21_stop: float, models: list[str]) -> None:
    sys.exudynFast = True
    from bunker.reduced import run_reduced
    from bunker.sim.run import SimulationError, run
    from bunker.spec import load_setup

    out.mkdir(parents=True, exist_ok=True)
    for e in EXPERIMENTS:
        setup = load_setup(e)
        for model in models:
            t0 = time.perf_counter()
            if model == "full":
                res = run(setup, data_dir=data_dir, stop_time=fig21_stop if e == "fig21" else full_stop)
            else:
                try:
                    res = run_reduced(setup, data_dir=data_dir)
                except SimulationError as err:  # fig21: not shown to converge over the step (README)
                    print(f"{e} {model}: {err}", flush=True)
                    continue
            res.signals.to_csv(out / f"{e}_{model}.csv", index=False, float_format="%.17g")
            print(f"{e} {model}: {len(res.signals)} rows, {time.perf_counter() - t0:.1f} s", flush=True)


def tic(a: np.ndarray, b: np.ndarray) -> float:
    den = np.sqrt(np.mean(a**2)) + np.sqrt(np.mean(b**2))
    return 0.0 if den == 0.0 else float(np.sqrt(np.mean((a - b) ** 2)) / den)


def compare(old: Path, new: Path) -> int:
    bad = 0
    for f in sorted(old.glob("*.csv")):
        g = new / f.name
        if not g.is_file():
            print(f"{f.stem}: missing in {new}")
            bad += 1
            continue
        a, b = pd.read_csv(f), pd.read_csv(g)
        missing = [c for c in a.columns if c not in b.columns]
        n = min(len(a), len(b))
        same, worst, where = 0, 0.0, ""
        for c in a.columns:
            if c in missing:
                continue
            x, y = a[c].to_numpy(float)[:n], b[c].to_numpy(float)[:n]
            if len(a) == len(b) and np.array_equal(x, y, equal_nan=True):
                same += 1
                continue
            v = tic(np.nan_to_num(x), np.nan_to_num(y))
            if v >= worst:
                worst, where = v, c
        ok = not missing and len(a) == len(b) and worst < LIMIT
        bad += not ok
        print(
            f"{f.stem}: {same}/{len(a.columns)} columns byte-identical, worst TIC {worst:.3g}"
            + (f" ({where})" if where else "")
            + (f", rows {len(a)} vs {len(b)}" if len(a) != len(b) else "")
            + (f", missing {missing}" if missing else "")
            + ("" if ok else "  <-- CHANGED")
        )
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("out", type=Path)
    r.add_argument("--data-dir")
    r.add_argument("--full-stop", type=float, default=2.0)
    r.add_argument("--fig21-stop", type=float, default=6.0)
    r.add_argument("--models", default="full,reduced")
    c = sub.add_parser("compare")
    c.add_argument("old", type=Path)
    c.add_argument("new", type=Path)
    args = ap.parse_args()
    if args.cmd == "record":
        record(args.out, _data_dir(args.data_dir), args.full_stop, args.fig21_stop, args.models.split(","))
        return 0
    return compare(args.old, args.new)


if __name__ == "__main__":
    sys.exit(main())
