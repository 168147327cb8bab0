"""preprocess(): sources -> measured.csv + preprocess.json, against the synthetic ground truth."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pandas as pd
import pytest
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore
from synth_recordings import GEAR_RATIO, GPS_DROPOUT, IMU_CSV_OFFSET, LONG_GAP, SHORT_GAP, T0_EPOCH

from bunker.cli import main as cli_main
from bunker.data.preprocess import (
    PreprocessOptions,
    load_options,
    options_from_dict,
    preprocess,
    preprocess_cli,
)
from bunker.data.sync import find_onset

STEADY = (3.5, 8.5)  # on the circle, V = 0.5 m/s, yaw rate 0.5 rad/s


def _read(out):
    return pd.read_csv(out / "measured.csv"), json.loads((out / "preprocess.json").read_text())


def _steady(df, t_true, extra=None):
    m = (
        (t_true > STEADY[0])
        & (t_true < STEADY[1])
        & ~((t_true > SHORT_GAP[0] - 0.2) & (t_true < SHORT_GAP[1] + 0.2))
    )
    return m if extra is None else m & extra


def test_bag_to_measured_csv(ros2_mcap_bag, truth, tmp_path):
    out = tmp_path / "out"
    summary = preprocess(
        [ros2_mcap_bag], out, PreprocessOptions(tf_child_frame="bunker", gear_ratio=GEAR_RATIO)
    )
    df, js = _read(out)
    assert js == json.loads(json.dumps(summary))
    assert list(df.columns)[:7] == ["t", "x", "y", "z", "roll", "pitch", "yaw"]
    assert {"vx", "vy", "speed", "yaw_rate", "pitch_rate", "long_accel", "sprocket_right", "imu_gz"} <= set(
        df
    )
    assert "cmd_v" not in df and "fix_quality" not in df  # only project columns
    t = df["t"].to_numpy()
    assert t[0] == 0.0 and np.allclose(np.diff(t), 0.02)
    t_true = t + js["clock"]["t0_reference_clock"] - T0_EPOCH
    m = _steady(df, t_true)
    assert np.nanmax(np.abs(df["speed"][m] - 0.5)) < 0.02
    assert np.nanmax(np.abs(df["yaw_rate"][m] - 0.5)) < 0.03
    assert np.nanmax(np.abs(df["yaw"] - truth.at("yaw", t_true))) < 6e-3
    assert np.nanmax(np.abs(df["x"] - truth.at("x", t_true))) < 4e-3
    assert np.nanmax(np.abs(df["pitch_rate"] - truth.rates_at(t_true)[:, 1])) < 0.01
    assert np.nanmax(np.abs(df["long_accel"] - truth.force_at(t_true)[:, 0])) < 0.06
    wr, _ = truth.sprockets_at(t_true)
    assert np.nanmax(np.abs(df["sprocket_right"] - wr)) < 1e-3
    # the short occlusion is interpolated, the long one is NaN and both are reported
    in_long = (t_true > LONG_GAP[0] + 0.02) & (t_true < LONG_GAP[1] - 0.02)
    in_short = (t_true > SHORT_GAP[0]) & (t_true < SHORT_GAP[1])
    assert df["x"][in_long].isna().all() and df["x"][in_short].notna().all()
    pose = next(s for s in js["streams"] if s["role"] == "pose")
    assert pose["stream"] == "/tf:bunker" and pose["rate_hz"] == pytest.approx(100.0, rel=0.01)
    assert [g["filled"] for g in pose["gaps"]] == [True, False]
    assert js["selection"]["imu"].endswith("/imu/data")
    assert any("ignored" in s and "/vicon/bunker/pose2d" in s for s in js["skipped"])
    assert js["time_base"]["rate_hz"] == 50.0
    cols = {c["name"]: c for c in js["columns"]}
    assert cols["speed"]["unit"] == "m/s" and "sqrt" in js["derivations"]["speed"]


def test_vicon_and_imu_csv_clock_sync(vicon_csv, imu_csv, truth, tmp_path):
    out = tmp_path / "out"
    preprocess([vicon_csv, imu_csv], out, PreprocessOptions(vicon_object="Bunker"))
    df, js = _read(out)
    (off,) = js["clock"]["offsets"]
    assert off["offset_s"] == pytest.approx(-IMU_CSV_OFFSET, abs=5e-3)
    assert off["correlation"] > 0.95 and "cross-correlation" in off["method"]
    t_true = df["t"].to_numpy()  # the Vicon clock starts at the true time 0
    ok = df["imu_gz"].notna()
    assert np.max(np.abs(df["imu_gz"][ok] - truth.rates_at(t_true[ok])[:, 2])) < 0.012


def test_onset_and_frame_alignment(ros1_bag, truth, tmp_path):
    out = tmp_path / "out"
    opt = PreprocessOptions(
        tf_child_frame="bunker", gear_ratio=GEAR_RATIO, sim_onset_time=1.0, initial_pose=(0.0, 0.0, 0.0)
    )
    preprocess([ros1_bag], out, opt)
    df, js = _read(out)
    assert js["onset"]["signal"] == "sprocket"
    t = df["t"].to_numpy()
    assert t[0] == 0.0
    assert find_onset(t, df["sprocket_right"], 0.5, min_duration=0.1) == pytest.approx(1.0, abs=0.021)
    first = df["t"] < 0.2
    assert np.abs(df["x"][first]).max() < 5e-3 and np.abs(df["y"][first]).max() < 5e-3
    assert np.abs(df["yaw"][first]).max() < 5e-3
    fa = js["frame_alignment"]
    assert fa["rotation"] == pytest.approx(-0.4, abs=3e-3) and fa["initial"][:2] == pytest.approx(
        [1.2, -0.7], abs=3e-3
    )
    # distance travelled and turning are unchanged by the alignment
    t_true = t + js["clock"]["t0_reference_clock"] - T0_EPOCH
    m = _steady(df, t_true)
    assert np.nanmax(np.abs(df["speed"][m] - 0.5)) < 0.02
    assert np.nanmax(np.abs(df["yaw"] - (truth.at("yaw", t_true) - 0.4))) < 8e-3


def test_gnss_and_imu_need_a_clock_offset(nmea_log, imu_csv, truth, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=r"cannot relate the clock of .*imu.csv.*clock_offsets"):
        preprocess([nmea_log, imu_csv], out)
    assert not out.exists()
    cfg = tmp_path / "pp.yaml"
    cfg.write_text(f"clock_offsets: {{imu.csv: {T0_EPOCH - IMU_CSV_OFFSET!r}}}\nmax_gnss_gap_s: 0.5\n")
    args = argparse.Namespace(source=[str(nmea_log), str(imu_csv)], out=str(out), config=str(cfg))
    assert preprocess_cli(args) == 0
    df, js = _read(out)
    assert js["clock"]["offsets"][0]["method"] == "clock_offsets"
    t_true = df["t"].to_numpy() + js["clock"]["t0_reference_clock"] - T0_EPOCH
    drop = (t_true > GPS_DROPOUT[0] + 0.05) & (t_true < GPS_DROPOUT[1] - 0.05)
    assert df["x"][drop].isna().all()
    gnss = next(s for s in js["streams"] if s["role"] == "gnss")
    assert [g["filled"] for g in gnss["gaps"]] == [False]
    # no pose, no IMU orientation: the heading is the GNSS course, the IMU yaw rate integrated in between
    assert js["frames"]["heading"]["source"] == "gnss_course" and js["warnings"] == []
    assert "IMU rate about world z" in js["derivations"]["yaw_rate"]
    near_drop = (t_true > GPS_DROPOUT[0] - 0.3) & (t_true < GPS_DROPOUT[1] + 0.3)  # derivative window edges
    m = _steady(df, t_true, extra=~near_drop)
    assert np.nanmax(np.abs(df["speed"][m] - 0.5)) < 0.08
    assert np.nanmax(np.abs(df["yaw_rate"][m] - truth.at("yaw_rate", t_true[m]))) < 0.03
    yaw_err = np.angle(np.exp(1j * (df["yaw"][m] - truth.at("yaw", t_true[m]))))
    assert np.nanmax(np.abs(yaw_err)) < 0.08  # 4.6 deg: the course over 2 s chords, offset over 10 s


def test_failures_leave_no_partial_outputs(ros2_sqlite_bag, tmp_path, monkeypatch):
    out = tmp_path / "out"
    with pytest.raises(FileNotFoundError, match="missing.bag"):
        preprocess([ros2_sqlite_bag, tmp_path / "missing.bag"], out)
    assert not out.exists()
    out.mkdir()
    opt = PreprocessOptions(tf_child_frame="bunker", sim_onset_time=1.0, onset_threshold=1e6)
    with pytest.raises(ValueError, match=r"onset_signal 'cmd'.*never exceeds"):
        preprocess([ros2_sqlite_bag], out, opt)
    assert list(out.iterdir()) == []
    with pytest.raises(KeyError, match=r"/nope.*topics present"):
        preprocess([ros2_sqlite_bag], out, PreprocessOptions(bag_topics=("/nope",)))

    calls = []

    def failing_replace(src, dst):
        calls.append(dst)
        raise OSError("disk full")

    monkeypatch.setattr("os.replace", failing_replace)  # the one writer, bunker.atomic
    with pytest.raises(OSError, match="disk full"):
        preprocess([ros2_sqlite_bag], out, PreprocessOptions(tf_child_frame="bunker"))
    assert calls and list(out.iterdir()) == []  # temporary files removed


def test_empty_bag_and_no_sources(tmp_path):
    with Writer(tmp_path / "empty", version=9) as w:
        w.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=get_typestore(Stores.ROS2_HUMBLE))
    with pytest.raises(ValueError, match="no messages"):
        preprocess([tmp_path / "empty"], tmp_path / "out")
    with pytest.raises(ValueError, match="no source"):
        preprocess([], tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_config_validation(tmp_path, capsys, nmea_log):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("rate_hz: 50\nmax_gap: 0.2\n")
    with pytest.raises(
        ValueError, match=r"bad.yaml: unknown option\(s\) \['max_gap'\]; allowed: .*max_gap_s"
    ):
        load_options(cfg)
    args = argparse.Namespace(source=[str(nmea_log)], out=str(tmp_path / "o"), config=str(cfg))
    with pytest.raises(ValueError, match="unknown option"):
        preprocess_cli(args)
    assert not (tmp_path / "o").exists()
    assert (
        cli_main(
            ["preprocess", "--source", str(nmea_log), "--out", str(tmp_path / "o"), "--config", str(cfg)]
        )
        == 2
    )
    assert "unknown option" in capsys.readouterr().err
    with pytest.raises(FileNotFoundError):
        load_options(tmp_path / "none.yaml")
    for doc, match in [
        ({"rate_hz": "fast"}, "must be a number"),
        ({"rate_hz": -1.0}, "must be > 0"),
        ({"initial_pose": [1.0]}, r"\[x, y\] or \[x, y, yaw\]"),
        ({"sync_imu": 1}, "true or false"),
        ({"onset_signal": "magic"}, "allowed"),
        ({"pose_offset_body": [0, 0]}, "list of 3"),
        ({"clock_offsets": [1]}, "map file names"),
        ({"derivative": None}, "must not be null"),
    ]:
        with pytest.raises(ValueError, match=match):
            options_from_dict(doc, where="cfg.yaml")
    ok = options_from_dict({"initial_pose": [0, 0, 1], "clock_offsets": {"a.csv": 2}, "gear_ratio": None})
    assert ok.initial_pose == (0.0, 0.0, 1.0) and ok.clock_offsets == {"a.csv": 2.0}
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert load_options(empty) == PreprocessOptions()


def test_stream_selection_body_offset_and_rtk_flags(vicon_csv, ros2_sqlite_bag, nmea_log, truth, tmp_path):
    plain, shifted = tmp_path / "plain", tmp_path / "shifted"
    preprocess([vicon_csv], plain, PreprocessOptions(vicon_object="Bunker"))
    preprocess(
        [vicon_csv], shifted, PreprocessOptions(vicon_object="Bunker", pose_offset_body=(0.1, 0.0, 0.0))
    )
    a, b = pd.read_csv(plain / "measured.csv"), pd.read_csv(shifted / "measured.csv")
    ok = a["x"].notna()
    expect = 0.1 * np.cos(a["yaw"][ok]) * np.cos(a["pitch"][ok])
    assert np.max(np.abs(b["x"][ok] - a["x"][ok] - expect)) < 1e-3  # RP 0.1 m ahead of the marker origin

    out = tmp_path / "sel"
    opt = PreprocessOptions(pose_source="/vicon/bunker/pose2d", tf_child_frame="bunker")
    summary = preprocess([ros2_sqlite_bag], out, opt)
    assert summary["selection"]["pose"].endswith("/vicon/bunker/pose2d")
    df = pd.read_csv(out / "measured.csv")
    assert "pitch" in df  # a planar pose: pitch and roll come from the IMU orientation
    with pytest.raises(KeyError, match=r"imu_source = 'nope' matches no imu stream"):
        preprocess([ros2_sqlite_bag], tmp_path / "x", PreprocessOptions(imu_source="nope"))
    with pytest.raises(KeyError, match=r"clock_offsets: key\(s\) \['imu.cvs'\] match no source"):
        preprocess([ros2_sqlite_bag], tmp_path / "x", PreprocessOptions(clock_offsets={"imu.cvs": 1.0}))
    assert not (tmp_path / "x").exists()

    summary = preprocess([nmea_log], tmp_path / "gnss")
    (gnss,) = [s for s in summary["streams"] if s["role"] == "gnss"]
    (interval,) = gnss["rtk_float_intervals"]
    assert interval == pytest.approx([4.0, 4.9], abs=1e-3)  # GPS_FLOAT, on the output time base
