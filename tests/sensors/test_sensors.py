"""Sensor models (docs/model.md §12.3): the integrating IMU against closed forms, the noise statistics,
the seeded streams, GNSS geodetic coordinates, occlusion gaps and fix outages, and the spec's errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pymap3d
import pytest
from scipy.spatial.transform import Rotation

from bunker.conventions import G_N
from bunker.sensors import Readings, SensorSuite, TruthSamples, imu_mean, sample_interval, state_at
from bunker.sensors.gnss import FIXED, FLOAT, NO_FIX
from bunker.sensors.imu import Imu
from bunker.spec import SpecError, load_sensors, load_setup

SENSORS, _ = load_sensors()


def _truth(t, p, v, w, R, spr=None, interval=None) -> TruthSamples:
    """Samples in the signals' 33-value layout from positions, velocities, angular velocities (world)
    and rotations at times t."""
    n = len(t)
    rows = np.zeros((n, 33))
    rows[:, 0:3], rows[:, 3:6], rows[:, 9:12] = p, v, w
    rows[:, 12:21] = np.asarray(R).reshape(n, 9)
    if spr is not None:
        rows[:, 21:23] = spr
    return TruthSamples(np.asarray(t, float), rows, interval or float(t[1] - t[0]))


def _motion(t, a_w=(0.0, 0.0, 0.0), w_b=(0.0, 0.0, 0.0), R0=None):
    """Constant world acceleration a_w of RP from rest at the origin, constant body rate w_b."""
    t = np.asarray(t, float)
    a_w = np.asarray(a_w, float)
    w_b = np.asarray(w_b, float)
    R0 = np.eye(3) if R0 is None else R0
    R = np.einsum("ij,njk->nik", R0, Rotation.from_rotvec(t[:, None] * w_b).as_matrix())
    w = np.einsum("nij,j->ni", R, w_b)
    return _truth(t, 0.5 * t[:, None] ** 2 * a_w, t[:, None] * a_w, w, R)


def _mean_of_imu(truth: TruthSamples, T: float, t_end: float, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    ks = np.arange(1, int(round(t_end / T)) + 1)
    return imu_mean(state_at(truth, ks * T - T), state_at(truth, ks * T), T, offset)


def test_at_rest_the_imu_reads_gravity_and_no_rate():
    t = np.linspace(0.0, 1.0, 11)
    level = _motion(t)
    f = _mean_of_imu(level, 0.1, 1.0)
    np.testing.assert_allclose(f, np.tile([0, 0, G_N, 0, 0, 0], (10, 1)), atol=1e-12)
    # tilted (pitch nose down 0.1 rad about +y): gravity in the body axes R^T (0, 0, g)
    R0 = Rotation.from_rotvec([0.0, 0.1, 0.0]).as_matrix()
    f = _mean_of_imu(_motion(t, R0=R0), 0.1, 1.0)
    np.testing.assert_allclose(f[:, :3], np.tile(R0.T @ [0, 0, G_N], (10, 1)), atol=1e-12)
    # before the first sample the vehicle is at rest: the first period of a run reads the same
    f0 = imu_mean(state_at(level, [-0.1]), state_at(level, [0.0]), 0.1)
    np.testing.assert_allclose(f0, [[0, 0, G_N, 0, 0, 0]], atol=1e-12)


def test_constant_acceleration_and_rotation_are_read_exactly():
    """The mean of the body-frame specific force over each period, against a fine quadrature of
    R(t)^T (a - g), for a constant world acceleration while turning at a constant body rate about a
    tilted axis; the gyro reads the body rate."""
    T, t_end = 0.05, 0.5
    a_w = np.array([0.8, -0.3, 0.2])
    w_b = np.array([0.3, -0.2, 1.5])
    R0 = Rotation.from_rotvec([0.05, -0.1, 0.7]).as_matrix()
    t = np.arange(0.0, t_end + 1e-12, T)  # samples at the period ends only
    f = _mean_of_imu(_motion(t, a_w, w_b, R0), T, t_end)
    np.testing.assert_allclose(f[:, 3:], np.tile(w_b, (len(f), 1)), rtol=1e-12)
    for k in range(len(f)):
        s = np.linspace(k * T, (k + 1) * T, 2001)
        R = np.einsum("ij,njk->nik", R0, Rotation.from_rotvec(s[:, None] * w_b).as_matrix())
        fb = np.einsum("nji,j->ni", R, a_w - np.array([0, 0, -G_N]))
        ref = np.trapezoid(fb, s, axis=0) / T
        np.testing.assert_allclose(f[k, :3], ref, rtol=0, atol=1e-8)
    # without rotation: a - g in the body axes, exactly
    f = _mean_of_imu(_motion(t, a_w), T, t_end)
    np.testing.assert_allclose(f[:, :3], np.tile(a_w + [0, 0, G_N], (len(f), 1)), atol=1e-12)


def test_lever_arm_term_is_the_centripetal_closed_form():
    """Spinning on the spot at w about world z with the IMU at r from RP: the mean specific force is
    w x (w x r) + (0, 0, g) in the body axes (constant there), within (w T)^2 / 12 of the (body-fixed)
    acceleration, the error of resolving the mean world acceleration at the middle of the period."""
    w = 2.0
    r = np.array([0.3, -0.1, 0.2])
    T = 0.01
    t = np.arange(0.0, 1.0 + 1e-12, 0.005)
    f = _mean_of_imu(_motion(t, w_b=(0.0, 0.0, w)), T, 1.0, offset=r)
    wv = np.array([0.0, 0.0, w])
    closed = np.cross(wv, np.cross(wv, r)) + [0, 0, G_N]
    tol = (w * T) ** 2 / 12 * np.linalg.norm(np.cross(wv, np.cross(wv, r)))
    np.testing.assert_allclose(f[:, :3], np.tile(closed, (len(f), 1)), atol=1.5 * tol + 1e-12)
    assert np.max(np.abs(f[:, 0] - G_N * 0 - closed[0])) > 0  # the term is there (-w^2 r_x = -1.2)
    assert closed[0] == pytest.approx(-(w**2) * r[0])


def _rest(t_end=1.0, dt=0.005) -> TruthSamples:
    return _motion(np.arange(0.0, t_end + 1e-12, dt))


def test_imu_white_noise_has_the_density_over_root_period():
    spec = dataclasses.replace(
        SENSORS.imu, rate_hz=200.0, accel_bias_random_walk=0.0, gyro_bias_random_walk=0.0
    )
    imu = Imu(spec, np.random.default_rng(3))
    r = imu.read(_rest(100.0), 100.0)
    assert len(r) == 20000
    err = r.values - [0, 0, G_N, 0, 0, 0]
    want = np.repeat([spec.accel_noise_density, spec.gyro_noise_density], 3) * math.sqrt(200.0)
    np.testing.assert_allclose(err.std(axis=0), want, rtol=0.03)
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=4 * want.max() / math.sqrt(20000))


def test_imu_bias_random_walk_variance_grows_linearly():
    """Over 300 seeds, the bias's variance at t is K^2 t (K the random-walk density); constant bias
    added on top."""
    spec = dataclasses.replace(
        SENSORS.imu,
        rate_hz=100.0,
        accel_noise_density=0.0,
        gyro_noise_density=0.0,
        accel_bias=(0.01, 0.0, 0.0),
    )
    truth = _rest(2.0)
    ends = np.array([Imu(spec, np.random.default_rng(s)).read(truth, 2.0).values for s in range(300)])
    bias = ends - [0, 0, G_N, 0, 0, 0]
    for k, t in ((49, 0.5), (199, 2.0)):
        var = bias[:, k, :].var(axis=0)
        want = np.repeat([spec.accel_bias_random_walk, spec.gyro_bias_random_walk], 3) ** 2 * t
        np.testing.assert_allclose(var, want, rtol=0.25)
    assert bias[:, :, 0].mean() == pytest.approx(0.01, abs=3e-4)


def _driving(t_end=3.0, dt=0.005) -> TruthSamples:
    """A turning drive: forward 0.6 m/s along a circle at 0.4 rad/s, sprockets at 7 and 5 rad/s."""
    t = np.arange(0.0, t_end + 1e-12, dt)
    yaw = 0.4 * t
    p = np.stack([1.5 * np.sin(yaw), 1.5 * (1 - np.cos(yaw)), np.full_like(t, 0.2)], axis=1)
    v = np.stack([0.6 * np.cos(yaw), 0.6 * np.sin(yaw), 0 * t], axis=1)
    R = Rotation.from_euler("z", yaw[:, None]).as_matrix()
    w = np.tile([0.0, 0.0, 0.4], (len(t), 1))
    return _truth(t, p, v, w, R, spr=np.tile([7.0, 5.0], (len(t), 1)))


def _noisy_spec():
    """Outages and gaps often, so the chains are exercised."""
    g = dataclasses.replace(SENSORS.gnss, float_rate=0.5, float_duration=0.6, no_fix_rate=0.3)
    m = dataclasses.replace(SENSORS.mocap, occlusion_rate=2.0, occlusion_duration=0.1)
    return dataclasses.replace(SENSORS, gnss=g, mocap=m)


def _read_in(suite: SensorSuite, truth: TruthSamples, cuts) -> dict[str, Readings]:
    parts: dict[str, list] = {}
    for t1 in cuts:
        for k, r in suite.read(truth, t1).items():
            parts.setdefault(k, []).append(r)
    return {k: Readings.concat(v, v[0].channels) for k, v in parts.items()}


def test_same_seed_same_readings_and_any_partition_of_time():
    spec, truth = _noisy_spec(), _driving()
    a = _read_in(SensorSuite(spec, seed=7), truth, np.arange(1, 151) * 0.02)
    b = _read_in(SensorSuite(spec, seed=7), truth, np.arange(1, 31) * 0.1)
    c = _read_in(SensorSuite(spec, seed=8), truth, [3.0])
    assert set(a) == {"imu", "gnss", "mocap", "encoders"}
    for k in a:
        assert len(a[k]) == len(b[k]) == len(c[k]) > 0
        np.testing.assert_array_equal(a[k].t, b[k].t)
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
        assert not np.allclose(np.nan_to_num(a[k].values), np.nan_to_num(c[k].values)), k
    assert [len(a[k]) for k in ("imu", "gnss", "mocap", "encoders")] == [300, 15, 360, 150]
    assert np.all(np.diff(a["imu"].t) > 0) and a["imu"].t[0] == pytest.approx(0.01)


def test_noise_off_reads_the_truth_at_the_mount_points():
    truth = _driving()
    r = SensorSuite(_noisy_spec(), seed=1, noise=False).read(truth, 3.0)
    np.testing.assert_allclose(r["encoders"].values, np.tile([7.0, 5.0], (150, 1)))
    m = r["mocap"]
    st = state_at(truth, m.t)
    np.testing.assert_allclose(m.values[:, :3], st.p, atol=1e-12)
    np.testing.assert_allclose(m.values[:, 5], np.angle(np.exp(1j * 0.4 * m.t)), atol=1e-9)
    assert not np.any(np.isnan(m.values)) and np.all(r["gnss"].column("fix") == FIXED)
    imu = r["imu"]
    # the steady turn: centripetal v w along body y, gravity on z, yaw rate on gz
    np.testing.assert_allclose(imu.values, np.tile([0, 0.6 * 0.4, G_N, 0, 0, 0.4], (300, 1)), atol=1e-6)


def test_gnss_geodetic_round_trip_and_antenna_offset():
    spec = dataclasses.replace(SENSORS.gnss, antenna_offset=(0.2, 0.1, 0.3))
    sensors = dataclasses.replace(SENSORS, gnss=spec)
    truth = _driving()
    g = SensorSuite(sensors, seed=0, noise=False).read(truth, 3.0)["gnss"]
    st = state_at(truth, g.t)
    antenna = st.p + st.R @ np.array([0.2, 0.1, 0.3])
    np.testing.assert_allclose(g.values[:, 3:6], antenna, atol=1e-12)
    e, n, u = pymap3d.geodetic2enu(
        g.column("lat_deg"), g.column("lon_deg"), g.column("alt_m"), spec.origin_lat_deg, spec.origin_lon_deg,
        spec.origin_alt_m,
    )  # fmt: skip
    np.testing.assert_allclose(np.stack([e, n, u], axis=1), antenna, atol=1e-6)
    # 1 m north is 1 / 111.1 km of latitude
    assert g.column("lat_deg")[0] > spec.origin_lat_deg
    noisy = SensorSuite(sensors, seed=0).read(_rest(400.0, 0.2), 400.0)["gnss"]
    assert len(noisy) == 2000
    np.testing.assert_allclose(np.std(noisy.values[:, 3:5], axis=0), spec.horizontal_std, rtol=0.06)
    assert np.std(noisy.column("z")) == pytest.approx(spec.vertical_std, rel=0.06)
    assert noisy.column("std_h_m")[0] == pytest.approx(0.007 + 1e-6 * np.linalg.norm([0.2, 0.1, 0.3]))


def test_gnss_float_and_no_fix_epochs():
    spec = _noisy_spec()
    g = SensorSuite(spec, seed=2).read(_rest(600.0, 0.2), 600.0)["gnss"]
    fix = g.column("fix")
    assert set(np.unique(fix)) == {FIXED, FLOAT, NO_FIX}
    none = fix == NO_FIX
    assert np.all(np.isnan(g.values[none][:, [0, 1, 2, 3, 4, 5, 7, 8]]))
    assert not np.any(np.isnan(g.values[~none]))
    std_float = g.column("std_h_m")[fix == FLOAT]
    np.testing.assert_allclose(std_float, spec.gnss.float_horizontal_std, atol=1e-6)
    # a fixed receiver enters float at 0.5/s, no fix at 0.3/s; float lasts 0.6 s, no fix 2 s on average:
    # the long-run fractions follow the rates x durations
    share = {c: float(np.mean(fix == c)) for c in (FLOAT, NO_FIX)}
    ratio = share[NO_FIX] / share[FLOAT]
    assert ratio == pytest.approx((0.3 * 2.0) / (0.5 * 0.6), rel=0.3)


def test_mocap_occlusion_gaps_are_nan_rows():
    spec = _noisy_spec()
    m = SensorSuite(spec, seed=4).read(_rest(200.0), 200.0)["mocap"]
    gap = np.isnan(m.values[:, 0])
    assert np.all(np.isnan(m.values[gap])) and not np.any(np.isnan(m.values[~gap]))
    rate, dur = spec.mocap.occlusion_rate, spec.mocap.occlusion_duration
    assert gap.mean() == pytest.approx(rate * dur / (1 + rate * dur), rel=0.2)
    starts = np.flatnonzero(np.diff(gap.astype(int)) == 1)
    assert len(starts) == pytest.approx(rate * 200 * (1 - gap.mean()), rel=0.2)
    seen = m.values[~gap]
    assert np.std(seen[:, 0]) == pytest.approx(spec.mocap.position_std, rel=0.05)
    assert np.std(seen[:, 3]) == pytest.approx(spec.mocap.attitude_std, rel=0.05)


def test_encoders_quantise_and_report_motor_rpm_with_a_gear_ratio():
    enc = dataclasses.replace(
        SENSORS.encoders, resolution=0.5, motor_gear_ratio=20.0, motor_rpm_resolution=1.0
    )
    suite = SensorSuite(dataclasses.replace(SENSORS, encoders=enc), noise=False)
    r = suite.read(_driving(), 1.0)["encoders"]
    assert r.channels == ("sprocket_right", "sprocket_left", "motor_rpm_right", "motor_rpm_left")
    rpm = [round(20 * 7 * 30 / np.pi), round(20 * 5 * 30 / np.pi)]
    np.testing.assert_allclose(r.values[0], [7.0, 5.0, *rpm])


def test_sample_interval_serves_every_sensor():
    assert sample_interval(0.02, SENSORS) == pytest.approx(0.005)  # IMU 100 Hz and mocap 120 Hz
    fast = dataclasses.replace(SENSORS, imu=dataclasses.replace(SENSORS.imu, rate_hz=200.0))
    assert sample_interval(0.02, fast) == pytest.approx(0.005)
    assert sample_interval(0.02, None) == 0.02


def test_sensor_parameters_with_bad_values_or_keys_are_named(tmp_path):
    s = load_setup("fig15", overrides=["sensors.imu.rate_hz=200", "sensors.gnss.fixed.horizontal_std_m=0.01"])
    assert s.sensors.imu.rate_hz == 200.0 and s.sensors.gnss.horizontal_std == 0.01
    names = [f"sensors/{n}.yaml" for n in ("imu", "gnss", "mocap", "encoders")]
    assert [f.name for f in s.sensor_sources] == names
    bad = [
        ("sensors.imu.gyroscope.noise_density_rad_s_per_sqrt_hz=-1e-4", r"imu.yaml: gyroscope."
         r"noise_density_rad_s_per_sqrt_hz = -0.0001 is below the minimum 0.0"),
        ("sensors.imu.rate=200",
         r"unknown parameter 'rate' .*valid: accelerometer, gyroscope, mount_offset_m, rate_hz"),
        ("sensors.lidar.rate_hz=10", r"unknown sensor 'lidar'; valid: imu, gnss, mocap, encoders"),
        ("sensors.mocap.rate_hz=0", r"mocap.yaml: rate_hz must be > 0, got 0"),
        ("sensors.gnss.antenna_offset_m=[0, 0, 20]",
         r"antenna_offset_m = \[0.0, 0.0, 20.0\] is more than 10 m"),
    ]  # fmt: skip
    for item, msg in bad:
        with pytest.raises(SpecError, match=msg):
            load_setup("fig15", overrides=[item])
    user = tmp_path / "params" / "sensors"
    user.mkdir(parents=True)
    text = (load_setup("fig15").sensor_sources[2].path).read_text()
    (user / "mocap.yaml").write_text(text.replace("position_std_m: 3.0e-4", "position_std_m: -3.0e-4"))
    msg = rf"{user / 'mocap.yaml'}: position_std_m = -0.0003 is below the minimum"
    with pytest.raises(SpecError, match=msg):
        load_setup("fig15", params_dir=tmp_path / "params")
    (user / "mocap.yaml").write_text(text + "latency_s: 0.01\n")
    with pytest.raises(SpecError, match=r"mocap.yaml: unknown key\(s\) latency_s; valid keys here: "):
        load_setup("fig15", params_dir=tmp_path / "params")


def test_rotation_maps_match_scipy_from_tiny_angles_to_pi():
    from bunker.sensors.truth import rotation, rotvec

    rng = np.random.default_rng(0)
    for angle in (1e-9, 1e-5, 1e-3, 0.5, 2.0, 3.1, np.pi - 1e-6):
        v = rng.normal(size=(50, 3))
        v *= angle / np.linalg.norm(v, axis=1)[:, None]
        R = Rotation.from_rotvec(v).as_matrix()
        np.testing.assert_allclose(rotation(v), R, atol=1e-14)
        np.testing.assert_allclose(rotvec(R), v, atol=1e-9 if angle > 3 else 1e-14)
