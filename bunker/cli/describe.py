"""``bunker describe``: the built model's mass, centre of mass, bodies, joints and DOF as JSON."""

from __future__ import annotations

import argparse

CHASSIS_FRAME = (
    "chassis frame C: x forward, y left, z up, origin at the attachment point of the left track "
    "suspension (bunker/conventions.py); the model as built, before it settles"
)
"""The frame of the centre of mass and the reference point that ``describe`` prints."""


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
    report = with_frames(describe(setup.vehicle, setup.terrain, exp.start_rp, exp.yaw), setup.vehicle)
    report["params"] = setup.params_info()
    report["available"] = catalog()
    report["bunker"] = provenance()
    print(json.dumps(report, indent=2))
    return 0


def with_frames(report: dict, vehicle) -> dict:
    """``report`` with the frame of its centre of mass and the reference point beside it.

    Adds, after ``center_of_mass_chassis_m``: ``center_of_mass_frame`` (:data:`CHASSIS_FRAME`),
    ``reference_point_chassis_m`` (RP, the point whose positions ``signals.csv`` gives, in C [m]) and
    ``center_of_mass_from_reference_point_m`` (CoM - RP in C axes [m]).

    Args:
        report: from :func:`bunker.model.describe.describe`.
        vehicle: the :class:`bunker.spec.VehicleSpec` it describes.
    """
    rp = [float(v) for v in vehicle.chassis.reference_point]
    out: dict = {}
    for key, value in report.items():
        out[key] = value
        if key == "center_of_mass_chassis_m":
            out["center_of_mass_frame"] = CHASSIS_FRAME
            out["reference_point_chassis_m"] = [round(v, 6) for v in rp]
            out["center_of_mass_from_reference_point_m"] = [
                round(c - r, 6) for c, r in zip(value, rp, strict=True)
            ]
    return out
