"""bunker.data.frames as pure functions: mount convention, tf chains, lever arm, gravity, heading."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from bunker.conventions import G_N
from bunker.data.frames import (
    ImuMount,
    Transform,
    apply_mount,
    check_gravity_frame,
    check_heading,
    check_yaw_rate,
    course_over_ground,
    fuse_course_and_rate,
    lever_arm_correction,
    lookup_transform,
    mount_rotation,
    mount_rpy_deg,
    resolve_mount,
    wrap,
)


def test_mount_rotation_is_a_ros_static_transform_body_to_imu():
    """rpy = (0, 0, 90 deg): the IMU x axis points along body +y (left); R = Rz(yaw) Ry(pitch) Rx(roll)
    maps IMU vectors into the body frame, as tf maps child-frame vectors into the parent frame."""
    np.testing.assert_allclose(mount_rotation((0, 0, 90)).apply([1, 0, 0]), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(mount_rotation((90, 0, 0)).apply([0, 1, 0]), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(mount_rotation((0, 90, 0)).apply([0, 0, 1]), [1, 0, 0], atol=1e-12)
    r, p, y = np.radians([10.0, -20.0, 30.0])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    np.testing.assert_allclose(mount_rotation((10, -20, 30)).as_matrix(), rz @ ry @ rx, atol=1e-12)
    np.testing.assert_allclose(mount_rpy_deg(mount_rotation((10, -20, 30))), (10, -20, 30), atol=1e-9)


def test_apply_mount_rotates_force_rate_and_orientation():
    """An IMU rolled by 90 deg (its y axis up) at rest: gravity's reaction on IMU +y becomes body +z; the
    IMU's orientation (roll 90 deg in the world) becomes the body's level attitude; the yaw is kept."""
    mount = ImuMount(rpy_deg=(90.0, 0.0, 0.0))
    q = Rotation.from_euler("ZYX", [0.7, 0.0, math.pi / 2])  # world <- IMU
    ypr = q.as_euler("ZYX")
    tab = pd.DataFrame(
        {
            "t": [0.0],
            "imu_ax": [0.0],
            "imu_ay": [G_N],
            "imu_az": [0.0],
            "imu_gx": [0.0],
            "imu_gy": [0.2],
            "imu_gz": [0.0],
            "roll": [ypr[2]],
            "pitch": [ypr[1]],
            "yaw": [ypr[0]],
        }
    )
    out = apply_mount(tab, mount)
    np.testing.assert_allclose(out[["imu_ax", "imu_ay", "imu_az"]].iloc[0], [0, 0, G_N], atol=1e-12)
    np.testing.assert_allclose(out[["imu_gx", "imu_gy", "imu_gz"]].iloc[0], [0, 0, 0.2], atol=1e-12)
    np.testing.assert_allclose(out[["roll", "pitch", "yaw"]].iloc[0], [0, 0, 0.7], atol=1e-12)
    flipped = apply_mount(tab, ImuMount(rpy_deg=(90.0, 0.0, 0.0), accel_sign=-1.0))
    assert flipped["imu_az"].iloc[0] == pytest.approx(-G_N)
    assert flipped["imu_gz"].iloc[0] == pytest.approx(0.2)  # the sign is the accelerometer's only
    assert apply_mount(tab, ImuMount()).equals(tab)


def test_lookup_transform_chains_and_inverts():
    """base -> mount (translation) -> imu (rotation); asked the other way round, the inverse."""
    q = Rotation.from_euler("ZYX", [30, -20, 10], degrees=True)
    trs = (
        Transform("base_link", "imu_mount", (0.3, 0.1, 0.2), (0, 0, 0, 1), "/tf_static"),
        Transform("imu_mount", "imu_link", (0.0, 0.0, 0.05), tuple(q.as_quat()), "/tf_static"),
        Transform("map", "base_link", (5.0, 0.0, 0.0), (0, 0, 0, 1), "/tf"),
    )
    rot, t, chain = lookup_transform(trs, "base_link", "imu_link")
    np.testing.assert_allclose(rot.as_matrix(), q.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(t, [0.3, 0.1, 0.25], atol=1e-12)
    assert chain == ["base_link", "imu_mount (/tf_static)", "imu_link (/tf_static)"]
    rot_i, t_i, _ = lookup_transform(trs, "imu_link", "base_link")
    np.testing.assert_allclose((rot_i * rot).as_matrix(), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(rot_i.apply([0.3, 0.1, 0.25]) + t_i, 0.0, atol=1e-12)
    assert lookup_transform(trs, "base_link", "gps") is None


def test_resolve_mount_options_over_tf_and_saying_which():
    q = Rotation.from_euler("ZYX", [0, 0, 90], degrees=True)
    trs = (Transform("base_link", "imu_link", (0.1, 0.0, 0.3), tuple(q.as_quat()), "/tf_static"),)
    kw = dict(accel_sign=1.0, body_frame="base_link", frame_id="imu_link", transforms=trs)
    tf = resolve_mount(rpy_deg=None, xyz_m=None, **kw)
    np.testing.assert_allclose(tf.rpy_deg, (90, 0, 0), atol=1e-9)
    np.testing.assert_allclose(tf.xyz_m, (0.1, 0.0, 0.3), atol=1e-12)
    assert tf.rotation_source == tf.offset_source == "transform base_link -> imu_link (/tf_static)"
    opt = resolve_mount(rpy_deg=(0.0, 0.0, 0.0), xyz_m=None, **kw)
    assert opt.rpy_deg == (0.0, 0.0, 0.0) and opt.xyz_m == pytest.approx((0.1, 0.0, 0.3))
    assert opt.rotation_source.startswith("option imu_mount_rpy_deg (over the recording's transform")
    none = resolve_mount(rpy_deg=None, xyz_m=None, **{**kw, "transforms": ()})
    assert none.is_identity and none.rotation_source == "no transform base_link -> imu_link in the recording"
    same = resolve_mount(rpy_deg=None, xyz_m=None, **{**kw, "frame_id": "base_link"})
    assert same.is_identity and "is the body frame" in same.rotation_source


def test_lever_arm_in_a_steady_turn_is_the_centripetal_term():
    """IMU 0.4 m ahead of RP, turning at 0.5 rad/s: it reads the extra -w^2 r along x; the correction
    returns RP's specific force. A linearly rising rate adds dw/dt x r = (0, 0.4 * alpha, 0)."""
    t = np.arange(0.0, 4.0, 0.02)
    w = np.where(t < 2.0, 0.5, 0.5 + 0.3 * (t - 2.0))
    alpha = np.where(t < 2.0, 0.0, 0.3)
    r = np.array([0.4, 0.0, 0.0])
    f_rp = np.column_stack([np.zeros_like(t), np.full_like(t, 0.25), np.full_like(t, G_N)])
    w_b = np.column_stack([np.zeros_like(t), np.zeros_like(t), w])
    a_b = np.column_stack([np.zeros_like(t), np.zeros_like(t), alpha])
    f_p = f_rp + np.cross(a_b, r) + np.cross(w_b, np.cross(w_b, r))
    assert f_p[10, 0] == pytest.approx(-0.25 * 0.4)
    df = pd.DataFrame({"t": t, **dict(zip(["imu_ax", "imu_ay", "imu_az"], f_p.T, strict=True))})
    df = df.assign(imu_gx=0.0, imu_gy=0.0, imu_gz=w)
    out = lever_arm_correction(df, tuple(r), 0.02, 11, 2)
    inner = (np.abs(t - 2.0) > 0.15) & (t > 0.15) & (t < 3.85)  # away from the kink and the ends
    np.testing.assert_allclose(out[["imu_ax", "imu_ay", "imu_az"]].to_numpy()[inner], f_rp[inner], atol=1e-9)
    assert lever_arm_correction(df, (0.0, 0.0, 0.0), 0.02, 11, 2) is df


def _still_then_moving(f_still, n_still=150, n_move=150, dt=0.02):
    t = np.arange(n_still + n_move) * dt
    f = np.tile(np.asarray(f_still, float), (t.size, 1))
    w = np.zeros((t.size, 3))
    w[n_still:, 2] = 0.5
    f[n_still:, 0] += 2.0  # accelerating: |f| off gravity
    return t, f, w


def test_gravity_check_passes_on_z_and_names_the_fix_otherwise():
    t, f, w = _still_then_moving([0.0, 0.0, G_N])
    ok = check_gravity_frame(t, f, w, ImuMount(), 5.0)
    assert (
        ok.passed
        and ok.window == "still"
        and ok.angle_deg < 1e-6
        and ok.t_end == pytest.approx(2.98, abs=0.25)
    )
    # the IMU: (0, 9.80, -0.1) in its own frame, mounted rolled
    t, f, w = _still_then_moving([0.0, 9.80, -0.1])
    bad = check_gravity_frame(t, f, w, ImuMount(), 5.0)
    assert not bad.passed and bad.angle_deg == pytest.approx(90.58, abs=0.01)
    np.testing.assert_allclose(bad.gravity_direction, [0, -1, 0.0102], atol=1e-3)
    np.testing.assert_allclose(bad.suggested_mount_rpy_deg, [90.58, 0, 0], atol=0.01)
    msg = bad.message("run.bag:/imu", ImuMount())
    assert "gravity points along body -y" in msg and "imu_mount_rpy_deg: [90.6, 0.0, 0.0]" in msg
    assert "imu_accel_sign" not in msg
    # after that mount the same data pass
    fixed = mount_rotation(bad.suggested_mount_rpy_deg).apply(f)
    assert check_gravity_frame(t, fixed, w, ImuMount(), 5.0).passed
    # a driver reporting gravity (-g on z): 180 deg; the hint names both readings
    t, f, w = _still_then_moving([0.0, 0.0, -G_N])
    flip = check_gravity_frame(t, f, w, ImuMount(), 5.0)
    assert flip.angle_deg == pytest.approx(180.0) and not flip.passed
    assert "imu_accel_sign: -1" in flip.message("s", ImuMount())
    assert "imu_mount_rpy_deg: [180.0, 0.0, 0.0]" in flip.message("s", ImuMount()).replace("-180.0", "180.0")


def test_gravity_check_without_a_still_window_uses_the_whole_stream_and_the_magnitude():
    t = np.arange(0.0, 4.0, 0.02)
    f = np.column_stack([0.5 * np.sin(3 * t), np.zeros_like(t), np.full_like(t, G_N)])
    w = np.column_stack([np.zeros_like(t), np.zeros_like(t), np.full_like(t, 0.3)])  # always turning
    g = check_gravity_frame(t, f, w, ImuMount(), 5.0)
    assert g.window == "whole stream" and g.passed
    scaled = check_gravity_frame(t, f / G_N, w, ImuMount(), 5.0)  # logged in g, read as m/s^2
    assert not scaled.passed and "wrong unit or scale" in scaled.message("s", ImuMount())


def test_course_and_heading_check_recover_a_constant_offset():
    dt = 0.02
    t = np.arange(0.0, 20.0, dt)
    yaw = 0.3 + 0.05 * t
    v = 0.9
    x = np.cumsum(v * np.cos(yaw)) * dt
    y = np.cumsum(v * np.sin(yaw)) * dt
    course, valid = course_over_ground(t, x, y, 2.0)
    assert valid[60:-60].all() and not valid[:40].any()
    assert np.nanmax(np.abs(wrap(course[valid] - yaw[valid]))) < 2e-3
    # reverse driving: the course is turned back by pi where the sign says so
    back, _ = course_over_ground(t, -x, -y, 2.0, forward=-np.ones_like(t))
    assert np.nanmax(np.abs(wrap(back[valid] - yaw[valid]))) < 2e-3
    rng = np.random.default_rng(0)
    mag = yaw + math.radians(25.0) + rng.normal(0, 0.02, t.size)
    c = check_heading(mag, course, valid, dt, names=("mag", "course"), threshold_deg=15.0)
    assert c.passed and c.offset_deg == pytest.approx(25.0, abs=0.2) and c.spread_deg < 2.0
    garbage = wrap(rng.uniform(-np.pi, np.pi, t.size))
    g = check_heading(garbage, course, valid, dt, names=("imu yaw", "GNSS course"), threshold_deg=15.0)
    assert g.passed is False and g.spread_deg > 90 and "imu yaw and GNSS course disagree" in g.message()
    few = check_heading(mag, course, valid & (t < 3.0), dt, names=("a", "b"), threshold_deg=15.0)
    assert few.passed is None and few.note.startswith("not checked")


def test_fusion_follows_the_course_and_bridges_stops_with_the_rate():
    """Moving (course valid) for 10 s, turning in place by 1 rad over 5 s (no course), moving again: the
    fused heading follows the rate through the turn and the course on both sides; a 0.01 rad/s gyro bias
    is taken out by the course."""
    dt = 0.02
    t = np.arange(0.0, 25.0, dt)
    rate = np.where((t > 10) & (t < 15), 0.2, 0.0)
    yaw = 1.0 + np.cumsum(rate) * dt
    valid = (t < 10) | (t > 15)
    course = np.where(valid, wrap(yaw), np.nan)
    fused = fuse_course_and_rate(t, course, valid, rate + 0.01)
    assert np.max(np.abs(wrap(fused - yaw))) < 0.06
    held = fuse_course_and_rate(t, course, valid, None)
    assert np.max(np.abs(wrap(held - yaw)[valid])) < 1e-9
    assert np.isnan(fuse_course_and_rate(t, course, np.zeros(t.size, bool), rate)).all()


def test_yaw_rate_check_gain_sign_and_axis():
    """The IMU z rate against a noisy course turning at 0.3 rad/s for 5 s: gain 1; upside down -1;
    another axis 0; straight driving only: not checked."""
    dt = 0.02
    t = np.arange(0.0, 20.0, dt)
    rate = np.where((t > 5) & (t < 10), 0.3, 0.0)
    heading = wrap(0.5 + np.cumsum(rate) * dt + np.random.default_rng(1).normal(0, 0.03, t.size))
    valid = np.ones(t.size, bool)
    ok = check_yaw_rate(rate, heading, valid, dt, "GNSS course")
    assert ok["passed"] and ok["gain"] == pytest.approx(1.0, abs=0.05) and ok["turning_s"] > 2.0
    down = check_yaw_rate(-rate, heading, valid, dt, "GNSS course")
    assert down["passed"] is False and down["gain"] == pytest.approx(-1.0, abs=0.05)
    assert "IMU z axis points down" in down["message"]
    other = check_yaw_rate(np.zeros(t.size), heading, valid, dt, "GNSS course")
    assert other["passed"] is False and "not the yaw rate" in other["message"]
    none = check_yaw_rate(rate, heading, valid & (t < 5), dt, "GNSS course")
    assert none["passed"] is None and none["gain"] is None
