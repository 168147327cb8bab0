"""Sensor readings -> ROS 2 bag (MCAP, sqlite3) -> bunker.data.rosbag and preprocess: the same values."""

from __future__ import annotations

import dataclasses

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
