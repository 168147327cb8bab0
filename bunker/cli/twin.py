"""``bunker twin EXPERIMENT... --move PATH=xFACTOR --out DIR``: a synthetic twin to calibrate against.

The model runs each experiment at moved parameters, its sensor models read the run, and the readings
are written as a ROS 2 bag with the ``preprocess.yaml`` to read it and the truth in ``twin.json``
(:func:`bunker.calibrate.twin.make_twin`). ``DIR`` is then a measured-data directory: ``bunker
calibrate --measured DIR/<experiment>`` or the pipeline's ``data.measured_dir``.
"""

from __future__ import annotations

import argparse
import sys

from bunker.cli._args import add_data_dir, add_input, add_output, add_overrides, overrides_of


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``twin`` to the command's sub-parsers."""
    p = sub.add_parser(
        "twin",
        help="make a synthetic twin: a recording (ROS 2 bag) of the model at moved parameters, "
        "with noisy sensors, and its truth (twin.json)",
    )
    p.add_argument("experiment", nargs="+", help="experiment name(s) (params/experiments/<name>.yaml)")
    p.add_argument(
        "--move",
        action="append",
        default=[],
        required=True,
        metavar="PATH=VALUE|PATH=xFACTOR",
        help="a parameter of the twin away from its default: a value (its file's unit) or a factor, "
        "e.g. terrain.soils.sandy_loam.kphi=x0.6 (repeatable)",
    )
    p.add_argument(
        "--model",
        default="full",
        choices=("full", "reduced"),
        help="the model that makes the measurement (default full)",
    )
    p.add_argument("--variant", default=None, help="vehicle variant (default: the experiment's)")
    p.add_argument(
        "--stop-time", type=float, default=None, help="simulated time [s] (default: the experiment's)"
    )
    add_overrides(p, "further overrides of the twin's runs, before the moves")
    add_input(p)
    add_data_dir(p, "default $BUNKER_DATA_DIR or raw_data/published")
    p.add_argument(
        "--sensors",
        default="imu,gnss,encoders",
        help="instruments the recording keeps, comma-separated of imu, gnss, encoders, mocap "
        "(default imu,gnss,encoders: an outdoor recording)",
    )
    p.add_argument("--noise", default="on", choices=("on", "off"), help="sensor noise (off: ideal sensors)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise streams")
    p.add_argument("--bag-storage", default="mcap", choices=("mcap", "sqlite3"), help="the bag's storage")
    add_output(p)


def run(args: argparse.Namespace) -> int:
    """Make the twin of every experiment named; one line per experiment on stdout."""
    from pathlib import Path

    from bunker.calibrate.twin import make_twin, parse_move
    from bunker.errors import ArgumentError
    from bunker.published import default_data_dir

    moved: dict[str, float | str] = {}
    for text in args.move:
        path, move = parse_move(text)
        if path in moved:
            raise ArgumentError(f"--move {text!r}: {path} is moved twice")
        moved[path] = move
    sensors = tuple(s.strip() for s in args.sensors.split(",") if s.strip())
    for experiment in dict.fromkeys(args.experiment):
        doc = make_twin(
            experiment,
            moved,
            out_dir=Path(args.out),
            model=args.model,
            seed=args.seed,
            noise=args.noise == "on",
            stop_time=args.stop_time,
            variant=args.variant,
            overrides=overrides_of(args),
            data_dir=Path(args.data_dir) if args.data_dir else default_data_dir(),
            input_source=args.input,
            sensors=sensors,
            storage=args.bag_storage,
            log=None if args.quiet else sys.stderr,
        )
        moves = ", ".join(
            f"{m['path']} {m['default']:.6g} -> {m['value']:.6g}"
            + (f" (x{m['factor']:g})" if m["factor"] is not None else "")
            for m in doc["moved"]
        )
        print(
            f"{experiment}: twin of the {doc['model']} model, {doc['stop_time_s']:g} s, "
            f"{'noisy' if doc['noise'] else 'ideal'} {'+'.join(doc['sensors'])}; {moves} -> "
            f"{Path(args.out) / experiment} ({doc['recording']}, preprocess.yaml, twin.json)"
        )
    return 0
