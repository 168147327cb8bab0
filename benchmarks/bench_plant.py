"""What stepping costs: a plant stepped at a control period against the same run in one call (issue 12).

    python benchmarks/bench_plant.py [--model full|reduced|both] [--stop 1.0] [--dt 0.02] [--repeats 2]
        [--follower-duration S] [--follower-dt 0.1] [--no-follower] [--fixed-costs] [--profile-step]
        [--json OUT]

Per model and repeat (interleaved: stepped, then one call, then the next repeat), on fig15's recorded
sprocket speeds sampled at the control times: the CPU time (``time.process_time``, this process: less
sensitive than wall time to the other jobs on a shared machine) of the plant from ``reset()`` (the
build included) to the last ``step`` returning, against ``run()`` of the same commands
(:meth:`bunker.plant.Plant.sprocket_input`), build included as well. Prints the medians, their ratio
(goal for the full model: at most 1.10) and the per-call overhead (stepped minus one call, per step)
in ms, and each repeat's pair.

Then the path follower (``examples/path_follower.py``, pure pursuit on sandy loam, reduced model; its
default horizon, two laps of the 2 m circle, 50.3 s, unless ``--follower-duration``), run as a user
runs it, ``--repeats`` times in a fresh process each: the wall time from the process's start to its end
(interpreter, imports, reset, loop, outputs) and its CPU time (the child's user + system,
``resource.getrusage``), the script's own split (imports, reset, loop) and the multiples of real time
of the loop alone and end to end (goal: 50x end to end). "End to end" is the whole process
(interpreter, imports, numba loading the compiled core, reset, loop, files; no figure, the example's
default), so its fixed costs count against the horizon. ``--fixed-costs`` measures them one by one
in a fresh process (CPU time of each stage, in the order the follower pays them). The machine's load
average is printed at the start and the end (wall times on a shared machine follow it; CPU times
much less). ``--profile-step`` adds where a reduced plant step's time goes (cProfile, cumulative time
per step of the main callees, and the CPU time per step of each measured alone). ``--json OUT``
writes the medians (``benchmarks/figures.py measure plant_follower``).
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


def _follower(duration: float | None, dt: float) -> dict:
    """One run of examples/path_follower.py (reduced model) in its own process: its summary and times
    (``duration`` None: the example's default horizon)."""
    import json
    import resource
    import subprocess
    import tempfile

    horizon = [] if duration is None else ["--duration", str(duration)]
    with tempfile.TemporaryDirectory(prefix="bench_follower_") as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, str(REPO / "examples" / "path_follower.py"), "--model", "reduced", *horizon]
            + ["--dt", str(dt), "--out", tmp],
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"process_wall": wall, "process_cpu": cpu, **summary}


def _profile_step(dt: float, n: int = 100) -> None:
    """Where a reduced plant step's time goes: cProfile cumulative time per step of the main callees,
    then each callee's CPU time per step measured alone (a timer around it, no profiler)."""
    import cProfile
    import pstats

    import bunker.plant as plant_mod
    from bunker.plant import Plant
    from bunker.reduced import stepper as stepper_mod
    from bunker.spec import load_setup

    plant = Plant(load_setup("fig20"), model="reduced")
    plant.reset()
    plant.step(dt, v=0.5, omega=0.25)
    t0 = time.process_time()
    for _ in range(n):
        plant.step(dt, v=0.5, omega=0.25)
    plain = (time.process_time() - t0) / n
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(n):
        plant.step(dt, v=0.5, omega=0.25)
    prof.disable()
    stats = pstats.Stats(prof).stats
    items = {
        "Plant.step (all)": ("plant.py", "step"),
        "ReducedStepper.advance (all)": ("reduced/stepper.py", "advance"),
        "  integrate (compiled core, 1 call)": ("reduced/model.py", "integrate"),
        "  belt_drive (input filter)": ("reduced/run.py", "belt_drive"),
        "  track_soil_approximation": ("reduced/run.py", "track_soil_approximation"),
        "the truth row (signals_row_at_sample)": ("sim/run.py", "signals_row_at_sample"),
        "the readings (SensorSuite.read)": ("sensors/suite.py", "read"),
    }
    cum = {}
    for (file, _line, name), (_cc, _nc, _tt, ct, _callers) in stats.items():
        for label, (f, fn) in items.items():
            if file.replace("\\", "/").endswith(f) and name == fn:
                cum[label] = cum.get(label, 0.0) + ct
    print(
        f"\nreduced plant step, fig20 (sandy loam), dt = {dt} s: {1e3 * plain:.2f} ms CPU per step unprofiled"
    )
    print("cumulative time per step under cProfile (which inflates Python-heavy items):")
    for label in items:
        print(f"  {label:40s} {1e3 * cum.get(label, 0.0) / n:7.2f} ms")
    spent: dict[str, float] = {}

    def timed(owner, name: str, label: str) -> None:
        f = getattr(owner, name)

        def wrapper(*args, **kwargs):
            c = time.process_time()
            try:
                return f(*args, **kwargs)
            finally:
                spent[label] = spent.get(label, 0.0) + time.process_time() - c

        setattr(owner, name, wrapper)

    timed(stepper_mod.rm, "integrate", "integrate (compiled core)")
    timed(stepper_mod, "belt_drive", "belt_drive (input filter)")
    timed(plant_mod, "signals_row_at_sample", "the truth row")
    timed(plant.sensors, "read", "the readings")
    t0 = time.process_time()
    for _ in range(n):
        plant.step(dt, v=0.5, omega=0.25)
    total = (time.process_time() - t0) / n
    print(f"CPU time per step, each callee timed alone (no profiler): step {1e3 * total:.2f} ms")
    for label, v in spent.items():
        print(f"  {label:40s} {1e3 * v / n:7.2f} ms")


def _report_follower(duration: float | None, dt: float, repeats: int) -> dict:
    """Print the path follower's speed: medians of ``repeats`` runs, each in a fresh process; returns
    the medians (times [s] and multiples of real time)."""
    horizon = "" if duration is None else f" --duration {duration}"
    cmd = f"examples/path_follower.py --model reduced{horizon} --dt {dt}"
    print(f"\npath follower ({cmd}), {repeats} runs, each in a fresh process; medians")
    runs = [_follower(duration, dt) for _ in range(repeats)]
    d = runs[0]["duration_s"]

    def med(key):
        return statistics.median(r[key] for r in runs)

    wall, cpu, loop = med("process_wall"), med("process_cpu"), med("loop_wall_s")
    print(
        f"  process start to end: {wall:.2f} s wall ({d / wall:.1f}x real time), "
        f"{cpu:.2f} s CPU ({d / cpu:.1f}x)"
    )
    print(
        f"  inside the script: imports {med('imports_wall_s'):.2f} s, reset {med('reset_wall_s'):.2f} s, "
        f"loop {loop:.2f} s ({d / loop:.1f}x real time, {1e3 * loop / (d / dt):.2f} ms per control step; "
        f"CPU {med('loop_cpu_s'):.2f} s, {d / med('loop_cpu_s'):.1f}x), "
        f"end to end {med('end_to_end_wall_s'):.2f} s ({d / med('end_to_end_wall_s'):.1f}x)"
    )
    each = ", ".join(f"{r['process_wall']:.2f}/{r['loop_wall_s']:.2f}" for r in runs)
    print(f"  each run (process wall / loop wall) [s]: {each}")
    ct = runs[0]["cross_track"]
    rms, late = 100 * ct["rms_m"], 100 * ct["rms_second_half_m"]
    print(f"  cross-track error: RMS {rms:.2f} cm, second half {late:.2f} cm")
    return {
        "duration_s": d,
        "control_period_s": dt,
        "runs": repeats,
        "process_wall_s": wall,
        "process_cpu_s": cpu,
        "loop_wall_s": loop,
        "loop_cpu_s": med("loop_cpu_s"),
        "x_real_time_end_to_end_cpu": d / cpu,
        "x_real_time_end_to_end_wall": d / wall,
        "x_real_time_loop_cpu": d / med("loop_cpu_s"),
        "x_real_time_loop_wall": d / loop,
        "ms_per_step_loop_cpu": 1e3 * med("loop_cpu_s") / (d / dt),
    }


_FIXED_COSTS = r"""
import json, sys, time
stages = []
def mark(name):
    stages.append((name, time.process_time()))
mark("interpreter start-up")
import numpy
mark("import numpy")
import pandas
mark("import pandas")
import numba
mark("import numba")
sys.path.insert(0, sys.argv[1])
import path_follower as pf
mark("import bunker.plant, bunker.spec, pure_pursuit (the example's imports)")
setup, path = pf.circle_setup("fig20", 2.0, 0.25)
mark("the setup (load_setup twice: the area, then the start on the circle)")
from bunker.sim.inputs import _filter_response
_filter_response(numpy.zeros(2), 1.0, 1e-4, 0.9, 0.0)
mark("numba's first call of a cached kernel (its target's set-up: typing, LLVM, scipy.linalg's BLAS)")
plant = pf.Plant(setup, model="reduced", sensors=())
plant.reset()
mark("Plant(...).reset() (the core and 2 more kernels loaded, belt path, settled start: cached)")
print(json.dumps(stages))
"""


def _fixed_costs() -> list[tuple[str, float]]:
    """The CPU time of each fixed cost of the path follower in a fresh process, in the order it pays
    them: [(stage, CPU time [s])]; the first is the interpreter's start-up (site, encodings)."""
    import json
    import subprocess

    proc = subprocess.run(
        [sys.executable, "-c", _FIXED_COSTS, str(REPO / "examples")],
        check=True,
        capture_output=True,
        text=True,
    )
    stages = json.loads(proc.stdout.strip().splitlines()[-1])
    out = [tuple(stages[0])]  # the CPU time at the script's first line: the interpreter's start-up
    for (_, c0), (name, c1) in zip(stages, stages[1:], strict=False):
        out.append((name, c1 - c0))
    return out


def _load() -> str:
    import os

    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} ({os.cpu_count()} cores)"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("full", "reduced", "both"), default="both")
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--dt", type=float, default=0.02, help="control period [s] (50 Hz: 0.02)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--data-dir", default=None)
    ap.add_argument(
        "--follower-duration",
        type=float,
        default=None,
        help="path follower's simulated time [s] (default: the example's, two laps, 50.3 s)",
    )
    ap.add_argument("--follower-dt", type=float, default=0.1, help="path follower's control period [s]")
    ap.add_argument("--no-follower", action="store_true", help="skip the path follower")
    ap.add_argument("--fixed-costs", action="store_true", help="the follower's fixed costs one by one")
    ap.add_argument("--profile-step", action="store_true", help="where a reduced plant step's time goes")
    ap.add_argument("--json", default=None, help="write the medians to this file")
    a = ap.parse_args(argv)
    sys.exudynFast = True
    sys.path.insert(0, str(REPO / "benchmarks"))
    from signals_unchanged import _data_dir

    data_dir = _data_dir(a.data_dir)
    models = ("full", "reduced") if a.model == "both" else (a.model,)
    print(f"start: {_load()}")
    print(f"fig15 recorded input, {a.stop} s simulated, control period {a.dt} s, {a.repeats} repeats")
    head = ("stepped CPU [s]", 16), ("one call CPU [s]", 17), ("ratio", 6), ("overhead/step [ms]", 19)
    print(f"{'model':8s} " + " ".join(f"{h:>{w}s}" for h, w in head))
    report: dict = {"stop_s": a.stop, "control_period_s": a.dt, "repeats": a.repeats, "models": {}}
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
        report["models"][model] = {
            "stepped_cpu_s": ws,
            "one_call_cpu_s": wo,
            "overhead_ms_per_step": 1e3 * (ws - wo) / n,
        }
    if not a.no_follower:
        report["follower"] = _report_follower(a.follower_duration, a.follower_dt, a.repeats)
    if a.fixed_costs:
        costs = _fixed_costs()
        print("\nthe path follower's fixed costs, one fresh process (CPU time of each stage):")
        for name, cpu in costs:
            print(f"  {cpu:6.3f} s  {name}")
        print(f"  {sum(c for _, c in costs):6.3f} s  in all")
        report["fixed_costs_cpu_s"] = dict(costs)
    print(f"end: {_load()}")
    report["load_average_end"] = _load()
    if a.profile_step:
        _profile_step(a.follower_dt)
    if a.json:
        import json

        from bunker.atomic import atomic_write_text

        atomic_write_text(Path(a.json), json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
