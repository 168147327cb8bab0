"""Synthetic recordings in the real formats, generated from one known ground truth.

Ground truth (:class:`Truth`): the vehicle stands still for 2 s, accelerates within 0.5 s onto a circle
at V = 0.5 m/s and yaw rate 0.5 rad/s, and at t = 9 s changes the yaw rate to -0.4 rad/s; pitch and roll
oscillate by a few centiradians. World frame = VICON frame = ENU for the GNSS. Writers add seeded noise
(an explicit ``numpy.random.Generator``), realistic rates (VICON 100 Hz, IMU 200 Hz, GPS 10 Hz, status
50 Hz, cmd 20 Hz) and gaps.
"""

from __future__ import annotations

import datetime as dt
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pymap3d
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer
from scipy.integrate import cumulative_trapezoid
from scipy.spatial.transform import Rotation

from bunker.conventions import G_N
from bunker.data.nmea import KNOT, nmea_checksum
from bunker.data.rosbag import make_typestore

T0_EPOCH = 1_700_000_000.0
GNSS_ORIGIN = (45.4786, 9.2272, 120.0)
GEOID_SEP = 47.3
GEAR_RATIO = 30.0
HALF_GAUGE = 0.3
SPROCKET_RADIUS = 0.1
SHORT_GAP = (5.00, 5.05)  # VICON occlusion, bridged
LONG_GAP = (10.0, 10.6)  # VICON occlusion, left NaN
GPS_DROPOUT = (6.0, 6.8)  # GGA quality 0
GPS_FLOAT = (4.0, 5.0)  # GGA quality 5


def _smoothstep(t: np.ndarray, a: float, b: float) -> np.ndarray:
    s = np.clip((t - a) / (b - a), 0.0, 1.0)
    return s * s * (3 - 2 * s)


@dataclass(frozen=True)
class Truth:
    """Dense ground truth (1 kHz) and interpolation to any times [s since start]."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    speed: np.ndarray
    yaw_rate: np.ndarray
    body_rates: np.ndarray  # (n, 3) FLU
    specific_force: np.ndarray  # (n, 3) FLU
    v: float = 0.5
    omega: float = 0.5
    t_onset: float = 2.0

    def at(self, name: str, t: np.ndarray) -> np.ndarray:
        return np.interp(t, self.t, getattr(self, name))

    def rates_at(self, t: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(t, self.t, self.body_rates[:, i]) for i in range(3)])

    def force_at(self, t: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(t, self.t, self.specific_force[:, i]) for i in range(3)])

    def rotation_at(self, t: np.ndarray) -> Rotation:
        return Rotation.from_euler(
            "ZYX", np.column_stack([self.at("yaw", t), self.at("pitch", t), self.at("roll", t)])
        )

    def sprockets_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v, w = self.at("speed", t), self.at("yaw_rate", t)
        return (v + w * HALF_GAUGE) / SPROCKET_RADIUS, (v - w * HALF_GAUGE) / SPROCKET_RADIUS


def make_truth(duration: float = 14.0) -> Truth:
    t = np.arange(0.0, duration + 1e-9, 0.001)
    r = _smoothstep(t, 2.0, 2.5)
    speed = 0.5 * r
    yaw_rate = 0.5 * r - 0.9 * _smoothstep(t, 9.0, 9.5)
    yaw = 0.4 + cumulative_trapezoid(yaw_rate, t, initial=0.0)
    x = 1.2 + cumulative_trapezoid(speed * np.cos(yaw), t, initial=0.0)
    y = -0.7 + cumulative_trapezoid(speed * np.sin(yaw), t, initial=0.0)
    z = np.full_like(t, 0.25)
    pitch = 0.03 * np.sin(2 * np.pi * 0.3 * t)
    roll = 0.02 * np.sin(2 * np.pi * 0.2 * t)
    dphi, dth, dpsi = np.gradient(roll, t), np.gradient(pitch, t), yaw_rate
    rates = np.column_stack(
        [
            dphi - np.sin(pitch) * dpsi,
            np.cos(roll) * dth + np.sin(roll) * np.cos(pitch) * dpsi,
            -np.sin(roll) * dth + np.cos(roll) * np.cos(pitch) * dpsi,
        ]
    )
    acc_w = np.column_stack(
        [np.gradient(np.gradient(x, t), t), np.gradient(np.gradient(y, t), t), np.zeros_like(t)]
    )
    rot = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))
    force = rot.inv().apply(acc_w + np.array([0.0, 0.0, G_N]))
    return Truth(t, x, y, z, yaw, pitch, roll, speed, yaw_rate, rates, force)


# ------------------------------------------------------------------------------------------------ bags


def _sample_times(rate: float, duration: float, rng: np.random.Generator, jitter: float = 0.0) -> np.ndarray:
    t = np.arange(0.0, duration, 1.0 / rate)
    if jitter:
        t = t + np.abs(rng.normal(0.0, jitter, t.size))
    return t


def _in(t: np.ndarray, gap: tuple[float, float]) -> np.ndarray:
    return (t > gap[0]) & (t < gap[1])


class _Msgs:
    """Message constructors for one typestore (ROS 1 headers carry a seq field)."""

    def __init__(self, store):
        self.s = store
        self.T = store.types
        self.ros1 = "seq" in self.T["std_msgs/msg/Header"].__dataclass_fields__

    def header(self, t: float, frame: str):
        sec = int(np.floor(t))
        stamp = self.T["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000
        )
        kw = {"seq": 0} if self.ros1 else {}
        return self.T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame, **kw)

    def vec(self, v):
        return self.T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def quat(self, q):
        return self.T["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        )

    def pose(self, p, q):
        point = self.T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2]))
        return self.T["geometry_msgs/msg/Pose"](position=point, orientation=self.quat(q))

    def transform(self, t, parent, child, p, q):
        tr = self.T["geometry_msgs/msg/Transform"](translation=self.vec(p), rotation=self.quat(q))
        return self.T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t, parent), child_frame_id=child, transform=tr
        )


def bag_messages(truth: Truth, rng: np.random.Generator, duration: float = 14.0):
    """(topic, msgtype, [(receive time [s since start], builder(msgs) -> message)])."""
    out = []
    # VICON pose / pose2d / tf at 100 Hz, receive time with jitter, two occlusions
    tv = _sample_times(100.0, duration, rng, jitter=0.0005)
    keep = ~(_in(tv, SHORT_GAP) | _in(tv, LONG_GAP))
    tv = tv[keep]
    pos = np.column_stack([truth.at("x", tv), truth.at("y", tv), truth.at("z", tv)]) + rng.normal(
        0, 5e-4, (tv.size, 3)
    )
    rot = truth.rotation_at(tv) * Rotation.from_rotvec(rng.normal(0, 1e-3, (tv.size, 3)))
    quat = rot.as_quat()
    yaw_noisy = rot.as_euler("ZYX")[:, 0]
    out.append(
        (
            "/vicon/bunker/pose",
            "geometry_msgs/msg/Pose",
            [(t, (lambda m, p=p, q=q: m.pose(p, q))) for t, p, q in zip(tv, pos, quat, strict=True)],
        )
    )
    out.append(
        (
            "/vicon/bunker/pose2d",
            "geometry_msgs/msg/Pose2D",
            [
                (
                    t,
                    (
                        lambda m, p=p, th=th: m.T["geometry_msgs/msg/Pose2D"](
                            x=float(p[0]), y=float(p[1]), theta=float(th)
                        )
                    ),
                )
                for t, p, th in zip(tv, pos, yaw_noisy, strict=True)
            ],
        )
    )

    def tf_msg(m, t, p, q):
        a = m.transform(T0_EPOCH + t, "world", "bunker", p, q)
        b = m.transform(T0_EPOCH + t, "world", "wand", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
        return m.T["tf2_msgs/msg/TFMessage"](transforms=[a, b])

    out.append(
        (
            "/tf",
            "tf2_msgs/msg/TFMessage",
            [
                (t, (lambda m, t=t, p=p, q=q: tf_msg(m, t, p, q)))
                for t, p, q in zip(tv, pos, quat, strict=True)
            ],
        )
    )

    # IMU at 200 Hz, header stamps on the true time
    ti = np.arange(0.0, duration, 1.0 / 200.0)
    acc = truth.force_at(ti) + rng.normal(0, 0.02, (ti.size, 3))
    gyr = truth.rates_at(ti) + rng.normal(0, 0.002, (ti.size, 3))
    iq = truth.rotation_at(ti).as_quat()

    def imu_msg(m, t, a, g, q):
        return m.T["sensor_msgs/msg/Imu"](
            header=m.header(T0_EPOCH + t, "imu_link"),
            orientation=m.quat(q),
            orientation_covariance=np.zeros(9),
            angular_velocity=m.vec(g),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=m.vec(a),
            linear_acceleration_covariance=np.zeros(9),
        )

    out.append(
        (
            "/imu/data",
            "sensor_msgs/msg/Imu",
            [
                (t + 0.002, (lambda m, t=t, a=a, g=g, q=q: imu_msg(m, t, a, g, q)))
                for t, a, g, q in zip(ti, acc, gyr, iq, strict=True)
            ],
        )
    )

    # GNSS at 10 Hz with a no-fix dropout
    tg = np.arange(0.0, duration, 0.1)
    e = truth.at("x", tg) + rng.normal(0, 0.005, tg.size)
    n = truth.at("y", tg) + rng.normal(0, 0.005, tg.size)
    u = truth.at("z", tg) + rng.normal(0, 0.01, tg.size)
    lat, lon, h = pymap3d.enu2geodetic(e, n, u, *GNSS_ORIGIN)
    drop = _in(tg, GPS_DROPOUT)

    def fix_msg(m, t, la, lo, hh, status):
        st = m.T["sensor_msgs/msg/NavSatStatus"](status=status, service=1)
        return m.T["sensor_msgs/msg/NavSatFix"](
            header=m.header(T0_EPOCH + t, "gps"),
            status=st,
            latitude=float(la),
            longitude=float(lo),
            altitude=float(hh),
            position_covariance=np.zeros(9),
            position_covariance_type=0,
        )

    out.append(
        (
            "/fix",
            "sensor_msgs/msg/NavSatFix",
            [
                (
                    t + 0.01,
                    (lambda m, t=t, la=la, lo=lo, hh=hh, d=d: fix_msg(m, t, la, lo, hh, -1 if d else 2)),
                )
                for t, la, lo, hh, d in zip(tg, lat, lon, h, drop, strict=True)
            ],
        )
    )

    # BunkerStatus at 50 Hz: motor rpm = sprocket speed * gear ratio, left motor mirrored (negative)
    ts = np.arange(0.0, duration, 0.02)
    wr, wl = truth.sprockets_at(ts)
    k = GEAR_RATIO * 60.0 / (2 * np.pi)

    def status_msg(m, t, r, l):
        motor = m.T["bunker_msgs/msg/BunkerMotorState"]
        return m.T["bunker_msgs/msg/BunkerStatus"](
            header=m.header(T0_EPOCH + t, "base_link"),
            linear_velocity=0.0,
            angular_velocity=0.0,
            base_state=0,
            control_mode=1,
            fault_code=0,
            battery_voltage=48.0,
            motor_states=[
                motor(current=1.0, rpm=float(r), temperature=30.0),
                motor(current=1.0, rpm=float(l), temperature=30.0),
            ],
        )

    out.append(
        (
            "/bunker_status",
            "bunker_msgs/msg/BunkerStatus",
            [
                (t + 0.001, (lambda m, t=t, r=r, l=l: status_msg(m, t, r, l)))
                for t, r, l in zip(ts, k * wr, -k * wl, strict=True)
            ],
        )
    )

    # cmd_vel at 20 Hz: the commanded profile starts 0.1 s before the motion
    tc = np.arange(0.0, duration, 0.05)
    cv = 0.5 * _smoothstep(tc + 0.1, 2.0, 2.5)

    def twist(m, v, w):
        return m.T["geometry_msgs/msg/Twist"](linear=m.vec((v, 0, 0)), angular=m.vec((0, 0, w)))

    out.append(
        (
            "/cmd_vel",
            "geometry_msgs/msg/Twist",
            [(t, (lambda m, v=v: twist(m, v, 0.5 if v > 0 else 0.0))) for t, v in zip(tc, cv, strict=True)],
        )
    )
    return out


def write_ros2_bag(path: Path, truth: Truth, rng: np.random.Generator, storage: str) -> Path:
    store = make_typestore(ros1=False)
    m = _Msgs(store)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    if path.exists():
        shutil.rmtree(path)
    with Writer(path, version=9, storage_plugin=plugin) as w:
        for topic, msgtype, items in bag_messages(truth, rng):
            conn = w.add_connection(topic, msgtype, typestore=store)
            for t, build in items:
                w.write(conn, int(round((T0_EPOCH + t) * 1e9)), store.serialize_cdr(build(m), msgtype))
    return path


def write_ros1_bag(path: Path, truth: Truth, rng: np.random.Generator) -> Path:
    store = make_typestore(ros1=True)
    m = _Msgs(store)
    with Writer1(path) as w:
        msgs = bag_messages(truth, rng)
        conns = {topic: w.add_connection(topic, msgtype, typestore=store) for topic, msgtype, _ in msgs}
        allmsgs = sorted(
            ((t, topic, msgtype, build) for topic, msgtype, items in msgs for t, build in items),
            key=lambda x: x[0],
        )
        for t, topic, msgtype, build in allmsgs:
            w.write(conns[topic], int(round((T0_EPOCH + t) * 1e9)), store.serialize_ros1(build(m), msgtype))
    return path


# ----------------------------------------------------------------------------------------- text formats


def write_vicon_csv(path: Path, truth: Truth, rng: np.random.Generator, duration: float = 14.0) -> Path:
    """Vicon Tracker export, 100 Hz, mm and deg, Euler XYZ, two objects, occlusions as empty cells."""
    frames = np.arange(1, int(duration * 100) + 1)
    t = (frames - 1) / 100.0
    pos = np.column_stack([truth.at("x", t), truth.at("y", t), truth.at("z", t)]) * 1000.0
    pos += rng.normal(0, 0.5, pos.shape)
    rot = truth.rotation_at(t) * Rotation.from_rotvec(rng.normal(0, 1e-3, (t.size, 3)))
    eul = np.degrees(rot.as_euler("XYZ"))
    occluded = _in(t, SHORT_GAP) | _in(t, LONG_GAP)
    lines = ["Objects", "100", ",,Global Angle Bunker:Bunker,,,,,,Global Angle Wand:Wand,,,,,"]
    lines.append("Frame,Sub Frame,RX,RY,RZ,TX,TY,TZ,RX,RY,RZ,TX,TY,TZ")
    lines.append(",,deg,deg,deg,mm,mm,mm,deg,deg,deg,mm,mm,mm")
    for f, e, p, occ in zip(frames, eul, pos, occluded, strict=True):
        bunker = ",,,,," if occ else ",".join(f"{v:.6f}" for v in (*e, *p))
        lines.append(f"{f},0,{bunker},0,0,0,100,200,300")
    lines.append("")
    lines.append("Trajectories")
    lines.append("100")
    path.write_text("\n".join(lines) + "\n")
    return path


def _dm(value: float, deg_digits: int) -> str:
    """NMEA (d)ddmm.mmmmmmm of an angle [deg]."""
    a = abs(value)
    d = int(a)
    return f"{d:0{deg_digits}d}{(a - d) * 60.0:010.7f}"


def gga_sentence(t_epoch: float, lat: float, lon: float, h: float, quality: int) -> str:
    tod = dt.datetime.fromtimestamp(t_epoch, tz=dt.UTC)
    hhmmss = tod.strftime("%H%M%S") + f".{int(round(tod.microsecond / 1e4)) % 100:02d}"
    la = _dm(lat, 2)
    lo = _dm(lon, 3)
    body = (
        f"GPGGA,{hhmmss},{la},{'N' if lat >= 0 else 'S'},{lo},{'E' if lon >= 0 else 'W'},{quality},12,0.6,"
        f"{h - GEOID_SEP:.4f},M,{GEOID_SEP:.1f},M,1.0,0001"
    )
    if quality == 0:
        body = f"GPGGA,{hhmmss},,,,,0,00,,,M,,M,,"
    return f"${body}*{nmea_checksum(body):02X}"


def rmc_sentence(t_epoch: float, lat: float, lon: float, speed: float, yaw: float) -> str:
    tod = dt.datetime.fromtimestamp(t_epoch, tz=dt.UTC)
    hhmmss = tod.strftime("%H%M%S") + f".{int(round(tod.microsecond / 1e4)) % 100:02d}"
    la = _dm(lat, 2)
    lo = _dm(lon, 3)
    course = np.degrees(np.pi / 2 - yaw) % 360.0
    body = f"GPRMC,{hhmmss},A,{la},N,{lo},E,{speed / KNOT:.4f},{course:.3f},{tod.strftime('%d%m%y')},,,R"
    return f"${body}*{nmea_checksum(body):02X}"


def write_nmea(
    path: Path,
    truth: Truth,
    rng: np.random.Generator,
    *,
    t0_epoch: float = T0_EPOCH,
    duration: float = 14.0,
    corrupt: bool = True,
) -> Path:
    """10 Hz GGA + RMC (RTK fixed), an RTK-float window, a no-fix dropout, a corrupt and a garbage line."""
    tg = np.arange(0.0, duration, 0.1)
    e = truth.at("x", tg) + rng.normal(0, 0.005, tg.size)
    n = truth.at("y", tg) + rng.normal(0, 0.005, tg.size)
    u = truth.at("z", tg) + rng.normal(0, 0.01, tg.size)
    lat, lon, h = pymap3d.enu2geodetic(e, n, u, *GNSS_ORIGIN)
    yaw_v = np.arctan2(np.gradient(truth.at("y", tg)), np.gradient(truth.at("x", tg)))
    lines = ["# rover log"]
    for i, t in enumerate(tg):
        q = 0 if _in(np.array([t]), GPS_DROPOUT)[0] else (5 if GPS_FLOAT[0] <= t < GPS_FLOAT[1] else 4)
        lines.append(gga_sentence(t0_epoch + t, lat[i], lon[i], h[i], q))
        lines.append(
            rmc_sentence(t0_epoch + t, lat[i], lon[i], truth.at("speed", np.array([t]))[0], yaw_v[i])
        )
        if corrupt and i == 30:
            bad = gga_sentence(t0_epoch + t + 0.05, lat[i], lon[i], h[i], 4)
            lines.append(bad[:-2] + ("00" if bad[-2:] != "00" else "11"))
            lines.append("garbage line without a sentence")
    path.write_text("\n".join(lines) + "\n")
    return path


IMU_CSV_OFFSET = 7.25
"""The IMU CSV clock reads true time + this [s]."""


def write_imu_csv(path: Path, truth: Truth, rng: np.random.Generator, duration: float = 14.0) -> Path:
    """200 Hz IMU log in g and deg/s with a units row, its own clock (true time + IMU_CSV_OFFSET)."""
    ti = np.arange(0.3, duration - 0.3, 1.0 / 200.0)
    acc = (truth.force_at(ti) + rng.normal(0, 0.02, (ti.size, 3))) / G_N
    gyr = np.degrees(truth.rates_at(ti) + rng.normal(0, 0.002, (ti.size, 3)))
    lines = ["time,ax,ay,az,gx,gy,gz,temperature", "s,g,g,g,deg/s,deg/s,deg/s,degC"]
    for t, a, g in zip(ti, acc, gyr, strict=True):
        lines.append(f"{t + IMU_CSV_OFFSET:.4f}," + ",".join(f"{v:.6f}" for v in (*a, *g)) + ",25.0")
    path.write_text("\n".join(lines) + "\n")
    return path
