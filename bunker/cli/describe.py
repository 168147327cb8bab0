"""``bunker describe``: the built model's mass, centre of mass, bodies, joints and DOF as JSON.

``--list-paths`` prints instead every number the experiment's setup reads, one parameter path a line
(``path<TAB>value<TAB>file``; the ``--set`` / ``--set-file`` / ``--fit`` syntax, docs/parameters.md),
with ``--set`` and ``--set-file`` applied to the values.
"""

from __future__ import annotations

import argparse

from bunker.cli._args import add_overrides, overrides_of


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``describe`` to the command's sub-parsers."""
    p = sub.add_parser(
        "describe",
        help="print the built model's mass, CoM (chassis frame), bodies, joints and DOF as JSON, or with "
        "--list-paths every parameter path and its value",
    )
    p.add_argument("--variant", default="as_published")
    p.add_argument(
        "--experiment",
        default="fig15",
        help="experiment whose terrain and start pose are described (default fig15)",
    )
    add_overrides(p, "e.g. vehicle.chassis.mass_kg=150")
    p.add_argument(
        "--list-paths",
        action="store_true",
        help="print every addressable number instead: path, value and file, tab-separated (soils the "
        "experiment's terrain does not use are marked '(unused)')",
    )


def run(args: argparse.Namespace) -> int:
    """Build the model and print its description (or, with ``--list-paths``, the parameter paths)."""
    import json

    from bunker.spec import load_setup

    setup = load_setup(args.experiment, args.variant, overrides_of(args))
    if args.list_paths:
        from bunker.spec import parameter_paths

        for p in parameter_paths(setup):
            print(f"{p.path}\t{p.value!r}\t{p.file}" + ("" if p.in_use else "\t(unused)"))
        return 0
    from bunker.sim.exudyn_module import select_exudyn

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
