"""Issue 11 items 2-5, 16-18: recordings that used to be read into silently wrong tables."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from synth_recordings import (
    IMU_CSV_OFFSET,
    T0_EPOCH,
    gga_sentence,
    write_imu_csv,
    write_nmea,
    write_vicon_csv,
)

from bunker.conventions import G_N
from bunker.data import detect_source, read_imu_csv, read_nmea, read_vicon_csv
from bunker.data.preprocess import PreprocessOptions, preprocess

VICON_HEADER = 5  # header lines before the first frame of a synthetic Vicon export


def _lines(path):
    return path.read_text().splitlines()


def _frame_line(frame: int) -> int:
    """1-based file line of a frame of the synthetic Vicon export (frames start at 1)."""
    return VICON_HEADER + frame


# ------------------------------------------------------------------------- item 2: clock jumps back


@pytest.fixture
def imu_jump(tmp_path, truth, rng):
    """IMU CSV whose clock jumps back by 3 s at t = 8 s (600 samples at 200 Hz overlap)."""
    path = write_imu_csv(tmp_path / "imu.csv", truth, rng)
    lines = _lines(path)
    head, rows = lines[:2], lines[2:]
    t = np.array([float(r.split(",", 1)[0]) for r in rows])
    k = int(np.searchsorted(t, 8.0 + IMU_CSV_OFFSET))
    shifted = [f"{t[i] - 3.0:.4f},{rows[i].split(',', 1)[1]}" for i in range(k, len(rows))]
    path.write_text("\n".join(head + rows[:k] + shifted) + "\n")
    before, after = round(t[k - 1], 4), round(t[k] - 3.0, 4)
    return path, k + 3, before, after  # file line of the first sample after the jump, its times [s]


def test_imu_clock_jump_back_is_an_error_naming_the_line(imu_jump):
    path, line, before, after = imu_jump
    with pytest.raises(ValueError) as exc:
        read_imu_csv(path)
    msg = str(exc.value)
    assert f"{path}: stream 'imu.csv': time column 'time' is not strictly increasing" in msg
    assert f"first at line {line} ({before:.6f} s -> {after:.6f} s)" in msg
    assert "1 backward jump(s)" in msg and "repair_time" in msg


def test_imu_clock_jump_repair_is_reported_in_preprocess_json(imu_jump, tmp_path):
    path, line, before, after = imu_jump
    rec = read_imu_csv(path, repair_time=True)
    rep = rec.info.time_repair
    assert rep["backward_jumps"] == 1 and rep["repeated_times"] == 0
    assert rep["first"] == [{"at": f"line {line}", "t_before": before, "t_after": after}]
    assert rep["rows_dropped"] >= 550  # the overlapping 3 s at 200 Hz, minus times not hit exactly
    assert any("1 backward jump(s)" in n and "repair_time" in n for n in rec.info.notes)
    out = tmp_path / "out"
    summary = preprocess([path], out, PreprocessOptions(repair_time=True))
    (stream,) = summary["streams"]
    assert stream["time_repair"]["backward_jumps"] == 1
    assert (
        json.loads((out / "preprocess.json").read_text())["streams"][0]["time_repair"]
        == stream["time_repair"]
    )
    with pytest.raises(ValueError, match="not strictly increasing"):
        preprocess([path], tmp_path / "out2")


def test_nmea_clock_jump_back_is_an_error(tmp_path, truth, rng):
    path = write_nmea(tmp_path / "rover.nmea", truth, rng, corrupt=False)
    lines = _lines(path)
    bad = gga_sentence(T0_EPOCH + 1.0, 45.4786, 9.2272, 120.0, 4)  # a fix from 1 s, after the 3 s one
    k = 1 + 2 * 30  # index of the GGA of t = 3 s (a comment line, then GGA + RMC every 0.1 s)
    assert lines[k].startswith("$GPGGA") and lines[k + 1].startswith("$GPRMC")
    lines.insert(k + 2, bad)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        ValueError, match=rf"rover.nmea: stream 'GGA': time column 'GGA time' .* line {k + 3} "
    ):
        read_nmea(path)
    rec = read_nmea(path, repair_time=True)
    assert rec.info.time_repair["repeated_times"] == 0 and rec.info.time_repair["rows_dropped"] == 1


# ------------------------------------------------------------- items 3, 4, 17: Vicon CSV exports


def _vicon(tmp_path, truth, rng, edit):
    """A synthetic Vicon export (objects Bunker and Wand), its frame lines changed by ``edit``."""
    path = write_vicon_csv(tmp_path / "vicon.csv", truth, rng)
    lines = _lines(path)
    end = lines.index("")
    lines[VICON_HEADER:end] = edit(lines[VICON_HEADER:end])
    path.write_text("\n".join(lines) + "\n")
    return path


def _zero_bunker(rows, frames):
    out = list(rows)
    for f in frames:
        cells = out[f - 1].split(",")
        cells[2:8] = ["0"] * 6
        out[f - 1] = ",".join(cells)
    return out


def test_vicon_zero_poses_are_occlusions_reported_as_gaps(tmp_path, truth, rng):
    """Frames 301..320 (t = 3.00..3.19 s) exported as 0,0,0: no speed of metres per second."""
    path = _vicon(tmp_path, truth, rng, lambda rows: _zero_bunker(rows, range(301, 321)))
    rec = read_vicon_csv(path, object_name="Bunker")
    t = rec.table["t"].to_numpy()
    assert not ((t > 2.995) & (t < 3.195)).any()
    assert not (rec.table[["x", "y", "z"]].to_numpy() == 0.0).all(axis=1).any()
    assert any(g.start == pytest.approx(2.99) and g.end == pytest.approx(3.20) for g in rec.info.gaps)
    assert "20 frames with position exactly (0, 0, 0) taken as occlusions" in " ".join(rec.info.notes)
    assert "t = 3.000..3.190 s" in " ".join(rec.info.notes)
    summary = preprocess([path], tmp_path / "out", PreprocessOptions(vicon_object="Bunker"))
    measured = pd.read_csv(tmp_path / "out" / "measured.csv")
    assert np.nanmax(measured["speed"]) < 0.7  # truth 0.5 m/s
    assert np.nanmax(np.abs(measured["yaw_rate"])) < 1.0  # truth 0.5 rad/s
    gaps = [(g["start"], g["end"]) for g in summary["streams"][0]["gaps"]]
    assert any(a == pytest.approx(2.99) and b == pytest.approx(3.20) for a, b in gaps)


def test_vicon_single_zero_frame_is_dropped(tmp_path, truth, rng):
    path = _vicon(tmp_path, truth, rng, lambda rows: _zero_bunker(rows, [401]))
    rec = read_vicon_csv(path, object_name="Bunker")
    assert 4.0 not in set(np.round(rec.table["t"].to_numpy(), 6))
    assert "1 frames with position exactly (0, 0, 0)" in " ".join(rec.info.notes)


def _shift_x(rows, frame, dx_mm):
    out = list(rows)
    cells = out[frame - 1].split(",")
    cells[5] = f"{float(cells[5]) + dx_mm:.6f}"
    out[frame - 1] = ",".join(cells)
    return out


def test_vicon_jump_beyond_the_speed_bound_is_an_occlusion(tmp_path, truth, rng):
    """Frame 401 (t = 4 s) 2 m off: 200 m/s from its neighbours; a 2 cm wobble is kept."""
    path = _vicon(tmp_path, truth, rng, lambda rows: _shift_x(_shift_x(rows, 401, 2000.0), 601, 20.0))
    rec = read_vicon_csv(path, object_name="Bunker")
    t = np.round(rec.table["t"].to_numpy(), 6)
    assert 4.0 not in set(t) and 6.0 in set(t)
    note = "1 frames out of reach of the track at 10 m/s taken as occlusions: t = 4.000..4.000 s"
    assert note in rec.info.notes
    with pytest.raises(ValueError, match=r"max_speed must be positive"):
        read_vicon_csv(path, object_name="Bunker", max_speed=0.0)


def test_vicon_wrong_first_frame_and_multi_frame_glitch(tmp_path, truth, rng):
    """A wrong first frame, and frames 701..703 (t = 7.00..7.02 s) 3 m off, are dropped, nothing else."""

    def edit(rows):
        rows = _shift_x(rows, 1, 50_000.0)
        for f in (701, 702, 703):
            rows = _shift_x(rows, f, 3000.0)
        return rows

    path = _vicon(tmp_path, truth, rng, edit)
    rec = read_vicon_csv(path, object_name="Bunker")
    good = read_vicon_csv(write_vicon_csv(tmp_path / "good.csv", truth, np.random.default_rng(11)), "Bunker")
    assert rec.info.n_samples == good.info.n_samples - 4
    assert rec.table["t"].iloc[0] == pytest.approx(0.01)
    assert (
        "4 frames out of reach of the track at 10 m/s taken as occlusions: t = 0.000..0.000 s, 7.000..7.020 s"
        in (rec.info.notes)
    )


def test_vicon_repeated_frame_is_reported(tmp_path, truth, rng):
    def repeat(rows):
        return rows[:300] + [rows[299]] + rows[300:]  # frame 300 twice

    path = _vicon(tmp_path, truth, rng, repeat)
    line = _frame_line(300) + 1
    msg = (
        r"vicon.csv: stream 'Bunker:Bunker': time column 'Frame' .*"
        rf"0 backward jump\(s\), 1 repeated time\(s\); first at line {line} "
    )
    with pytest.raises(ValueError, match=msg):
        read_vicon_csv(path, object_name="Bunker")
    rec = read_vicon_csv(path, object_name="Bunker", repair_time=True)
    assert rec.info.time_repair["repeated_times"] == 1 and rec.info.time_repair["rows_dropped"] == 1
    assert rec.info.time_repair["first"][0]["at"] == f"line {line}"


def test_vicon_renumbered_frames_are_reported(tmp_path, truth, rng):
    def renumber(rows):  # the frame counter restarts at 1 after frame 600
        return rows[:600] + [f"{i + 1}," + r.split(",", 1)[1] for i, r in enumerate(rows[600:])]

    path = _vicon(tmp_path, truth, rng, renumber)
    msg = rf"'Frame' .*1 backward jump\(s\).*first at line {_frame_line(601)} \(5.990000 s -> 0.000000 s\)"
    with pytest.raises(ValueError, match=msg):
        read_vicon_csv(path, object_name="Bunker")
    with pytest.raises(ValueError, match="not strictly increasing"):
        preprocess([path], tmp_path / "out", PreprocessOptions(vicon_object="Bunker"))
    summary = preprocess([path], tmp_path / "out", PreprocessOptions(vicon_object="Bunker", repair_time=True))
    rep = summary["streams"][0]["time_repair"]
    assert rep["backward_jumps"] == 1 and rep["rows_dropped"] > 500


def test_vicon_several_objects_names_the_preprocess_option(tmp_path, truth, rng):
    path = write_vicon_csv(tmp_path / "vicon.csv", truth, rng)
    with pytest.raises(
        ValueError, match=r"several objects \['Bunker:Bunker', 'Wand:Wand'\]; .*option vicon_object"
    ):
        read_vicon_csv(path)
    with pytest.raises(ValueError, match="vicon_object"):
        preprocess([path], tmp_path / "out")


# ------------------------------------------------------------------------- item 5: IMU unit mismatch


def _imu_scaled(tmp_path, truth, rng, factor, units_row):
    path = write_imu_csv(tmp_path / "imu.csv", truth, rng)
    lines = _lines(path)
    rows = []
    for r in lines[2:]:
        c = r.split(",")
        c[1:4] = [f"{float(v) * factor:.6f}" for v in c[1:4]]
        rows.append(",".join(c))
    path.write_text("\n".join([lines[0], units_row, *rows]) + "\n")
    return path


def test_imu_values_in_m_s2_under_a_g_header(tmp_path, truth, rng):
    path = _imu_scaled(tmp_path, truth, rng, G_N, "s,g,g,g,deg/s,deg/s,deg/s,degC")
    with pytest.raises(ValueError) as exc:
        read_imu_csv(path)
    msg = str(exc.value)
    assert msg.startswith(
        f"{path}: accelerations ax, ay, az (declared unit g): median specific-force magnitude"
    )
    assert "the values look like m/s^2, not g" in msg and "at rest 96." in msg


def test_imu_values_in_g_under_a_m_s2_header(tmp_path, truth, rng):
    path = _imu_scaled(tmp_path, truth, rng, 1.0, "s,m/s^2,m/s^2,m/s^2,deg/s,deg/s,deg/s,degC")
    with pytest.raises(ValueError, match=r"at rest 1(\.\d+)? m/s\^2.*the values look like g, not m/s\^2"):
        read_imu_csv(path)


def test_imu_values_matching_no_usual_unit(tmp_path, truth, rng):
    path = _imu_scaled(tmp_path, truth, rng, 3.0, "s,g,g,g,deg/s,deg/s,deg/s,degC")
    with pytest.raises(
        ValueError, match=r"the values are 3(\.\d+)? g with the declared unit, no usual unit fits"
    ):
        read_imu_csv(path)


def test_imu_in_mg_is_recognised(tmp_path, truth, rng):
    path = _imu_scaled(tmp_path, truth, rng, 1000.0, "s,g,g,g,deg/s,deg/s,deg/s,degC")
    with pytest.raises(ValueError, match=r"look like mg, not g"):
        read_imu_csv(path)


# ----------------------------------------------------------------------- item 16: NMEA without fix


def test_nmea_every_fix_of_quality_zero(tmp_path):
    path = tmp_path / "nofix.nmea"
    fixes = [gga_sentence(T0_EPOCH + 0.1 * i, 45.0, 9.0, 100.0, 0) for i in range(40)]
    path.write_text("\n".join([*fixes[:20], "garbage line", *fixes[20:]]) + "\n")
    with pytest.raises(ValueError) as exc:
        read_nmea(path)
    msg = str(exc.value)
    assert "every fix was rejected for its fix quality (40 of quality 0; 0 = no fix)" in msg
    assert "nmea_accept_quality" in msg and "1 lines rejected (first: line 21)" in msg


def test_nmea_counts_per_quality(tmp_path):
    path = tmp_path / "gps.nmea"
    q = [1] * 5 + [2] * 3 + [0] * 2
    path.write_text(
        "\n".join(gga_sentence(T0_EPOCH + i, 45.0, 9.0, 100.0, k) for i, k in enumerate(q)) + "\n"
    )
    with pytest.raises(ValueError, match=r"\(2 of quality 0, 5 of quality 1, 3 of quality 2; 0 = no fix\)$"):
        read_nmea(path)


# --------------------------------------------------------------------- item 18: binary files


def _ascii_printable(msg: str) -> bool:
    return all(" " <= c <= "~" for c in msg)


@pytest.mark.parametrize("name", ["random.csv", "random.nmea", "random.txt"])
def test_random_bytes_give_a_printable_message(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(np.random.default_rng(3).bytes(5000))
    with pytest.raises(ValueError) as exc:
        detect_source(path)
    assert _ascii_printable(str(exc.value)) and "not a text file" in str(exc.value)
    with pytest.raises(ValueError) as exc:
        preprocess([path], tmp_path / "out")
    assert _ascii_printable(str(exc.value))


def test_binary_without_nul_bytes(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes(b"Zeit,Beschleunigung\n" + bytes(range(0x80, 0x100)) * 20)
    with pytest.raises(ValueError, match=r"not a text file \(byte 0x80 at offset 20 is not UTF-8 text\)"):
        detect_source(path)
    for reader in (read_imu_csv, read_vicon_csv):
        with pytest.raises(ValueError, match="not a text CSV file"):
            reader(path)


def test_unrecognised_text_is_quoted_printable(tmp_path):
    path = tmp_path / "table.csv"
    path.write_text("größe\u200b,wert\n1,2\n", encoding="utf-8")
    with pytest.raises(ValueError) as exc:
        detect_source(path)
    assert "first line 'gr??e?,wert'" in str(exc.value) and _ascii_printable(str(exc.value))


def test_strict_nmea_quotes_printable_text(tmp_path):
    path = tmp_path / "rover.nmea"
    good = gga_sentence(T0_EPOCH, 45.0, 9.0, 100.0, 4)
    path.write_text(f"{good}\n\x1b[2J$GPGGA,\u00e9\u00e9*00\n", encoding="utf-8")
    with pytest.raises(ValueError) as exc:
        read_nmea(path, strict=True)
    assert "line 2: rejected NMEA sentence" in str(exc.value) and _ascii_printable(str(exc.value))


def test_bag_header_stamps_going_back(tmp_path):
    """A PoseStamped topic whose header stamps jump back 1 s at message 50 (receive times increase)."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    from bunker.data import BagOptions, read_bag

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    stamps = [T0_EPOCH + 0.02 * i - (1.0 if i >= 50 else 0.0) for i in range(100)]
    with Writer(tmp_path / "run", version=9) as w:
        c = w.add_connection("/vicon/bunker", "geometry_msgs/msg/PoseStamped", typestore=store)
        for i, s in enumerate(stamps):
            sec = int(s)
            header = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((s - sec) * 1e9))),
                frame_id="w",
            )
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=0.01 * i, y=0.0, z=0.2),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            )
            msg = T["geometry_msgs/msg/PoseStamped"](header=header, pose=pose)
            w.write(c, int(round((T0_EPOCH + 0.02 * i) * 1e9)), store.serialize_cdr(msg, c.msgtype))
    msg = (
        r"run: stream '/vicon/bunker': time column 'header.stamp' .*1 backward jump\(s\).*first at sample 50"
    )
    with pytest.raises(ValueError, match=msg):
        read_bag(tmp_path / "run")
    (rec,) = read_bag(tmp_path / "run", BagOptions(repair_time=True)).recordings
    rep = rec.info.time_repair  # the last 50 stamps repeat the first 50: dropped, and counted
    assert rep["backward_jumps"] == 1 and rep["rows_dropped"] == 50 and rec.info.n_samples == 50
