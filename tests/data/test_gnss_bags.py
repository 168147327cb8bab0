"""Bags like issue 17's real recording: a non-RTK NavSatFix and wheel odometry, through preprocess and
scoring. The recording: a skid-steer robot outdoors, IMU at 30 Hz in ``imu_link``, a NavSatFix at 2.5 Hz
with status SBAS and 0.81 m^2 covariance, wheel odometry on ``/odom``. Its RTK twin: status GBAS_FIX at
10 Hz with the paper's 7 mm."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pymap3d
import pytest
from rosbags.rosbag1 import Writer as Writer1
from scipy.integrate import cumulative_trapezoid
from scipy.spatial.transform import Rotation
from synth_recordings import GNSS_ORIGIN, T0_EPOCH, _Msgs

from bunker.data.gnss_quality import derivative_noise_gain
from bunker.data.preprocess import PreprocessOptions, preprocess
from bunker.data.rosbag import make_typestore, read_bag
from bunker.metrics.accuracy import NOT_ASSESSED, RECEIVER_LIMITED
from bunker.steps.metrics import score_experiment, summarise

DURATION = 120.0
ODOM_SCALE = 1.05  # the wheel odometry over-reads the speed by 5 % (slip): it is not the truth


def _truth(t: np.ndarray) -> dict[str, np.ndarray]:
    """Planar drive: 0.6 m/s after a start at 2-4 s, yaw rate 0.2 sin(2 pi t / 40) rad/s."""
    fine = np.linspace(0.0, DURATION + 1.0, 120001)
    s = np.clip((fine - 2.0) / 2.0, 0.0, 1.0)
    v = 0.6 * s * s * (3 - 2 * s)
    w = 0.2 * np.sin(2 * np.pi * fine / 40.0)
    yaw = cumulative_trapezoid(w, fine, initial=0.0)
    x = cumulative_trapezoid(v * np.cos(yaw), fine, initial=0.0)
    y = cumulative_trapezoid(v * np.sin(yaw), fine, initial=0.0)
    cols = {"x": x, "y": y, "yaw": yaw, "v": v, "w": w}
    return {k: np.interp(t, fine, a) for k, a in cols.items()}


def _write_bag(path, *, fix_rate: float, status: int, sigma: float, cov_type: int, odom_topics=("/odom",)):
    """A ROS 1 bag: /imu/data (30 Hz, imu_link, with orientation), /fix (white noise of ``sigma`` per
    axis, covariance sigma^2), Odometry topics at 20 Hz (frame odom, child base_link)."""
    store = make_typestore(ros1=True)
    m = _Msgs(store)
    rng = np.random.default_rng(17)
    msgs: list[tuple[float, str, str, object]] = []
    ti = np.arange(0.0, DURATION, 1.0 / 30.0)
    tr = _truth(ti)
    quat = Rotation.from_euler("z", tr["yaw"][:, None]).as_quat()
    for t, q, w in zip(ti, quat, tr["w"], strict=True):
        imu = m.T["sensor_msgs/msg/Imu"](
            header=m.header(T0_EPOCH + t, "imu_link"),
            orientation=m.quat(q),
            orientation_covariance=np.zeros(9),
            angular_velocity=m.vec((0.0, 0.0, w)),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=m.vec((0.0, 0.0, 9.81)),
            linear_acceleration_covariance=np.zeros(9),
        )
        msgs.append((t, "/imu/data", "sensor_msgs/msg/Imu", imu))
    tg = np.arange(0.0, DURATION, 1.0 / fix_rate)
    tr = _truth(tg)
    e, n = tr["x"] + rng.normal(0, sigma, tg.size), tr["y"] + rng.normal(0, sigma, tg.size)
    lat, lon, h = pymap3d.enu2geodetic(e, n, np.zeros_like(e), *GNSS_ORIGIN)
    for t, la, lo, hh in zip(tg, lat, lon, h, strict=True):
        fix = m.T["sensor_msgs/msg/NavSatFix"](
            header=m.header(T0_EPOCH + t, "gps"),
            status=m.T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
            latitude=float(la),
            longitude=float(lo),
            altitude=float(hh),
            position_covariance=np.diag([sigma**2, sigma**2, (2 * sigma) ** 2]).ravel(),
            position_covariance_type=cov_type,
        )
        msgs.append((t, "/fix", "sensor_msgs/msg/NavSatFix", fix))
    to = np.arange(0.0, DURATION, 0.05)
    tr = _truth(to)
    T = m.T
    for topic in odom_topics:
        for t, x, y, yaw, v, w in zip(to, tr["x"], tr["y"], tr["yaw"], tr["v"], tr["w"], strict=True):
            q = Rotation.from_euler("z", yaw).as_quat()
            twist = T["geometry_msgs/msg/Twist"](
                linear=m.vec((ODOM_SCALE * v, 0.0, 0.0)), angular=m.vec((0, 0, w))
            )
            odom = T["nav_msgs/msg/Odometry"](
                header=m.header(T0_EPOCH + t, "odom"),
                child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=m.pose((ODOM_SCALE * x, ODOM_SCALE * y, 0.0), q), covariance=np.zeros(36)
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
            )
            msgs.append((t, topic, "nav_msgs/msg/Odometry", odom))
    msgs.sort(key=lambda r: r[0])
    with Writer1(path) as w:
        conns = {}
        for _, topic, msgtype, _ in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
        for t, topic, msgtype, msg in msgs:
            w.write(
                conns[topic], int(round((T0_EPOCH + t + 0.003) * 1e9)), store.serialize_ros1(msg, msgtype)
            )
    return path


@pytest.fixture(scope="module")
def sbas_bag(tmp_path_factory):
    return _write_bag(
        tmp_path_factory.mktemp("sbas") / "field.bag", fix_rate=2.5, status=1, sigma=0.9, cov_type=1
    )


@pytest.fixture(scope="module")
def rtk_bag(tmp_path_factory):
    return _write_bag(
        tmp_path_factory.mktemp("rtk") / "rtk.bag", fix_rate=10.0, status=2, sigma=0.007, cov_type=2
    )


def _perfect_model(path):
    """signals.csv of a model that is the truth, at 50 Hz."""
    t = np.arange(0.0, DURATION - 1.0, 0.02)
    tr = _truth(t)
    vx, vy = tr["v"] * np.cos(tr["yaw"]), tr["v"] * np.sin(tr["yaw"])
    df = pd.DataFrame(
        {"t": t, "x": tr["x"], "y": tr["y"], "yaw": tr["yaw"], "vx": vx, "vy": vy, "speed": tr["v"]}
    )
    df["v_forward"], df["yaw_rate"] = tr["v"], tr["w"]
    df.to_csv(path, index=False)
    return path


def _preprocess(bag, out):
    preprocess([bag], out, PreprocessOptions(gnss_origin=GNSS_ORIGIN))
    return pd.read_csv(out / "measured.csv"), json.loads((out / "preprocess.json").read_text())


SCORED = ["x", "y", "vx", "vy", "speed", "v_forward", "yaw_rate"]


def test_sbas_navsatfix_per_fix_type_and_sigma(sbas_bag):
    recs = {r.info.stream: r for r in read_bag(sbas_bag).recordings}
    fix = recs["/fix"].table
    assert set(fix["gnss_fix_type"]) == {"sbas"} and set(fix["gnss_sigma_source"]) == {"covariance"}
    np.testing.assert_allclose(fix["gnss_sigma_h_m"], 0.9)
    assert recs["/fix"].info.rate_hz == pytest.approx(2.5)
    odom = recs["/odom"]
    assert odom.info.kind == "odom" and {"odom_v_forward", "odom_yaw_rate"} <= set(odom.table.columns)
    assert any("('odom', 'base_link')" in n for n in odom.info.notes)


def test_sbas_recording_accuracy_in_preprocess_json_and_scores(sbas_bag, tmp_path, capsys):
    """preprocess.json says SBAS, 0.9 m, metre class; the perfect model's vx, vy TIC is the receiver's
    (marked receiver-limited, close to the predicted floor, a warning on stderr); x, y over a ~70 m drive
    are fine; the IMU yaw rate is not assessed."""
    measured, pre = _preprocess(sbas_bag, tmp_path / "pre")
    acc = pre["gnss_accuracy"]
    assert acc["stream"].endswith(":/fix")
    assert acc["fix_types"] == {"sbas": 1.0} and acc["main_fix_type"] == "sbas"
    assert acc["sigma_h_m"]["median"] == pytest.approx(0.9) and acc["accuracy_class"] == "metre"
    assert acc["used_for"] == ["x", "y", "vx", "vy", "speed", "v_forward"]
    # the 2 s derivative window at 2.5 Hz (5 fixes at least), 101 samples at 50 Hz
    assert acc["derivative_gain_per_s"] == pytest.approx(
        derivative_noise_gain(2.5, 0.02, window=101), rel=1e-3
    )
    assert acc["signal_noise"]["vx"]["sigma"] == pytest.approx(0.9 * acc["derivative_gain_per_s"])
    assert acc["signal_noise"]["x"]["sigma"] == pytest.approx(0.9)
    stream = next(s for s in pre["streams"] if s["stream"] == "/fix")
    assert stream["accuracy"]["accuracy_class"] == "metre"

    sim = _perfect_model(tmp_path / "signals.csv")
    table = score_experiment(
        sim, tmp_path / "scores.csv", "fig15", measured_csv=tmp_path / "pre" / "measured.csv", signals=SCORED
    )
    row = table.set_index("signal")
    for c in ("vx", "vy", "speed", "v_forward"):
        assert row.loc[c, "accuracy"] == RECEIVER_LIMITED, c
        assert row.loc[c, "tic_floor"] >= 0.1, c
    for c in ("vx", "vy"):  # the rule predicts what the receiver alone does to a perfect model
        assert row.loc[c, "tic"] > 0.1
        assert 0.5 < row.loc[c, "tic"] / row.loc[c, "tic_floor"] < 1.5, row.loc[c]
    for c in ("x", "y"):  # 0.9 m against tens of metres: the TIC is the model's
        assert row.loc[c, "accuracy"] == "ok" and row.loc[c, "tic_floor"] < 0.1 and row.loc[c, "tic"] < 0.1, c
    assert row.loc["yaw_rate", "accuracy"] == NOT_ASSESSED and math.isnan(row.loc["yaw_rate", "tic_floor"])
    assert set(table["gnss_accuracy"]) == {"metre: sbas (100% of fixes), median sigma 0.9 m, positions used"}
    err = capsys.readouterr().err
    assert "fig15 vx: TIC" in err and "receiver-limited" in err and "fig15 x:" not in err
    back = pd.read_csv(tmp_path / "scores.csv")
    assert list(back["accuracy"][back.signal.isin(["vx", "vy"])]) == [RECEIVER_LIMITED] * 2

    # the report: summary and runs tables carry the flag and the receiver's class
    (tmp_path / "run.json").write_text(json.dumps({"experiment": "fig15", "variant": ""}))
    out = tmp_path / "metrics"
    summary = summarise(
        [tmp_path / "scores.csv"],
        [tmp_path / "run.json"],
        out / "scores.csv",
        out / "summary.csv",
        out / "runs.csv",
        out / "summary.png",
        measured={"fig15": True},
    )
    s = summary.set_index("signal")
    assert s.loc["vx", "accuracy"] == RECEIVER_LIMITED and s.loc["vx", "status"] == "ok"
    runs = pd.read_csv(out / "runs.csv")
    assert runs["gnss_accuracy"].iloc[0].startswith("metre: sbas")


def test_rtk_recording_is_not_receiver_limited(rtk_bag, tmp_path, capsys):
    measured, pre = _preprocess(rtk_bag, tmp_path / "pre")
    acc = pre["gnss_accuracy"]
    assert acc["fix_types"] == {"rtk_fixed": 1.0} and acc["accuracy_class"] == "centimetre"
    sim = _perfect_model(tmp_path / "signals.csv")
    table = score_experiment(
        sim, tmp_path / "scores.csv", "fig15", measured_csv=tmp_path / "pre" / "measured.csv", signals=SCORED
    )
    row = table.set_index("signal")
    for c in ("x", "y", "vx", "vy", "speed"):
        assert row.loc[c, "accuracy"] == "ok" and row.loc[c, "tic_floor"] < 0.05, row.loc[c]
        assert row.loc[c, "tic"] < 0.05, row.loc[c]
    assert "receiver-limited" not in capsys.readouterr().err


def test_odometry_is_its_own_columns_never_the_truth(sbas_bag, tmp_path):
    """The /odom twist becomes odom_v_forward / odom_yaw_rate (the 5 % over-read kept); positions come
    from the GNSS, not from the odometry's pose."""
    measured, pre = _preprocess(sbas_bag, tmp_path / "pre")
    assert pre["selection"]["odom"].endswith(":/odom") and "pose" not in pre["selection"]
    assert pre["selection"]["gnss"].endswith(":/fix")
    tr = _truth(measured["t"].to_numpy())
    ok = measured["t"] > 5.0
    np.testing.assert_allclose(measured["odom_v_forward"][ok], ODOM_SCALE * tr["v"][ok], atol=2e-3)
    np.testing.assert_allclose(measured["odom_yaw_rate"][ok], tr["w"][ok], atol=2e-3)
    cols = {c["name"]: c for c in pre["columns"]}
    assert cols["odom_v_forward"]["source"].startswith("odom:") and cols["x"]["source"].startswith("gnss:")
    # x is the GNSS's (0.9 m noise), not the odometry pose's (5 % long): within the receiver's noise
    assert np.sqrt(np.mean((measured["x"] - tr["x"]) ** 2)) < 1.0


def test_odometry_named_as_pose_source_is_the_truth(tmp_path):
    bag = _write_bag(
        tmp_path / "gt.bag",
        fix_rate=2.5,
        status=1,
        sigma=0.9,
        cov_type=1,
        odom_topics=("/ground_truth/odom", "/odom"),
    )
    measured, pre = _preprocess(bag, tmp_path / "pre")
    # a topic named ground truth is not the drive's odometry, and not used unless named
    assert pre["selection"]["odom"].endswith(":/odom") and "pose" not in pre["selection"]
    assert any("/ground_truth/odom not used: named as ground truth" in s for s in pre["skipped"])
    preprocess(
        [bag], tmp_path / "gt", PreprocessOptions(gnss_origin=GNSS_ORIGIN, pose_source="/ground_truth/odom")
    )
    pre = json.loads((tmp_path / "gt" / "preprocess.json").read_text())
    assert pre["selection"]["pose"].endswith(":/ground_truth/odom")
    assert pre["gnss_accuracy"]["used_for"] == [] and pre["gnss_accuracy"]["signal_noise"] == {}
    measured = pd.read_csv(tmp_path / "gt" / "measured.csv")
    tr = _truth(measured["t"].to_numpy())
    np.testing.assert_allclose(measured["x"], ODOM_SCALE * tr["x"], atol=1e-3)


def test_cli_prints_the_accuracy_class(sbas_bag, tmp_path, capsys):
    from bunker import cli

    assert cli.main(["preprocess", "--source", str(sbas_bag), "--out", str(tmp_path / "pre")]) == 0
    out = capsys.readouterr().out
    assert "GNSS accuracy: metre: sbas (100% of fixes)" in out and "odom_v_forward" in out
