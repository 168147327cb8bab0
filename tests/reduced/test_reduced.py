"""Reduced mode (rigid-track body model): mass, equilibrium, kinematics, law identity, numerics, errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from bunker.columns import SIGNAL_COLUMNS
from bunker.forces.closed_form import kinematic_turn
from bunker.reduced import belt as bt
from bunker.reduced import model as rm
from bunker.reduced import run_reduced
from bunker.sim.inputs import SprocketInput
from bunker.sim.run import SimulationError
from bunker.spec import SpecError, load_setup

G = 9.80665
LAYOUT = ["reduced.belt_path=layout"]


def _speeds(t_end: float, right: float, left: float, t_on: float = 0.5) -> SprocketInput:
    """Rest until t_on, then constant sprocket speeds [rad/s]."""
    t = np.array([0.0, t_on, t_on, t_end + 1.0])
    return SprocketInput(
        "commanded",
        f"test {right}/{left} rad/s",
        t,
        np.array([0.0, 0.0, right, right]),
        np.array([0.0, 0.0, left, left]),
    )


def _run(t_end, right=0.0, left=0.0, experiment="fig15", overrides=LAYOUT, **kw):
    setup = load_setup(experiment, overrides=list(overrides))
    return run_reduced(setup, None, "commanded", t_end, sprocket_input=_speeds(t_end, right, left), **kw)


def test_lumped_body_has_the_full_models_mass_and_centre_of_mass():
    for variant in ("as_published", "corrected"):
        v = load_setup("fig15", variant).vehicle
        rv = rm.lumped_vehicle(v)
        m, com = v.mass_properties()
        assert rv.mass == pytest.approx(m, rel=1e-12)
        assert np.allclose(rv.com, com, atol=1e-12)
        eig = np.linalg.eigvalsh(rv.inertia)
        assert np.all(eig > 0)
        assert np.allclose(rv.inertia, rv.inertia.T)
        # principal moments of a real body obey the triangle inequality
        assert eig[0] + eig[1] >= eig[2]
    assert load_setup("fig15").vehicle.mass_properties()[0] == pytest.approx(181.1826, abs=1e-4)


def test_belt_pitch_radius_is_the_firmware_wheel_radius():
    setup = load_setup("fig15")
    rv = rm.lumped_vehicle(setup.vehicle)
    # closed form of the chain's pitch radius vs the independent firmware value r_k = 0.0866 m
    assert rv.pitch_radius == pytest.approx(setup.experiment.commanded.wheel_radius, rel=3e-3)
    assert rv.pitch_radius > 0.08  # larger than the sprocket itself (joints at mid-thickness)
    assert rv.belt_sign == -1.0  # forward drive moves the lower run backwards (its slots point +x)


def test_the_element_law_is_the_full_models():
    """The reduced loop calls the full model's per-element contact (inlined, the same source)."""
    from bunker.conventions import M_AUTHORS
    from bunker.forces import terrain_contact as tc
    from bunker.forces import track_element as te
    from bunker.model import adapter as ad
    from bunker.reduced.run import _consts

    setup = load_setup("fig20")
    P = _consts(setup, rm.lumped_vehicle(setup.vehicle))
    assert rm._element_contact is te.element_contact_inline
    consts = ad._effective_consts(P.law, 5e-3)
    rng = np.random.default_rng(3)
    n_contact = 0
    for trial in range(40):
        e = trial % 80
        a = rng.normal(size=3) * 0.05
        c, s = math.cos(a[1]), math.sin(a[1])
        Ae = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.array(
            [[math.cos(a[2]), -math.sin(a[2]), 0], [math.sin(a[2]), math.cos(a[2]), 0], [0, 0, 1]]
        )
        qe = np.zeros(7)
        qe[:3] = [rng.uniform(-1, 1), rng.uniform(-1, 1), 0.006 + rng.uniform(-0.012, 0.004)]
        qte = np.zeros(7)
        qte[:3] = rng.normal(size=3) * 0.2
        motion = te.ElementMotion(qe, qte, Ae, Ae @ M_AUTHORS, rng.normal(size=3) * 0.5)
        committed = te.PointStates(*(rng.uniform(0, 1e-3, (1, 4)) for _ in range(7)))
        delayed = tc.DelayedState(committed.sinkage, committed.deflection)
        outs = []
        for fn in (te.element_contact, rm._element_contact):
            trial_states = te.point_states(1)
            work = te.element_work()
            load = fn(motion, P.track, e, consts, 5e-3, committed, delayed, 0, trial_states, work)
            outs.append((load, trial_states))
        assert outs[0][0] == outs[1][0]  # bit-identical load (in_contact, force, torque, origin)
        for x, y in zip(outs[0][1], outs[1][1], strict=True):
            assert np.array_equal(x, y)
        n_contact += bool(outs[0][0].in_contact)
    assert 5 < n_contact < 40  # both branches exercised


def test_far_elements_skip_the_frame_but_keep_their_velocities():
    """The belt loop's quick rejection (:func:`bunker.forces.track_element.far_above`, before the
    element's frame is built) gives the loads and trial states of sending every element through the
    per-element contact: the same loads, the same states, the points' velocities to rounding."""
    from bunker.forces import track_element as te
    from bunker.reduced.run import _consts

    setup = load_setup("fig20")
    rv = rm.lumped_vehicle(setup.vehicle)
    P = _consts(setup, rv)
    ne = setup.vehicle.track.n
    never_far = P._replace(track=P.track._replace(element=P.track.element._replace(far_height=1e9)))
    rng = np.random.default_rng(11)
    for _ in range(3):
        a = rng.normal(size=3) * 0.03
        R = np.array([[1, 0, 0], [0, math.cos(a[0]), -math.sin(a[0])], [0, math.sin(a[0]), math.cos(a[0])]])
        R = R @ np.array(
            [[math.cos(a[1]), 0, math.sin(a[1])], [0, 1, 0], [-math.sin(a[1]), 0, math.cos(a[1])]]
        )
        # the lower run of the layout path (lowest slot) 5 mm into the ground
        low = float(np.min(rv.slot_p[:, :, 2]))
        r = R @ rv.com + np.array([0.3, -0.2, -low - 0.005])
        nu = np.concatenate([rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.5])
        step = rm.Step(2e-3, nu.copy(), r, R, rng.uniform(-0.5, 0.5, 2), rng.normal(size=2) * 0.4)
        committed = te.PointStates(*(rng.uniform(0, 1e-3, (2 * ne, 4)) for _ in range(7)))
        outs = []
        for model in (P, never_far):
            trial = te.point_states(2 * ne)
            sc = rm.scratch()
            for s in range(2):
                rm._loads_track(s, r, R, nu, step, model, committed, trial, sc[s])
            outs.append((trial, [(x.Fp.copy(), x.Tp.copy()) for x in sc]))
        (quick, loads_q), (asked, loads_a) = outs
        in_contact = np.any(asked.pressure > 0, axis=1)
        assert 10 < in_contact.sum() < ne  # the lower runs touch, the upper runs are far
        slot_z = (r - R @ rv.com)[2] + rv.slot_p @ R[2]  # world height of the slots [m]
        assert np.sum(slot_z > P.track.element.far_height + 0.02) > 20  # quick rejection exercised
        for (fq, tq), (fa, ta) in zip(loads_q, loads_a, strict=True):
            assert np.any(fq != 0)
            np.testing.assert_array_equal(fq, fa)
            np.testing.assert_array_equal(tq, ta)
        for name in ("shear_x", "shear_z", "sinkage", "deflection", "pressure"):
            np.testing.assert_array_equal(getattr(quick, name), getattr(asked, name))
        assert np.all(asked.vel_x != 0)
        np.testing.assert_allclose(quick.vel_x, asked.vel_x, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(quick.vel_z, asked.vel_z, rtol=1e-11, atol=1e-13)


def test_rest_on_the_rigid_floor_is_a_static_equilibrium():
    res = _run(
        1.5, overrides=[*LAYOUT, *_NEWTON_TIGHT]
    )  # the equilibrium of the model, not of a loose Newton
    s = res.signals
    last = s.iloc[-1]
    # contact forces carry the weight: the specific force is g, upwards (the body tilts by < 1 mrad)
    f = np.array([last.imu_ax, last.imu_ay, last.imu_az])
    assert np.linalg.norm(f) == pytest.approx(G, rel=1e-5)
    assert last.imu_az == pytest.approx(G, rel=1e-5)
    assert abs(last.v_forward) < 1e-4 and abs(last.yaw_rate) < 1e-5
    assert abs(s.z.iloc[-1] - s.z.iloc[-10]) < 1e-6
    assert res.info["total_mass_kg"] == pytest.approx(181.1826, abs=1e-4)
    assert res.info["model"] == "reduced"
    assert list(s.columns) == list(SIGNAL_COLUMNS)


def test_straight_driving_matches_skid_steer_kinematics():
    w = 6.0
    res = _run(4.0, w, w)
    s = res.signals[res.signals.t > 3.0]
    rv = rm.lumped_vehicle(load_setup("fig15").vehicle)
    # the lower run's material speed: belt rate x the joint spacing there (slots nearest the ground)
    low = np.argsort(rv.slot_p[0, :, 2])[:10]
    spacing = float(np.mean(np.linalg.norm(rv.slot_d[0, low], axis=1)))
    v_kin = w * rv.sprocket_radius * spacing / load_setup("fig15").vehicle.track.element_length
    assert v_kin == pytest.approx(w * rv.pitch_radius, rel=5e-3)
    v = float(s.v_forward.mean())
    slip = 1 - v / v_kin
    # no load to pull on the rigid floor: the speed is the belt speed within the chordal effects at the
    # ends of the contact patch (-0.1 %) and the little slip the Janosi law needs
    assert -5e-3 < slip < 0.03, slip
    assert abs(float(s.yaw_rate.mean())) < 1e-3
    assert abs(float(s.sprocket_right.mean()) - w) < 1e-9


def test_turning_is_left_for_a_faster_right_track_and_slower_than_kinematic():
    setup = load_setup("fig15", overrides=LAYOUT)
    res = _run(5.0, 8.0, 2.0)
    s = res.signals[res.signals.t > 4.0]
    rv = rm.lumped_vehicle(setup.vehicle)
    B = setup.vehicle.chassis.track_gauge  # distance of the track planes (0.574 m)
    _, yaw_kin, _ = kinematic_turn(8.0, 2.0, rv.pitch_radius, B)  # no-slip skid-steer kinematics
    yr = float(s.yaw_rate.mean())
    assert 0.3 * yaw_kin < yr < yaw_kin  # skid steering slips
    assert float(s.v_forward.mean()) == pytest.approx(5.0 * rv.pitch_radius, rel=0.02)  # mean belt speed


_NEWTON_TIGHT = ["reduced.newton.tolerance_velocity_m_s=1e-7", "reduced.newton.tolerance_angular_rad_s=1e-7"]


def _fixed(h):
    """Fixed step h with Newton converged to 1e-7."""
    return [*LAYOUT, f"reduced.step_size_s={h}", f"reduced.min_step_size_s={h}", *_NEWTON_TIGHT]  # fmt: skip


def test_first_order_convergence_in_step_size():
    finals = {}
    for h in (5e-3, 2.5e-3, 1.25e-3):
        res = _run(3.0, 8.0, 3.0, overrides=_fixed(h))
        assert res.info["steps"] == round(3.0 / h) and res.info["rejected_steps"] == 0
        finals[h] = float(res.signals.yaw.iloc[-1])
    e1 = abs(finals[5e-3] - finals[1.25e-3])
    e2 = abs(finals[2.5e-3] - finals[1.25e-3])
    assert e2 < e1
    assert e1 < 0.05  # a 5 ms step is within a few hundredths of a radian after 2.5 s of turning


def test_variable_step_follows_the_error_tolerance():
    """A tighter error tolerance takes smaller steps (rejecting some) and lands closer to the converged
    solution; the loose production tolerance keeps the largest step on steady turning."""
    start = ["experiment.initial_state=layout"]  # one start for all (each setting has its own settled one)
    ref = float(_run(3.0, 8.0, 3.0, overrides=[*_fixed(1.25e-3), *start]).signals.yaw.iloc[-1])
    out = {}
    for tol in (0.1, 3e-3):
        ov = [
            *LAYOUT,
            *start,
            f"reduced.error_tolerance.velocity_m_s={tol}",
            f"reduced.error_tolerance.angular_rad_s={tol}",
        ]
        out[tol] = _run(3.0, 8.0, 3.0, overrides=ov)
    loose, tight = out[0.1].info, out[3e-3].info
    assert tight["rejected_steps"] > 0 and tight["steps"] > loose["steps"]
    assert 1.25e-3 <= tight["mean_step_size_s"] < loose["mean_step_size_s"] <= 1e-2
    err = {tol: abs(float(r.signals.yaw.iloc[-1]) - ref) for tol, r in out.items()}
    assert err[3e-3] < err[0.1] < 0.05
    # outputs stay on the output grid whatever the steps
    for r in out.values():
        assert np.allclose(np.diff(r.signals.t), 0.02)


def test_runs_are_reproducible():
    a = _run(2.0, 5.0, 3.0).signals
    b = _run(2.0, 5.0, 3.0).signals
    assert a.equals(b)


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match=r"reduced/default.yaml.*min_step_size_s = 0.000625.*rate delay"):
        _run(0.1, overrides=[*LAYOUT, "reduced.min_step_size_s=6.25e-4"])
    with pytest.raises(
        SpecError, match=r"min_step_size_s = 0.003 must be step_size_s = 0.01 divided by a power"
    ):
        load_setup("fig15", overrides=["reduced.min_step_size_s=3e-3"])
    with pytest.raises(SpecError, match=r"error_tolerance.velocity_m_s"):
        load_setup("fig15", overrides=["reduced.error_tolerance.velocity_m_s=-1"])
    with pytest.raises(ValueError, match=r"step_size_s = 0.003 must divide the output interval 0.02"):
        _run(0.1, overrides=[*LAYOUT, "reduced.step_size_s=3e-3", "reduced.min_step_size_s=3e-3"])
    with pytest.raises(SpecError, match=r"newton.foo.*valid: broyden"):
        load_setup("fig15", overrides=["reduced.newton.foo=1"])
    with pytest.raises(SpecError, match=r"belt_path"):
        load_setup("fig15", overrides=["reduced.belt_path=rigid"])


def test_newton_failure_raises_with_the_time_reached():
    ov = [*LAYOUT, "reduced.newton.max_iterations=1", "reduced.newton.tolerance_velocity_m_s=1e-9"]
    with pytest.raises(SimulationError, match=r"fig15 \(reduced model\): Newton did not converge at t = "):
        _run(1.0, overrides=ov)


@pytest.fixture(scope="module")
def settled(tmp_path_factory):
    """One settled belt path (a 1 s full-model run at rest), written to a temporary file."""
    setup = load_setup("fig15")
    f = tmp_path_factory.mktemp("belt") / "belt.npz"
    path = bt.belt_path(setup, f)
    return setup, f, path


def test_settled_belt_path_is_the_loaded_track(settled):
    setup, f, path = settled
    lay = bt.layout_path(setup.vehicle)
    assert path.source == str(f) and f.is_file()
    assert path.p.shape == lay.p.shape
    # the chassis sinks onto its springs, and under load the lower run lies on the floor from the
    # sprocket to the front idler (x = -0.37 ... 0.31 m), where the layout's rear part is lifted by 2 cm
    assert path.dz < 0
    pw = path.p[0] @ path.R_rel.T  # in the chassis axes at rest (level floor)
    run_ = (pw[:, 0] > -0.37) & (pw[:, 0] < 0.31) & (pw[:, 2] < 0)
    assert run_.sum() >= 24
    assert np.ptp(pw[run_, 2]) < 4e-3
    lw = lay.p[0]
    lrun = (lw[:, 0] > -0.37) & (lw[:, 0] < 0.31) & (lw[:, 2] < 0)
    assert np.ptp(lw[lrun, 2]) > 0.015
    # both sides identical (the same geometry) and the elements keep their pitch
    assert np.allclose(path.p[0, :, [0, 2]], path.p[1, :, [0, 2]], atol=1e-6)
    d = np.linalg.norm(np.roll(path.p[0], -1, 0) - path.p[0], axis=1)
    assert np.allclose(d, setup.vehicle.track.element_length, rtol=0.02)


def test_settled_belt_path_file_is_reused_and_checked(settled, monkeypatch, tmp_path):
    setup, f, path = settled

    def no_settle(*a, **k):
        raise AssertionError("settled again although the file matches")

    monkeypatch.setattr(bt, "settle", no_settle)
    again = bt.belt_path(setup, f)
    assert np.array_equal(again.p, path.p) and again.dz == path.dz
    # a different vehicle (override) has a different key: it must settle again
    other = load_setup("fig15", overrides=["vehicle.chassis.mass_kg=120"])
    assert bt.cache_key(other, 1.0) != bt.cache_key(setup, 1.0)
    with pytest.raises(AssertionError, match="settled again"):
        bt.belt_path(other, f)
    bad = tmp_path / "bad.npz"
    np.savez(bad, p=np.zeros((2, 3, 3)), th=np.zeros((2, 3)), dz=np.array(0.0), R_rel=np.eye(3))
    with pytest.raises(ValueError, match=r"bad.npz: p has shape \(2, 3, 3\)"):
        bt.load(bad, setup.vehicle)
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        bt.load(tmp_path / "missing.npz", setup.vehicle)


def test_reduced_run_with_the_settled_path_turns(settled):
    setup, f, _ = settled
    res = run_reduced(setup, None, "commanded", 3.0, belt_file=f, sprocket_input=_speeds(3.0, 8.0, 2.0))
    assert res.info["belt_path"] == str(f)
    s = res.signals[res.signals.t > 2.5]
    assert float(s.yaw_rate.mean()) > 0.2
    i = res.info
    assert i["retried_steps"] >= 0 and 300 <= i["steps"] <= 2400  # steps of 10 ... 1.25 ms
    assert i["mean_step_size_s"] == pytest.approx(3.0 / i["steps"])


def test_cli_simulate_reduced(tmp_path):
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "bunker.cli", "simulate", "fig15", "--model", "reduced", "--stop-time", "1",
           "--input", "commanded", "--set", "reduced.belt_path=layout", "--out", str(out)]  # fmt: skip
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    assert "(reduced)" in p.stdout and "x real time" in p.stdout
    info = json.loads((out / "run.json").read_text())
    assert info["model"] == "reduced" and 100 <= info["steps"] <= 800  # steps of 10 ... 1.25 ms
    assert (out / "signals.csv").read_text().splitlines()[0].split(",") == list(SIGNAL_COLUMNS)
    p = subprocess.run([*cmd, "--scene"], capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    # the scene goes through the same viewer path as the full model's
    from bunker.spec import load_terrain
    from bunker.viz.from_result import load_scene_npz, scene_trajectory
    from bunker.viz.rerun_log import write_rrd

    scene = load_scene_npz(out / "scene.npz")
    setup = load_setup("fig15", overrides=LAYOUT)
    traj = scene_trajectory(scene, setup.vehicle, load_terrain("linoleum"))
    assert scene["elements_pos"]["left"].shape == (51, 80, 3)
    assert scene["rollers_quat_xyzw"]["right"].shape == (51, len(setup.vehicle.rollers), 4)
    rrd = write_rrd(tmp_path / "r.rrd", "fig15", pd.read_csv(out / "signals.csv"), traj)
    assert rrd.stat().st_size > 10_000


def test_driving_over_a_grid_terrain_mound():
    """The 0.1 m mound of params/terrain/hill.yaml (bicubic grid, sandy loam): the body rises over it,
    pitches nose-up then nose-down, comes back to the level and keeps straight (symmetric mound)."""
    import dataclasses

    from bunker.spec import load_terrain

    setup = load_setup("fig15", overrides=LAYOUT)
    rp = np.array(setup.experiment.start_rp, float)
    rp[:2] = (0.5, 0.0)
    exp = dataclasses.replace(setup.experiment, start_rp=rp, yaw=0.0)
    setup = dataclasses.replace(setup, terrain=load_terrain("hill"), experiment=exp)
    s = run_reduced(setup, None, "commanded", 10.0, sprocket_input=_speeds(10.0, 8.0, 8.0)).signals
    z0 = float(s.z.iloc[0])
    crest = s[(s.x > 2.5) & (s.x < 3.1)]
    assert float(crest.z.max()) - z0 > 0.05
    assert float(s.pitch.min()) < -0.05 and float(s.pitch.max()) > 0.04
    after = s[s.x > 6.0]
    assert len(after) > 10 and abs(float(after.z.iloc[-1]) - z0) < 5e-3
    assert abs(float(s.y.iloc[-1])) < 0.02 and abs(float(s.yaw.iloc[-1])) < 0.02


def test_belt_cache_key_is_memoised_until_a_file_changes(monkeypatch):
    import bunker.spec as spec

    setup = load_setup("fig15")
    bt._KEYS.clear()
    calls = []
    real = spec.experiment_files
    monkeypatch.setattr(spec, "experiment_files", lambda *a, **k: calls.append(a) or real(*a, **k))
    k1 = bt.cache_key(setup, 1.0)
    k2 = bt.cache_key(setup, 1.0)
    assert k1 == k2 and len(calls) == 1  # the second key without parsing the parameter files
    assert bt.cache_key(setup, 0.5) != k1 and len(calls) == 2  # another settling time: another key
    # a vehicle file that changed (its stamp no longer matches) is read again
    memo = next(m for m in bt._KEYS if m[2] == 1.0)
    stamps, key = bt._KEYS[memo]
    bt._KEYS[memo] = (((stamps[0][0], stamps[0][1] - 1, stamps[0][2]), *stamps[1:]), key)
    assert bt.cache_key(setup, 1.0) == k1 and len(calls) == 3


def _plan_from(t0: float) -> SprocketInput:
    """One absolute plan (rest until 0.5 s, then 8 / 3 rad/s), with its times counted from t0."""
    t = np.array([0.0, 0.5, 0.5, 100.0]) - t0
    return SprocketInput("commanded", "plan", t, np.array([0, 0, 8.0, 8.0]), np.array([0, 0, 3.0, 3.0]))


def test_a_run_continued_from_its_state_is_the_same_run():
    """Receding horizon: 0-2 s, then 2-4 s from the returned state, equals one 0-4 s run (same steps,
    states to rounding), and the signals' time continues."""
    from bunker.reduced import ReducedState

    setup = load_setup("fig20", overrides=LAYOUT)
    one = run_reduced(setup, stop_time=4.0, sprocket_input=_plan_from(0.0))
    a = run_reduced(setup, stop_time=2.0, sprocket_input=_plan_from(0.0))
    assert isinstance(a.state, ReducedState) and a.state.t == pytest.approx(2.0)
    b = run_reduced(setup, stop_time=2.0, sprocket_input=_plan_from(2.0), initial_state=a.state)
    assert b.signals.t.iloc[0] == pytest.approx(2.0) and b.signals.t.iloc[-1] == pytest.approx(4.0)
    assert b.info["start_time_s"] == pytest.approx(2.0)
    assert a.info["steps"] + b.info["steps"] == one.info["steps"]
    end1, endb = one.signals.iloc[-1], b.signals.iloc[-1]
    for c in ("x", "y", "z", "v_forward", "yaw_rate", "sinkage_grouser13_left"):
        assert endb[c] == pytest.approx(end1[c], abs=1e-9)
    assert endb.yaw == pytest.approx(end1.yaw, abs=1e-9)  # the unwrapped yaw goes on (no 2 pi jump)
    np.testing.assert_allclose(b.state.r, one.state.r, atol=1e-9)
    for x, y in zip(b.state.contact, one.state.contact, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-9)
    # the state at rest differs from a fresh start: continuing is not restarting
    fresh = run_reduced(setup, stop_time=2.0, sprocket_input=_plan_from(2.0))
    assert abs(float(fresh.signals.x.iloc[-1]) - float(endb.x)) > 0.1


def test_bad_initial_states_are_named():
    import dataclasses

    setup = load_setup("fig15", overrides=LAYOUT)
    st = _run(0.2).state
    with pytest.raises(ValueError, match=r"initial_state belongs to another setup"):
        run_reduced(load_setup("fig20", overrides=LAYOUT), stop_time=0.1, initial_state=st)
    bad = dataclasses.replace(st, nu=np.array([0.0, np.nan, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match=r"initial_state.nu: expected finite values of shape \(6,\)"):
        run_reduced(setup, stop_time=0.1, initial_state=bad)
    with pytest.raises(ValueError, match=r"initial_state.contact: expected six \(160, 4\) arrays"):
        run_reduced(setup, stop_time=0.1, initial_state=dataclasses.replace(st, contact=st.contact[:5]))
    with pytest.raises(TypeError, match="initial_state must be a ReducedState"):
        run_reduced(setup, stop_time=0.1, initial_state={"t": 0.0})


def test_scene_elements_ride_the_belt_and_rest_on_the_ground():
    """Driving straight: the elements of the lower run stand still on the floor (skid-steer slip aside)
    while the chassis moves, they are where the belt path puts them, and the rollers turn."""
    res = _run(2.0, 8.0, 8.0, record_scene=True)
    sc = res.scene
    t = sc["t"]
    assert np.allclose(t, res.signals.t)
    a, b = np.searchsorted(t, 1.5), np.searchsorted(t, 1.7)
    chassis_dx = np.linalg.norm(sc["chassis_pos"][b] - sc["chassis_pos"][a])
    assert chassis_dx > 0.08
    for side in ("left", "right"):
        pos = sc["elements_pos"][side]
        low = pos[a, :, 2] < np.min(pos[a, :, 2]) + 0.01  # the lower run at t = 1.5 s
        low &= pos[b, :, 2] < np.min(pos[b, :, 2]) + 0.01  # and still there at 1.7 s
        assert low.sum() >= 10
        moved = np.linalg.norm(pos[b, low] - pos[a, low], axis=1)
        assert np.median(moved) < 0.1 * chassis_dx
        # consecutive elements are one pitch apart, as on the belt
        d = np.linalg.norm(np.diff(pos[b], axis=0), axis=1)
        assert np.allclose(d, load_setup("fig15").vehicle.track.element_length, rtol=0.05)
        q = sc["rollers_quat_xyzw"][side]
        assert np.linalg.norm(q[b] - q[a]) > 0.1  # the rollers turn with the belt


def test_step_halvings_are_counted_by_cause():
    """Newton failures and slow Newton steps halve the step; run.json counts them apart."""
    info = _run(2.0, 8.0, 3.0, overrides=[*LAYOUT, "reduced.newton.iterations_before_refresh=1"]).info
    # a matrix refresh after every iteration makes both causes occur on this turn
    assert info["halved_after_newton_failure"] > 0 and info["halved_after_slow_newton"] > 0
    total = info["halved_after_newton_failure"] + info["halved_after_slow_newton"] + info["rejected_steps"]
    # the levels balance: halvings minus doublings is the number of levels below the largest step at the
    # end, between 0 and 3 (10 ms down to 1.25 ms)
    assert 0 <= total - info["doubled_steps"] <= 3


def test_the_element_loop_is_compiled_without_reference_counting():
    """``_loads_track`` runs with numba's reference counting off (``_nrt=False``): with it on, the atomic
    updates for the arrays taken out of the bundles per element doubled the residual's cost (78 against
    31 us on fig15). numba refuses an allocation there, so an edit that needs one fails to compile rather
    than silently slowing the loop down."""
    from bunker.model import adapter as ad

    assert rm._loads_track.targetoptions.get("_nrt") is False
    # the full model's loops over the same per-element contact, and the callable contact itself
    for fn in (ad._force_loops, ad._jacobian_loops, ad._element_terrain, ad._pair, ad._pair_core):
        assert fn.targetoptions.get("_nrt") is False, fn.__name__
