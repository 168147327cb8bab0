"""Sensor readings -> ROS 2 bag (MCAP, sqlite3) -> bunker.data.rosbag and preprocess: the same values."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pymap3d
import pytest

from bunker.data.bag_out import T0_EPOCH, TOPICS, write_bag
from bunker.data.preprocess import preprocess
from bunker.data.rosbag import BagOptions, bag_topics, read_bag
from bunker.plant import Plant
from bunker.sensors import Readings
from bunker.spec import load_setup


def _plant_readings(seed: int = 3) -> tuple[dict[str, Readings], object]:
    """1.5 s of the reduced plant turning, with GNSS outages and mocap gaps switched on."""
    overrides = [
        "reduced.belt_path=layout",
        "sensors.gnss.float.rate_per_s=1.0",
        "sensors.gnss.no_fix.rate_per_s=1.0",
        "sensors.mocap.occlusion.rate_per_s=3.0",
    ]
    setup = load_setup("fig15", overrides=overrides)
    plant = Plant(setup, model="reduced", seed=seed)
    plant.reset()
    parts: dict[str, list] = {}
    for _ in range(15):
        obs = plant.step(0.1, v=0.5, omega=0.4)
        for k in TOPICS:
            parts.setdefault(k, []).append(getattr(obs, k))
    return {k: Readings.concat(v, v[0].channels) for k, v in parts.items()}, setup


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bag_round_trip(tmp_path, storage):
    readings, setup = _plant_readings()
    gnss = setup.sensors.gnss
    bag = write_bag(tmp_path / "run", readings, storage=storage, gear_ratio=20.0)
    assert bag_topics(bag) == {
        "/imu/data": "sensor_msgs/msg/Imu",
        "/fix": "sensor_msgs/msg/NavSatFix",
        "/vicon/pose": "geometry_msgs/msg/PoseStamped",
        "/bunker_status": "bunker_msgs/msg/BunkerStatus",
    }
    origin = (gnss.origin_lat_deg, gnss.origin_lon_deg, gnss.origin_alt_m)
    got = read_bag(bag, BagOptions(gear_ratio=20.0, gnss_origin=origin))
    by_kind = {r.info.kind: r.table for r in got.recordings}
    imu = by_kind["imu"]
    np.testing.assert_allclose(imu.t.to_numpy() - T0_EPOCH, readings["imu"].t, atol=1e-6)
    for j, c in enumerate(readings["imu"].channels):
        np.testing.assert_allclose(imu[c], readings["imu"].values[:, j], rtol=1e-12, atol=1e-12, err_msg=c)
    # mocap: the seen frames only, angles through the quaternion
    m = readings["mocap"]
    seen = ~np.isnan(m.values[:, 0])
    assert 0 < seen.sum() < len(m)
    pose = by_kind["pose"]
    np.testing.assert_allclose(pose.t.to_numpy() - T0_EPOCH, m.t[seen], atol=1e-6)
    for j, c in enumerate(("x", "y", "z", "roll", "pitch")):
        np.testing.assert_allclose(pose[c], m.values[seen, j], atol=1e-9, err_msg=c)
    dyaw = np.angle(np.exp(1j * (pose["yaw"].to_numpy() - m.values[seen, 5])))
    assert np.max(np.abs(dyaw)) < 1e-9
    # GNSS: the no-fix epochs are dropped by the reader; the others are the ENU position again
    g = readings["gnss"]
    fixed = g.column("fix") != 0
    assert 0 < fixed.sum() < len(g)
    fix = by_kind["gnss"]
    np.testing.assert_allclose(fix.t.to_numpy() - T0_EPOCH, g.t[fixed], atol=1e-6)
    for c in ("x", "y", "z"):
        np.testing.assert_allclose(fix[c], g.column(c)[fixed], atol=1e-6, err_msg=c)
    # encoders: the status message's rpm back to sprocket speeds with the same gear ratio
    mot = by_kind["motors"]
    for c in ("sprocket_right", "sprocket_left"):
        np.testing.assert_allclose(mot[c], readings["encoders"].column(c), rtol=1e-12, err_msg=c)


def test_a_simulated_bag_goes_through_preprocess(tmp_path):
    readings, setup = _plant_readings(seed=4)
    bag = write_bag(tmp_path / "run", readings, storage="mcap")
    out = tmp_path / "pre"
    preprocess([bag], out)
    measured = pd.read_csv(out / "measured.csv")
    for c in ("x", "y", "yaw", "imu_ax", "imu_gz"):
        assert c in measured.columns and measured[c].notna().mean() > 0.8, c
    # the preprocessed yaw rate follows the IMU's (0.4 rad/s commanded, reached within the run)
    assert measured.imu_gz.iloc[-5:].mean() == pytest.approx(
        readings["imu"].column("imu_gz")[-50:].mean(), abs=0.05
    )


def test_bad_bag_arguments_are_named(tmp_path):
    readings, _ = _plant_readings()
    with pytest.raises(ValueError, match="storage 'zip' unknown; valid: mcap, sqlite3"):
        write_bag(tmp_path / "b", readings, storage="zip")
    with pytest.raises(ValueError, match=r"sensors \['lidar'\] unknown"):
        write_bag(tmp_path / "b", {**readings, "lidar": readings["imu"]})
    with pytest.raises(ValueError, match="gear_ratio must be a positive number, got -1"):
        write_bag(tmp_path / "b", readings, gear_ratio=-1)
    assert dataclasses.is_dataclass(readings["imu"]) and pymap3d is not None


def test_simulate_writes_a_bag_that_preprocess_reads(tmp_path, capsys):
    """``bunker simulate fig15 --model reduced --bag DIR --noise off`` then ``bunker preprocess --source
    DIR``: the ideal IMU of the bag is the run's truth at 100 Hz, the pose the run's."""
    from bunker import cli

    out, bag, pre = tmp_path / "run", tmp_path / "bag", tmp_path / "pre"
    args = ["simulate", "fig15", "--model", "reduced", "--input", "commanded", "--stop-time", "6"]
    args += ["--set", "reduced.belt_path=layout", "--out", str(out), "--bag", str(bag), "--noise", "off"]
    args += ["--bag-storage", "sqlite3", "--quiet"]
    assert cli.main(args) == 0
    assert bag_topics(bag)["/imu/data"] == "sensor_msgs/msg/Imu" and (bag / "metadata.yaml").is_file()
    assert cli.main(["preprocess", "--source", str(bag), "--out", str(pre)]) == 0
    sig = pd.read_csv(out / "signals.csv")
    got = {r.info.kind: r.table for r in read_bag(bag).recordings}
    imu = got["imu"]
    assert len(imu) == 600 and imu.t.iloc[-1] - T0_EPOCH == pytest.approx(6.0)
    assert float(sig.imu_gz.abs().max()) > 0.3  # it turned
    # the 50 Hz signal is the mean over 20 ms, the bag's IMU the mean over each 10 ms: pairs average to it
    pairs = imu.imu_gz.to_numpy().reshape(-1, 2).mean(axis=1)
    np.testing.assert_allclose(pairs, sig.imu_gz.to_numpy()[1:], atol=1e-4)
    pose = got["pose"]
    np.testing.assert_allclose(
        np.interp(sig.t, pose.t - T0_EPOCH, pose.x)[sig.t > 0.1], sig.x[sig.t > 0.1], atol=2e-3
    )
    measured = pd.read_csv(pre / "measured.csv")
    assert {"x", "y", "yaw", "imu_gz"} <= set(measured.columns)


# ---- the run's truth, transforms and commands; round trips scored as the pipeline scores ------------


def _messages(bag, topic):
    """(receive time [ns], message) of one topic of a bag."""
    from rosbags.highlevel import AnyReader

    from bunker.data.rosbag import make_typestore

    with AnyReader([bag], default_typestore=make_typestore()) as r:
        conns = [c for c in r.connections if c.topic == topic]
        return [(t, r.deserialize(raw, c.msgtype)) for c, t, raw in r.messages(connections=conns)]


def _stamp(msg_header):
    return msg_header.stamp.sec + 1e-9 * msg_header.stamp.nanosec - T0_EPOCH


def _cli(*args):
    from bunker import cli

    assert cli.main([str(a) for a in args]) == 0


def _tic(signals_csv, measured_csv, tmp_path):
    """The pipeline's scores (bunker.steps.metrics.score_experiment) of yaw, yaw rate and speed."""
    from bunker.steps.metrics import score_experiment

    table = score_experiment(
        signals_csv, tmp_path / "scores.csv", "fig15", measured_csv=measured_csv, signals=SCORED
    )
    assert (table.status == "ok").all() and (table.n > 200).all(), table
    return dict(zip(table.signal, table.tic, strict=True))


SCORED = ["yaw", "yaw_rate", "speed"]


def test_reduced_run_bag_round_trip_scores_below_0_01(tmp_path):
    """``bunker simulate fig15 --model reduced --bag B --noise off``, ``bunker preprocess --source B``: the
    measured table scores TIC < 0.01 against the run on yaw, yaw rate and speed (20 s: the turn starts at
    4.6 s; over 6 s the 0.2 s Savitzky-Golay derivative at the start step alone gives 0.02). The bag's
    truth, transforms and commands are the run's, with REP-105 frames and the run's stamps."""
    out, bag, pre = tmp_path / "run", tmp_path / "bag", tmp_path / "pre"
    run = ["simulate", "fig15", "--model", "reduced", "--input", "commanded", "--stop-time", 20]
    _cli(*run, "--set", "reduced.belt_path=layout", "--out", out, "--bag", bag, "--noise", "off", "--quiet")
    _cli("preprocess", "--source", bag, "--out", pre)
    tic = _tic(out / "signals.csv", pre / "measured.csv", tmp_path)
    assert max(tic.values()) < 0.01, tic
    assert tic["yaw"] < 1e-5, tic  # the pose itself, on the run's time origin (measured 1.5e-6)

    sig = pd.read_csv(out / "signals.csv")
    assert float(sig.yaw_rate.abs().max()) > 0.3 and float(sig.speed.max()) > 0.4  # it drove and turned
    topics = bag_topics(bag)
    assert topics["/ground_truth/odom"] == "nav_msgs/msg/Odometry"
    assert topics["/tf"] == topics["/tf_static"] == "tf2_msgs/msg/TFMessage"
    assert topics["/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
    assert topics["/sprocket_cmd"] == "sensor_msgs/msg/JointState"
    # odometry: pose of base_link (RP) in odom, twist in base_link, at the signals' times
    odom = _messages(bag, "/ground_truth/odom")
    assert len(odom) == len(sig)
    assert {(m.header.frame_id, m.child_frame_id) for _, m in odom} == {("odom", "base_link")}
    t = np.array([_stamp(m.header) for _, m in odom])
    np.testing.assert_allclose(t, sig.t, atol=1e-6)
    np.testing.assert_allclose([ns * 1e-9 - T0_EPOCH for ns, _ in odom], sig.t, atol=1e-6)
    np.testing.assert_allclose([m.pose.pose.position.x for _, m in odom], sig.x, atol=1e-9)
    np.testing.assert_allclose([m.pose.pose.position.y for _, m in odom], sig.y, atol=1e-9)
    np.testing.assert_allclose([m.twist.twist.linear.x for _, m in odom], sig.v_forward, atol=1e-6)
    wz = np.array([m.twist.twist.angular.z for _, m in odom])
    assert np.max(np.abs(wz - sig.yaw_rate)) < 0.01 * np.max(np.abs(sig.yaw_rate))  # body z ~ yaw axis
    # /tf: map -> odom (identity) and odom -> base_link (the truth); /tf_static: the sensor mounts
    tf = _messages(bag, "/tf")
    assert len(tf) == len(sig)
    pairs = {(x.header.frame_id, x.child_frame_id) for _, m in tf for x in m.transforms}
    assert pairs == {("map", "odom"), ("odom", "base_link")}
    base = [x for _, m in tf for x in m.transforms if x.child_frame_id == "base_link"]
    np.testing.assert_allclose([x.transform.translation.x for x in base], sig.x, atol=1e-9)
    (static,) = _messages(bag, "/tf_static")
    mounts = {x.child_frame_id: x for x in static[1].transforms}
    assert set(mounts) == {"imu_link", "gnss_link", "mocap_marker"}
    assert {x.header.frame_id for x in mounts.values()} == {"base_link"}
    # the sensors' frames
    assert _messages(bag, "/imu/data")[0][1].header.frame_id == "imu_link"
    assert _messages(bag, "/fix")[0][1].header.frame_id == "gnss_link"
    assert _messages(bag, "/vicon/pose")[0][1].header.frame_id == "map"
    # commands: the sprocket references, and v, omega of the firmware map (the run was commanded by them)
    spr = _messages(bag, "/sprocket_cmd")
    assert list(spr[0][1].name) == ["sprocket_right", "sprocket_left"]
    vel = np.array([m.velocity for _, m in spr])
    np.testing.assert_allclose(vel, sig[["sprocket_ref_right", "sprocket_ref_left"]], atol=1e-12)
    cm = load_setup("fig15").experiment.commanded
    cmd = _messages(bag, "/cmd_vel")
    v = np.array([m.twist.linear.x for _, m in cmd])
    w = np.array([m.twist.angular.z for _, m in cmd])
    np.testing.assert_allclose(v, cm.wheel_radius * vel.sum(axis=1) / 2, atol=1e-12)
    np.testing.assert_allclose(w, cm.wheel_radius * (vel[:, 0] - vel[:, 1]) / cm.track_base, atol=1e-12)
    assert v.max() == pytest.approx(0.5, abs=0.02) and {m.header.frame_id for _, m in cmd} == {"base_link"}
    # the truth as the pose: /tf's base_link through preprocess (tf_child_frame) is the run's yaw
    (tmp_path / "tf.yaml").write_text("tf_child_frame: base_link\n")
    _cli("preprocess", "--source", bag, "--out", tmp_path / "pre_tf", "--config", tmp_path / "tf.yaml")
    assert _tic(out / "signals.csv", tmp_path / "pre_tf" / "measured.csv", tmp_path)["yaw"] < 1e-6


def test_noise_is_on_by_default_and_a_recorded_input_has_no_cmd_vel(tmp_path, data_dir):
    common = ["simulate", "fig15", "--model", "reduced", "--stop-time", 1, "--input", "recorded"]
    common += ["--data-dir", data_dir]
    common += ["--set", "reduced.belt_path=layout", "--quiet"]
    _cli(*common, "--out", tmp_path / "r1", "--bag", tmp_path / "noisy")
    _cli(*common, "--out", tmp_path / "r2", "--bag", tmp_path / "ideal", "--noise", "off")
    topics = bag_topics(tmp_path / "noisy")
    assert "/cmd_vel" not in topics and "/sprocket_cmd" in topics  # v, omega unknown for a recording
    noisy = np.array([m.angular_velocity.z for _, m in _messages(tmp_path / "noisy", "/imu/data")])
    ideal = np.array([m.angular_velocity.z for _, m in _messages(tmp_path / "ideal", "/imu/data")])
    assert noisy.shape == ideal.shape == (100,)
    assert 1e-4 < np.std(noisy - ideal) < 0.01  # the gyro's white noise, 1.75e-4 rad/s/sqrt(Hz) at 100 Hz


def _ramp_recorder(model, seed, noise, horizon, dt=0.1, v=0.4, omega=0.3, ramp=1.0):
    """A plant stepped through PlantRecorder: v and omega ramp to ``v`` [m/s], ``omega`` [rad/s] over
    ``ramp`` [s] (0.4 m/s, 0.3 rad/s over 1 s)."""
    from bunker.data.bag_out import PlantRecorder

    setup = load_setup("fig15", overrides=["reduced.belt_path=layout"])
    rec = PlantRecorder(Plant(setup, model=model, seed=seed, noise=noise))
    obs = [rec.reset()]
    while rec.plant.t < horizon - 1e-9:
        s = min(1.0, (rec.plant.t + dt) / ramp)
        obs.append(rec.step(dt, v=v * s, omega=omega * s))
    return rec, obs


def test_plant_recorder_readings_are_the_plants_and_its_bag_round_trips(tmp_path):
    """The recorder's readings (readings_for_run of the kept truth samples) are those the plant returned
    (same seed, noise on); its bag, with noise off, through preprocess scores TIC < 0.01 against the
    plant's signals (5 s of the reduced plant; smooth commands: the 0.2 s Savitzky-Golay derivative of
    a step at t = 0 alone gives 0.04)."""
    from bunker.data.bag_out import write_plant_bag

    rec, obs = _ramp_recorder("reduced", seed=7, noise=True, horizon=2.0)
    got = rec.readings()
    for name in TOPICS:
        stepped = Readings.concat([getattr(o, name) for o in obs], got[name].channels)
        assert len(stepped) == len(got[name]) > 0, name
        np.testing.assert_allclose(got[name].t, stepped.t, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(got[name].values, stepped.values, atol=1e-9, err_msg=name)
    bag = write_plant_bag(rec, tmp_path / "noisy")
    imu = {r.info.kind: r.table for r in read_bag(bag).recordings}["imu"]
    np.testing.assert_allclose(imu.imu_gz, got["imu"].column("imu_gz"), atol=1e-12)
    assert len(imu) == 200

    rec, _ = _ramp_recorder("reduced", seed=7, noise=False, horizon=5.0)
    bag = rec.write(tmp_path / "ideal", storage="sqlite3")
    assert bag_topics(bag)["/cmd_vel"] == "geometry_msgs/msg/TwistStamped"  # every step gave v, omega
    _cli("preprocess", "--source", bag, "--out", tmp_path / "pre")
    rec.plant.signals().to_csv(tmp_path / "signals.csv", index=False)
    tic = _tic(tmp_path / "signals.csv", tmp_path / "pre" / "measured.csv", tmp_path)
    assert max(tic.values()) < 0.01, tic
    # the run's time origin is kept: t = 0 at the first command (the run's t = 0), not at the first
    # motion-capture frame 1/120 s later (2.5e-3 rad of yaw at 0.3 rad/s); the pose is NaN before it
    clock = json.loads((tmp_path / "pre" / "preprocess.json").read_text())["clock"]
    assert clock["t0_reference_clock"] == pytest.approx(T0_EPOCH, abs=1e-6)
    measured, sig = pd.read_csv(tmp_path / "pre" / "measured.csv"), rec.plant.signals()
    assert measured.t.iloc[0] == 0.0 and np.isnan(measured.x.iloc[0]) and measured.x.iloc[1:].notna().all()
    dyaw = measured.yaw.iloc[1:] - np.interp(measured.t.iloc[1:], sig.t, sig.yaw)
    assert np.max(np.abs(dyaw)) < 2e-4  # measured 6.9e-5 rad (the 50 Hz box mean of the 120 Hz frames)
    cmd = _messages(bag, "/cmd_vel")
    last = cmd[-1][1].twist
    assert last.linear.x == pytest.approx(0.4) and last.angular.z == pytest.approx(0.3)


def test_plant_recorder_and_bag_errors_are_named(tmp_path):
    from bunker.data.bag_out import PlantRecorder
    from bunker.plant import PlantError

    rec = PlantRecorder(Plant(load_setup("fig15", overrides=["reduced.belt_path=layout"]), model="reduced"))
    with pytest.raises(PlantError, match="call reset"):
        rec.step(0.1, v=0.1, omega=0.0)
    rec.reset()
    with pytest.raises(ValueError, match="nothing to write"):
        rec.write(tmp_path / "b")
    readings, _ = _plant_readings()
    with pytest.raises(ValueError, match=r"mount frames \['lidar'\] unknown; valid: imu, gnss, mocap"):
        write_bag(tmp_path / "b", readings, mounts={"lidar": (0.0, 0.0, 0.0)})
    assert not (tmp_path / "b").exists()


def test_full_plant_recorder_keeps_the_integrations_samples(tmp_path):
    """The full model's plant through the recorder (0.3 s, noise on): the readings of the kept samples
    are the plant's, and the bag's truth has one message per output interval. (No TIC round trip on the
    full model: 1.5 s of its plant cost 20 s of wall time and score 0.04 on yaw rate, the 0.2 s
    Savitzky-Golay derivative of the start against the exact, vibrating 50 Hz truth.)"""
    rec, obs = _ramp_recorder("full", seed=3, noise=True, horizon=0.3)
    got = rec.readings()
    for name in TOPICS:
        stepped = Readings.concat([getattr(o, name) for o in obs], got[name].channels)
        assert len(stepped) == len(got[name]) > 0, name
        np.testing.assert_allclose(got[name].values, stepped.values, atol=1e-9, err_msg=name)
    bag = rec.write(tmp_path / "bag")
    sig = rec.plant.signals()
    odom = _messages(bag, "/ground_truth/odom")
    assert len(odom) == len(sig) == 16
    np.testing.assert_allclose([m.pose.pose.position.x for _, m in odom], sig.x, atol=1e-9)


def test_full_plant_bag_round_trip_scores_below_0_01(tmp_path):
    """The full model's round trip (issue 12 item 4, both models): 1.2 s of its plant (v, omega ramping
    to 0.5 m/s, 1 rad/s over 0.3 s), noise off, through the recorder's bag and ``bunker preprocess``
    at the motion capture's 120 Hz with ``derivative: central``: TIC < 0.01 on yaw, yaw rate and speed
    (measured 0.0000, 0.0026, 0.0024; about 11 s CPU).

    Why these options and this turn: the full model's truth carries the tracks' element-passing ripple
    (10 and 18 Hz strongest) in its instantaneous yaw rate and speed, which ``signals.csv`` samples at
    50 Hz. Preprocess's defaults smooth it away: the 0.2 s Savitzky-Golay derivative at 50 Hz scores
    0.0112 and 0.0183 here, central differences at 50 Hz 0.0070 and 0.0078; at the source's rate the
    derivative keeps it. The TIC is about the ripple's RMS over twice the signal's: at 0.3 rad/s (the
    reduced tests' ramp) the simulation's own 50 Hz yaw, differentiated, scores 0.019 against its own
    yaw rate, a floor for any 50 Hz estimate from the pose; so the vehicle turns at 1 rad/s."""
    from bunker.steps.metrics import score_experiment

    rec, _ = _ramp_recorder("full", seed=3, noise=False, horizon=1.2, v=0.5, omega=1.0, ramp=0.3)
    bag = rec.write(tmp_path / "bag")
    (tmp_path / "ideal.yaml").write_text("rate_hz: 120.0\nderivative: central\n")
    _cli("preprocess", "--source", bag, "--out", tmp_path / "pre", "--config", tmp_path / "ideal.yaml")
    sig = rec.plant.signals()
    sig.to_csv(tmp_path / "signals.csv", index=False)
    table = score_experiment(
        tmp_path / "signals.csv",
        tmp_path / "scores.csv",
        "fig15",
        measured_csv=tmp_path / "pre" / "measured.csv",
        signals=SCORED,
    )
    assert (table.status == "ok").all() and (table.n >= 59).all(), table
    tic = dict(zip(table.signal, table.tic, strict=True))
    assert max(tic.values()) < 0.01, tic
    assert float(sig.yaw_rate.iloc[-10:].mean()) > 0.8 and float(sig.speed.iloc[-10:].mean()) > 0.4
