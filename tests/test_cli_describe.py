"""``bunker describe``: the centre of mass with its frame and the reference point (issue 11, item 21)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bunker import cli
from bunker.spec import load_setup


@pytest.mark.parametrize("variant", ["as_published", "corrected"])
def test_describe_names_the_frame_of_the_centre_of_mass(capsys, variant):
    assert cli.main(["describe", "--variant", variant]) == 0
    d = json.loads(capsys.readouterr().out)
    keys = list(d)
    i = keys.index("center_of_mass_chassis_m")
    assert keys[i + 1 : i + 4] == [
        "center_of_mass_frame",
        "reference_point_chassis_m",
        "center_of_mass_from_reference_point_m",
    ]
    assert d["center_of_mass_frame"].startswith("chassis frame C: x forward, y left, z up, origin at")
    vehicle = load_setup("fig15", variant).vehicle
    rp = np.asarray(vehicle.chassis.reference_point)
    np.testing.assert_allclose(d["reference_point_chassis_m"], rp, atol=1e-6)
    offset = np.asarray(d["center_of_mass_chassis_m"]) - rp
    np.testing.assert_allclose(d["center_of_mass_from_reference_point_m"], offset, atol=2e-6)
    # docs/model.md §12.1: RP is 4.2 mm ahead of and 186.6 mm above the vehicle CoM (as_published)
    if variant == "as_published":
        np.testing.assert_allclose(offset[[0, 2]], [-0.0042, -0.1866], atol=1e-4)
