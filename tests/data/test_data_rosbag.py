"""ROS 1 / ROS 2 (sqlite3, mcap) bag readers against the synthetic ground truth."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from synth_recordings import GEAR_RATIO, GNSS_ORIGIN, GPS_DROPOUT, LONG_GAP, SHORT_GAP, T0_EPOCH

from bunker.data.rosbag import BagOptions, bag_topics, read_bag, read_bag_topic, resolve_bag

BAGS = ["ros2_sqlite_bag", "ros2_mcap_bag", "ros1_bag"]
FORMATS = {"ros2_sqlite_bag": "rosbag2_sqlite3", "ros2_mcap_bag": "rosbag2_mcap", "ros1_bag": "rosbag1"}


@pytest.fixture(params=BAGS)
def bag(request):
    return request.param, request.getfixturevalue(request.param)


def _streams(path, **kw):
    contents = read_bag(path, BagOptions(tf_child_frame="bunker", gear_ratio=GEAR_RATIO, **kw))
    return {r.info.stream: r for r in contents.recordings}, contents


def test_bag_formats_topics_and_rates(bag):
    name, path = bag
    assert resolve_bag(path)[1] == FORMATS[name]
    topics = bag_topics(path)
    assert topics["/bunker_status"] == "bunker_msgs/msg/BunkerStatus"
    assert topics["/tf"] == "tf2_msgs/msg/TFMessage"
    streams, contents = _streams(path)
    assert set(streams) == {
        "/vicon/bunker/pose",
        "/vicon/bunker/pose2d",
        "/tf:bunker",
        "/imu/data",
        "/fix",
        "/bunker_status",
        "/cmd_vel",
    }
    rates = {k: r.info.rate_hz for k, r in streams.items()}
    assert rates["/vicon/bunker/pose"] == pytest.approx(100.0, rel=0.01)
    assert rates["/imu/data"] == pytest.approx(200.0, rel=1e-3)
    assert rates["/fix"] == pytest.approx(10.0, rel=1e-3)
    assert rates["/bunker_status"] == pytest.approx(50.0, rel=1e-3)
    assert streams["/vicon/bunker/pose"].info.clock == "bag_receive"
    assert streams["/imu/data"].info.clock == "header_stamp"
    assert all(r.info.format == FORMATS[name] for r in streams.values())


def test_pose_topics_recover_truth(bag, truth):
    _, path = bag
    streams, _ = _streams(path)
    for name in ("/vicon/bunker/pose", "/tf:bunker", "/vicon/bunker/pose2d"):
        tab = streams[name].table
        t = tab["t"].to_numpy() - T0_EPOCH
        assert np.max(np.abs(tab["x"] - truth.at("x", t))) < 4e-3
        assert np.max(np.abs(tab["y"] - truth.at("y", t))) < 4e-3
        assert np.max(np.abs(tab["yaw"] - truth.at("yaw", t))) < 6e-3  # unwrapped like the truth
    full = streams["/vicon/bunker/pose"].table
    t = full["t"].to_numpy() - T0_EPOCH
    assert np.max(np.abs(full["pitch"] - truth.at("pitch", t))) < 6e-3
    assert np.max(np.abs(full["roll"] - truth.at("roll", t))) < 6e-3
    assert np.max(np.abs(full["z"] - 0.25)) < 4e-3
    assert "pitch" not in streams["/vicon/bunker/pose2d"].table


def test_pose_gaps_are_reported(bag):
    _, path = bag
    streams, _ = _streams(path)
    gaps = [(g.start - T0_EPOCH, g.end - T0_EPOCH) for g in streams["/vicon/bunker/pose"].info.gaps]
    assert len(gaps) == 2
    for (a, b), (ga, gb) in zip(gaps, (SHORT_GAP, LONG_GAP), strict=True):
        assert a == pytest.approx(ga, abs=0.012) and b == pytest.approx(gb, abs=0.012)


def test_tf_child_frame_selection(ros2_sqlite_bag):
    wand = read_bag_topic(ros2_sqlite_bag, "/tf", BagOptions(tf_child_frame="wand"))
    assert np.allclose(wand.table["z"], 1.0)
    contents = read_bag(ros2_sqlite_bag, BagOptions(gear_ratio=GEAR_RATIO))
    assert "/tf:bunker" not in {r.info.stream for r in contents.recordings}
    assert any("tf_child_frame" in s and "wand" in s for s in contents.skipped)
    with pytest.raises(KeyError, match=r"child frame 'nope'.*bunker"):
        read_bag(ros2_sqlite_bag, BagOptions(tf_child_frame="nope"))


def test_imu_navsatfix_status_twist(bag, truth):
    _, path = bag
    streams, _ = _streams(path, gnss_origin=GNSS_ORIGIN)
    imu = streams["/imu/data"].table
    t = imu["t"].to_numpy() - T0_EPOCH
    rates = truth.rates_at(t)
    force = truth.force_at(t)
    for i, c in enumerate("xyz"):
        assert np.max(np.abs(imu[f"imu_g{c}"] - rates[:, i])) < 0.012
        assert np.max(np.abs(imu[f"imu_a{c}"] - force[:, i])) < 0.12
    assert imu["imu_az"].mean() == pytest.approx(9.80665, abs=0.01)
    assert np.max(np.abs(imu["pitch"] - truth.at("pitch", t))) < 1e-6

    fix = streams["/fix"]
    t = fix.table["t"].to_numpy() - T0_EPOCH
    assert np.max(np.abs(fix.table["x"] - truth.at("x", t))) < 0.03
    assert np.max(np.abs(fix.table["y"] - truth.at("y", t))) < 0.03
    assert np.max(np.abs(fix.table["z"] - truth.at("z", t))) < 0.06
    assert fix.info.n_rejected == 7  # status -1 during the dropout
    (gap,) = fix.info.gaps
    assert gap.start - T0_EPOCH == pytest.approx(GPS_DROPOUT[0], abs=0.02)

    motors = streams["/bunker_status"].table
    t = motors["t"].to_numpy() - T0_EPOCH
    wr, wl = truth.sprockets_at(t)
    assert np.allclose(motors["sprocket_right"], wr, atol=1e-9)
    assert np.allclose(motors["sprocket_left"], wl, atol=1e-9)  # left rpm negative, sign -1

    cmd = streams["/cmd_vel"].table
    assert cmd["cmd_v"].max() == pytest.approx(0.5)
    assert set(np.unique(cmd["cmd_omega"])) == {0.0, 0.5}


def test_status_needs_gear_ratio(ros2_mcap_bag):
    contents = read_bag(ros2_mcap_bag, BagOptions(tf_child_frame="bunker"))
    assert "/bunker_status" not in {r.info.stream for r in contents.recordings}
    assert any("gear_ratio" in s for s in contents.skipped)
    with pytest.raises(ValueError, match="gear_ratio"):
        read_bag_topic(ros2_mcap_bag, "/bunker_status")
    with pytest.raises(ValueError, match="gear_ratio"):
        BagOptions(gear_ratio=-2.0)


def test_missing_topic_names_bag_and_topics(ros1_bag):
    with pytest.raises(KeyError, match=r"/odom.*topics present.*/imu/data"):
        read_bag_topic(ros1_bag, "/odom")


def test_empty_bags(tmp_path):
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(tmp_path / "empty2", version=9) as w:
        w.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=store)
    with pytest.raises(ValueError, match="no messages"):
        read_bag(tmp_path / "empty2")
    with Writer1(tmp_path / "empty1.bag") as w:
        w.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=get_typestore(Stores.ROS1_NOETIC))
    with pytest.raises(ValueError, match="no messages"):
        read_bag(tmp_path / "empty1.bag")


def test_not_a_bag(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_bag(tmp_path / "nothing")
    (tmp_path / "dir").mkdir()
    with pytest.raises(ValueError, match="metadata.yaml"):
        read_bag(tmp_path / "dir")
    (tmp_path / "fake.bag").write_bytes(b"not a bag at all")
    with pytest.raises(ValueError, match="ROSBAG"):
        read_bag(tmp_path / "fake.bag")


def test_foreign_bunker_status_definition_is_a_clear_error(tmp_path):
    """A bag embedding a different BunkerStatus definition is read with it and rejected by name."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(
        get_types_from_msg(
            "std_msgs/Header header\nfloat64 battery_voltage\n", "bunker_msgs/msg/BunkerStatus"
        )
    )
    cls, hdr, stamp = (
        store.types["bunker_msgs/msg/BunkerStatus"],
        store.types["std_msgs/msg/Header"],
        store.types["builtin_interfaces/msg/Time"],
    )
    with Writer(tmp_path / "foreign", version=9) as w:
        c = w.add_connection("/bunker_status", "bunker_msgs/msg/BunkerStatus", typestore=store)
        msg = cls(header=hdr(stamp=stamp(sec=1, nanosec=0), frame_id=""), battery_voltage=48.0)
        w.write(c, 10**9, store.serialize_cdr(msg, "bunker_msgs/msg/BunkerStatus"))
    with pytest.raises(ValueError, match=r"foreign.*BunkerStatus does not match.*battery_voltage"):
        read_bag(tmp_path / "foreign", BagOptions(gear_ratio=10.0))
