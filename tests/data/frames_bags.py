"""Bags of an outdoor drive with a mounted IMU and a non-RTK GNSS, written with rosbags (ROS 1 and 2).

Ground truth (:func:`drive_truth`, flat ground): at rest for 3 s, up to 0.9 m/s within 1 s, straight at
heading 0.7 rad for 10 s, a 90 deg left turn over 5 s, straight for 10 s, stop, at rest for 3 s. The IMU
(30 Hz, frame ``imu_link``) measures in its own frame, rotated by ``mount_rpy_deg`` from the body frame
(``v_body = R v_imu``) and placed at ``mount_xyz_m``; its orientation can carry a magnetometer offset or a
wrong (mirrored) heading, and its driver may report the gravity vector instead of the specific force. The
GNSS (``NavSatFix`` at 2.5 Hz, status SBAS) sees the body origin with 5 cm white noise, as its
covariance says (the course check scales its chord with that sigma; tests/data/test_gnss_bags.py has
the 0.81 m^2 white-noise receiver).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pymap3d
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from scipy.integrate import cumulative_trapezoid
from scipy.spatial.transform import Rotation
from synth_recordings import _smoothstep as _smooth

from bunker.conventions import G_N
from bunker.data import bag_out
from bunker.data.frames import mount_rotation
from bunker.data.rosbag import make_typestore

T0 = 1_600_000_000.0
ORIGIN = (47.0, 8.0, 400.0)
V = 0.9
YAW0 = 0.7
STRAIGHT = ((5.0, 13.5), (20.5, 28.5))  # straight driving at V [s]


@dataclass(frozen=True)
class Drive:
    """Dense truth at 1 kHz: body speed [m/s], yaw rate [rad/s], yaw [rad], ENU position [m]."""

    t: np.ndarray
    speed: np.ndarray
    yaw_rate: np.ndarray
    yaw: np.ndarray
    x: np.ndarray
    y: np.ndarray

    def at(self, name: str, t: np.ndarray) -> np.ndarray:
        return np.interp(t, self.t, getattr(self, name))

    def body_force(self, t: np.ndarray) -> np.ndarray:
        """Specific force at RP in body axes (flat ground) [m/s^2] (n, 3)."""
        acc = np.interp(t, self.t, np.gradient(self.speed, self.t))
        return np.column_stack([acc, self.at("speed", t) * self.at("yaw_rate", t), np.full(t.size, G_N)])

    def body_rate(self, t: np.ndarray) -> np.ndarray:
        return np.column_stack([np.zeros(t.size), np.zeros(t.size), self.at("yaw_rate", t)])


def drive_truth(duration: float = 33.0) -> Drive:
    t = np.arange(0.0, duration + 1e-9, 0.001)
    speed = V * (_smooth(t, 3.0, 4.0) - _smooth(t, 29.0, 30.0))
    yaw_rate = (np.pi / 2 / 5.0) * (_smooth(t, 14.0, 14.5) - _smooth(t, 19.0, 19.5))
    yaw = YAW0 + cumulative_trapezoid(yaw_rate, t, initial=0.0)
    x = cumulative_trapezoid(speed * np.cos(yaw), t, initial=0.0)
    y = cumulative_trapezoid(speed * np.sin(yaw), t, initial=0.0)
    return Drive(t, speed, yaw_rate, yaw, x, y)


@dataclass(frozen=True)
class ImuCase:
    """How the IMU of a bag is mounted and what its driver reports.

    Attributes:
        mount_rpy_deg: the IMU frame in the body frame [deg].
        mount_xyz_m: the IMU origin in the body frame [m].
        accel_sign: -1: the driver reports the gravity vector (minus the specific force).
        heading_offset_deg: constant offset of the reported yaw (magnetometer) [deg].
        mirrored_heading: report the yaw as 2 yaw0 - yaw (a wrong heading with a large spread).
        tf_static: publish ``/tf_static`` base_link -> ... -> imu_link with this (rpy [deg], xyz [m]), or
            None; written as a chain base_link -> imu_mount -> imu_link.
        frame_id: the IMU messages' frame id.
        tf_topic: ``/tf_static`` (once) or ``/tf`` (the mount republished at 10 Hz).
    """

    mount_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_sign: float = 1.0
    heading_offset_deg: float = 0.0
    mirrored_heading: bool = False
    tf_static: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    frame_id: str = "imu_link"
    tf_topic: str = "/tf_static"


_Msgs = bag_out._Msgs  # the simulator's message builders (ROS 1 and ROS 2 typestores)


def messages(drive: Drive, case: ImuCase, rng: np.random.Generator):
    """(receive time [s], topic, msgtype, builder(msgs) -> message), time-ordered."""
    out = []
    rot = mount_rotation(case.mount_rpy_deg)
    r = np.asarray(case.mount_xyz_m, float)
    ti = np.arange(0.0, drive.t[-1], 1.0 / 30.0)
    f_b, w_b = drive.body_force(ti), drive.body_rate(ti)
    alpha = np.column_stack([np.zeros(ti.size), np.zeros(ti.size), np.gradient(w_b[:, 2], ti)])
    f_p = f_b + np.cross(alpha, r) + np.cross(w_b, np.cross(w_b, r))
    f_i = case.accel_sign * rot.inv().apply(f_p) + rng.normal(0.0, 0.02, f_p.shape)
    w_i = rot.inv().apply(w_b) + rng.normal(0.0, 0.002, w_b.shape)
    yaw = drive.at("yaw", ti)
    if case.mirrored_heading:
        yaw = 2 * YAW0 - yaw
    yaw = yaw + np.radians(case.heading_offset_deg)
    q_i = (Rotation.from_euler("z", yaw[:, None]) * rot).as_quat()

    def imu(m, t, a, g, q):
        return m.T["sensor_msgs/msg/Imu"](
            header=m.header(T0 + t, case.frame_id),
            orientation=m.quat(q),
            orientation_covariance=np.diag([1e-3] * 3).ravel(),
            angular_velocity=m.vec(g),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=m.vec(a),
            linear_acceleration_covariance=np.zeros(9),
        )

    out += [
        (t, "/imu/data", "sensor_msgs/msg/Imu", lambda m, t=t, a=a, g=g, q=q: imu(m, t, a, g, q))
        for t, a, g, q in zip(ti, f_i, w_i, q_i, strict=True)
    ]
    tg = np.arange(0.0, drive.t[-1], 0.4)
    e = drive.at("x", tg) + rng.normal(0, 0.05, tg.size)
    n = drive.at("y", tg) + rng.normal(0, 0.05, tg.size)
    lat, lon, h = pymap3d.enu2geodetic(e, n, np.zeros(tg.size), *ORIGIN)

    def fix(m, t, la, lo, hh):
        return m.T["sensor_msgs/msg/NavSatFix"](
            header=m.header(T0 + t, "gps"),
            status=m.T["sensor_msgs/msg/NavSatStatus"](status=1, service=1),
            latitude=float(la),
            longitude=float(lo),
            altitude=float(hh),
            position_covariance=np.diag([0.05**2, 0.05**2, 0.1**2]).ravel(),
            position_covariance_type=2,
        )

    out += [
        (t + 0.01, "/fix", "sensor_msgs/msg/NavSatFix", lambda m, t=t, a=a, b=b, c=c: fix(m, t, a, b, c))
        for t, a, b, c in zip(tg, lat, lon, h, strict=True)
    ]
    if case.tf_static is not None:
        (rpy, xyz) = case.tf_static
        q = mount_rotation(rpy)
        # a chain: base_link -> imu_mount (the translation, half the rotation) -> imu_link (the rest)
        half = Rotation.from_rotvec(q.as_rotvec() / 2)

        def tf(m, t=0.0):
            return m.T["tf2_msgs/msg/TFMessage"](
                transforms=[
                    m.transform(T0 + t, "base_link", "imu_mount", xyz, half.as_quat()),
                    m.transform(T0 + t, "imu_mount", "imu_link", (0, 0, 0), (half.inv() * q).as_quat()),
                    m.transform(T0 + t, "base_link", "gps", (0, 0, 0.5), (0, 0, 0, 1)),
                ]
            )

        times = [0.0] if case.tf_topic == "/tf_static" else np.arange(0.0, drive.t[-1], 0.1)
        out += [(t, case.tf_topic, "tf2_msgs/msg/TFMessage", lambda m, t=t: tf(m, t)) for t in times]
    return sorted(out, key=lambda x: x[0])


def write_drive_bag(path: Path, case: ImuCase, *, ros1: bool = True, seed: int = 0) -> Path:
    """Write the drive as a ROS 1 ``.bag`` (``ros1``) or a ROS 2 sqlite3 bag directory."""
    store = make_typestore(ros1=ros1)
    m = _Msgs(store)
    msgs = messages(drive_truth(), case, np.random.default_rng(seed))
    if path.exists():
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    writer = Writer1(path) if ros1 else Writer2(path, version=9)
    with writer as w:
        conns = {}
        for _, topic, msgtype, _ in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
        for t, topic, msgtype, build in msgs:
            msg = build(m)
            raw = store.serialize_ros1(msg, msgtype) if ros1 else store.serialize_cdr(msg, msgtype)
            w.write(conns[topic], int(round((T0 + t) * 1e9)), raw)
    return path
