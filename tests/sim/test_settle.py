"""Settled start of the full model (bunker.sim.settle, docs/model.md §11.1): at rest from t = 0, at the
experiment's start pose, reported in run.json, cached once per vehicle / terrain / pose / solver."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bunker.sim import settle
from bunker.sim.run import run
from bunker.spec import load_setup

G = 9.80665


@pytest.fixture(scope="module")
def fig15():
    """fig15 with zero input (its commanded input is zero until 4.6 s) from the settled start."""
    setup = load_setup("fig15")
    return setup, run(setup, None, "commanded", stop_time=0.6)


def _at_rest(signals, window: float = 0.5) -> tuple[float, float]:
    """Largest RP speed (3D, the vertical from z) and largest | |specific force| - g | over the window."""
    t = signals.t.to_numpy()
    vz = np.gradient(signals.z.to_numpy(), t)
    w = t <= window + 1e-9
    v = np.sqrt(signals.vx.to_numpy() ** 2 + signals.vy.to_numpy() ** 2 + vz**2)[w]
    f = np.linalg.norm(signals[["imu_ax", "imu_ay", "imu_az"]].to_numpy(), axis=1)[w]
    return float(v.max()), float(np.abs(f - G).max())


def test_fig15_starts_at_rest(fig15):
    """The issue's acceptance: |v| < 1 mm/s and |imu_a - g| < 0.05 m/s^2 over the first 0.5 s."""
    setup, res = fig15
    v, da = _at_rest(res.signals)
    assert v < 1e-3 and da < 0.05
    assert res.signals.speed[res.signals.t <= 0.5].max() < 1e-3


def test_start_pose_is_the_experiments(fig15):
    """The pre-roll's creep (about 13 mm back while the vehicle drops) is moved back: x, y and yaw at
    t = 0 are the experiment's; height and pitch are the settled ones."""
    setup, res = fig15
    first = res.signals.iloc[0]
    exp = setup.experiment
    assert first.x == pytest.approx(exp.start_rp[0], abs=1e-9)
    assert first.y == pytest.approx(exp.start_rp[1], abs=1e-9)
    assert first.yaw == pytest.approx(exp.yaw, abs=1e-9)
    block = res.info["settled_start"]
    assert first.z == pytest.approx(block["chassis_height_m"], abs=1e-9)
    assert first.pitch == pytest.approx(block["pitch_rad"], abs=1e-9)
    assert 1e-3 < block["chassis_drop_m"] < 8e-3
    creep = block["creep_removed"]
    assert np.hypot(creep["x_m"], creep["y_m"]) > 1e-3  # there was creep to remove


def test_run_json_reports_the_settled_state(fig15):
    setup, res = fig15
    info = res.info
    assert info["initial_state"] == "settled"
    block = info["settled_start"]
    assert block["pre_roll_s"] == setup.solver.settle_time == 1.2
    names = [r.name for r in setup.vehicle.rollers]
    for side in ("left", "right"):
        loads = block["roller_loads_N"][side]
        assert list(loads) == names
        assert all(v > 50.0 for v in loads.values())  # every roller is loaded (track tension, weight)
        assert 0.0 < block["sinkage_m"][side] < 1e-4  # the rigid floor's small penetration
        assert block["max_sinkage_m"][side] >= block["sinkage_m"][side]
    fz = block["track_force_z_N"]["left"] + block["track_force_z_N"]["right"]
    assert fz == pytest.approx(info["total_mass_kg"] * G, rel=5e-3)  # the tracks carry the weight
    assert block["residual"]["speed_m_s"] < 1e-3
    assert block["cache"] in ("computed", "file", "memory") and block["cache_file"].endswith(".npz")


def test_the_cache_is_hit_and_keyed(fig15, monkeypatch):
    """A second start reads the state (no pre-roll: counted), and the key changes with what matters
    (vehicle, terrain, solver, start pose) but not with what does not (stop time, inputs)."""
    setup, res = fig15
    calls = []
    real = settle._pre_roll_full
    monkeypatch.setattr(settle, "_pre_roll_full", lambda s: calls.append(s) or real(s))
    monkeypatch.setattr(settle, "_MEMO", {})
    state, info = settle.full_settled_state(setup)
    assert calls == [] and info["cache"] == "file"
    state2, info2 = settle.full_settled_state(setup)
    assert calls == [] and info2["cache"] == "memory" and state2 is state
    key = settle.cache_key(setup, "full")
    same = ["experiment.stop_time_s=3", "experiment.inputs.commanded.V_m_s=[[0, 0], [1, 0.2]]"]
    assert settle.cache_key(load_setup("fig15", overrides=same), "full") == key
    for changed in (
        ["vehicle.chassis.mass_kg=120"],
        ["terrain.soil_inside=sandy_loam"],
        ["solver.settle_time_s=1.0"],
        ["solver.step_size_s=1e-3"],
        ["experiment.yaw_rad=0.3"],
        ["experiment.start_rp_m=[5.4, 0.45838, 2.0]"],
    ):
        assert settle.cache_key(load_setup("fig15", overrides=changed), "full") != key, changed
    assert settle.cache_key(load_setup("fig16"), "full") != key  # another start pose
    assert settle.cache_key(setup, "reduced") != key


def test_a_started_model_continues_the_pre_roll(fig15):
    """The first step continues the settled state: the first samples agree with the cached state (no
    jump in the sprocket angle, contact forces or position; the kernel's times start at 0)."""
    from bunker.model.build import set_model_state
    from bunker.sim.run import prepare

    setup, res = fig15
    state, _ = settle.full_settled_state(setup)
    built, *_ = prepare(setup, None, "commanded", 0.1)
    assert built.start["initial_state"] == "settled"
    assert built.kernel.state.committed_time[0] == 0.0
    np.testing.assert_array_equal(built.kernel.state.committed.sinkage, state.kernel["committed.sinkage"])
    # a state for another model is refused with its shapes
    bad = dataclasses.replace(state, ode2=state.ode2[:-1])
    with pytest.raises(ValueError, match=r"model state: ode2 has shape"):
        set_model_state(built, bad)
    # the start's contact forces are the settled ones (the first row of the signals is at rest)
    first = res.signals.iloc[0]
    assert first.track_force_left_z + first.track_force_right_z == pytest.approx(
        res.info["total_mass_kg"] * G, rel=5e-3
    )


def test_layout_start_is_the_old_start():
    """``initial_state: layout`` builds the model in its layout and sets nothing (the state before
    the settled start existed)."""
    from bunker.sim.run import prepare

    setup = load_setup("fig15", overrides=["experiment.initial_state=layout"])
    built, *_ = prepare(setup, None, "commanded", 0.1)
    assert built.start == {"initial_state": "layout"}
    import exudyn as exu

    q = np.asarray(built.mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
    assert np.all(q == 0.0)  # the reference (layout) configuration
    assert built.kernel.state.history.head_count[1] == 1


def test_rigs_keep_their_layout_start():
    """A model assembled by its caller (the rigs add items first) starts from the layout."""
    from bunker.sim.run import prepare

    built, *_ = prepare(load_setup("fig15"), None, "commanded", 0.1, assemble=False)
    built.mbs.Assemble()
    assert built.start == {"initial_state": "layout"}


def test_the_plant_starts_settled(fig15):
    """The plant's full model is prepared like a run: it starts from the same settled state."""
    from bunker.plant import Plant

    setup, res = fig15
    plant = Plant(setup, model="full")
    obs = plant.reset()
    assert plant._integ.model.start["initial_state"] == "settled"
    assert obs.truth["z"] == pytest.approx(float(res.signals.z.iloc[0]), abs=1e-12)
    assert obs.truth["x"] == pytest.approx(setup.experiment.start_rp[0], abs=1e-9)
