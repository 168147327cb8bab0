"""Simulation steps of the workflow and the command line: one run of either model -> its output set."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

__all__ = ["reduced_belt_path", "run_summary", "simulate_experiment"]


def simulate_experiment(
    experiment: str,
    variant: str | None,
    out_dir: str | Path,
    *,
    model: str = "full",
    data_dir: str | Path | None = None,
    input_source: str = "auto",
    stop_time: float | None = None,
    overrides: Sequence[str] = (),
    scene: bool = False,
    belt_file: str | Path | None = None,
    allow_short_input: bool = False,
    log: IO[str] | None = None,
    summary: bool = True,
    bag: str | Path | None = None,
    bag_storage: str = "mcap",
    noise: bool = True,
    seed: int = 0,
) -> dict[str, Any]:
    """Simulate one experiment and write ``out_dir/signals.csv``, ``run.json`` (and ``scene.npz``).

    Args:
        experiment: experiment name (``params/experiments/<name>.yaml``).
        variant: vehicle variant, or None for the experiment's.
        out_dir: output directory (the set is written atomically, :func:`bunker.sim.output.write_result`).
        model: ``full`` or ``reduced`` (:func:`bunker.sim.run.run`).
        data_dir: directory of the published recordings (None: commanded inputs only).
        input_source: ``auto``, ``recorded`` or ``commanded``.
        stop_time: simulated time [s]; None = the experiment's.
        overrides: ``section.key=value`` strings.
        scene: also record the body poses (``scene.npz``, for the Rerun recording).
        belt_file: reduced model: its belt path (:func:`reduced_belt_path`; None: the user cache).
        allow_short_input: hold a recorded input that ends early at its last value (else an error).
        log: stream for progress lines (full model, about every 2 s of wall time; None: silent).
        summary: also write :func:`run_summary` to ``log`` at the end.
        bag, bag_storage, noise, seed: also write the run's sensor readings as a ROS 2 bag directory
            (:func:`bunker.data.bag_out.write_run_bag`; ``mcap`` or ``sqlite3``; noise off: ideal sensors).

    Returns:
        The run metadata (content of ``run.json``).

    Raises:
        BunkerError: bad names, overrides or inputs, or a failed run (nothing is written then).
    """
    from bunker.sim.exudyn_module import select_exudyn
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, list(overrides))
    if model == "full":
        select_exudyn(setup.solver.exudyn_fast)
    from bunker.sim.output import write_result
    from bunker.sim.run import run

    def progress(t: float, t_end: float, wall: float) -> None:
        print(
            f"  t = {t:7.3f} / {t_end:g} s   wall {wall:7.1f} s   RTF {wall / max(t, 1e-9):6.2f}",
            file=log,
            flush=True,
        )

    res = run(
        setup,
        Path(data_dir) if data_dir is not None else None,
        input_source,
        stop_time,
        record_scene=scene,
        progress=progress if log is not None else None,
        model=model,
        belt_file=Path(belt_file) if belt_file is not None else None,
        allow_short_input=allow_short_input,
    )
    write_result(res, Path(out_dir))
    if bag is not None:
        from bunker.data.bag_out import write_run_bag

        write_run_bag(setup, res, Path(bag), seed=seed, noise=noise, storage=bag_storage)
    if log is not None and summary:
        print(run_summary(res.info, out_dir), file=log, flush=True)
    return res.info


def run_summary(info: dict[str, Any], out_dir: str | Path) -> str:
    """One line about a finished run: simulated and wall time, speed, input, variant, where it went."""
    rtf = info["real_time_factor"]
    if info.get("model") == "reduced":
        head = f"{info['experiment']} (reduced): {info['stop_time_s']:g} s simulated in "
        speed = f"{info['wall_time_solve_s']:.2f} s (RTF {rtf:.4f}, {1 / rtf:.0f}x real time)"
    else:
        head = f"{info['experiment']}: {info['stop_time_s']:g} s simulated in "
        speed = f"{info['wall_time_solve_s']:.1f} s (RTF {rtf:.2f})"
    return (
        f"{head}{speed}, input {info['input_source']} ({info['input_description']}), "
        f"variant {info['variant']} -> {out_dir}"
    )


def reduced_belt_path(variant: str | None, out_file: str | Path, overrides: Sequence[str] = ()) -> Path:
    """Settle the full model at rest and write the reduced model's belt path (:mod:`bunker.reduced.belt`).

    The settling run uses the set-up of ``settle_experiment`` (``params/reduced/default.yaml``). The
    file is written atomically; an existing file with the same cache key is kept as it is.
    """
    from bunker.reduced.belt import belt_path, layout_path, save
    from bunker.spec import load_reduced, load_setup

    setup = load_setup(load_reduced().settle_experiment, variant, list(overrides))
    if setup.reduced.belt_path == "layout":
        # nothing to settle; still write the file so that the workflow has one input
        return save(layout_path(setup.vehicle), Path(out_file), "layout")
    belt_path(setup, Path(out_file))
    return Path(out_file)
