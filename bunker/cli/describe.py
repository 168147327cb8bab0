"""``bunker describe``: the built model's mass, centre of mass, bodies, joints and DOF as JSON."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``describe`` to the command's sub-parsers."""
    p = sub.add_parser(
        "describe", help="print the built model's mass, CoM (chassis frame), bodies, joints and DOF as JSON"
    )
    p.add_argument("--variant", default="as_published")
    p.add_argument("--set", dest="overrides", action="append", default=[])


def run(args: argparse.Namespace) -> int:
    """Build the model and print its description."""
    import json

    from bunker.sim.exudyn_module import select_exudyn
    from bunker.spec import load_setup

    setup = load_setup("fig15", args.variant, args.overrides)
    select_exudyn(setup.solver.exudyn_fast)
    from bunker.model.describe import describe
    from bunker.spec import catalog
    from bunker.version import provenance

    exp = setup.experiment
    report = describe(setup.vehicle, setup.terrain, exp.start_rp, exp.yaw)
    report["params"] = setup.params_info()
    report["available"] = catalog()
    report["bunker"] = provenance()
    print(json.dumps(report, indent=2))
    return 0
