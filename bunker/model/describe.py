"""Summary of a built model: mass, centre of mass, bodies, joints, coordinates and DOF."""

from __future__ import annotations

import numpy as np

from bunker.model.build import DriveFunctions, build_model, mass_properties
from bunker.spec import SIDES, TerrainSpec, VehicleSpec

CHASSIS_FRAME = (
    "chassis frame C: x forward, y left, z up, origin at the attachment point of the left track "
    "suspension (bunker/conventions.py); the model as built, before it settles"
)
"""The frame the description gives the centre of mass and the reference point in."""


def describe(vehicle: VehicleSpec, terrain: TerrainSpec, start_rp, yaw: float) -> dict:
    """Build the model at a pose and report what Exudyn holds (JSON-ready dict, SI units).

    The pose is an experiment's start (``ExperimentSpec.start_rp`` and ``yaw``; ``bunker describe``
    uses fig15's); what is reported does not depend on it. The centre of mass is given in the chassis
    frame C (x forward, y left, z up, origin at the left track attachment point), named in the report
    (``center_of_mass_frame``), beside the reference point RP in C (the point whose positions
    ``signals.csv`` gives) and the CoM relative to RP (``center_of_mass_from_reference_point_m``, C axes).

    Args:
        vehicle: the vehicle spec.
        terrain: the terrain spec the model is built with.
        start_rp: world position (x, y, z) of the reference point RP [m] (project frame W, z up).
        yaw: heading about world z [rad].
    """
    zero = DriveFunctions(
        angle={s: (lambda t: 0.0) for s in SIDES}, speed={s: (lambda t: 0.0) for s in SIDES}
    )
    model = build_model(vehicle, terrain, np.asarray(start_rp, float), yaw, zero)
    mbs = model.mbs
    mbs.Assemble()
    m, com_w = mass_properties(model)
    com_c = model.R0.T @ (com_w - model.origin0)
    n2 = len(mbs.systemData.GetODE2Coordinates())
    nae = len(mbs.systemData.GetAECoordinates())
    m_spec, com_spec = vehicle.mass_properties()
    rp = np.asarray(vehicle.chassis.reference_point, float)
    return {
        "variant": vehicle.variant,
        "total_mass_kg": round(m, 6),
        "center_of_mass_chassis_m": [round(float(v), 6) for v in com_c],
        "center_of_mass_frame": CHASSIS_FRAME,
        "reference_point_chassis_m": [round(float(v), 6) for v in rp],
        "center_of_mass_from_reference_point_m": [round(float(v), 6) for v in com_c - rp],
        "spec_total_mass_kg": round(m_spec, 6),
        "bodies": len(model.bodies),
        "track_elements_per_side": vehicle.track.n,
        "revolute_joints": model.n_joints,
        "bushings": model.n_bushings,
        "ode2_coordinates": n2,
        "algebraic_equations": nae,
        "dof": n2 - nae,
    }
