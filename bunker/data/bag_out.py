"""Sensor readings -> a ROS 2 bag (sqlite3 or MCAP storage), written with :mod:`rosbags` (no ROS needed).

The messages are those :mod:`bunker.data.rosbag` reads back (so a simulated run goes through
``bunker preprocess --source BAG`` like a recording):

================  ================================  ==========================================================
topic             message type                      content
================  ================================  ==========================================================
``/imu/data``     sensor_msgs/msg/Imu               specific force and angular rate (FLU, REP-103); no
                                                    orientation (``orientation_covariance[0] = -1``); the
                                                    diagonal covariances of the white noise per output
``/fix``          sensor_msgs/msg/NavSatFix         latitude, longitude, ellipsoidal altitude; status 2
                                                    (GBAS: RTK fixed), 1 (SBAS: float), -1 (no fix, NaN
                                                    position); diagonal covariance from std_h, std_v
``/vicon/pose``   geometry_msgs/msg/PoseStamped     the marker body's pose in the world frame; nothing in
                                                    an occlusion gap (a tracker publishes nothing)
``/bunker_status``  bunker_msgs/msg/BunkerStatus    motor rpm = gear ratio x sprocket speed (the left
                                                    motor mirrored, negative forward, as the AgileX driver)
================  ================================  ==========================================================

Header stamps and receive times are ``t0_epoch`` + the reading time [s] (UNIX epoch nanoseconds).
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from scipy.spatial.transform import Rotation

from bunker.data.rosbag import make_typestore
from bunker.sensors.readings import Readings

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
"""ROS 2 storage formats :func:`write_bag` writes."""

TOPICS = {"imu": "/imu/data", "gnss": "/fix", "mocap": "/vicon/pose", "encoders": "/bunker_status"}
"""Topic of each sensor's readings."""

T0_EPOCH = 1.7e9
"""Default UNIX time of the run's t = 0 [s] (2023-11-14)."""

_NAVSAT_STATUS = {4.0: 2, 5.0: 1, 0.0: -1}
"""GGA fix quality -> NavSatStatus.status (GBAS fix, SBAS fix, no fix)."""


class _Msgs:
    def __init__(self, store):
        self.T = store.types

    def header(self, t: float, frame: str):
        ns = int(round(t * 1e9))
        stamp = self.T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return self.T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def vec(self, v):
        return self.T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def quat(self, q):
        return self.T["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        )


def _imu(m: _Msgs, t, row, cov_a, cov_g):
    unknown = np.zeros(9)
    unknown[0] = -1.0
    return m.T["sensor_msgs/msg/Imu"](
        header=m.header(t, "imu_link"),
        orientation=m.quat((0.0, 0.0, 0.0, 1.0)),
        orientation_covariance=unknown,
        angular_velocity=m.vec(row[3:6]),
        angular_velocity_covariance=np.diag([cov_g] * 3).ravel(),
        linear_acceleration=m.vec(row[0:3]),
        linear_acceleration_covariance=np.diag([cov_a] * 3).ravel(),
    )


def _fix(m: _Msgs, t, r: Readings, i):
    status = _NAVSAT_STATUS.get(float(r.column("fix")[i]), -1)
    sh, sv = r.column("std_h_m")[i], r.column("std_v_m")[i]
    return m.T["sensor_msgs/msg/NavSatFix"](
        header=m.header(t, "gnss_antenna"),
        status=m.T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=float(r.column("lat_deg")[i]),
        longitude=float(r.column("lon_deg")[i]),
        altitude=float(r.column("alt_m")[i]),
        position_covariance=np.diag([sh**2, sh**2, sv**2]).ravel(),
        position_covariance_type=2 if status >= 0 else 0,
    )


def _pose(m: _Msgs, t, row):
    q = Rotation.from_euler("ZYX", [row[5], row[4], row[3]]).as_quat()  # x, y, z, w
    point = m.T["geometry_msgs/msg/Point"](x=float(row[0]), y=float(row[1]), z=float(row[2]))
    pose = m.T["geometry_msgs/msg/Pose"](position=point, orientation=m.quat(q))
    return m.T["geometry_msgs/msg/PoseStamped"](header=m.header(t, "world"), pose=pose)


def _status(m: _Msgs, t, right_rpm, left_rpm):
    motor = m.T["bunker_msgs/msg/BunkerMotorState"]
    return m.T["bunker_msgs/msg/BunkerStatus"](
        header=m.header(t, "base_link"),
        linear_velocity=0.0,
        angular_velocity=0.0,
        base_state=0,
        control_mode=1,
        fault_code=0,
        battery_voltage=48.0,
        motor_states=[
            motor(current=0.0, rpm=float(right_rpm), temperature=25.0),
            motor(current=0.0, rpm=float(left_rpm), temperature=25.0),
        ],
    )


def write_bag(
    path: Path | str,
    readings: dict[str, Readings],
    *,
    storage: str = "mcap",
    t0_epoch: float = T0_EPOCH,
    gear_ratio: float = 1.0,
    imu_noise: tuple[float, float] = (0.0, 0.0),
) -> Path:
    """Write sensor readings (:func:`bunker.sensors.readings_for_run`) as a ROS 2 bag directory.

    Args:
        path: the bag directory to create (replaced if it exists).
        readings: sensor name (``imu``, ``gnss``, ``mocap``, ``encoders``) -> readings; missing or empty
            sensors get no topic.
        storage: ``"mcap"`` or ``"sqlite3"``.
        t0_epoch: UNIX time of the run's t = 0 [s].
        gear_ratio: motor revolutions per sprocket revolution for the status message's rpm (the
            encoders' ``motor_gear_ratio``; 1: the rpm is the sprocket's); read the bag back with
            :class:`bunker.data.rosbag.BagOptions` ``gear_ratio`` equal to it.
        imu_noise: the IMU's white noise per output, accel [m/s^2] and gyro [rad/s] (the covariances).

    Returns:
        The bag directory (written beside it and renamed into place: a failed write leaves no bag).

    Raises:
        ValueError: unknown storage or sensor, or a non-positive gear ratio.
    """
    if storage not in STORAGES:
        raise ValueError(f"write_bag: storage {storage!r} unknown; valid: {', '.join(STORAGES)}")
    unknown = sorted(set(readings) - set(TOPICS))
    if unknown:
        raise ValueError(f"write_bag: sensors {unknown} unknown; valid: {', '.join(TOPICS)}")
    if not (gear_ratio > 0 and math.isfinite(gear_ratio)):
        raise ValueError(f"write_bag: gear_ratio must be a positive number, got {gear_ratio!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    try:
        _write(tmp, readings, storage, t0_epoch, gear_ratio, imu_noise)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if path.exists():
        shutil.rmtree(path)
    os.replace(tmp, path)
    return path


def _write(path: Path, readings, storage, t0_epoch, gear_ratio, imu_noise) -> None:
    store = make_typestore(ros1=False)
    m = _Msgs(store)
    rpm = gear_ratio * 30.0 / math.pi
    plan = {
        "imu": (
            "sensor_msgs/msg/Imu",
            lambda t, r, i: _imu(m, t, r.values[i], imu_noise[0] ** 2, imu_noise[1] ** 2),
        ),
        "gnss": ("sensor_msgs/msg/NavSatFix", lambda t, r, i: _fix(m, t, r, i)),
        "mocap": ("geometry_msgs/msg/PoseStamped", lambda t, r, i: _pose(m, t, r.values[i])),
        "encoders": (
            "bunker_msgs/msg/BunkerStatus",
            lambda t, r, i: _status(
                m, t, rpm * r.column("sprocket_right")[i], -rpm * r.column("sprocket_left")[i]
            ),
        ),
    }
    with Writer(path, version=9, storage_plugin=STORAGES[storage]) as w:
        for name, (msgtype, build) in plan.items():
            r = readings.get(name)
            if r is None or len(r) == 0:
                continue
            conn = w.add_connection(TOPICS[name], msgtype, typestore=store)
            for i, t in enumerate(r.t):
                if name == "mocap" and np.isnan(r.values[i, 0]):
                    continue
                stamp = t0_epoch + float(t)
                w.write(conn, int(round(stamp * 1e9)), store.serialize_cdr(build(stamp, r, i), msgtype))


def write_run_bag(
    setup, result, path: Path | str, *, seed: int = 0, noise: bool = True, storage: str = "mcap"
) -> Path:
    """The sensor readings of a finished run (:func:`bunker.sensors.readings_for_run`) as a ROS 2 bag.

    Args:
        setup: the run's setup (its ``sensors``); result: the run's :class:`bunker.sim.run.Result`.
        path: the bag directory; seed, noise: as :class:`bunker.plant.Plant`; storage: ``mcap`` or
            ``sqlite3``.

    The status message's rpm uses the encoders' ``motor_gear_ratio`` (1 when unknown: then the rpm is
    the sprocket's, read back with ``gear_ratio=1``).
    """
    from bunker.sensors import readings_for_run

    readings = readings_for_run(
        setup, result.samples, seed=seed, noise=noise, t_end=result.info["stop_time_s"]
    )
    sp = setup.sensors
    T = 1.0 / sp.imu.rate_hz
    imu_noise = (sp.imu.accel_noise_density / math.sqrt(T), sp.imu.gyro_noise_density / math.sqrt(T))
    return write_bag(
        path,
        readings,
        storage=storage,
        gear_ratio=sp.encoders.motor_gear_ratio or 1.0,
        imu_noise=imu_noise if noise else (0.0, 0.0),
    )
