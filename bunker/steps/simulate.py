"""Simulation steps of the workflow and the command line: one run of either model -> its output set."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

__all__ = ["data_warnings", "reduced_belt_path", "run_summary", "simulate_experiment"]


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
    require_data: bool = False,
    warn: IO[str] | None = None,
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
        overrides: ``path=value`` strings (:mod:`bunker.spec.paths`) and ``@<file>`` override files, in
            the order they apply (:func:`bunker.spec.load_setup`); ``run.json`` records the applied
            strings (``overrides``) and each file's path, SHA-256 and values (``override_files``).
        scene: also record the body poses (``scene.npz``, for the Rerun recording).
        belt_file: reduced model: its belt path (:func:`reduced_belt_path`; None: the user cache).
        allow_short_input: hold a recorded input that ends early at its last value (else an error).
        log: stream for progress lines (full model, about every 2 s of wall time; None: silent).
        summary: also write :func:`run_summary` to ``log`` at the end.
        bag, bag_storage, noise, seed: also write the run (its sensor readings, truth, transforms and
            commands) as a ROS 2 bag directory (:func:`bunker.data.bag_out.write_run_bag`; ``mcap`` or
            ``sqlite3``; noise off: ideal sensors).
        require_data: ``data_dir`` was named by the user: a directory that does not exist, a file, or
            one without the experiment's recording (input ``auto`` or ``recorded``) is an error. Else a
            run that falls back to the commanded profile because the recording is not there says so
            in a warning (``warn`` and ``run.json``'s ``warnings``).
        warn: stream for warnings, written before the solve (None: ``log``).

    Returns:
        The run metadata (content of ``run.json``), with ``data_dir``, ``warnings`` and ``input_files``
        (path, SHA-256 and check of the recorded input, every parameter file and the reduced model's
        belt path file).

    Raises:
        BunkerError: bad names, overrides or inputs, a published input that fails its checksum, or a
            failed run (nothing is written then).
        OSError: the output directory cannot be written (checked before the solve, naming it).
    """
    from bunker.atomic import check_output_dir
    from bunker.published import input_files
    from bunker.sim.exudyn_module import select_exudyn
    from bunker.sim.output import RUN_FILES
    from bunker.spec import load_setup

    setup = load_setup(experiment, variant, list(overrides))
    check_output_dir(out_dir, RUN_FILES)
    data = Path(data_dir) if data_dir is not None else None
    warnings = data_warnings(setup.experiment, data, input_source, required=require_data)
    for w in warnings:
        print(f"warning: {w}", file=warn if warn is not None else log, flush=True)
    inputs = input_files(setup, data, input_source)  # published inputs checked before the solve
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
        data,
        input_source,
        stop_time,
        record_scene=scene,
        progress=progress if log is not None else None,
        model=model,
        belt_file=Path(belt_file) if belt_file is not None else None,
        allow_short_input=allow_short_input,
    )
    belt = res.info.get("belt_path")
    if belt and Path(belt).is_file():  # the reduced model's settled belt path (a cached file)
        from bunker.manifest import sha256_of

        inputs.append({"role": "belt path", "path": str(belt), "sha256": sha256_of(belt), "checked": "-"})
    res.info.update(
        data_dir=None if data is None else str(data),
        warnings=warnings,
        input_files=inputs,
        override_files=[f.as_dict() for f in setup.override_files],  # path, SHA-256, values applied
    )
    write_result(res, Path(out_dir))
    if bag is not None:
        from bunker.data.bag_out import write_run_bag

        write_run_bag(setup, res, Path(bag), seed=seed, noise=noise, storage=bag_storage)
    if log is not None and summary:
        print(run_summary(res.info, out_dir), file=log, flush=True)
    return res.info


def data_warnings(experiment, data_dir: Path | None, input_source: str, *, required: bool) -> list[str]:
    """What a run's data directory lacks: an error when it was named, else warnings.

    Args:
        experiment: the run's :class:`bunker.spec.ExperimentSpec`.
        data_dir: the data directory (None: none).
        input_source: ``auto``, ``recorded`` or ``commanded``.
        required: the user named ``data_dir`` (``--data-dir``): what is missing is an error.

    Returns:
        Warnings (empty when the recording is there or not needed), e.g. that the run falls back to
        the commanded profile because ``<data_dir>/<file>`` does not exist.

    Raises:
        ArgumentError: ``required`` and the directory does not exist, is a file, or lacks the
            experiment's recording that the input source would use.
    """
    from bunker.errors import ArgumentError

    if required and data_dir is not None:
        if not data_dir.exists():
            raise ArgumentError(f"--data-dir {data_dir}: no such directory")
        if not data_dir.is_dir():
            raise ArgumentError(f"--data-dir {data_dir}: not a directory (a file)")
    wanted = input_source != "commanded" and experiment.recorded_file is not None
    if not wanted:
        return []
    path = None if data_dir is None else data_dir / experiment.recorded_file
    if path is not None and path.is_file():
        return []
    where = "no data directory" if path is None else f"{path} not found"
    if data_dir is not None and not data_dir.is_dir():
        where = (
            f"the data directory {data_dir} does not exist"
            if not data_dir.exists()
            else f"{data_dir} is a file"
        )
    if required:
        raise ArgumentError(
            f"--data-dir {data_dir}: the recording of {experiment.name!r} is missing ({where}); "
            "get it with `bunker fetch-data`, or run on the commanded profile with --input commanded"
        )
    if input_source == "recorded":
        return []  # the runner's error names the missing file
    return [
        f"{experiment.name}: recorded input {experiment.recorded_file} unavailable ({where}); running on "
        "the commanded profile (get the recordings with `bunker fetch-data`)"
    ]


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
