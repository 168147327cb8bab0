"""``bunker simulate EXPERIMENT --out DIR``: one run of the full or the reduced model."""

from __future__ import annotations

import argparse
import sys

from bunker.cli._args import add_data_dir, add_input, add_output, add_overrides, overrides_of


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``simulate`` to the command's sub-parsers."""
    p = sub.add_parser("simulate", help="run an experiment and write DIR/signals.csv and DIR/run.json")
    p.add_argument("experiment", help="experiment name (params/experiments/<name>.yaml)")
    p.add_argument(
        "--variant", default=None, help="vehicle variant (default: the experiment's, as_published)"
    )
    p.add_argument(
        "--stop-time", type=float, default=None, help="simulated time [s] (default: the experiment's)"
    )
    add_overrides(p, "e.g. solver.step_size_s=5e-4, terrain.soils.sandy_loam.phi_deg=25")
    add_input(p)
    add_data_dir(p, "default $BUNKER_DATA_DIR or raw_data/published")
    p.add_argument(
        "--allow-short-input",
        action="store_true",
        help="hold a recorded input that ends before the stop time at its last value (else an error)",
    )
    p.add_argument("--scene", action="store_true", help="also write DIR/scene.npz (element and roller poses)")
    p.add_argument(
        "--model",
        default="full",
        choices=("full", "reduced"),
        help="full: the Exudyn model (80 elements per track); reduced: the rigid-track body model for "
        "control design (bunker.reduced, settings in params/reduced/default.yaml, same soil law)",
    )
    p.add_argument(
        "--bag",
        default=None,
        metavar="DIR",
        help="also write the run as a ROS 2 bag directory: IMU, GNSS, motion capture, status, the ground "
        "truth (/ground_truth/odom, /tf), the sensor mounts (/tf_static) and the commands (/sprocket_cmd, "
        "/cmd_vel) (bunker.data.bag_out)",
    )
    p.add_argument("--bag-storage", default="mcap", choices=("mcap", "sqlite3"), help="the bag's storage")
    p.add_argument(
        "--noise", default="on", choices=("on", "off"), help="sensor noise in the bag (off: ideal sensors)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise streams")
    add_output(p)


def run(args: argparse.Namespace) -> int:
    """Run the experiment, write its outputs, print one line about it (progress on stderr).

    A ``--data-dir`` that does not exist, is a file or lacks the experiment's recording is an error;
    without ``--data-dir`` (``$BUNKER_DATA_DIR`` or the default directory) a missing recording is a
    warning on stderr (also in run.json) and the run uses the commanded profile.
    """
    from pathlib import Path

    from bunker.published import default_data_dir
    from bunker.steps.simulate import run_summary, simulate_experiment

    info = simulate_experiment(
        args.experiment,
        args.variant,
        args.out,
        model=args.model,
        data_dir=Path(args.data_dir) if args.data_dir else default_data_dir(),
        require_data=bool(args.data_dir),
        input_source=args.input,
        stop_time=args.stop_time,
        overrides=overrides_of(args),
        scene=args.scene,
        allow_short_input=args.allow_short_input,
        log=None if args.quiet else sys.stderr,
        warn=sys.stderr,
        summary=False,
        bag=args.bag,
        bag_storage=args.bag_storage,
        noise=args.noise == "on",
        seed=args.seed,
    )
    print(run_summary(info, args.out))
    return 0
