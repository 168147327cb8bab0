"""The plant (issue 12): stepping equals one run, the integrator goes on across calls, bad calls are named."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bunker.columns import SIGNAL_COLUMNS
from bunker.metrics import tic
from bunker.plant import (
    ENCODER_CHANNELS,
    GNSS_CHANNELS,
    IMU_CHANNELS,
    MAX_SPROCKET_SPEED,
    MOCAP_CHANNELS,
    Plant,
    PlantError,
    Readings,
)
from bunker.sensors import readings_for_run
from bunker.sim.inputs import select_input
from bunker.sim.run import SimulationError, run
from bunker.spec import load_setup

LAYOUT = ["reduced.belt_path=layout"]


def _step_recorded(plant: Plant, data_dir, t_end: float, dt: float = 0.02):
    """Step fig15's recorded sprocket speeds, sampled at the control times, from t = 0 to t_end."""
    rec = select_input(plant.setup.experiment, data_dir, "recorded")
    obs = plant.reset()
    for k in range(int(round(t_end / dt))):
        r, l = rec.at(k * dt)
        obs = plant.step(dt, right=float(r), left=float(l))
    return obs


def test_reduced_stepping_is_one_run(data_dir):
    """Stepping fig15's recorded input in 0.02 s calls gives run()'s signals for the same commands (to
    rounding); the observation's truth is the last signals row; fig15's recorded input starts moving
    the vehicle within the window, so the comparison is not one of rest states."""
    setup = load_setup("fig15", overrides=LAYOUT)
    plant = Plant(setup, model="reduced")
    obs = _step_recorded(plant, data_dir, 6.0)
    stepped = plant.signals()
    one = run(setup, sprocket_input=plant.sprocket_input(), stop_time=6.0, model="reduced").signals
    assert obs.t == pytest.approx(6.0) and list(stepped.columns) == list(SIGNAL_COLUMNS)
    assert len(stepped) == len(one) == 301
    np.testing.assert_allclose(stepped.t, one.t, atol=1e-12)
    for c in SIGNAL_COLUMNS:
        # to rounding, on the column's own scale: the reduced track forces are differences of ~1e3 N
        # terms (m (a - g)), whose last digits differ across numpy/numba builds (seen on Python 3.13)
        scale = max(1.0, float(np.abs(one[c]).max()))
        np.testing.assert_allclose(stepped[c], one[c], rtol=1e-9, atol=1e-9 * scale, err_msg=c)
    assert {c: obs.truth[c] for c in SIGNAL_COLUMNS} == pytest.approx(dict(one.iloc[-1]), rel=1e-9, abs=1e-9)
    assert float(one.speed.max()) > 0.1  # it drove


def test_full_stepping_continues_exudyn_and_is_one_run(data_dir):
    """The full model's solver is entered again per call (not rebuilt, not restarted): 0.3 s of fig15's
    recorded input in 0.02 s calls equals one run within TIC 1e-3 on yaw, yaw rate and speed (exactly
    it differs only by Exudyn's step times, t_k + j h per call instead of j h from 0: rounding). From the
    layout start: its release transient moves the vehicle (from the settled start the window is at rest,
    and the TIC of solver noise around zero says nothing)."""
    setup = load_setup("fig15", overrides=["experiment.initial_state=layout"])
    plant = Plant(setup, model="full")
    assert plant.reset().t == 0.0
    solver = plant._integ.solver
    rec = select_input(setup.experiment, data_dir, "recorded")
    for k in range(15):
        r, l = rec.at(k * 0.02)
        obs = plant.step(0.02, right=float(r), left=float(l))
        assert plant._integ.solver is solver and plant._integ.time == pytest.approx(obs.t)
        assert len(obs.imu) == 2 and obs.imu.t[-1] == pytest.approx(obs.t)
    stepped = plant.signals()
    one = run(setup, sprocket_input=plant.sprocket_input(), stop_time=0.3).signals
    assert len(stepped) == len(one) == 16
    for c in ("yaw", "yaw_rate", "speed"):
        assert tic(stepped[c].to_numpy(), one[c].to_numpy()) < 1e-3, c
    np.testing.assert_allclose(stepped.x, one.x, atol=1e-8)
    assert obs.truth["x"] == pytest.approx(float(one.x.iloc[-1]), abs=1e-8)


def test_firmware_map_and_observation_layout():
    """v, omega pass through params/firmware.yaml's map; the readings due in the interval, timestamped."""
    # the layout start (not settled): the IMU must read the fall onto the floor and the landing
    setup = load_setup("fig15", overrides=[*LAYOUT, "experiment.initial_state=layout"])
    cm = setup.experiment.commanded
    a = Plant(setup, model="reduced")
    a.reset()
    obs = a.step(0.04, v=0.5, omega=1.0)
    b = Plant(setup, model="reduced")
    b.reset()
    b.step(
        0.04,
        right=(0.5 + 1.0 * cm.track_base / 2) / cm.wheel_radius,
        left=(0.5 - 1.0 * cm.track_base / 2) / cm.wheel_radius,
    )
    np.testing.assert_array_equal(a.sprocket_input().right, b.sprocket_input().right)
    np.testing.assert_array_equal(a.sprocket_input().left, b.sprocket_input().left)
    assert a.signals().equals(b.signals())
    assert obs.t == pytest.approx(0.04) and set(obs.truth) == set(SIGNAL_COLUMNS)
    # the readings due in (0, 0.04] s with their own timestamps: IMU 100 Hz, mocap 120 Hz, encoders 50 Hz
    counts = {"imu": 4, "gnss": 0, "mocap": 4, "encoders": 2}
    channels = {
        "imu": IMU_CHANNELS,
        "gnss": GNSS_CHANNELS,
        "mocap": MOCAP_CHANNELS,
        "encoders": ENCODER_CHANNELS,
    }
    for name, n in counts.items():
        r = getattr(obs, name)
        assert r.channels == channels[name] and r.values.shape == (n, len(r.channels)), name
        assert np.all((r.t > 0.0) & (r.t <= 0.04 + 1e-12)), name
    np.testing.assert_allclose(obs.imu.t, [0.01, 0.02, 0.03, 0.04])
    # the layout belt path starts above the floor: the IMU reads the fall (~0) and the landing
    assert abs(obs.imu.column("imu_az")[0]) < 0.1 and obs.imu.column("imu_az").max() > 9.80665
    assert GNSS_CHANNELS == ("lat_deg", "lon_deg", "alt_m", "x", "y", "z", "fix", "std_h_m", "std_v_m")
    empty = b.reset()
    for name in ("imu", "gnss", "mocap", "encoders"):
        r = getattr(empty, name)
        assert len(r) == 0 and r.t.shape == (0,) and r.values.shape == (0, len(r.channels))
    # the command is held through the filter: the reference of the interval is the command
    assert a.signals().sprocket_ref_right.iloc[-1] == pytest.approx((0.5 + 0.707 / 2) / 0.0866)


def test_rejected_calls_name_the_value_and_leave_the_plant_unchanged():
    setup = load_setup("fig15", overrides=LAYOUT)
    plant = Plant(setup, model="reduced")
    with pytest.raises(PlantError, match=r"call reset\(\) first"):
        plant.step(0.02, right=1.0, left=1.0)
    plant.reset()
    plant.step(0.02, right=2.0, left=1.0)
    before = (plant.t, plant.sprocket_input(), plant.signals())
    bad = [
        (dict(dt=0.02, right=float("nan"), left=1.0), r"right = nan is not finite"),
        (dict(dt=0.02, v=0.5, omega=float("inf")), r"omega = inf is not finite"),
        (dict(dt=0.02, right=MAX_SPROCKET_SPEED + 1, left=0.0), r"right sprocket speed 101 rad/s beyond"),
        (dict(dt=0.02, v=20.0, omega=0.0), r"right sprocket speed 230.9 rad/s \(from v = 20.0, omega = 0.0"),
        (dict(dt=0.0, right=1.0, left=1.0), r"dt = 0.0 must be a positive number"),
        (dict(dt=-0.02, right=1.0, left=1.0), r"dt = -0.02 must be a positive"),
        (dict(dt=0.03, right=1.0, left=1.0), r"dt = 0.03 s is not a multiple of the output interval 0.02 s"),
        (dict(dt=0.02, v=0.5, right=1.0), r"either v and omega, or right and left"),
        (dict(dt=0.02, v=0.5), r"omega is missing"),
        (dict(dt=0.02, right="fast", left=1.0), r"right = 'fast' is not a number"),
    ]
    for kw, msg in bad:
        with pytest.raises(PlantError, match=msg):
            plant.step(**kw)
    assert plant.t == before[0] and plant.failed is None
    np.testing.assert_array_equal(plant.sprocket_input().t, before[1].t)
    assert plant.signals().equals(before[2])
    # and it steps on as if nothing happened
    plant.step(0.02, right=2.0, left=1.0)
    other = Plant(setup, model="reduced")
    other.reset()
    other.step(0.02, right=2.0, left=1.0)
    other.step(0.02, right=2.0, left=1.0)
    assert plant.signals().equals(other.signals())
    with pytest.raises(PlantError, match="model 'rigid' unknown; valid: full, reduced"):
        Plant(setup, model="rigid")


def test_a_solver_failure_stops_the_plant(monkeypatch):
    """A solver failure is raised, recorded in ``failed``, and no later step continues silently."""
    setup = load_setup("fig15", overrides=LAYOUT)
    plant = Plant(setup, model="reduced")
    plant.reset()
    plant.step(0.02, right=1.0, left=1.0)

    def diverge(*args, **kwargs):
        raise SimulationError("experiment fig15 (reduced model): Newton did not converge at t = 0.0300 s")

    monkeypatch.setattr(plant._stepper, "advance", diverge)
    with pytest.raises(SimulationError, match="Newton did not converge"):
        plant.step(0.02, right=1.0, left=1.0)
    assert plant.failed is not None and "Newton did not converge" in plant.failed
    assert plant.t == pytest.approx(0.02)
    with pytest.raises(PlantError, match=r"the plant failed \(experiment fig15.*call reset\(\)"):
        plant.step(0.02, right=1.0, left=1.0)
    monkeypatch.undo()
    assert plant.reset().t == 0.0 and plant.failed is None
    assert plant.step(0.02, right=1.0, left=1.0).t == pytest.approx(0.02)


def _readings(plant: Plant, dt: float, t_end: float, **cmd) -> dict[str, Readings]:
    plant.reset()
    parts: dict[str, list] = {k: [] for k in ("imu", "gnss", "mocap", "encoders")}
    for _ in range(int(round(t_end / dt))):
        obs = plant.step(dt, **cmd)
        for k, v in parts.items():
            v.append(getattr(obs, k))
    return {k: Readings.concat(v, v[0].channels) for k, v in parts.items()}


def test_reduced_plant_readings_are_seeded_and_do_not_depend_on_the_control_period():
    """Same seed: the same readings stepping in 0.02 s and in 0.1 s calls (to the truth's rounding: the
    reduced model continued at different times); another seed: other noise; readings_for_run of the one
    batch run with the plant's commands: the plant's readings. The IMU at 200 Hz (--set) samples the
    truth at 5 ms."""
    setup = load_setup("fig15", overrides=[*LAYOUT, "sensors.imu.rate_hz=200"])
    cmd = dict(v=0.5, omega=0.4)
    a = _readings(Plant(setup, model="reduced", seed=5), 0.02, 1.0, **cmd)
    plant = Plant(setup, model="reduced", seed=5)
    b = _readings(plant, 0.1, 1.0, **cmd)
    c = _readings(Plant(setup, model="reduced", seed=6), 0.1, 1.0, **cmd)
    one = run(setup, sprocket_input=plant.sprocket_input(), stop_time=1.0, model="reduced")
    assert one.info["sample_interval_s"] == pytest.approx(0.005)
    batch = readings_for_run(setup, one.samples, seed=5)
    assert [len(a[k]) for k in ("imu", "gnss", "mocap", "encoders")] == [200, 5, 120, 50]
    for k in a:
        np.testing.assert_array_equal(a[k].t, b[k].t)
        np.testing.assert_allclose(a[k].values, b[k].values, rtol=1e-9, atol=1e-6, err_msg=k)
        np.testing.assert_allclose(batch[k].values, b[k].values, rtol=1e-9, atol=1e-6, err_msg=k)
        assert np.max(np.abs(c[k].values - b[k].values)) > 1e-4, k
    # noise off: the ideal IMU in the steady turn reads the yaw rate
    ideal = _readings(Plant(setup, model="reduced", noise=False), 0.1, 1.0, **cmd)
    assert ideal["imu"].column("imu_gz")[-1] == pytest.approx(plant.signals().imu_gz.iloc[-1], abs=0.02)
    coarse = dataclasses.replace(one.samples, interval=0.02)
    with pytest.raises(ValueError, match=r"every 0.02 s, its sensors need 0.005 s \(imu 200 Hz"):
        readings_for_run(setup, coarse)


def test_a_plant_reads_only_the_sensors_asked_for():
    """sensors=("imu", "gnss"): those read what a plant of all four reads for the seed (own streams), the
    others are empty; sensors=(): no readings, the same truth; an unknown sensor is named."""
    setup = load_setup("fig15", overrides=LAYOUT)
    cmd = dict(v=0.5, omega=0.4)
    every = _readings(Plant(setup, model="reduced", seed=3), 0.1, 0.4, **cmd)
    some_plant = Plant(setup, model="reduced", seed=3, sensors=("gnss", "imu"))
    some = _readings(some_plant, 0.1, 0.4, **cmd)
    for k in ("imu", "gnss"):
        assert len(some[k]) == len(every[k]) > 0, k
        np.testing.assert_array_equal(some[k].values, every[k].values, err_msg=k)
    for k in ("mocap", "encoders"):
        assert len(some[k]) == 0 and some[k].channels == every[k].channels, k
    none_plant = Plant(setup, model="reduced", seed=3, sensors=())
    none = _readings(none_plant, 0.1, 0.4, **cmd)
    assert all(len(r) == 0 for r in none.values()) and len(every["imu"]) == 40
    assert none_plant.signals().equals(some_plant.signals())
    with pytest.raises(PlantError, match=r"sensors \['lidar'\] unknown; valid: imu, gnss, mocap, encoders"):
        Plant(setup, model="reduced", sensors=("imu", "lidar"))


def test_reduced_truth_computes_the_row_when_a_column_beyond_the_pose_is_read():
    """obs.truth of the reduced plant is a Mapping of every signals column; a controller reading only
    the pose (t, x, y, z, yaw) gets the numbers of the row computed at once, bit for bit, and the row
    of a step read later is the same as one read at once; unknown columns raise KeyError."""
    import copy
    import pickle
    from collections.abc import Mapping

    from bunker.plant import LazyTruth

    setup = load_setup("fig15", overrides=LAYOUT)
    pose_only, eager = Plant(setup, model="reduced", sensors=()), Plant(setup, model="reduced", sensors=())
    a, b = pose_only.reset(), eager.reset()
    rows, kept = [], []
    for k in range(12):  # turning through yaw = pi and beyond on the left track's spin
        b_row = dict(b.truth)
        for c in ("t", "x", "y", "z", "yaw"):
            assert a.truth[c] == b_row[c], (k, c)
        rows.append(b_row)
        kept.append(a.truth)
        a = pose_only.step(0.1, right=-30.0, left=30.0)
        b = eager.step(0.1, right=-30.0, left=30.0)
    assert all(dict(t) == r for t, r in zip(kept, rows, strict=True))  # read after the run: the same
    assert rows[-1]["yaw"] - rows[0]["yaw"] < -np.pi  # unwrapped across +-pi
    truth = a.truth
    assert isinstance(truth, LazyTruth) and isinstance(truth, Mapping)
    assert list(truth) == list(SIGNAL_COLUMNS) and len(truth) == len(SIGNAL_COLUMNS)
    assert "slip_left" in truth and "nope" not in truth and truth.get("nope") is None
    with pytest.raises(KeyError, match="nope"):
        truth["nope"]
    assert pickle.loads(pickle.dumps(truth)) == dict(truth) == copy.deepcopy(truth)
    last = pose_only.signals().iloc[-1]
    assert {c: truth[c] for c in SIGNAL_COLUMNS} == pytest.approx(dict(last), rel=1e-9, abs=1e-9)
