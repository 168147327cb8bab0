"""``bunker calibrate --experiment EXP --measured DIR|measured.csv --fit PATH ... --out DIR``.

Fits parameter paths to measurements (:func:`bunker.calibrate.calibrate`, docs/calibration.md) and writes
``DIR/fitted.yaml``, ``DIR/calibration.json``, ``DIR/calibration.png`` and ``DIR/cache.json``. Exit
status 0 when the fit converged, 1 when it stopped at the evaluation limit (the outputs are written,
the optimum is the best evaluation so far), 2 for bad input or a failed fit (``DIR`` untouched, the
history so far in ``DIR.partial.json``).
"""

from __future__ import annotations

import argparse
import sys

from bunker.cli._args import add_data_dir, add_overrides, overrides_of

EXIT_EVALUATION_LIMIT = 1
"""Exit status of a fit that stopped at its evaluation limit (outputs written)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``calibrate`` to the command's sub-parsers."""
    p = sub.add_parser(
        "calibrate",
        help="fit parameters (e.g. soil constants) to measurements; write DIR/fitted.yaml and more",
    )
    p.add_argument(
        "--experiment", action="append", required=True, help="experiment to fit (repeatable: a joint fit)"
    )
    p.add_argument(
        "--measured",
        action="append",
        required=True,
        metavar="DIR|CSV",
        help="its measurement, one per --experiment in the same order: a measured.csv (t and signal "
        "columns, as bunker preprocess writes it) or a directory of recordings (preprocessed as the "
        "pipeline does)",
    )
    p.add_argument(
        "--fit",
        action="append",
        required=True,
        metavar="PATH",
        help="parameter path to fit, e.g. terrain.soils.sandy_loam.kphi (repeatable)",
    )
    p.add_argument(
        "--bounds",
        action="append",
        default=[],
        metavar="PATH=LO:HI",
        help="bounds of a fitted parameter (default: start/10..start*10 for scale parameters, "
        "documented ranges for the others; docs/calibration.md)",
    )
    p.add_argument(
        "--scale",
        action="append",
        default=[],
        metavar="PATH=log|linear",
        help="fit a parameter in log or linear scale against the default rule",
    )
    p.add_argument(
        "--model",
        default="reduced",
        choices=("reduced", "full", "reduced-then-full"),
        help="the model of the evaluations; reduced-then-full: the reduced model finds the optimum, a "
        "few full-model evaluations refine it",
    )
    p.add_argument(
        "--signals",
        default=None,
        metavar="A,B,...",
        help="signals to fit (signals.csv columns; default: the experiment's scored signals that the "
        "measurement has)",
    )
    p.add_argument("--variant", default=None, help="vehicle variant (default: the experiment's)")
    add_overrides(p, "applied to every evaluation before the fitted values")
    add_data_dir(p, "the recorded inputs; default $BUNKER_DATA_DIR or raw_data/published")
    p.add_argument("--workers", type=int, default=None, help="processes for the evaluations (default: cores)")
    p.add_argument(
        "--max-evaluations", type=int, default=200, help="evaluation limit of the (reduced) fit (default 200)"
    )
    p.add_argument(
        "--full-evaluations",
        type=int,
        default=None,
        help="full-model evaluations of reduced-then-full (default 2 (p + 1) + 1 for p parameters)",
    )
    p.add_argument(
        "--global-starts", type=int, default=0, help="Latin-hypercube start points in the bounds (default 0)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the Latin hypercube")
    p.add_argument(
        "--no-fit-settings",
        action="store_true",
        help="evaluate the reduced model with its production settings (default: a fixed 10 ms step and "
        "Newton tolerance 1e-4, bunker.calibrate.FIT_REDUCED_OVERRIDES)",
    )
    p.add_argument("--no-figure", action="store_true", help="do not write DIR/calibration.png")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def _pairs(items: list[str], option: str) -> dict[str, str]:
    from bunker.errors import ArgumentError

    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ArgumentError(f"{option} {item!r}: expected PATH=VALUE")
        out[key.strip()] = value.strip()
    return out


def run(args: argparse.Namespace) -> int:
    """Run the fit, print its result (progress on stderr)."""
    from bunker.calibrate import calibrate

    def progress(p: dict) -> None:
        print(
            f"calibrate ({p['model']}): {p['evaluations']} evaluations ({p['simulated']} simulated), "
            f"best sum TIC^2 {p['best']:.4g} (rms TIC {p['best_rms_tic']:.4f}), {p['elapsed_s']:.1f} s",
            file=sys.stderr,
            flush=True,
        )

    signals = [s.strip() for s in args.signals.split(",") if s.strip()] if args.signals else None
    overrides = overrides_of(args)
    res = calibrate(
        args.experiment,
        args.measured,
        args.fit,
        bounds=args.bounds,
        scale=_pairs(args.scale, "--scale"),
        model=args.model,
        signals=signals,
        out=args.out,
        variant=args.variant,
        overrides=overrides,
        data_dir=args.data_dir,
        workers=args.workers,
        max_evaluations=args.max_evaluations,
        full_evaluations=args.full_evaluations,
        global_starts=args.global_starts,
        seed=args.seed,
        fit_settings=not args.no_fit_settings,
        progress=None if args.quiet else progress,
        figure=not args.no_figure,
    )
    for w in res.warnings:
        print(f"bunker calibrate: warning: {w}", file=sys.stderr)
    values = ", ".join(f"{k} = {v:.6g}" for k, v in res.optimum.items())
    last = res.stages[-1].model
    after = res.tic_after[last]["sum_tic2"]
    before = res.tic_before[res.stages[0].model]["sum_tic2"]
    print(
        f"wrote {res.out}/fitted.yaml ({res.status}; {values}; sum TIC^2 {before:.4g} -> {after:.4g}; "
        f"{len(res.history)} evaluations, {res.wall_time:.1f} s)"
    )
    return EXIT_EVALUATION_LIMIT if res.status == "evaluation_limit" else 0
