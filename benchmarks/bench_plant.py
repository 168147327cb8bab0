"""What stepping costs: a plant stepped at a control period against the same run in one call (issue 12).

    python benchmarks/bench_plant.py [--model full|reduced|both] [--stop 1.0] [--dt 0.02] [--repeats 2]

Per model and repeat (interleaved: stepped, then one call, then the next repeat), on fig15's recorded
sprocket speeds sampled at the control times: the plant's wall time from ``reset()`` to the last
``step`` returning (its build excluded), against ``run()`` of the same commands
(:meth:`bunker.plant.Plant.sprocket_input`), whose build is excluded as well (``wall_time_solve_s``;
the full model's ``prepare`` and the reduced model's compile/belt path are not stepping costs). Prints
the wall times, their ratio (goal for the full model: at most 1.10) and the per-call overhead
(stepped minus one call, per step) in ms. Timings on a shared machine are noisy: compare the medians.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _stepped(model: str, stop: float, dt: float, data_dir: Path):
    from bunker.plant import Plant
    from bunker.sim.inputs import select_input
    from bunker.spec import load_setup

    overrides = ["reduced.belt_path=layout"] if model == "reduced" else []
    setup = load_setup("fig15", overrides=overrides)
    rec = select_input(setup.experiment, data_dir, "recorded")
    plant = Plant(setup, model=model)
    plant.reset()
    n = int(round(stop / dt))
    t0 = time.perf_counter()
    for k in range(n):
        r, l = rec.at(k * dt)
        plant.step(dt, right=float(r), left=float(l))
    wall = time.perf_counter() - t0
    return setup, plant, wall, n


def _one_call(model: str, setup, plant, stop: float) -> float:
    from bunker.sim.run import run

    res = run(setup, sprocket_input=plant.sprocket_input(), stop_time=stop, model=model)
    return float(res.info["wall_time_solve_s"])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("full", "reduced", "both"), default="both")
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--dt", type=float, default=0.02, help="control period [s] (50 Hz: 0.02)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--data-dir", default=None)
    a = ap.parse_args(argv)
    sys.exudynFast = True
    sys.path.insert(0, str(REPO / "benchmarks"))
    from signals_unchanged import _data_dir

    data_dir = _data_dir(a.data_dir)
    models = ("full", "reduced") if a.model == "both" else (a.model,)
    print(f"fig15 recorded input, {a.stop} s simulated, control period {a.dt} s, {a.repeats} repeats")
    print(
        f"{'model':8s} {'stepped [s]':>12s} {'one call [s]':>13s} {'ratio':>6s} {'overhead/step [ms]':>19s}"
    )
    for model in models:
        steps, ones = [], []
        for _ in range(a.repeats):
            setup, plant, w_step, n = _stepped(model, a.stop, a.dt, data_dir)
            steps.append(w_step)
            ones.append(_one_call(model, setup, plant, a.stop))
        ws, wo = statistics.median(steps), statistics.median(ones)
        print(f"{model:8s} {ws:12.3f} {wo:13.3f} {ws / wo:6.3f} {1e3 * (ws - wo) / n:19.2f}")
        each = ", ".join(f"{x:.3f}/{y:.3f}" for x, y in zip(steps, ones, strict=True))
        print(f"{'':8s} each repeat (stepped/one call): {each}")


if __name__ == "__main__":
    main()
