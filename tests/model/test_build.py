"""The built Exudyn model: mass, centre of mass, topology, and the massless-link decision."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.model.describe import describe
from bunker.sim.run import run
from bunker.spec import load_setup, load_vehicle


@pytest.mark.parametrize(("variant", "mass"), [("as_published", 181.1826), ("corrected", 180.0)])
def test_built_mass_and_com_match_spec(variant, mass):
    s = load_setup("fig15", variant)
    d = describe(s.vehicle, s.terrain, s.experiment.start_rp, s.experiment.yaw)
    assert d["total_mass_kg"] == pytest.approx(mass, abs=1e-4)
    _, com_spec = s.vehicle.mass_properties()
    np.testing.assert_allclose(d["center_of_mass_chassis_m"], com_spec, atol=2e-6)
    # 1 chassis + 2 x (6 links + 8 rollers + 80 elements); 2 x 14 revolute joints; 2 x 80 bushings
    assert d["bodies"] == 189 and d["revolute_joints"] == 28 and d["bushings"] == 160
    # docs/model.md §5: 6 + 2 x (6 + 8 + 80 * 6) = 994 mechanical DOF
    assert d["dof"] == 994


def test_element_count_is_configurable_in_the_spec():
    v = load_vehicle()
    assert v.track.n == 80
    assert v.track.element_length == pytest.approx(2.2268 / 80)


def test_massless_link_stand_in_mass_is_negligible():
    """Stand-in masses of 10 g vs 2 g for the massless links: the settled chassis state is the same."""
    res = {}
    for m in (0.01, 0.002):
        over = [
            f"vehicle.suspension.massless_links.mass_kg={m}",
            "vehicle.suspension.massless_links.inertia_kgm2=1e-6",
            "experiment.initial_state=layout",  # the settling itself is compared (no pre-roll)
        ]
        res[m] = run(load_setup("fig15", overrides=over), None, "commanded", stop_time=0.6).signals
    a, b = res[0.01].iloc[-1], res[0.002].iloc[-1]
    assert abs(a.z - b.z) < 2e-5  # m
    assert abs(a.pitch - b.pitch) < 2e-4  # rad
    assert abs(a.x - b.x) < 2e-4
