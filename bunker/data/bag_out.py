"""A run or a plant -> a ROS 2 bag (MCAP or sqlite3 storage), written with :mod:`rosbags` (no ROS needed).

The sensor topics are those :mod:`bunker.data.rosbag` reads back (so a simulated run goes through
``bunker preprocess --source BAG`` like a recording); the ground truth, the transforms and the commands
are there for a ROS 2 stack, Foxglove or the Rerun viewer replaying the run (docs/model.md §12.3):

==================  ================================  ========================================================
topic               message type                      content
==================  ================================  ========================================================
``/imu/data``       sensor_msgs/msg/Imu               specific force and angular rate in ``imu_link`` (FLU,
                                                      REP-103); no orientation (``orientation_covariance[0]
                                                      = -1``); diagonal covariances of the white noise
``/fix``            sensor_msgs/msg/NavSatFix         latitude, longitude, ellipsoidal altitude of
                                                      ``gnss_link``; status 2 (GBAS: RTK fixed), 1 (SBAS:
                                                      float), -1 (no fix, NaN position); diagonal covariance
``/vicon/pose``     geometry_msgs/msg/PoseStamped     the marker body's pose (frame ``mocap_marker``) in
                                                      ``map``; nothing in an occlusion gap
``/bunker_status``  bunker_msgs/msg/BunkerStatus      motor rpm = gear ratio x sprocket speed (the left motor
                                                      mirrored, negative forward, as the AgileX driver)
``/ground_truth/``  nav_msgs/msg/Odometry             the truth at the output interval: pose of ``base_link``
``odom``                                              (RP, chassis axes) in ``odom``, twist in ``base_link``;
                                                      zero covariances
``/tf``             tf2_msgs/msg/TFMessage            ``map -> odom`` (identity: the truth does not drift) and
                                                      ``odom -> base_link`` (the truth), per output interval
``/tf_static``      tf2_msgs/msg/TFMessage            ``base_link -> imu_link, gnss_link, mocap_marker`` (the
                                                      sensors' mount offsets), once at t = 0, transient local
``/cmd_vel``        geometry_msgs/msg/TwistStamped    commanded v [m/s], omega [rad/s] in ``base_link`` (the
                                                      firmware map's inverse of the sprocket references);
                                                      only where the run was commanded by v, omega
``/sprocket_cmd``   sensor_msgs/msg/JointState        the sprocket speed references (motor input) [rad/s],
                                                      ``velocity`` of joints ``sprocket_right``,
                                                      ``sprocket_left`` (positive forward), per output
                                                      interval
==================  ================================  ========================================================

Frames follow REP-105: ``map`` is the simulation's world frame (z up), ``odom`` coincides with it,
``base_link`` is the chassis at the reference point RP. Since ``/tf`` carries two child frames,
``bunker preprocess`` takes the motion capture as the pose by default (``tf_child_frame: base_link``
in its config reads the truth instead). Header stamps and receive times are ``t0_epoch`` + the run's
time [s] (UNIX epoch nanoseconds).
"""

from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from scipy.spatial.transform import Rotation

from bunker.data.rosbag import make_typestore
from bunker.sensors.readings import Readings

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
"""ROS 2 storage formats :func:`write_bag` writes."""

TOPICS = {"imu": "/imu/data", "gnss": "/fix", "mocap": "/vicon/pose", "encoders": "/bunker_status"}
"""Topic of each sensor's readings."""

RUN_TOPICS = {
    "odom": "/ground_truth/odom",
    "tf": "/tf",
    "tf_static": "/tf_static",
    "cmd_vel": "/cmd_vel",
    "sprocket_cmd": "/sprocket_cmd",
}
"""Topics of the ground truth, the transforms and the commands (the module table)."""

FRAMES = {
    "map": "map",
    "odom": "odom",
    "base": "base_link",
    "imu": "imu_link",
    "gnss": "gnss_link",
    "mocap": "mocap_marker",
}
"""Frame ids (REP-105 for map, odom, base_link)."""

T0_EPOCH = 1.7e9
"""Default UNIX time of the run's t = 0 [s] (2023-11-14)."""

_NAVSAT_STATUS = {4.0: 2, 5.0: 1, 0.0: -1}
"""GGA fix quality -> NavSatStatus.status (GBAS fix, SBAS fix, no fix)."""

_LATCHED = Qos(
    QosHistory.KEEP_LAST,
    1,
    QosReliability.RELIABLE,
    QosDurability.TRANSIENT_LOCAL,
    QosTime(0, 0),
    QosTime(0, 0),
    QosLiveliness.AUTOMATIC,
    QosTime(0, 0),
    False,
)
"""The QoS of ``/tf_static`` (as tf2's static broadcaster offers it)."""


@dataclass(frozen=True)
class Truth:
    """The ground truth a bag's ``/ground_truth/odom`` and ``/tf`` carry.

    Attributes:
        t: times (n,) [s].
        p: RP position in the world frame (n, 3) [m].
        q: orientation world from chassis as quaternions x, y, z, w (n, 4).
        v_body: RP velocity in chassis axes (n, 3) [m/s].
        w_body: angular velocity in chassis axes (n, 3) [rad/s].
    """

    t: np.ndarray
    p: np.ndarray
    q: np.ndarray
    v_body: np.ndarray
    w_body: np.ndarray

    @staticmethod
    def from_samples(samples, times: np.ndarray) -> Truth:
        """The truth at ``times`` [s] from a run's truth samples (:func:`bunker.sensors.state_at`)."""
        from bunker.sensors.truth import state_at

        st = state_at(samples, np.asarray(times, float))
        Rt = np.transpose(st.R, (0, 2, 1))
        return Truth(
            st.t,
            st.p,
            Rotation.from_matrix(st.R).as_quat(),
            np.einsum("nij,nj->ni", Rt, st.v),
            np.einsum("nij,nj->ni", Rt, st.w),
        )


@dataclass(frozen=True)
class Commands:
    """The commands a bag's ``/sprocket_cmd`` and ``/cmd_vel`` carry.

    Attributes:
        t: times (n,) [s].
        right, left: sprocket speed references (n,) [rad/s], positive forward.
        v, omega: commanded linear [m/s] and angular [rad/s] velocity (n,), or None where the run was
            not commanded by them (no ``/cmd_vel``).
    """

    t: np.ndarray
    right: np.ndarray
    left: np.ndarray
    v: np.ndarray | None = None
    omega: np.ndarray | None = None

    @staticmethod
    def from_signals(signals, firmware=None) -> Commands:
        """The references of a ``signals.csv`` table; with ``firmware`` (``experiment.commanded``:
        ``wheel_radius`` r [m], ``track_base`` B [m]) also v = r (R + L) / 2, omega = r (R - L) / B."""
        t = signals["t"].to_numpy(float)
        right = signals["sprocket_ref_right"].to_numpy(float)
        left = signals["sprocket_ref_left"].to_numpy(float)
        if firmware is None:
            return Commands(t, right, left)
        r, B = float(firmware.wheel_radius), float(firmware.track_base)
        return Commands(t, right, left, r * (right + left) / 2.0, r * (right - left) / B)


class _Msgs:
    """Message builders on a typestore's types (ROS 2, or ROS 1 whose headers carry ``seq``)."""

    def __init__(self, store):
        self.T = store.types
        self.ros1 = "seq" in self.T["std_msgs/msg/Header"].__dataclass_fields__

    def header(self, t: float, frame: str):
        ns = int(round(t * 1e9))
        stamp = self.T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        return self.T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame, **({"seq": 0} if self.ros1 else {}))

    def vec(self, v):
        return self.T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def quat(self, q):
        return self.T["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        )

    def transform(self, t, parent, child, p, q):
        tr = self.T["geometry_msgs/msg/Transform"](translation=self.vec(p), rotation=self.quat(q))
        return self.T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t, parent), child_frame_id=child, transform=tr
        )


def _imu(m: _Msgs, t, row, cov_a, cov_g):
    unknown = np.zeros(9)
    unknown[0] = -1.0
    return m.T["sensor_msgs/msg/Imu"](
        header=m.header(t, FRAMES["imu"]),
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
        header=m.header(t, FRAMES["gnss"]),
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
    return m.T["geometry_msgs/msg/PoseStamped"](header=m.header(t, FRAMES["map"]), pose=pose)


def _status(m: _Msgs, t, right_rpm, left_rpm):
    motor = m.T["bunker_msgs/msg/BunkerMotorState"]
    return m.T["bunker_msgs/msg/BunkerStatus"](
        header=m.header(t, FRAMES["base"]),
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


def _odom(m: _Msgs, t, tr: Truth, i):
    T = m.T
    point = T["geometry_msgs/msg/Point"](x=float(tr.p[i, 0]), y=float(tr.p[i, 1]), z=float(tr.p[i, 2]))
    pose = T["geometry_msgs/msg/Pose"](position=point, orientation=m.quat(tr.q[i]))
    twist = T["geometry_msgs/msg/Twist"](linear=m.vec(tr.v_body[i]), angular=m.vec(tr.w_body[i]))
    return T["nav_msgs/msg/Odometry"](
        header=m.header(t, FRAMES["odom"]),
        child_frame_id=FRAMES["base"],
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def _tf(m: _Msgs, t, tr: Truth, i):
    return m.T["tf2_msgs/msg/TFMessage"](
        transforms=[
            m.transform(t, FRAMES["map"], FRAMES["odom"], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
            m.transform(t, FRAMES["odom"], FRAMES["base"], tr.p[i], tr.q[i]),
        ]
    )


def _tf_static(m: _Msgs, t, mounts: dict[str, tuple[float, float, float]]):
    return m.T["tf2_msgs/msg/TFMessage"](
        transforms=[
            m.transform(t, FRAMES["base"], FRAMES[name], off, (0.0, 0.0, 0.0, 1.0))
            for name, off in mounts.items()
        ]
    )


def _sprocket_cmd(m: _Msgs, t, c: Commands, i):
    return m.T["sensor_msgs/msg/JointState"](
        header=m.header(t, FRAMES["base"]),
        name=["sprocket_right", "sprocket_left"],
        position=np.zeros(0),
        velocity=np.array([c.right[i], c.left[i]], float),
        effort=np.zeros(0),
    )


def _cmd_vel(m: _Msgs, t, c: Commands, i):
    twist = m.T["geometry_msgs/msg/Twist"](
        linear=m.vec((c.v[i], 0.0, 0.0)), angular=m.vec((0.0, 0.0, c.omega[i]))
    )
    return m.T["geometry_msgs/msg/TwistStamped"](header=m.header(t, FRAMES["base"]), twist=twist)


def write_bag(
    path: Path | str,
    readings: dict[str, Readings],
    *,
    storage: str = "mcap",
    t0_epoch: float = T0_EPOCH,
    gear_ratio: float = 1.0,
    imu_noise: tuple[float, float] = (0.0, 0.0),
    truth: Truth | None = None,
    commands: Commands | None = None,
    mounts: dict[str, tuple[float, float, float]] | None = None,
) -> Path:
    """Write sensor readings (:func:`bunker.sensors.readings_for_run`) and the run's truth and commands
    as a ROS 2 bag directory (topics: the module table).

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
        truth: the ground truth (``/ground_truth/odom``, ``/tf``), or None (neither topic).
        commands: the commands (``/sprocket_cmd``; ``/cmd_vel`` when it has v and omega), or None.
        mounts: sensor frame (``imu``, ``gnss``, ``mocap``) -> its origin from RP in chassis axes [m]
            (``/tf_static``), or None (no ``/tf_static``).

    Returns:
        The bag directory (written beside it and renamed into place: a failed write leaves no bag).

    Raises:
        ValueError: unknown storage, sensor or mount frame, or a non-positive gear ratio.
    """
    if storage not in STORAGES:
        raise ValueError(f"write_bag: storage {storage!r} unknown; valid: {', '.join(STORAGES)}")
    unknown = sorted(set(readings) - set(TOPICS))
    if unknown:
        raise ValueError(f"write_bag: sensors {unknown} unknown; valid: {', '.join(TOPICS)}")
    bad_mounts = sorted(set(mounts or {}) - {"imu", "gnss", "mocap"})
    if bad_mounts:
        raise ValueError(f"write_bag: mount frames {bad_mounts} unknown; valid: imu, gnss, mocap")
    if not (gear_ratio > 0 and math.isfinite(gear_ratio)):
        raise ValueError(f"write_bag: gear_ratio must be a positive number, got {gear_ratio!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    try:
        _write(tmp, readings, storage, t0_epoch, gear_ratio, imu_noise, truth, commands, mounts)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if path.exists():
        shutil.rmtree(path)
    os.replace(tmp, path)
    return path


def _write(path: Path, readings, storage, t0_epoch, gear_ratio, imu_noise, truth, commands, mounts) -> None:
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
    streams = []  # (topic, msgtype, times, build(stamp, i), skip(i), qos)
    for name, (msgtype, build) in plan.items():
        r = readings.get(name)
        if r is None or len(r) == 0:
            continue
        skip = (lambda i, r=r: np.isnan(r.values[i, 0])) if name == "mocap" else None
        streams.append((TOPICS[name], msgtype, r.t, lambda t, i, r=r, b=build: b(t, r, i), skip, ()))
    if truth is not None and len(truth.t):
        streams.append(
            (
                RUN_TOPICS["odom"],
                "nav_msgs/msg/Odometry",
                truth.t,
                lambda t, i: _odom(m, t, truth, i),
                None,
                (),
            )
        )
        streams.append(
            (RUN_TOPICS["tf"], "tf2_msgs/msg/TFMessage", truth.t, lambda t, i: _tf(m, t, truth, i), None, ())
        )
    if mounts:
        t_static = np.zeros(1) if truth is None or not len(truth.t) else truth.t[:1]
        streams.append(
            (
                RUN_TOPICS["tf_static"],
                "tf2_msgs/msg/TFMessage",
                t_static,
                lambda t, i: _tf_static(m, t, mounts),
                None,
                (_LATCHED,),
            )
        )
    if commands is not None and len(commands.t):
        streams.append(
            (
                RUN_TOPICS["sprocket_cmd"],
                "sensor_msgs/msg/JointState",
                commands.t,
                lambda t, i: _sprocket_cmd(m, t, commands, i),
                None,
                (),
            )
        )
        if commands.v is not None and commands.omega is not None:
            streams.append(
                (
                    RUN_TOPICS["cmd_vel"],
                    "geometry_msgs/msg/TwistStamped",
                    commands.t,
                    lambda t, i: _cmd_vel(m, t, commands, i),
                    None,
                    (),
                )
            )
    with Writer(path, version=9, storage_plugin=STORAGES[storage]) as w:
        for topic, msgtype, times, build, skip, qos in streams:
            conn = w.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos)
            for i, t in enumerate(times):
                if skip is not None and skip(i):
                    continue
                stamp = t0_epoch + float(t)
                w.write(conn, int(round(stamp * 1e9)), store.serialize_cdr(build(stamp, i), msgtype))


def sensor_mounts(spec) -> dict[str, tuple[float, float, float]]:
    """The sensors' origins from RP in chassis axes [m] (``/tf_static``) of a :class:`SensorsSpec`."""
    return {
        "imu": tuple(spec.imu.mount_offset),
        "gnss": tuple(spec.gnss.antenna_offset),
        "mocap": tuple(spec.mocap.body_offset),
    }


def _imu_noise(spec, noise: bool) -> tuple[float, float]:
    if not noise:
        return (0.0, 0.0)
    T = 1.0 / spec.imu.rate_hz
    return (spec.imu.accel_noise_density / math.sqrt(T), spec.imu.gyro_noise_density / math.sqrt(T))


def _bag_of(setup, samples, signals, t_end, path, *, seed, noise, storage, firmware) -> Path:
    from bunker.sensors import readings_for_run

    readings = readings_for_run(setup, samples, seed=seed, noise=noise, t_end=t_end)
    sp = setup.sensors
    return write_bag(
        path,
        readings,
        storage=storage,
        gear_ratio=sp.encoders.motor_gear_ratio or 1.0,
        imu_noise=_imu_noise(sp, noise),
        truth=Truth.from_samples(samples, signals["t"].to_numpy(float)),
        commands=Commands.from_signals(signals, firmware),
        mounts=sensor_mounts(sp),
    )


def write_run_bag(
    setup, result, path: Path | str, *, seed: int = 0, noise: bool = True, storage: str = "mcap"
) -> Path:
    """A finished run as a ROS 2 bag: its sensor readings (:func:`bunker.sensors.readings_for_run`),
    truth, transforms and commands (the module table).

    Args:
        setup: the run's setup (its ``sensors``); result: the run's :class:`bunker.sim.run.Result`.
        path: the bag directory; seed, noise: as :class:`bunker.plant.Plant`; storage: ``mcap`` or
            ``sqlite3``.

    ``/cmd_vel`` is written when the run's input was the experiment's commanded (V, omega) profile. The
    status message's rpm uses the encoders' ``motor_gear_ratio`` (1 when unknown: then the rpm is the
    sprocket's, read back with ``gear_ratio=1``).
    """
    cm = setup.experiment.commanded
    by_v = result.info.get("input_source") == "commanded" and getattr(cm, "V", None) is not None
    return _bag_of(
        setup,
        result.samples,
        result.signals,
        result.info["stop_time_s"],
        path,
        seed=seed,
        noise=noise,
        storage=storage,
        firmware=cm if by_v else None,
    )


class PlantRecorder:
    """Steps a :class:`bunker.plant.Plant` and keeps its run, to write it as a ROS 2 bag.

    ::

        rec = PlantRecorder(Plant(load_setup("fig15"), model="reduced", seed=1))
        obs = rec.reset()
        while obs.t < 5.0:
            obs = rec.step(0.1, v=0.5, omega=0.2)       # the plant's observation
        rec.write("run_bag")                             # the run so far (the module's topics)

    The truth samples of every step are kept (:meth:`bunker.plant.Plant.truth_samples_since`), so the
    bag's readings are :func:`bunker.sensors.readings_for_run` of the whole run: with the plant's seed and
    noise they are the readings the plant returned. ``/cmd_vel`` is written when every step was
    commanded by v and omega.

    Args:
        plant: the plant (reset by :meth:`reset`).
    """

    def __init__(self, plant):
        self.plant = plant
        self._t: list[np.ndarray] = []
        self._rows: list[np.ndarray] = []
        self._by_v = True
        self._interval: float | None = None

    def reset(self):
        """Reset the plant and forget the recorded run; returns the plant's first observation."""
        obs = self.plant.reset()
        s = self.plant.truth_samples_since(0.0)
        self._t, self._rows, self._interval = [s.t[:1]], [s.rows[:1]], s.interval
        self._by_v = True
        return obs

    def step(self, dt: float, **command):
        """:meth:`bunker.plant.Plant.step` with the same arguments; keeps the interval's truth samples."""
        if self._interval is None:
            from bunker.plant import PlantError

            raise PlantError("PlantRecorder.step: call reset() first")
        obs = self.plant.step(dt, **command)
        s = self.plant.truth_samples_since(float(self._t[-1][-1]))
        new = s.t > self._t[-1][-1] + 1e-12
        self._t.append(s.t[new])
        self._rows.append(s.rows[new])
        self._by_v = self._by_v and command.get("v") is not None
        return obs

    def samples(self):
        """The truth samples of the run so far (:class:`bunker.sensors.TruthSamples`)."""
        from bunker.sensors import TruthSamples

        if self._interval is None:
            raise ValueError("PlantRecorder.samples: call reset() first")
        return TruthSamples(np.concatenate(self._t), np.concatenate(self._rows), self._interval)

    def readings(self, *, noise: bool | None = None) -> dict[str, Readings]:
        """Every sensor's readings of the run so far (:func:`bunker.sensors.readings_for_run`, the plant's
        seed; ``noise`` None: the plant's)."""
        from bunker.sensors import readings_for_run

        p = self.plant
        return readings_for_run(
            p.setup, self.samples(), seed=p.seed, noise=p.noise if noise is None else noise, t_end=p.t
        )

    def write(self, path: Path | str, *, storage: str = "mcap", noise: bool | None = None) -> Path:
        """Write the run so far as a ROS 2 bag directory (the module's topics).

        Args:
            path: the bag directory (replaced if it exists).
            storage: ``mcap`` or ``sqlite3``.
            noise: sensor noise (None: the plant's; the streams of the plant's seed).

        Raises:
            ValueError: the plant was not reset or has not stepped.
        """
        p = self.plant
        if self._interval is None or p.t <= 0.0:
            raise ValueError("PlantRecorder.write: nothing to write (call reset() and step() first)")
        return _bag_of(
            p.setup,
            self.samples(),
            p.signals(),
            p.t,
            path,
            seed=p.seed,
            noise=p.noise if noise is None else noise,
            storage=storage,
            firmware=p.setup.experiment.commanded if self._by_v else None,
        )


def write_plant_bag(recorder: PlantRecorder, path: Path | str, *, storage: str = "mcap", noise=None) -> Path:
    """:meth:`PlantRecorder.write` (the plant's run so far as a ROS 2 bag)."""
    return recorder.write(path, storage=storage, noise=noise)
