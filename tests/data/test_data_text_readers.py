"""Vicon CSV, NMEA and IMU CSV readers, and source detection."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest
from synth_recordings import (
    GNSS_ORIGIN,
    GPS_DROPOUT,
    GPS_FLOAT,
    IMU_CSV_OFFSET,
    LONG_GAP,
    SHORT_GAP,
    T0_EPOCH,
    gga_sentence,
    make_truth,
    rmc_sentence,
    write_nmea,
)

from bunker.conventions import G_N
from bunker.data import detect_source, read_imu_csv, read_nmea, read_vicon_csv
from bunker.data.nmea import nmea_checksum

# ------------------------------------------------------------------------------------------ Vicon CSV


def test_vicon_csv_recovers_truth(vicon_csv, truth):
    rec = read_vicon_csv(vicon_csv, object_name="Bunker")
    assert rec.info.stream == "Bunker:Bunker"
    assert rec.info.rate_hz == pytest.approx(100.0)
    assert rec.info.clock_domain.startswith("relative:")
    tab = rec.table
    t = tab["t"].to_numpy()
    assert t[0] == 0.0
    for c, tol in (("x", 3e-3), ("y", 3e-3), ("z", 3e-3), ("yaw", 6e-3), ("pitch", 6e-3), ("roll", 6e-3)):
        assert np.max(np.abs(tab[c] - truth.at(c, t))) < tol, c
    gaps = [(g.start, g.end) for g in rec.info.gaps]
    assert gaps == [pytest.approx(SHORT_GAP, abs=0.011), pytest.approx(LONG_GAP, abs=0.011)]


def test_vicon_csv_object_selection_errors(vicon_csv):
    with pytest.raises(ValueError, match=r"several objects .*Bunker:Bunker.*Wand:Wand"):
        read_vicon_csv(vicon_csv)
    with pytest.raises(KeyError, match=r"'Robot' not found.*Bunker:Bunker"):
        read_vicon_csv(vicon_csv, object_name="Robot")
    wand = read_vicon_csv(vicon_csv, object_name="Wand:Wand")
    assert np.allclose(wand.table[["x", "y", "z"]].to_numpy(), [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="rotation must be one of"):
        read_vicon_csv(vicon_csv, object_name="Bunker", rotation="quaternion")


def _vicon_text(
    units="rad,rad,rad,m,m,m", header="Frame,Sub Frame,RX,RY,RZ,TX,TY,TZ", rows=("1,0,0,0,0.5,1,2,3",)
):
    return "\n".join(["Objects", "120", ",,Bunker", header, ",," + units, *rows]) + "\n"


def test_vicon_csv_helical_and_units(tmp_path):
    p = tmp_path / "h.csv"
    rv = np.array([0.1, -0.05, 0.7])
    p.write_text(_vicon_text(rows=(f"10,0,{rv[0]},{rv[1]},{rv[2]},1,2,3", "11,0,0,0,0,1,2,3")))
    rec = read_vicon_csv(p, rotation="helical")
    from scipy.spatial.transform import Rotation

    ypr = Rotation.from_rotvec(rv).as_euler("ZYX")
    assert rec.table.loc[0, ["yaw", "pitch", "roll"]].to_numpy() == pytest.approx(ypr)
    assert rec.table["t"].tolist() == pytest.approx([0.0, 1 / 120])
    assert rec.table.loc[0, "x"] == 1.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (_vicon_text(units="deg,deg,deg,cm,cm,cm"), r"unit 'cm' of column TX"),
        (_vicon_text(header="Frame,Sub Frame,X,Y,Z"), "marker trajectories"),
        ("Markers\n100\n", "too short"),
        ("Markers\n100\n,,a\nFrame,Sub Frame\n,,\n", "line 1: expected a section name"),
        (_vicon_text(rows=("1,0,0,0,abc,1,2,3",)), "line 6: not a number"),
    ],
)
def test_vicon_csv_bad_inputs(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_vicon_csv(p)


# ----------------------------------------------------------------------------------------------- NMEA


def test_nmea_recovers_truth_and_counts_rejects(nmea_log, truth):
    rec = read_nmea(nmea_log, origin=GNSS_ORIGIN)
    tab = rec.table
    assert rec.info.clock == "gps_utc" and rec.info.clock_domain == "epoch"
    assert rec.info.rate_hz == pytest.approx(10.0, rel=1e-3)
    t = tab["t"].to_numpy() - T0_EPOCH
    assert np.allclose(np.diff(t)[:5], 0.1, atol=2e-3) and t[0] == pytest.approx(0.0, abs=1e-3)
    for c, tol in (("x", 0.03), ("y", 0.03), ("z", 0.06)):
        assert np.max(np.abs(tab[c] - truth.at(c, t))) < tol, c
    # RTK float flagged, no-fix dropped (a gap), corrupt and garbage lines counted
    in_float = (t >= GPS_FLOAT[0] - 1e-6) & (t < GPS_FLOAT[1] - 1e-6)
    assert tab["rtk_float"].to_numpy().tolist() == in_float.tolist()
    assert set(tab["fix_quality"]) == {4, 5}
    (gap,) = rec.info.gaps
    assert (gap.start - T0_EPOCH, gap.end - T0_EPOCH) == pytest.approx(GPS_DROPOUT, abs=0.11)
    assert rec.info.n_rejected == 2 + 7
    assert any("checksum mismatch" in n for n in rec.info.notes)
    moving = (t > 3.0) & (t < 8.5)
    assert np.nanmax(np.abs(tab["speed_over_ground"][moving] - 0.5)) < 1e-3


def test_nmea_strict_and_empty(nmea_log, tmp_path):
    with pytest.raises(ValueError, match=r"rover.nmea: line \d+: rejected NMEA sentence: checksum mismatch"):
        read_nmea(nmea_log, strict=True)
    bad = tmp_path / "bad.nmea"
    good = gga_sentence(T0_EPOCH, 45.0, 9.0, 100.0, 4)
    bad.write_text(good[:-2] + "00\n$GPGGA,garbled\nnot nmea at all\n")
    with pytest.raises(ValueError, match=r"bad.nmea: no valid GGA sentence \(3 rejected lines"):
        read_nmea(bad)
    nofix = tmp_path / "nofix.nmea"
    nofix.write_text(gga_sentence(T0_EPOCH, 45.0, 9.0, 100.0, 0) + "\n")
    with pytest.raises(ValueError, match=r"no GGA fix of accepted quality.*\(1 of quality 0;"):
        read_nmea(nofix)
    with pytest.raises(FileNotFoundError):
        read_nmea(tmp_path / "missing.nmea")
    weird = tmp_path / "weird.nmea"
    body = "GPGGA,xx,4807.038,N,01131.000,E,4,08,0.9,545.4,M,46.9,M,,"
    weird.write_text(f"${body}*{nmea_checksum(body):02X}\n{good}\n")
    rec = read_nmea(weird)
    assert rec.info.n_rejected == 1 and any("hhmmss" in n for n in rec.info.notes)


def test_nmea_midnight_rollover_and_no_date(tmp_path):
    truth = make_truth(duration=3.0)
    midnight = dt.datetime(2024, 5, 1, tzinfo=dt.UTC).timestamp()
    p = write_nmea(
        tmp_path / "m.nmea", truth, np.random.default_rng(0), t0_epoch=midnight - 1.0, duration=2.0
    )
    rec = read_nmea(p)
    t = rec.table["t"].to_numpy()
    assert t[0] == pytest.approx(midnight - 1.0, abs=1e-3)
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(midnight + 0.9, abs=1e-3)
    only_gga = tmp_path / "gga.nmea"
    only_gga.write_text(
        "\n".join(gga_sentence(midnight + 10 + 0.2 * k, 45.0, 9.0, 100.0, 4) for k in range(5))
    )
    rec = read_nmea(only_gga)
    assert rec.info.clock == "gps_time_of_day" and rec.info.clock_domain.startswith("relative:")
    assert rec.table["t"].iloc[0] == pytest.approx(10.0)
    assert rec.table["z"].abs().max() < 1e-6  # height = altitude + geoid separation, constant
    assert rmc_sentence(midnight, 45.0, 9.0, 1.0, 0.0).startswith("$GPRMC")


# -------------------------------------------------------------------------------------------- IMU CSV


def test_imu_csv_units_row_in_g_and_deg_s(imu_csv, truth):
    rec = read_imu_csv(imu_csv)
    tab = rec.table
    assert rec.info.rate_hz == pytest.approx(200.0)
    assert list(tab.columns) == ["t", "imu_ax", "imu_ay", "imu_az", "imu_gx", "imu_gy", "imu_gz"]
    t = tab["t"].to_numpy() - IMU_CSV_OFFSET
    rates, force = truth.rates_at(t), truth.force_at(t)
    for i, c in enumerate("xyz"):
        assert np.max(np.abs(tab[f"imu_g{c}"] - rates[:, i])) < 0.012
        assert np.max(np.abs(tab[f"imu_a{c}"] - force[:, i])) < 0.12
    assert tab["imu_az"].mean() == pytest.approx(G_N, abs=0.01)


def test_imu_csv_header_units_sidecar_and_frd(tmp_path):
    p = tmp_path / "h.csv"
    p.write_text("time [ms],ax [g],az (m/s^2),gz [deg/s],pitch [deg]\n0,0.1,-9.8,90,2\n10,0.2,-9.8,-90,4\n")
    rec = read_imu_csv(p, frame="FRD")
    tab = rec.table
    assert tab["t"].tolist() == pytest.approx([0.0, 0.01])
    assert tab["imu_ax"].tolist() == pytest.approx([0.1 * G_N, 0.2 * G_N])
    assert tab["imu_az"].tolist() == pytest.approx([9.8, 9.8])  # FRD z down -> FLU z up
    assert tab["imu_gz"].tolist() == pytest.approx([-np.pi / 2, np.pi / 2])
    assert tab["pitch"].tolist() == pytest.approx(np.radians([-2.0, -4.0]))
    q = tmp_path / "s.csv"
    q.write_text("stamp,wx,wy,wz\n1700000000.0,1,2,3\n1700000000.01,1,2,3\n")
    (tmp_path / "s.units.yaml").write_text("units: {stamp: s, wx: rad/s, wy: rad/s, wz: deg/s}\nframe: FLU\n")
    rec = read_imu_csv(q)
    assert rec.info.clock_domain == "epoch"
    assert rec.table["imu_gz"].iloc[0] == pytest.approx(np.radians(3.0))


@pytest.mark.parametrize(
    ("text", "sidecar", "match"),
    [
        ("t [s],ax\n0,1\n", None, r"no unit declared for column 'ax'.*units row"),
        ("t [s],ax [furlong]\n0,1\n", None, r"unit 'furlong' of column 'ax' not allowed for accel"),
        ("t [s],ax [g]\ns,m/s^2\n0,1\n", None, r"column 'ax' has conflicting units"),
        ("t [s],ax [g]\n0,1\n0.01,abc\n", None, r"column 'ax': value 'abc' is not a number"),
        ("x,y\n0,1\n", None, "no time column"),
        ("t [s],temp [degC]\n0,1\n", None, "no IMU column"),
        ("t,ax\n0,1\n", "units: {t: s}\nbogus: 1\n", r"unknown keys \['bogus'\]"),
    ],
)
def test_imu_csv_bad_inputs(tmp_path, text, sidecar, match):
    p = tmp_path / "imu.csv"
    p.write_text(text)
    if sidecar is not None:
        (tmp_path / "imu.units.yaml").write_text(sidecar)
    with pytest.raises(ValueError, match=match):
        read_imu_csv(p)


def test_imu_csv_missing_and_bad_frame(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_imu_csv(tmp_path / "none.csv")
    p = tmp_path / "imu.csv"
    p.write_text("t [s],ax [g]\n0,1\n")
    with pytest.raises(ValueError, match=r"frame 'NED' not allowed"):
        read_imu_csv(p, frame="NED")


# ------------------------------------------------------------------------------------------ detection


def test_detect_source(ros2_sqlite_bag, ros2_mcap_bag, ros1_bag, vicon_csv, nmea_log, imu_csv, tmp_path):
    expected = {
        ros2_sqlite_bag: "rosbag2_sqlite3",
        ros2_mcap_bag: "rosbag2_mcap",
        ros1_bag: "rosbag1",
        vicon_csv: "vicon_csv",
        nmea_log: "nmea",
        imu_csv: "imu_csv",
    }
    for path, fmt in expected.items():
        assert detect_source(path).format == fmt
    det = detect_source(ros2_mcap_bag)
    assert det.kinds == ("cmd", "gnss", "imu", "motors", "pose", "pose2d")
    assert det.topics["/imu/data"] == "sensor_msgs/msg/Imu"
    db = next(ros2_sqlite_bag.glob("*.db3"))
    assert detect_source(db).format == "rosbag2_sqlite3"
    txt = tmp_path / "gps.txt"
    txt.write_text(nmea_log.read_text())
    assert detect_source(txt).format == "nmea"
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="CSV not recognised"):
        detect_source(other)
    unknown = tmp_path / "notes.txt"
    unknown.write_text("hello\n")
    with pytest.raises(ValueError, match="format not recognised"):
        detect_source(unknown)
    with pytest.raises(FileNotFoundError):
        detect_source(tmp_path / "missing.bag")
