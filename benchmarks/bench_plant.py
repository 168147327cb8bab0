"""What stepping costs: a plant stepped at a control period against the same run in one call (issue 12).

    python benchmarks/bench_plant.py [--model full|reduced|both] [--stop 1.0] [--dt 0.02] [--repeats 2]
        [--follower-duration 30] [--follower-dt 0.1] [--no-follower] [--profile-step]

Per model and repeat (interleaved: stepped, then one call, then the next repeat), on fig15's recorded
sprocket speeds sampled at the control times: the CPU time (``time.process_time``, this process: less
sensitive than wall time to the other jobs on a shared machine) of the plant from ``reset()`` (the
build included) to the last ``step`` returning, against ``run()`` of the same commands
(:meth:`bunker.plant.Plant.sprocket_input`), build included as well. Prints the medians, their ratio
(goal for the full model: at most 1.10) and the per-call overhead (stepped minus one call, per step)
in ms, and each repeat's pair.

Then the path follower (``examples/path_follower.py``, pure pursuit on sandy loam, reduced model),
run as a user runs it, ``--repeats`` times in a fresh process each: the wall time from the process's
start to its end (interpreter, imports, reset, loop, outputs) and its CPU time (the child's user +
system, ``resource.getrusage``), the script's own split (imports, reset, loop) and the multiples of
real time of the loop alone and end to end (goal: 50x end to end). ``--profile-step`` adds where a
reduced plant step's time goes (cProfile, cumulative time per step of the main callees).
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


def _follower(duration: float, dt: float) -> dict:
    """One run of examples/path_follower.py (reduced model) in its own process: its summary and times."""
    import json
    import resource
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="bench_follower_") as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, str(REPO / "examples" / "path_follower.py"), "--model", "reduced"]
            + ["--duration", str(duration), "--dt", str(dt), "--out", tmp],
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"process_wall": wall, "process_cpu": cpu, **summary}


def _profile_step(dt: float, n: int = 100) -> None:
    """Where a reduced plant step's time goes: cProfile cumulative time per step of the main callees."""
    import cProfile
    import pstats

    from bunker.plant import Plant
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
        "reduced run() (all)": ("reduced/run.py", "run"),
        "  belt_path (npz read per call)": ("reduced/belt.py", "belt_path"),
        "  integrate (compiled core, 2 calls)": ("reduced/model.py", "integrate"),
        "  signals_table (DataFrame per call)": ("sim/run.py", "signals_table"),
        "  filter_drive (input filter)": ("sim/inputs.py", "filter_drive"),
        "  terrain_extent_check": ("sim/run.py", "terrain_extent_check"),
        "  track_soil_approximation": ("reduced/run.py", "track_soil_approximation"),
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


def _report_follower(d: float, dt: float, repeats: int) -> None:
    """Print the path follower's speed: medians of ``repeats`` runs, each in a fresh process."""
    cmd = f"examples/path_follower.py --model reduced --duration {d} --dt {dt}"
    print(f"\npath follower ({cmd}), {repeats} runs, each in a fresh process; medians")
    runs = [_follower(d, dt) for _ in range(repeats)]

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


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("full", "reduced", "both"), default="both")
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--dt", type=float, default=0.02, help="control period [s] (50 Hz: 0.02)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--data-dir", default=None)
    ap.add_argument(
        "--follower-duration", type=float, default=30.0, help="path follower's simulated time [s]"
    )
    ap.add_argument("--follower-dt", type=float, default=0.1, help="path follower's control period [s]")
    ap.add_argument("--no-follower", action="store_true", help="skip the path follower")
    ap.add_argument("--profile-step", action="store_true", help="where a reduced plant step's time goes")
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
    if not a.no_follower:
        _report_follower(a.follower_duration, a.follower_dt, a.repeats)
    if a.profile_step:
        _profile_step(a.follower_dt)


if __name__ == "__main__":
    main()
