"""Command line interface: ``bunker simulate | describe | fetch-data | preprocess | rig``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _add_preprocess(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("preprocess", help="read measurement recordings and write DIR/measured.csv")
    p.add_argument("--source", action="append", required=True, help="recording file (repeatable)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--config", default=None, help="optional YAML with preprocessing options")


def _add_simulate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="run an experiment and write DIR/signals.csv and DIR/run.json")
    p.add_argument("experiment", help="experiment name (params/experiments/<name>.yaml)")
    p.add_argument(
        "--variant", default=None, help="vehicle variant (default: the experiment's, as_published)"
    )
    p.add_argument(
        "--stop-time", type=float, default=None, help="simulated time [s] (default: the experiment's)"
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a parameter, e.g. solver.step_size_s=5e-4 (repeatable)",
    )
    p.add_argument(
        "--input",
        default="auto",
        choices=("auto", "recorded", "commanded"),
        help="sprocket input: recorded file when available (auto), or force one",
    )
    p.add_argument(
        "--data-dir",
        default=None,
        help="directory of the published files (default $BUNKER_DATA_DIR or raw_data/published)",
    )
    p.add_argument("--scene", action="store_true", help="also write DIR/scene.npz (element and roller poses)")
    p.add_argument(
        "--model",
        default="full",
        choices=("full", "reduced"),
        help="full: the Exudyn model (80 elements per track); reduced: the rigid-track body model for "
        "control design (bunker.reduced, settings in params/reduced/default.yaml, same soil law)",
    )
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def _add_describe(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("describe", help="print the built model's mass, CoM, bodies, joints and DOF as JSON")
    p.add_argument("--variant", default="as_published")
    p.add_argument("--set", dest="overrides", action="append", default=[])


def _add_fetch(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fetch-data", help="download (or copy) the authors' published files and verify checksums"
    )
    p.add_argument(
        "--dest", default=None, help="target directory (default $BUNKER_DATA_DIR or raw_data/published)"
    )
    p.add_argument("--source-dir", default=None, help="copy from this local directory instead of downloading")


def _use_fast_exudyn(enabled: bool) -> None:
    """Select Exudyn's AVX2 module (must happen before exudyn is imported, EXUDYN_NOTES §1.2)."""
    import contextlib

    if enabled and "exudyn" not in sys.modules:
        sys.exudynFast = True
    with contextlib.redirect_stdout(sys.stderr):  # exudyn announces its module on stdout
        import exudyn  # noqa: F401


def _simulate(args) -> int:
    from bunker.published import default_data_dir
    from bunker.spec import load_setup

    setup = load_setup(args.experiment, args.variant, args.overrides)
    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    if args.model == "reduced":
        return _simulate_reduced(args, setup, data_dir)
    _use_fast_exudyn(setup.solver.exudyn_fast)
    from bunker.sim.output import write_result
    from bunker.sim.run import run

    def progress(t, t_end, wall):
        print(
            f"  t = {t:7.3f} / {t_end:g} s   wall {wall:7.1f} s   RTF {wall / max(t, 1e-9):6.2f}",
            file=sys.stderr,
            flush=True,
        )

    res = run(
        setup,
        data_dir,
        args.input,
        args.stop_time,
        record_scene=args.scene,
        progress=None if args.quiet else progress,
    )
    write_result(res, Path(args.out))
    i = res.info
    print(
        f"{args.experiment}: {i['stop_time_s']:g} s simulated in {i['wall_time_solve_s']:.1f} s "
        f"(RTF {i['real_time_factor']:.2f}), input {i['input_source']} ({i['input_description']})"
        f" -> {args.out}"
    )
    return 0


def _simulate_reduced(args, setup, data_dir: Path) -> int:
    from bunker.reduced import run_reduced
    from bunker.sim.output import write_result

    res = run_reduced(setup, data_dir, args.input, args.stop_time, record_scene=args.scene)
    write_result(res, Path(args.out))
    i = res.info
    print(
        f"{args.experiment} (reduced): {i['stop_time_s']:g} s simulated in {i['wall_time_solve_s']:.2f} s "
        f"(RTF {i['real_time_factor']:.4f}, {1 / i['real_time_factor']:.0f}x real time), "
        f"input {i['input_source']} ({i['input_description']}) -> {args.out}"
    )
    return 0


def _describe(args) -> int:
    from bunker.spec import load_setup

    setup = load_setup("fig15", args.variant, args.overrides)
    _use_fast_exudyn(setup.solver.exudyn_fast)
    from bunker.model.describe import describe

    exp = setup.experiment
    print(json.dumps(describe(setup.vehicle, setup.terrain, exp.start_rp, exp.yaw), indent=2))
    return 0


def _fetch(args) -> int:
    from bunker.published import default_data_dir, fetch

    dest = Path(args.dest) if args.dest else default_data_dir()
    files = fetch(dest, source_dir=Path(args.source_dir) if args.source_dir else None)
    for f in files:
        print(f"verified {f}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bunker", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_simulate(sub)
    _add_describe(sub)
    _add_fetch(sub)
    _add_preprocess(sub)
    from bunker.rigs_cli import add_rig_parser

    add_rig_parser(sub)
    args = parser.parse_args(argv)
    from bunker.sim.inputs import InputError
    from bunker.sim.run import SimulationError
    from bunker.spec import SpecError

    try:
        if args.command == "simulate":
            return _simulate(args)
        if args.command == "describe":
            return _describe(args)
        if args.command == "fetch-data":
            return _fetch(args)
        if args.command == "rig":
            from bunker.rigs_cli import rig_cli

            return rig_cli(args)
        if args.command == "preprocess":
            from bunker.data.preprocess import preprocess_cli

            return preprocess_cli(args)
    except (SpecError, InputError, SimulationError, ValueError, FileNotFoundError, KeyError, OSError) as exc:
        print(f"bunker {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
