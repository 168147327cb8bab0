"""A path follower closed around the plant: pure pursuit on a 2 m circle on sandy loam (issue 12).

    python examples/path_follower.py --model reduced --out DIR                # two laps, 50.3 s
    python examples/path_follower.py --model full --duration 6 --out DIR      # ~7x slower than real time

The terrain is fig20's outdoor field of sandy loam (``params/terrain/sandy_loam.yaml``, 14.8 x 7.2 m
centred on the origin); the path is a counter-clockwise circle of ``--radius`` (2 m) about the field's
centre, starting at polar angle 0, i.e. at (R, 0) heading +y. The vehicle starts at rest ``--offset``
(0.25 m) outside the path's start, heading along it (the experiment's start pose replaced through
``load_setup`` overrides), so the follower has an error to remove. Every ``--dt`` (0.1 s) the
controller reads the ground truth (``obs.truth``: RP's x, y and yaw) and commands the cruise speed
``--speed`` (0.5 m/s, fig20's) and omega = v kappa from pure pursuit with the lookahead ``--lookahead``
(0.8 m, about 0.75 vehicle lengths; ``examples/pure_pursuit.py`` says how L trades overshoot against
convergence). ``plant.step(dt, v=, omega=)`` maps (v, omega) to sprocket speeds through the firmware map
(``params/firmware.yaml``), and holds them over the period.

The horizon is ``--laps`` (2) laps of the circle at the cruise speed, 2 x 2 pi 2 m / 0.5 m/s = 50.3 s
with the defaults (the approach takes the first 10 s; ``--duration`` sets it in seconds instead).

Printed and written to ``DIR``: the cross-track error (RP's distance to the circle) RMS and max over the
whole run and over its second half (after the approach), the final error, and the speed: the loop
alone and end to end from the script's start (imports, reset, loop, outputs), as multiples of real
time. Files: ``signals.csv`` (the plant's ground truth at the output interval), ``commands.csv`` (per
control step: t, v, omega and the signed error the controller saw) and ``summary.json``; with
``--figure`` also the figure ``path_follower_<model>.png`` (``--figure FILE`` puts it elsewhere): the
path and the trajectory from above, the signed error against time, the commanded and achieved yaw
rate. The figure is not drawn by default: matplotlib's import and drawing cost about 1 s, more than
the two laps' loop.

The first run after an install settles the reduced model's belt path from the full model (about a
minute, then cached in ``~/.cache/bunker``) and compiles the numba kernels (cached beside the package).

On sandy loam the tracks slip: the yaw rate the vehicle reaches is below the commanded one (0.25 of
0.275 rad/s on the reduced model), and pure pursuit, which knows only the geometry, asks for the
extra turn from a small standing error (0.5 cm inside the circle with the defaults).
"""

from __future__ import annotations

import time

T_START = time.perf_counter()  # before the imports: "end to end" counts them

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path as FilePath  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

sys.path.insert(0, str(FilePath(__file__).resolve().parent))  # pure_pursuit beside this file
from pure_pursuit import Path, PurePursuit  # noqa: E402

from bunker.atomic import atomic_dir, atomic_path  # noqa: E402
from bunker.errors import BunkerError  # noqa: E402
from bunker.plant import Plant  # noqa: E402
from bunker.sim.run import footprint_half_length  # noqa: E402
from bunker.spec import Setup, load_setup  # noqa: E402

T_IMPORTED = time.perf_counter()


@dataclass(frozen=True)
class Run:
    """One closed-loop run.

    Attributes:
        signals: the plant's ground truth at the output interval (``signals.csv`` columns).
        commands: per control step: t [s] (start of the hold), v [m/s], omega [rad/s], cross_track [m]
            (signed, positive left of the path, as the controller saw it).
        reset_wall: wall time of the plant's construction and reset() [s] (the full model's build).
        loop_wall: wall time of the stepping loop (controller and plant) [s].
        loop_cpu: CPU time of this process in the loop [s] (less sensitive to other jobs than wall time).
    """

    signals: pd.DataFrame
    commands: pd.DataFrame
    reset_wall: float
    loop_wall: float
    loop_cpu: float


def circle_setup(experiment: str, radius: float, offset: float) -> tuple[Setup, Path]:
    """The experiment with its start pose moved onto the circle, and the circle.

    Args:
        experiment: the experiment whose vehicle, terrain and solver are used (fig20: sandy loam).
        radius: circle radius R [m]; offset: start distance outside the circle [m].

    Returns:
        (setup, path): the start pose is (cx + R + offset, cy) heading +y, at the experiment's start
        height; the path is the CCW circle about the terrain area's centre (cx, cy) starting at (R, 0).

    Raises:
        ValueError: the circle (with the offset and the vehicle's footprint) does not fit in the area.
    """
    base = load_setup(experiment)
    x0, x1, y0, y1 = base.terrain.area
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    reach = radius + abs(offset) + footprint_half_length(base.vehicle)
    if cx + reach > x1 or cy + reach > y1:
        raise ValueError(
            f"circle of radius {radius} m with offset {offset} m and the footprint's "
            f"{footprint_half_length(base.vehicle):.3f} m does not fit in the area of "
            f"{base.terrain.source}: x {x0}..{x1} m, y {y0}..{y1} m"
        )
    z = float(base.experiment.start_rp[2])
    start = f"[{cx + radius + offset!r}, {cy!r}, {z!r}]"
    setup = load_setup(
        experiment,
        overrides=[
            "experiment.frame=project_z_up",
            f"experiment.start_rp_m={start}",
            f"experiment.yaw_rad={math.pi / 2!r}",
        ],
    )
    return setup, Path.circle((cx, cy), radius, start_angle=0.0)


def follow(setup: Setup, controller: PurePursuit, model: str, duration: float, dt: float) -> Run:
    """Close the loop: ``duration`` seconds of pure pursuit on the plant, one command per ``dt``.

    Args:
        setup: the experiment (start pose on the path, :func:`circle_setup`).
        controller: the pure pursuit law; model: "reduced" or "full"; duration, dt: [s].
    """
    t0 = time.perf_counter()
    plant = Plant(setup, model=model, sensors=())  # steers on the ground truth: no sensor readings
    obs = plant.reset()
    t1, c1 = time.perf_counter(), time.process_time()
    rows = []
    for _ in range(int(round(duration / dt))):
        tr = obs.truth
        v, omega, e = controller.command(tr["x"], tr["y"], tr["yaw"])
        rows.append((obs.t, v, omega, e))
        obs = plant.step(dt, v=v, omega=omega)
    loop, loop_cpu = time.perf_counter() - t1, time.process_time() - c1
    commands = pd.DataFrame(rows, columns=["t", "v", "omega", "cross_track"])
    return Run(plant.signals(), commands, t1 - t0, loop, loop_cpu)


def tracking_error(t: np.ndarray, e: np.ndarray) -> dict:
    """Cross-track error summary [m]: RMS and max of |e| over the whole run and over its second half
    (t >= half the duration, after the approach), and its value at the end.

    Args:
        t: sample times [s]; e: signed cross-track error at those times [m] (``Path.cross_track``).
    """
    e = np.abs(e)
    late = t >= 0.5 * t[-1]
    return {
        "rms_m": float(np.sqrt(np.mean(e**2))),
        "max_m": float(np.max(e)),
        "rms_second_half_m": float(np.sqrt(np.mean(e[late] ** 2))),
        "max_second_half_m": float(np.max(e[late])),
        "final_m": float(e[-1]),
    }


def plot(path: Path, run: Run, e: np.ndarray, errors: dict, title: str, file: FilePath) -> None:
    """The figure: trajectory and path from above, signed cross-track error ``e`` [m] at the signals'
    times, commanded and achieved yaw rate."""
    from matplotlib.figure import Figure

    s = run.signals
    fig = Figure(figsize=(12, 4.2), layout="constrained")
    ax = fig.subplots(1, 3)
    ax[0].plot(path.points[:, 0], path.points[:, 1], "k--", lw=1, label="path")
    ax[0].plot(s["x"], s["y"], "C0", lw=1.5, label="RP")
    ax[0].plot(s["x"].iloc[0], s["y"].iloc[0], "C0o", label="start")
    ax[0].set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="from above")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].axhline(0.0, color="k", lw=0.8)
    ax[1].plot(s["t"], 100 * e, "C1")
    ax[1].set(
        xlabel="t [s]",
        ylabel="cross-track error [cm] (+ left of the path)",
        title=f"RMS {100 * errors['rms_m']:.1f} cm, second half {100 * errors['rms_second_half_m']:.1f} cm",
    )
    ax[2].step(run.commands["t"], run.commands["omega"], "k", where="post", lw=1, label="commanded")
    ax[2].plot(s["t"], s["yaw_rate"], "C2", lw=1, label="achieved")
    ax[2].set(xlabel="t [s]", ylabel="yaw rate [rad/s]", title="yaw rate")
    ax[2].legend(fontsize=8)
    for a in ax[1:]:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    with atomic_path(file) as tmp:
        fig.savefig(tmp, dpi=110)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("reduced", "full"), default="reduced")
    ap.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: --laps)")
    ap.add_argument("--laps", type=float, default=2.0, help="horizon in laps of the circle at --speed")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument(
        "--figure",
        nargs="?",
        const="",
        default=None,
        help="draw the figure (to FIGURE; bare: OUT/path_follower_<model>.png)",
    )
    ap.add_argument("--experiment", default="fig20", help="vehicle, terrain, solver of this experiment")
    ap.add_argument("--radius", type=float, default=2.0, help="circle radius [m]")
    ap.add_argument("--offset", type=float, default=0.25, help="start outside the circle [m]")
    ap.add_argument("--lookahead", type=float, default=0.8, help="pure pursuit lookahead L [m]")
    ap.add_argument("--speed", type=float, default=0.5, help="cruise speed [m/s]")
    ap.add_argument("--dt", type=float, default=0.1, help="control period [s]")
    a = ap.parse_args(argv)
    out = FilePath(a.out)
    figure = None if a.figure is None else FilePath(a.figure or out / f"path_follower_{a.model}.png")
    if a.duration is None:
        if not (a.laps > 0 and math.isfinite(a.laps) and a.speed > 0 and a.radius > 0):
            ap.error(f"--laps {a.laps} needs a positive number of laps, --speed and --radius")
        a.duration = round(a.laps * 2 * math.pi * a.radius / a.speed, 6)
    if not (a.duration > 0 and math.isfinite(a.duration)):
        ap.error(f"--duration {a.duration} must be a positive number of seconds")
    try:
        setup, path = circle_setup(a.experiment, a.radius, a.offset)
        controller = PurePursuit(path, lookahead=a.lookahead, speed=a.speed)
    except (ValueError, BunkerError) as exc:
        ap.error(str(exc))
    try:
        run = follow(setup, controller, a.model, a.duration, a.dt)
    except BunkerError as exc:  # a bad period or command (PlantError), a solver failure (SimulationError)
        sys.exit(f"path_follower.py: {exc}")
    e = path.cross_track(run.signals[["x", "y"]].to_numpy())
    errors = tracking_error(run.signals["t"].to_numpy(), e)
    title = (
        f"{a.model} model, {setup.terrain.name}: pure pursuit (L = {a.lookahead} m, v = {a.speed} m/s, "
        f"dt = {a.dt} s) on a {a.radius} m circle"
    )
    t_plot = time.perf_counter()
    if figure is not None:
        plot(path, run, e, errors, title, figure)
    summary = {
        "model": a.model,
        "experiment": a.experiment,
        "terrain": setup.terrain.name,
        "duration_s": a.duration,
        "control_period_s": a.dt,
        "radius_m": a.radius,
        "start_offset_m": a.offset,
        "lookahead_m": a.lookahead,
        "speed_m_s": a.speed,
        "cross_track": errors,
        "imports_wall_s": T_IMPORTED - T_START,
        "reset_wall_s": run.reset_wall,
        "loop_wall_s": run.loop_wall,
        "loop_x_real_time": a.duration / run.loop_wall,
        "loop_cpu_s": run.loop_cpu,
        "figure_wall_s": time.perf_counter() - t_plot,
    }
    with atomic_dir(out) as tmp:
        run.signals.to_csv(tmp / "signals.csv", index=False)
        run.commands.to_csv(tmp / "commands.csv", index=False)
        summary["end_to_end_wall_s"] = time.perf_counter() - T_START
        summary["end_to_end_x_real_time"] = a.duration / summary["end_to_end_wall_s"]
        summary["end_to_end_cpu_s"] = time.process_time()  # this process's CPU time since it started
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(title)
    print(
        f"cross-track error: RMS {100 * errors['rms_m']:.2f} cm, max {100 * errors['max_m']:.2f} cm; "
        f"second half: RMS {100 * errors['rms_second_half_m']:.2f} cm, "
        f"max {100 * errors['max_second_half_m']:.2f} cm; final {100 * errors['final_m']:.2f} cm"
    )
    print(
        f"speed: loop {run.loop_wall:.2f} s wall for {a.duration} s simulated "
        f"({summary['loop_x_real_time']:.1f}x real time; CPU {run.loop_cpu:.2f} s, "
        f"{a.duration / max(run.loop_cpu, 1e-9):.1f}x); end to end {summary['end_to_end_wall_s']:.2f} s "
        f"({summary['end_to_end_x_real_time']:.1f}x: imports {summary['imports_wall_s']:.2f} s, "
        f"reset {run.reset_wall:.2f} s; CPU {summary['end_to_end_cpu_s']:.2f} s, "
        f"{a.duration / summary['end_to_end_cpu_s']:.1f}x)"
    )
    drawn = f" and {figure}" if figure is not None else " (no figure: --figure draws it)"
    print(f"wrote {out}/signals.csv, commands.csv, summary.json{drawn}")
    return summary


if __name__ == "__main__":
    main()
