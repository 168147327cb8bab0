"""Element counts other than 80 (issue 14, item 3; docs/model.md §6.7): the same belt, finer."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.model.describe import describe
from bunker.sim.run import run, sinkage_element
from bunker.spec import SpecError, load_setup, load_vehicle
from bunker.spec.vehicle import element_at_arc, equivalent_element

COUNTS = (80, 100, 120)


@pytest.mark.parametrize("n", COUNTS)
def test_grousers_are_laid_at_their_pitch(n):
    t = load_vehicle(overrides=[("track.n_elements", n)]).track
    assert t.n == n and t.element_length == pytest.approx(2.2268 / n)
    assert t.grouser_lg.sum() == pytest.approx(38 * 0.0146)  # every grouser once, whole or in two pieces
    whole = t.grouser_fr & t.grouser_fl
    assert int(whole.sum()) + int((t.grouser_has & ~whole).sum()) // 2 == 38
    # the centre of grouser k is at arc length 0.0586 (k - 1), whatever the count
    le = t.element_length
    whole_c = [i * le + t.grouser_cm2[i] for i in np.flatnonzero(whole)]
    first = np.flatnonzero(t.grouser_fl & ~t.grouser_fr)  # a split grouser's first piece ends the element
    split_c = [i * le + (le - t.grouser_lg[i]) + 0.0146 / 2 for i in first]
    assert len(first) == int((t.grouser_has & ~whole).sum()) // 2
    s = np.sort(np.mod(np.array(whole_c + split_c) + 1e-6, 2.2268) - 1e-6)
    np.testing.assert_allclose(s, 0.0586 * np.arange(38), atol=1e-9)


def test_per_length_properties_are_kept():
    """Bushing stiffness E A / l_e and element mass M / n: the chain of n elements is the same belt."""
    tracks = {n: load_vehicle("corrected", overrides=[("track.n_elements", n)]).track for n in COUNTS}
    for t in tracks.values():
        np.testing.assert_allclose(
            t.bushing_stiffness * t.element_length, tracks[80].bushing_stiffness * tracks[80].element_length
        )
        assert t.element_mass.sum() == pytest.approx(tracks[80].element_mass.sum(), abs=1e-12)  # 7.5 kg
        assert t.element_mass.sum() == pytest.approx(6.2517 + 38 * 0.03285)


@pytest.mark.parametrize(("variant", "n", "mass"), [("corrected", 120, 180.0), ("as_published", 120, None)])
def test_built_model_at_120_elements(variant, n, mass):
    s = load_setup("fig15", variant, overrides=[f"vehicle.track.n_elements={n}"])
    d = describe(s.vehicle, s.terrain, s.experiment.start_rp, s.experiment.yaw)
    assert d["bodies"] == 1 + 2 * (6 + 8 + n) and d["bushings"] == 2 * n
    assert d["dof"] == 6 + 2 * (6 + 8 + 6 * n)
    spec_mass, _ = s.vehicle.mass_properties()
    assert d["total_mass_kg"] == pytest.approx(spec_mass, abs=1e-6)
    if mass is not None:
        assert d["total_mass_kg"] == pytest.approx(mass, abs=1e-6)
    else:  # as_published: every piece of a split grouser carries a whole grouser (docs/model.md §5)
        t = s.vehicle.track
        split = int((t.grouser_has & ~(t.grouser_fr & t.grouser_fl)).sum())
        assert split == 60
        assert d["total_mass_kg"] == pytest.approx(180.0 + 2 * (split // 2) * 0.03285, abs=1e-6)


def test_120_elements_settle_like_80():
    """From the layout on flat linoleum, the chassis after 0.4 s stands as with 80 elements."""
    last = {}
    for n in (80, 120):
        over = [f"vehicle.track.n_elements={n}", "experiment.initial_state=layout"]
        res = run(load_setup("fig15", "corrected", overrides=over), None, "commanded", stop_time=0.4)
        last[n] = res.signals.iloc[-1]
        # run.json says which element the sinkage columns come from (experiment element 12 of 80)
        assert res.info["sinkage_sensor"] == {
            "experiment_element": 12,
            "layout_elements": 80,
            "element": {80: 12, 120: 18}[n],
            "n_elements": n,
        }
    assert abs(last[120].z - last[80].z) < 1.5e-3  # m
    assert abs(last[120].pitch - last[80].pitch) < 5e-3  # rad
    assert abs(last[120].x - last[80].x) < 2e-3  # m


def test_element_at_arc_and_equivalent_element():
    assert element_at_arc(80, 2.2268, 0.0) == 0
    assert element_at_arc(80, 2.2268, 2.2268 / 80) == 1  # a span includes its start
    assert element_at_arc(80, 2.2268, -1e-6) == 79  # wrapped
    assert element_at_arc(120, 2.2268, 0.0586 * 6) == 18
    t80 = load_vehicle().track
    assert [equivalent_element(t80, i, 80) for i in range(80)] == list(range(80))
    # the experiments' sensor (element 13, grouser 7 at 0.3516 m) follows its grouser to 100 and 120
    for n, expected in ((100, 15), (120, 18)):
        tn = load_vehicle(overrides=[("track.n_elements", n)]).track
        i = equivalent_element(t80, 12, n)
        assert i == expected and tn.grouser_has[i]
        assert i * tn.element_length <= 0.0586 * 6 < (i + 1) * tn.element_length
    with pytest.raises(SpecError, match="80-element track"):
        equivalent_element(t80, 80, 120)


def test_run_maps_the_sensor_element_of_the_published_layout():
    """``sinkage_sensor_element`` counts on the published 80 elements: at another count the run records
    the element at the same arc position (the same grouser); at 80 the index itself."""
    t80 = load_vehicle().track
    for i in (0, 12, 40, 79):
        assert sinkage_element(load_setup("fig21", overrides=[f"experiment.sinkage_sensor_element={i}"])) == i
    for n in (100, 120):
        for i in (0, 5, 12, 41, 79):
            over = [f"vehicle.track.n_elements={n}", f"experiment.sinkage_sensor_element={i}"]
            setup = load_setup("fig21", overrides=over)
            j = sinkage_element(setup)
            assert j == equivalent_element(t80, i, n)
            tn = setup.vehicle.track
            # the centre of element i's grouser piece (or of the element) lies in element j's span
            s = i * t80.element_length + (
                t80.grouser_cm2[i] if t80.grouser_has[i] else t80.element_length / 2
            )
            assert j * tn.element_length <= s < (j + 1) * tn.element_length
            assert bool(tn.grouser_has[j]) == bool(t80.grouser_has[i])
    assert sinkage_element(load_setup("fig21", overrides=["vehicle.track.n_elements=120"])) == 18
    # the index is checked against the published layout, not the simulated count
    over = ["vehicle.track.n_elements=120", "experiment.sinkage_sensor_element=100"]
    with pytest.raises(SpecError, match="sinkage_sensor_element = 100 is not an element of the 80-element"):
        sinkage_element(load_setup("fig21", overrides=over))
