"""Element-count convergence of the full model (issue 14, item 3): TIC between 80 and a finer track.

Usage:
    python benchmarks/element_count.py [--experiment fig15 --experiment fig18 ...] [--n 120]
        [--variant corrected] [--runs-dir DIR] [--data-dir DIR] [--json OUT]

For each experiment it runs the full model with 80 elements per track and with ``--n`` elements
(``vehicle.track.n_elements``: the published layout resampled, the grousers re-laid at their pitch,
per-length properties kept; docs/model.md §6.7), both on the recorded input over the experiment's
window (fig15 and fig18 0-12 s, fig20 0-8 s: each turn's first 4-8 s), and prints the TIC of the
finer run against the 80-element one for yaw, yaw rate, speed, vx, vy, the sensor grouser's sinkage
(the run maps the experiment's sensor element to the one carrying its grouser:
:func:`bunker.sim.run.sinkage_element`) and the
per-track mean sinkage. Runs are
kept as ``DIR/<experiment>_<variant>_<n>/signals.csv`` (default ``/tmp/bunker_element_count``) and
read back when present, so the table can be re-printed without simulating.

Default variant: ``corrected``. Its element count changes only the discretisation (180 kg at every
count, element inertia from the element mass). In ``as_published`` two quirks scale with the count:
every piece of a split grouser carries a whole grouser's mass (181.18 kg at 80, 181.97 kg at 120
elements) and every element has the whole track's inertia (docs/model.md §5, §6.1).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
WINDOWS = {"fig15": 12.0, "fig16": 12.0, "fig18": 12.0, "fig20": 8.0}
"""Simulated window per experiment [s] (None: the whole experiment)."""
SIGNALS = ("yaw", "yaw_rate", "speed", "vx", "vy")
SINKAGE = ("sinkage_grouser13_left", "sinkage_grouser13_right", "sinkage_left", "sinkage_right")
GOAL = 0.02
"""Target TIC between the counts on yaw rate and speed (issue 14)."""


def data_dir(arg: str | None) -> Path:
    """The published inputs: ``arg``, ``$BUNKER_DATA_DIR``, ``raw_data/published`` or ``../shared/...``."""
    import os

    published = [REPO / "raw_data" / "published", REPO.parent / "shared" / "raw_data" / "published"]
    for c in (arg, os.environ.get("BUNKER_DATA_DIR"), *published):
        if c and (Path(c) / "Fig_15_speeds.mat").is_file():
            return Path(c)
    sys.exit("published data not found: pass --data-dir")


def overrides_for(experiment: str, variant: str, n: int) -> list[str]:
    """The ``--set`` overrides of an n-element run: the count. The sensor element follows its grouser
    by itself (the experiment's index counts on the published 80 elements,
    :func:`bunker.sim.run.sinkage_element`)."""
    return [] if n == 80 else [f"vehicle.track.n_elements={n}"]


def signals_of(
    experiment: str, variant: str, n: int, runs_dir: Path, data: Path, stop: float | None = None
) -> pd.DataFrame:
    """The signals of one full-model run, read from ``runs_dir`` or simulated (and kept there).

    Args:
        experiment: experiment name; variant: vehicle variant; n: elements per track.
        runs_dir: where the runs are kept; data: the published inputs.
        stop: simulated time [s] (None: the experiment's window of :data:`WINDOWS`).
    """
    out = runs_dir / f"{experiment}_{variant}_{n}"
    f = out / "signals.csv"
    if f.is_file():
        return pd.read_csv(f)
    sys.exudynFast = True
    from bunker.atomic import atomic_write_text
    from bunker.sim.run import run
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant=variant, overrides=overrides_for(experiment, variant, n))
    stop = stop if stop is not None else WINDOWS.get(experiment)
    res = run(setup, data_dir=data, stop_time=stop)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(f, res.signals.to_csv(index=False, float_format="%.17g"))
    return res.signals


def convergence(fine: pd.DataFrame, coarse: pd.DataFrame) -> dict[str, float]:
    """TIC of every compared signal of the finer run against the 80-element run on their common rows."""
    from bunker.metrics.tic import tic

    k = min(len(fine), len(coarse))
    if not np.allclose(fine["t"].to_numpy()[:k], coarse["t"].to_numpy()[:k]):
        raise ValueError("the two runs have different output times")
    return {c: float(tic(fine[c].to_numpy()[:k], coarse[c].to_numpy()[:k])) for c in SIGNALS + SINKAGE}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--experiment", action="append", help="default: fig15, fig18, fig20")
    ap.add_argument("--n", type=int, default=120, help="the finer element count (default 120)")
    ap.add_argument("--variant", default="corrected", help="vehicle variant (default corrected)")
    ap.add_argument("--runs-dir", type=Path, default=Path("/tmp/bunker_element_count"))
    ap.add_argument("--data-dir")
    ap.add_argument("--json", type=Path, help="also write the table as JSON")
    a = ap.parse_args(argv)
    data = data_dir(a.data_dir)
    exps = a.experiment or ["fig15", "fig18", "fig20"]
    rows = {}
    print(f"TIC of {a.n} against 80 elements per track, variant {a.variant}")
    print("| experiment | window | " + " | ".join(SIGNALS + SINKAGE) + " |")
    print("|---" * (2 + len(SIGNALS) + len(SINKAGE)) + "|")
    for e in exps:
        coarse = signals_of(e, a.variant, 80, a.runs_dir, data)
        fine = signals_of(e, a.variant, a.n, a.runs_dir, data)
        r = convergence(fine, coarse)
        rows[e] = r
        window = f"0-{min(fine['t'].iloc[-1], coarse['t'].iloc[-1]):g} s"
        print(f"| {e} | {window} | " + " | ".join(f"{r[c]:.4f}" for c in SIGNALS + SINKAGE) + " |")
    worst = max(max(r["yaw_rate"], r["speed"]) for r in rows.values())
    print(f"worst TIC on yaw rate and speed: {worst:.4f} (goal < {GOAL})")
    if a.json:
        a.json.write_text(json.dumps({"n": a.n, "variant": a.variant, "tic": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
