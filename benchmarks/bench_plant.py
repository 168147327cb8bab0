"""What stepping costs: a plant stepped at a control period against the same run in one call (issue 12).

    python benchmarks/bench_plant.py [--model full|reduced|both] [--stop 1.0] [--dt 0.02] [--repeats 2]

Per model and repeat (interleaved: stepped, then one call, then the next repeat), on fig15's recorded
sprocket speeds sampled at the control times: the CPU time (``time.process_time``, this process: less
sensitive than wall time to the other jobs on a shared machine) of the plant from ``reset()`` (the
build included) to the last ``step`` returning, against ``run()`` of the same commands
(:meth:`bunker.plant.Plant.sprocket_input`), build included as well. Prints the medians, their ratio
(goal for the full model: at most 1.10) and the per-call overhead (stepped minus one call, per step)
in ms, and each repeat's pair.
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
    n = int(round(stop / dt))
    cmds = [tuple(float(x) for x in rec.at(k * dt)) for k in range(n)]
    t0 = time.process_time()
    plant = Plant(setup, model=model)
    plant.reset()
    for r, l in cmds:
        plant.step(dt, right=r, left=l)
    cpu = time.process_time() - t0
    return setup, plant, cpu, n


def _one_call(model: str, setup, plant, stop: float) -> float:
    from bunker.sim.run import run

    sin = plant.sprocket_input()
    t0 = time.process_time()
    run(setup, sprocket_input=sin, stop_time=stop, model=model)
    return time.process_time() - t0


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
    head = ("stepped CPU [s]", 16), ("one call CPU [s]", 17), ("ratio", 6), ("overhead/step [ms]", 19)
    print(f"{'model':8s} " + " ".join(f"{h:>{w}s}" for h, w in head))
    for model in models:
        steps, ones = [], []
        for _ in range(a.repeats):
            setup, plant, w_step, n = _stepped(model, a.stop, a.dt, data_dir)
            steps.append(w_step)
            ones.append(_one_call(model, setup, plant, a.stop))
        ws, wo = statistics.median(steps), statistics.median(ones)
        print(f"{model:8s} {ws:16.3f} {wo:17.3f} {ws / wo:6.3f} {1e3 * (ws - wo) / n:19.2f}")
        each = ", ".join(f"{x:.3f}/{y:.3f}" for x, y in zip(steps, ones, strict=True))
        print(f"{'':8s} each repeat (stepped/one call): {each}")


if __name__ == "__main__":
    main()
