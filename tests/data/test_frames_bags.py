"""Issue 17 items 1-3 end to end: bags of an outdoor drive (frames_bags.py) through ``preprocess``.

Each bag reproduces one case of a real recording: an IMU mounted rotated (with and without ``/tf_static``),
a driver reporting the gravity vector, a magnetometer heading with an offset, an IMU heading that is wrong.
The truth drives forward at 0.9 m/s, so ``v_forward`` must be +0.9 while driving straight.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pandas as pd
import pytest
from frames_bags import STRAIGHT, ImuCase, V, drive_truth, write_drive_bag

from bunker.cli import main as cli_main
from bunker.conventions import G_N
from bunker.data.preprocess import PreprocessOptions, options_from_dict, preprocess
from bunker.data.rosbag import read_bag

ROTATED = (90.0, 0.0, 0.0)  # the IMU: at rest (0, 9.81, 0) in its own frame
GENERAL = ((30.0, -20.0, 120.0), (0.3, 0.1, 0.2))


def _run(tmp_path, case, name, ros1=True, **options):
    bag = write_drive_bag(tmp_path / (f"{name}.bag" if ros1 else name), case, ros1=ros1)
    out = tmp_path / f"out_{name}"
    err = io.StringIO()
    js = preprocess([bag], out, PreprocessOptions(**options), warn=err)
    df = pd.read_csv(out / "measured.csv")
    assert js == json.loads((out / "preprocess.json").read_text())
    return df, js, err.getvalue()


def _straight(df):
    m = np.zeros(len(df), bool)
    for a, b in STRAIGHT:
        m |= (df.t > a) & (df.t < b)
    return m


def _rest(df):
    return df.t < 2.5


def _assert_body_frame_right(df):
    """Gravity on +z at rest, level attitude, forward speed +0.9 m/s, the yaw rate of the turn."""
    rest, straight = _rest(df), _straight(df)
    assert df.imu_az[rest].mean() == pytest.approx(G_N, abs=0.05)
    assert np.abs(df[["imu_ax", "imu_ay"]][rest].mean()).max() < 0.05
    if "roll" in df:
        assert np.abs(df.roll[rest]).max() < 0.01 and np.abs(df.pitch[rest]).max() < 0.01
    assert df.v_forward[straight].mean() == pytest.approx(V, abs=0.03)
    turn = (df.t > 15.0) & (df.t < 18.5)
    assert df.imu_gz[turn].mean() == pytest.approx(np.pi / 10, abs=0.01)
    truth = drive_truth()
    yaw_err = np.angle(np.exp(1j * (df.yaw - truth.at("yaw", df.t.to_numpy()))))
    assert np.nanmax(np.abs(yaw_err[straight])) < np.radians(4.0)


def test_a_well_mounted_imu_gives_no_warning(tmp_path):
    df, js, err = _run(tmp_path, ImuCase(frame_id="base_link"), "good")
    assert js["warnings"] == [] and err == ""
    fr = js["frames"]
    assert fr["imu_mount"]["rotation_source"] == "IMU frame_id 'base_link' is the body frame"
    assert fr["gravity_check"]["passed"] and fr["gravity_check"]["angle_deg"] < 1.0
    assert fr["heading"]["source"] == "imu" and fr["heading"]["checks"]["imu_vs_course"]["passed"]
    _assert_body_frame_right(df)


def test_a_rotated_imu_without_tf_is_reported_with_the_rotation_that_aligns_it(tmp_path):
    """The issue's recording: without the mount, preprocess.json and stderr say that the IMU frame is not
    the body frame, where gravity points and the mount that would fix it; the heading falls back to
    the GNSS course, so v_forward still has the right sign."""
    df, js, err = _run(tmp_path, ImuCase(mount_rpy_deg=ROTATED), "rotated")
    w, rate = js["warnings"]
    assert (
        rate.startswith("yaw-rate check: the IMU rate about body z is")
        and "x the rate of GNSS course" in rate
    )
    assert abs(js["frames"]["heading"]["yaw_rate_check"]["gain"]) < 0.05  # another axis's rate
    assert "held in between" in js["frames"]["heading"]["fusion"]  # not the IMU's wrong axis
    assert w.startswith("IMU frame is not the body frame") and "gravity points along body -y" in w
    assert "imu_mount_rpy_deg: [90.0, " in w and "no transform base_link -> imu_link" in w
    assert f"warning: {w}" in err
    g = js["frames"]["gravity_check"]
    assert g["angle_deg"] == pytest.approx(90.0, abs=0.5) and not g["passed"]
    assert g["suggested_mount_rpy_deg"] == pytest.approx([90.0, 0.0, 0.0], abs=0.5)
    assert df.imu_ay[_rest(df)].mean() == pytest.approx(G_N, abs=0.05)  # as recorded: wrong, and said so
    hd = js["frames"]["heading"]
    assert hd["source"] == "gnss_course" and "failed a check" in hd["reason"]
    assert df.v_forward[_straight(df)].mean() == pytest.approx(V, abs=0.05)
    with pytest.raises(ValueError, match=r"strict_frames: IMU frame is not the body frame.*body -y"):
        _run(tmp_path, ImuCase(mount_rpy_deg=ROTATED), "rotated_strict", strict_frames=True)
    assert not (tmp_path / "out_rotated_strict").exists()


def test_the_mount_option_puts_gravity_on_z(tmp_path):
    df, js, err = _run(tmp_path, ImuCase(mount_rpy_deg=ROTATED), "rot_opt", imu_mount_rpy_deg=ROTATED)
    assert js["warnings"] == [] and err == ""
    assert js["frames"]["imu_mount"]["rotation_source"] == "option imu_mount_rpy_deg"
    assert js["frames"]["heading"]["source"] == "imu"
    _assert_body_frame_right(df)


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
def test_the_recordings_tf_static_chain_is_used_with_its_lever_arm(tmp_path, ros1):
    """A general mount (roll 30, pitch -20, yaw 120 deg, 0.3/0.1/0.2 m off RP) published as
    base_link -> imu_mount -> imu_link on /tf_static: used, reported, lever arm removed in the turn."""
    case = ImuCase(mount_rpy_deg=GENERAL[0], mount_xyz_m=GENERAL[1], tf_static=GENERAL)
    df, js, err = _run(tmp_path, case, "tf", ros1=ros1)
    assert js["warnings"] == [] and err == ""
    m = js["frames"]["imu_mount"]
    assert m["rotation_source"] == "transform base_link -> imu_mount (/tf_static) -> imu_link (/tf_static)"
    assert m["imu_mount_rpy_deg"] == pytest.approx(list(GENERAL[0]), abs=1e-6)
    assert m["imu_mount_xyz_m"] == pytest.approx(list(GENERAL[1]), abs=1e-9)
    _assert_body_frame_right(df)
    turn = (df.t > 15.0) & (df.t < 18.5)  # RP's centripetal v w, not the IMU point's
    assert df.imu_ay[turn].mean() == pytest.approx(V * np.pi / 10, abs=0.02)
    assert df.imu_ax[turn].mean() == pytest.approx(0.0, abs=0.01)  # uncorrected: -w^2 x = -0.03


def test_a_mount_republished_on_tf_is_used(tmp_path):
    case = ImuCase(mount_rpy_deg=GENERAL[0], mount_xyz_m=GENERAL[1], tf_static=GENERAL, tf_topic="/tf")
    df, js, _ = _run(tmp_path, case, "tf_dynamic", ros1=False)
    assert js["warnings"] == []
    assert js["frames"]["imu_mount"]["rotation_source"] == (
        "transform base_link -> imu_mount (/tf) -> imu_link (/tf)"
    )
    _assert_body_frame_right(df)


def test_options_override_a_wrong_tf_static_and_say_so(tmp_path):
    """The published transform gives gravity pointing down (identity for an IMU mounted rolled): with
    it alone the check warns; imu_mount_rpy_deg wins over it and the report names both."""
    case = ImuCase(mount_rpy_deg=ROTATED, tf_static=((0.0, 0.0, 0.0), (0.0, 0.0, 0.1)))
    _, js, _ = _run(tmp_path, case, "wrong_tf")
    assert "IMU frame is not the body frame" in js["warnings"][0] and "(/tf_static)" in js["warnings"][0]
    df, js, _ = _run(tmp_path, case, "wrong_tf_opt", imu_mount_rpy_deg=ROTATED)
    assert js["warnings"] == []
    src = js["frames"]["imu_mount"]["rotation_source"]
    assert src.startswith("option imu_mount_rpy_deg (over the recording's transform base_link -> imu_mount")
    assert js["frames"]["imu_mount"]["offset_source"].startswith("transform base_link")  # xyz from the tf
    _assert_body_frame_right(df)


def test_a_driver_reporting_gravity_is_named_and_imu_accel_sign_fixes_it(tmp_path):
    """Gravity on -z: a sign-flipping driver or an IMU upside down; the yaw rate tells them apart."""
    _, js, _ = _run(tmp_path, ImuCase(accel_sign=-1.0), "flip")
    w, hint = js["warnings"]
    assert "gravity points along body +z" in w and "imu_accel_sign: -1" in w
    assert "z axis is up, so the driver reports the gravity vector: set imu_accel_sign: -1" in hint
    assert js["frames"]["heading"]["yaw_rate_check"]["gain"] == pytest.approx(1.0, abs=0.1)
    _, js, _ = _run(tmp_path, ImuCase(mount_rpy_deg=(180.0, 0.0, 0.0)), "upside_down")
    w, rate, hint = js["warnings"]
    assert "gravity points along body +z" in w and "imu_mount_rpy_deg: [180.0, 0.0, 0.0]" in w.replace(
        "-180", "180"
    )
    assert rate.startswith("yaw-rate check: the IMU rate about body z is -1.0") and "points down" in rate
    assert "the IMU is mounted upside down" in hint
    df, js, err = _run(tmp_path, ImuCase(accel_sign=-1.0), "flip_fixed", imu_accel_sign=-1.0)
    assert js["warnings"] == [] and err == "" and js["frames"]["imu_mount"]["imu_accel_sign"] == -1.0
    _assert_body_frame_right(df)


def test_a_magnetometer_heading_offset_is_estimated_and_removed(tmp_path):
    df, js, err = _run(tmp_path, ImuCase(heading_offset_deg=25.0), "mag")
    assert js["warnings"] == [] and err == ""
    hd = js["frames"]["heading"]
    c = hd["checks"]["imu_vs_course"]
    assert c["offset_deg"] == pytest.approx(25.0, abs=1.0) and c["spread_deg"] < 5.0 and c["passed"]
    assert c["duration_s"] > 15.0 and c["reference"].startswith("GNSS course (")
    assert hd["source"] == "imu" and hd["offset_removed_deg"] == pytest.approx(c["offset_deg"])
    _assert_body_frame_right(df)
    # asked for the IMU heading, the same; asked for the GNSS course, the fused heading
    df2, js2, _ = _run(tmp_path, ImuCase(heading_offset_deg=25.0), "mag_gnss", heading_source="gnss_course")
    assert js2["frames"]["heading"]["source"] == "gnss_course" and js2["frames"]["heading"]["requested"] == (
        "gnss_course"
    )
    assert "IMU rate about world z" in js2["derivations"]["yaw_rate"]
    _assert_body_frame_right(df2)


def test_a_wrong_imu_heading_is_a_warning_naming_both_sources_and_the_course_is_used(tmp_path):
    df, js, err = _run(tmp_path, ImuCase(mirrored_heading=True), "mirror")
    (w,) = js["warnings"]
    assert w.startswith("heading check: IMU orientation yaw (") and "/imu/data) and GNSS course (" in w
    assert "/fix) disagree" in w and f"warning: {w}" in err
    c = js["frames"]["heading"]["checks"]["imu_vs_course"]
    assert c["spread_deg"] > 60.0 and c["passed"] is False
    assert js["frames"]["heading"]["source"] == "gnss_course"
    assert df.v_forward[_straight(df)].mean() == pytest.approx(V, abs=0.05)
    _, js, _ = _run(tmp_path, ImuCase(mirrored_heading=True), "mirror_imu", heading_source="imu")
    assert js["frames"]["heading"]["source"] == "imu" and js["warnings"] == [
        w.replace("mirror", "mirror_imu")
    ]


def test_a_heading_source_that_is_not_there_is_an_error(tmp_path):
    bag = write_drive_bag(tmp_path / "g.bag", ImuCase())
    with pytest.raises(
        ValueError, match=r"heading_source = 'pose': no such heading.*\['imu', 'gnss_course'\]"
    ):
        preprocess([bag], tmp_path / "o", PreprocessOptions(heading_source="pose"))


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        ({"imu_mount_rpy_deg": [90, 0]}, r"f.yaml: option imu_mount_rpy_deg = \[90, 0\] must be a list of 3"),
        ({"imu_mount_xyz_m": [0, float("nan"), 0]}, r"f.yaml: option imu_mount_xyz_m = \(0.0, nan, 0.0\)"),
        ({"imu_mount_rpy_deg": ["a", 0, 0]}, r"f.yaml: option imu_mount_rpy_deg = 'a' must be a number"),
        ({"imu_accel_sign": 2}, r"f.yaml: option imu_accel_sign = 2.0 not allowed; must be 1 or -1"),
        ({"heading_source": "compass"}, r"option heading_source = 'compass' not allowed; allowed: \("),
        ({"heading_spread_max_deg": 0}, r"option heading_spread_max_deg = 0.0 not allowed"),
        ({"strict_frames": "yes"}, r"option strict_frames = 'yes' must be true or false"),
        ({"imu_mount_rpy": [0, 0, 0]}, r"unknown option\(s\) \['imu_mount_rpy'\]"),
    ],
)
def test_frame_options_are_validated(doc, match):
    with pytest.raises(ValueError, match=match):
        options_from_dict(doc, where="f.yaml")


def test_cli_config_and_stderr(tmp_path, capsys):
    """``bunker preprocess --config`` takes the mount options; the warning goes to stderr."""
    bag = write_drive_bag(tmp_path / "r.bag", ImuCase(mount_rpy_deg=ROTATED))
    assert cli_main(["preprocess", "--source", str(bag), "--out", str(tmp_path / "a")]) == 0
    assert "warning: IMU frame is not the body frame" in capsys.readouterr().err
    (tmp_path / "pp.yaml").write_text("imu_mount_rpy_deg: [90, 0, 0]\nimu_mount_xyz_m: [0.0, 0.0, 0.0]\n")
    args = [
        "preprocess",
        "--source",
        str(bag),
        "--out",
        str(tmp_path / "b"),
        "--config",
        str(tmp_path / "pp.yaml"),
    ]
    assert cli_main(args) == 0
    assert capsys.readouterr().err == ""
    js = json.loads((tmp_path / "b" / "preprocess.json").read_text())
    assert js["options"]["imu_mount_rpy_deg"] == [90.0, 0.0, 0.0] and js["warnings"] == []


def _rotated_imu_csv(path, rpy_deg):
    """The drive's IMU at 100 Hz as a CSV log (units in the header), in the frame of an IMU mounted rpy."""
    from bunker.data.frames import mount_rotation

    drive = drive_truth()
    t = np.arange(0.0, 30.0, 0.01)
    inv = mount_rotation(rpy_deg).inv()
    f, w = inv.apply(drive.body_force(t)), inv.apply(drive.body_rate(t))
    cols = {"t [s]": t, "ax [m/s^2]": f[:, 0], "ay [m/s^2]": f[:, 1], "az [m/s^2]": f[:, 2]}
    cols |= {"gx [rad/s]": w[:, 0], "gy [rad/s]": w[:, 1], "gz [rad/s]": w[:, 2]}
    pd.DataFrame(cols).to_csv(path, index=False)
    return path


def test_imu_csv_takes_the_same_mount_options(tmp_path):
    from bunker.data.frames import ImuMount
    from bunker.data.imu_csv import read_imu_csv

    csv = _rotated_imu_csv(tmp_path / "imu.csv", (0.0, -90.0, 0.0))  # IMU x axis up
    err = io.StringIO()
    js = preprocess([csv], tmp_path / "a", warn=err)
    assert (
        "gravity points along body -x" in js["warnings"][0]
        and "imu_mount_rpy_deg: [0.0, -90.0, 0.0]" in err.getvalue()
    )
    assert js["frames"]["imu_mount"]["rotation_source"] == "no frame id (not a bag)"
    js = preprocess([csv], tmp_path / "b", PreprocessOptions(imu_mount_rpy_deg=(0.0, -90.0, 0.0)), warn=err)
    df = pd.read_csv(tmp_path / "b" / "measured.csv")
    assert js["warnings"] == [] and df.imu_az[df.t < 2.5].mean() == pytest.approx(G_N, abs=1e-6)
    turn = (df.t > 15.0) & (df.t < 18.5)
    assert df.yaw_rate[turn].mean() == pytest.approx(np.pi / 10, abs=1e-3)  # the IMU rate about world z
    rec = read_imu_csv(csv, mount=ImuMount(rpy_deg=(0.0, -90.0, 0.0)))
    assert rec.table.imu_az.iloc[0] == pytest.approx(G_N) and "IMU frame -> body frame" in rec.info.notes[-1]


def _plant_bag(path, imu_offset):
    """4 s of the reduced plant (1.2 s at rest, then v = 0.5 m/s, omega = 0.8 rad/s), noise off, written
    by bag_out with the sensors' /tf_static (base_link -> imu_link at the IMU's mount offset)."""
    from bunker.data.bag_out import TOPICS, sensor_mounts, write_bag
    from bunker.plant import Plant
    from bunker.sensors import Readings
    from bunker.spec import load_setup

    over = ["reduced.belt_path=layout", f"sensors.imu.mount_offset_m=[{', '.join(map(str, imu_offset))}]"]
    setup = load_setup("fig15", overrides=over)
    plant = Plant(setup, model="reduced", seed=3, noise=False)
    plant.reset()
    parts: dict[str, list] = {}
    for i in range(40):
        obs = plant.step(0.1, v=0.0 if i < 12 else 0.5, omega=0.0 if i < 12 else 0.8)
        for k in TOPICS:
            parts.setdefault(k, []).append(getattr(obs, k))
    readings = {k: Readings.concat(v, v[0].channels) for k, v in parts.items()}
    return write_bag(path, readings, gear_ratio=20.0, mounts=sensor_mounts(setup.sensors))


def test_the_simulators_bags_round_trip_without_warning_and_the_lever_arm_is_removed(tmp_path):
    """bag_out's /tf_static is read as the mount; an IMU 0.3/0.1/0.2 m off RP in the turn reads
    -w^2 r = (-0.24, -0.08) m/s^2 more than at RP (w = 0.89 rad/s); after preprocess both give RP's
    specific force."""
    out = {}
    for name, off in (("rp", (0.0, 0.0, 0.0)), ("off", (0.3, 0.1, 0.2))):
        err = io.StringIO()
        js = preprocess([_plant_bag(tmp_path / name, off)], tmp_path / f"o_{name}", warn=err)
        assert js["warnings"] == [] and err.getvalue() == ""
        m = js["frames"]["imu_mount"]
        assert m["rotation_source"] == "transform base_link -> imu_link (/tf_static)"
        assert m["imu_mount_xyz_m"] == pytest.approx(list(off)) and m["imu_mount_rpy_deg"] == [0.0, 0.0, 0.0]
        assert js["frames"]["gravity_check"]["passed"] and js["frames"]["heading"]["source"] == "pose"
        out[name] = pd.read_csv(tmp_path / f"o_{name}" / "measured.csv")
    a, b = out["rp"], out["off"]
    turning = (a.t > 3.0).to_numpy()
    assert a.imu_gz[turning].mean() > 0.7
    # means over the turn (the samples differ by up to 0.14 m/s^2: the chassis' vibration above the
    # 0.2 s derivative window gives dw/dt x r that the smoothed angular acceleration does not follow)
    for c in ("imu_ax", "imu_ay", "imu_az"):
        assert b[c][turning].mean() == pytest.approx(a[c][turning].mean(), abs=0.005), c
    raw = {k: {r.info.kind: r.table for r in read_bag(tmp_path / k).recordings}["imu"] for k in ("rp", "off")}
    extra = raw["off"].imu_ax.iloc[-50:].mean() - raw["rp"].imu_ax.iloc[-50:].mean()  # as the IMU read it
    assert extra == pytest.approx(-0.236, abs=0.02)


def test_a_metre_class_gnss_gives_no_false_heading_warning(tmp_path):
    """The 0.81 m^2 white-noise SBAS receiver of tests/data/test_gnss_bags.py with a right IMU: the course
    chord grows with sigma (8 sqrt(2) sigma long at the typical speed), the straight driving it leaves
    is too short for a verdict, so no heading or yaw-rate warning and the IMU heading is kept."""
    from test_gnss_bags import _write_bag

    bag = _write_bag(tmp_path / "sbas.bag", fix_rate=2.5, status=1, sigma=0.9, cov_type=2)
    err = io.StringIO()
    js = preprocess([bag], tmp_path / "o", warn=err)
    assert js["warnings"] == [] and err.getvalue() == ""
    hd = js["frames"]["heading"]
    assert hd["gnss_sigma_h_m"] == pytest.approx(0.9) and hd["course_window_s"] > 10.0
    assert hd["checks"]["imu_vs_course"]["passed"] is None and hd["source"] == "imu"
