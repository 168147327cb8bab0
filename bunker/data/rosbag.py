"""ROS 1 and ROS 2 bags (sqlite3 and mcap storage) read without ROS, with :mod:`rosbags`.

Supported message types and what they become (columns of :mod:`bunker.columns`):

====================================  =======  ===========================================================
message type                          kind     columns, time base
====================================  =======  ===========================================================
geometry_msgs/msg/Pose                pose     x, y, z, roll, pitch, yaw; bag receive time (unstamped)
geometry_msgs/msg/PoseStamped         pose     same; header stamp
geometry_msgs/msg/TransformStamped    pose     same; header stamp
tf2_msgs/msg/TFMessage                pose     same, one child frame (``tf_child_frame``); header stamp
geometry_msgs/msg/Pose2D              pose2d   x, y, yaw (= theta); bag receive time
sensor_msgs/msg/Imu                   imu      imu_ax..imu_az, imu_gx..imu_gz, and roll/pitch/yaw when the
                                               orientation is given (covariance[0] != -1); header stamp
sensor_msgs/msg/NavSatFix             gnss     x, y, z in a local ENU frame (pymap3d; the altitude is
                                               ellipsoidal by the message definition), fix_quality
                                               (status), gnss_fix_type, gnss_sigma_h_m (from status and
                                               covariance, :mod:`bunker.data.gnss_quality`); fixes with
                                               status -1 (no fix) are dropped; header stamp
nav_msgs/msg/Odometry                 odom     odom_v_forward, odom_v_lateral, odom_yaw_rate (twist, in
                                               ``child_frame_id``), and x, y, z, roll, pitch, yaw (pose, in
                                               ``header.frame_id``); header stamp. Odometry, never the
                                               pose: see below
bunker_msgs/msg/BunkerStatus          motors   sprocket_right, sprocket_left from the motor rpm;
                                               odom_v, odom_omega; header stamp
geometry_msgs/msg/Twist               cmd      cmd_v, cmd_omega (``cmd_vel``); bag receive time
geometry_msgs/msg/TwistStamped        cmd      same; header stamp
====================================  =======  ===========================================================

``nav_msgs/msg/Odometry`` (a wheel/track controller's ``/odom``, ``/odometry/wheel``, frame ``odom``,
child ``base_link``) is dead reckoning from the drive: :mod:`bunker.data.preprocess` keeps its twist as
the ``odom_*`` columns to compare with the model's sprocket speeds and never takes it as the ground
truth unless ``pose_source`` names the topic (e.g. the simulator's ``/ground_truth/odom``).

A ``/tf_static`` topic (static transforms: sensor mounts) is not read as a stream unless named in
``BagOptions.topics``; :func:`bunker.data.frames.read_bag_frames` reads it (and ``/tf``) for the IMU's
mount. A header stamp of zero falls back to the receive time (noted in ``info.notes``).
Poses are those of the tracked body in the tracking system's world frame (z up assumed) and its body
frame (FLU assumed); IMU data are read in the IMU's own frame (its ``frame_id``) and turned into the body
frame by ``preprocess`` (:mod:`bunker.data.frames`). All times are UNIX epoch seconds (clock domain
``epoch``).

``bunker_msgs/msg/BunkerStatus`` is not part of any ROS distribution; :data:`BUNKER_STATUS_MSG` and
:data:`BUNKER_MOTOR_STATE_MSG` define it as in the AgileX/Weston Robot ``bunker_ros`` driver
(``motor_states[0]`` = right motor, ``motor_states[1]`` = left motor, rpm at the motor shaft). Bags that
embed their own definition are read with it; bags without embedded definitions use this one.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pymap3d
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from bunker.data.gnss_quality import fix_sigma, navsat_fix_type, navsat_sigma_h, quality_columns
from bunker.data.recording import CLOCK_EPOCH, Recording, make_recording, quat_to_ypr
from bunker.yamlio import YamlError, read_yaml

BUNKER_MOTOR_STATE_MSG = """\
# State of one drive motor of the AgileX Bunker (bunker_ros driver).
float64 current      # motor current [A]
float64 rpm          # motor shaft speed [rev/min], sign as reported by the motor driver
float64 temperature  # motor temperature [degC]
"""
"""Definition registered for ``bunker_msgs/msg/BunkerMotorState``."""

BUNKER_STATUS_MSG = """\
# Status of the AgileX Bunker base (bunker_ros driver).
std_msgs/Header header
float64 linear_velocity   # robot-estimated forward velocity [m/s]
float64 angular_velocity  # robot-estimated yaw rate [rad/s]
uint8 base_state
uint8 control_mode
uint16 fault_code
float64 battery_voltage   # [V]
bunker_msgs/BunkerMotorState[2] motor_states  # [0] right motor, [1] left motor
"""
"""Definition registered for ``bunker_msgs/msg/BunkerStatus``."""

SUPPORTED_TYPES: dict[str, str] = {
    "geometry_msgs/msg/Pose": "pose",
    "geometry_msgs/msg/PoseStamped": "pose",
    "geometry_msgs/msg/TransformStamped": "pose",
    "tf2_msgs/msg/TFMessage": "pose",
    "geometry_msgs/msg/Pose2D": "pose2d",
    "sensor_msgs/msg/Imu": "imu",
    "sensor_msgs/msg/NavSatFix": "gnss",
    "bunker_msgs/msg/BunkerStatus": "motors",
    "geometry_msgs/msg/Twist": "cmd",
    "geometry_msgs/msg/TwistStamped": "cmd",
    "nav_msgs/msg/Odometry": "odom",
}
"""Message types this module reads, and the kind of stream each becomes."""

_TF = "tf2_msgs/msg/TFMessage"

_ROSBAG2_STORAGE = {"sqlite3": "rosbag2_sqlite3", "mcap": "rosbag2_mcap"}


@dataclass(frozen=True)
class BagOptions:
    """How to interpret a bag.

    Attributes:
        topics: read only these topics (each must exist, else KeyError); None reads every topic of a
            supported type.
        tf_child_frame: child frame of ``/tf`` transforms to read as the pose; None picks the only child
            frame when there is exactly one, otherwise the tf topic is skipped (noted).
        tf_parent_frame: required parent frame of those transforms; None accepts any.
        gear_ratio: motor revolutions per sprocket revolution [-]; None skips BunkerStatus topics (noted),
            since rpm cannot be converted to sprocket speed without it.
        motor_sign_right: sign applied to the right motor rpm so that forward is positive [-].
        motor_sign_left: sign applied to the left motor rpm (the AgileX drivers report the mirrored left
            motor negative when driving forward, hence -1 by default) [-].
        motor_index_right: index of the right motor in ``motor_states`` [-].
        motor_index_left: index of the left motor in ``motor_states`` [-].
        gnss_origin: ENU origin (latitude [deg], longitude [deg], ellipsoidal height [m]); None uses the
            first valid fix.
        repair_time: sort a stream whose times are not strictly increasing and drop repeated times
            (reported in ``info.time_repair``) instead of raising ValueError.
    """

    topics: tuple[str, ...] | None = None
    tf_child_frame: str | None = None
    tf_parent_frame: str | None = None
    gear_ratio: float | None = None
    motor_sign_right: float = 1.0
    motor_sign_left: float = -1.0
    motor_index_right: int = 0
    motor_index_left: int = 1
    gnss_origin: tuple[float, float, float] | None = None
    repair_time: bool = False

    def __post_init__(self) -> None:
        if self.gear_ratio is not None and not (self.gear_ratio > 0 and math.isfinite(self.gear_ratio)):
            raise ValueError(f"gear_ratio must be a positive number, got {self.gear_ratio!r}")
        for name in ("motor_sign_right", "motor_sign_left"):
            if getattr(self, name) not in (1, -1, 1.0, -1.0):
                raise ValueError(f"{name} must be +1 or -1, got {getattr(self, name)!r}")


def bunker_types() -> dict[str, Any]:
    """Type definitions of ``bunker_msgs/msg/BunkerMotorState`` and ``bunker_msgs/msg/BunkerStatus``."""
    types: dict[str, Any] = {}
    types.update(get_types_from_msg(BUNKER_MOTOR_STATE_MSG, "bunker_msgs/msg/BunkerMotorState"))
    types.update(get_types_from_msg(BUNKER_STATUS_MSG, "bunker_msgs/msg/BunkerStatus"))
    return types


TF_MESSAGE_MSG = "geometry_msgs/TransformStamped[] transforms\n"
"""Definition of ``tf2_msgs/msg/TFMessage``, registered where the base typestore lacks it (ROS 1)."""


def make_typestore(ros1: bool = False) -> Typestore:
    """A fresh typestore (ROS 1 Noetic or ROS 2 Humble) with bunker_msgs (and, if missing, TFMessage)."""
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    types = bunker_types()
    if "tf2_msgs/msg/TFMessage" not in store.types:
        types.update(get_types_from_msg(TF_MESSAGE_MSG, "tf2_msgs/msg/TFMessage"))
    store.register(types)
    return store


def resolve_bag(path: Path | str) -> tuple[Path, str]:
    """The path rosbags opens and the bag format.

    A ROS 2 bag is a directory with ``metadata.yaml``; passing its ``.db3``/``.mcap`` file is accepted.
    A ROS 1 bag is a ``.bag`` file.

    Returns:
        (path to open, format) with format ``rosbag1``, ``rosbag2_sqlite3`` or ``rosbag2_mcap``.

    Raises:
        FileNotFoundError: the path does not exist.
        ValueError: the path is not a bag, naming it and what was expected.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"bag not found: {path}")
    if path.is_file() and path.suffix == ".bag":
        with path.open("rb") as fh:
            magic = fh.read(13)
        if magic != b"#ROSBAG V2.0\n":
            raise ValueError(f"{path}: not a ROS 1 bag (expected header '#ROSBAG V2.0', got {magic[:13]!r})")
        return path, "rosbag1"
    bag_dir = path if path.is_dir() else path.parent
    meta = bag_dir / "metadata.yaml"
    if not meta.exists():
        raise ValueError(
            f"{path}: not a bag (a ROS 2 bag is a directory with metadata.yaml, a ROS 1 bag a .bag file)"
        )
    try:
        info = read_yaml(meta)["rosbag2_bagfile_information"]
        storage = str(info["storage_identifier"])
    except (YamlError, KeyError, TypeError) as exc:
        raise ValueError(f"{meta}: not a rosbag2 metadata file ({exc})") from None
    if storage not in _ROSBAG2_STORAGE:
        raise ValueError(f"{meta}: storage_identifier {storage!r} not supported; allowed: sqlite3, mcap")
    return bag_dir, _ROSBAG2_STORAGE[storage]


def _open(path: Path, fmt: str) -> AnyReader:
    return AnyReader([path], default_typestore=make_typestore(ros1=fmt == "rosbag1"))


def bag_topics(path: Path | str) -> dict[str, str]:
    """Topics of a bag and their message types (``topic -> 'pkg/msg/Type'``)."""
    bag, fmt = resolve_bag(path)
    try:
        with _open(bag, fmt) as reader:
            return {c.topic: c.msgtype for c in reader.connections}
    except AnyReaderError as exc:
        raise ValueError(f"{path}: cannot read bag: {exc}") from None


def _stamp(header: Any) -> float:
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def _pose_row(position: Any, orientation: Any) -> tuple[float, ...]:
    return (
        float(position.x),
        float(position.y),
        float(position.z),
        float(orientation.x),
        float(orientation.y),
        float(orientation.z),
        float(orientation.w),
    )


def _pose_frame(rows: list[tuple[float, ...]]) -> pd.DataFrame:
    a = np.asarray(rows, dtype=float).reshape(-1, 8)
    ypr = quat_to_ypr(a[:, 4], a[:, 5], a[:, 6], a[:, 7])
    return pd.DataFrame(
        {
            "t": a[:, 0],
            "x": a[:, 1],
            "y": a[:, 2],
            "z": a[:, 3],
            "roll": ypr[:, 2],
            "pitch": ypr[:, 1],
            "yaw": ypr[:, 0],
        }
    )


class _Collector:
    """Accumulates decoded rows per stream while iterating once over a bag."""

    def __init__(self) -> None:
        self.rows: dict[tuple[str, str], list[tuple[float, ...]]] = defaultdict(list)
        self.zero_stamps: dict[tuple[str, str], int] = defaultdict(int)
        self.rejected: dict[tuple[str, str], int] = defaultdict(int)
        self.tf_frames: dict[str, set[tuple[str, str]]] = defaultdict(set)
        self.frames: dict[tuple[str, str], set[tuple[str, str]]] = defaultdict(set)  # Odometry (frame, child)

    def time(self, key: tuple[str, str], header: Any, t_receive: float) -> float:
        t = _stamp(header)
        if t == 0.0:
            self.zero_stamps[key] += 1
            return t_receive
        return t


def _decode(col: _Collector, topic: str, msgtype: str, msg: Any, t_rx: float, opt: BagOptions) -> None:
    key = (topic, "")
    if msgtype == "geometry_msgs/msg/Pose":
        col.rows[key].append((t_rx, *_pose_row(msg.position, msg.orientation)))
    elif msgtype == "geometry_msgs/msg/PoseStamped":
        col.rows[key].append(
            (col.time(key, msg.header, t_rx), *_pose_row(msg.pose.position, msg.pose.orientation))
        )
    elif msgtype == "geometry_msgs/msg/TransformStamped":
        tr = msg.transform
        col.rows[key].append((col.time(key, msg.header, t_rx), *_pose_row(tr.translation, tr.rotation)))
    elif msgtype == "tf2_msgs/msg/TFMessage":
        for ts in msg.transforms:
            parent, child = ts.header.frame_id.lstrip("/"), ts.child_frame_id.lstrip("/")
            col.tf_frames[topic].add((parent, child))
            k = (topic, child)
            if opt.tf_parent_frame is not None and parent != opt.tf_parent_frame.lstrip("/"):
                continue
            tr = ts.transform
            col.rows[k].append((col.time(k, ts.header, t_rx), *_pose_row(tr.translation, tr.rotation)))
    elif msgtype == "geometry_msgs/msg/Pose2D":
        col.rows[key].append((t_rx, float(msg.x), float(msg.y), float(msg.theta)))
    elif msgtype == "sensor_msgs/msg/Imu":
        la, av, q = msg.linear_acceleration, msg.angular_velocity, msg.orientation
        has_q = float(msg.orientation_covariance[0]) != -1.0
        quat = (float(q.x), float(q.y), float(q.z), float(q.w)) if has_q else (math.nan,) * 4
        col.rows[key].append(
            (
                col.time(key, msg.header, t_rx),
                float(la.x),
                float(la.y),
                float(la.z),
                float(av.x),
                float(av.y),
                float(av.z),
                *quat,
            )
        )
    elif msgtype == "sensor_msgs/msg/NavSatFix":
        status = int(msg.status.status)
        if status < 0:
            col.rejected[key] += 1
            return
        cov = msg.position_covariance
        col.rows[key].append(
            (
                col.time(key, msg.header, t_rx),
                float(msg.latitude),
                float(msg.longitude),
                float(msg.altitude),
                float(status),
                navsat_sigma_h(float(cov[0]), float(cov[4]), int(msg.position_covariance_type)),
            )
        )
    elif msgtype == "nav_msgs/msg/Odometry":
        p, tw = msg.pose.pose, msg.twist.twist
        col.frames[key].add((msg.header.frame_id.lstrip("/"), msg.child_frame_id.lstrip("/")))
        col.rows[key].append(
            (
                col.time(key, msg.header, t_rx),
                *_pose_row(p.position, p.orientation),
                float(tw.linear.x),
                float(tw.linear.y),
                float(tw.angular.z),
            )
        )
    elif msgtype == "bunker_msgs/msg/BunkerStatus":
        states = getattr(msg, "motor_states", None)
        n = max(opt.motor_index_right, opt.motor_index_left) + 1
        if states is None or len(states) < n or not all(hasattr(s, "rpm") for s in states[:n]):
            fields = [f for f in getattr(msg, "__dataclass_fields__", {}) if not f.startswith("_")]
            raise ValueError(
                f"topic {topic!r}: BunkerStatus does not match the expected definition: need motor_states "
                f"with an 'rpm' field at indices {opt.motor_index_right} and {opt.motor_index_left}; "
                f"message fields: {fields}"
            )
        header = getattr(msg, "header", None)
        col.rows[key].append(
            (
                t_rx if header is None else col.time(key, header, t_rx),
                float(states[opt.motor_index_right].rpm),
                float(states[opt.motor_index_left].rpm),
                float(getattr(msg, "linear_velocity", math.nan)),
                float(getattr(msg, "angular_velocity", math.nan)),
            )
        )
    elif msgtype == "geometry_msgs/msg/Twist":
        col.rows[key].append((t_rx, float(msg.linear.x), float(msg.angular.z)))
    elif msgtype == "geometry_msgs/msg/TwistStamped":
        col.rows[key].append(
            (col.time(key, msg.header, t_rx), float(msg.twist.linear.x), float(msg.twist.angular.z))
        )


def _enu(lat: np.ndarray, lon: np.ndarray, h: np.ndarray, origin: tuple[float, float, float] | None):
    lat0, lon0, h0 = origin if origin is not None else (float(lat[0]), float(lon[0]), float(h[0]))
    e, n, u = pymap3d.geodetic2enu(lat, lon, h, lat0, lon0, h0)
    return np.asarray(e, float), np.asarray(n, float), np.asarray(u, float), (lat0, lon0, h0)


def _table(msgtype: str, rows: list[tuple[float, ...]], opt: BagOptions) -> tuple[pd.DataFrame, list[str]]:
    notes: list[str] = []
    if msgtype in (
        "geometry_msgs/msg/Pose",
        "geometry_msgs/msg/PoseStamped",
        "geometry_msgs/msg/TransformStamped",
        "tf2_msgs/msg/TFMessage",
    ):
        return _pose_frame(rows), notes
    a = np.asarray(rows, dtype=float)
    if msgtype == "geometry_msgs/msg/Pose2D":
        return pd.DataFrame({"t": a[:, 0], "x": a[:, 1], "y": a[:, 2], "yaw": a[:, 3]}), notes
    if msgtype == "sensor_msgs/msg/Imu":
        df = pd.DataFrame({"t": a[:, 0]})
        for i, c in enumerate(("imu_ax", "imu_ay", "imu_az", "imu_gx", "imu_gy", "imu_gz")):
            df[c] = a[:, 1 + i]
        if np.isfinite(a[:, 7:11]).all():
            ypr = quat_to_ypr(a[:, 7], a[:, 8], a[:, 9], a[:, 10])
            df["roll"], df["pitch"], df["yaw"] = ypr[:, 2], ypr[:, 1], ypr[:, 0]
        else:
            notes.append("orientation not provided (orientation_covariance[0] == -1): no roll/pitch/yaw")
        return df, notes
    if msgtype == "sensor_msgs/msg/NavSatFix":
        e, n, u, origin = _enu(a[:, 1], a[:, 2], a[:, 3], opt.gnss_origin)
        notes.append(
            f"ENU origin lat={origin[0]:.9f} deg, lon={origin[1]:.9f} deg, h={origin[2]:.3f} m (WGS84)"
        )
        status = a[:, 4].astype(int)
        kinds = [navsat_fix_type(st, sg) for st, sg in zip(status, a[:, 5], strict=True)]
        sigma, source = fix_sigma(kinds, covariance=a[:, 5])
        quality = quality_columns(kinds, sigma, source)
        df = pd.DataFrame({"t": a[:, 0], "x": e, "y": n, "z": u, "fix_quality": a[:, 4], **quality})
        return df, notes
    if msgtype == "nav_msgs/msg/Odometry":
        df = _pose_frame([r[:8] for r in rows])
        df["odom_v_forward"], df["odom_v_lateral"], df["odom_yaw_rate"] = a[:, 8], a[:, 9], a[:, 10]
        return df, notes
    if msgtype == "bunker_msgs/msg/BunkerStatus":
        assert opt.gear_ratio is not None
        k = 2.0 * math.pi / 60.0 / opt.gear_ratio
        notes.append(
            f"sprocket = sign * rpm * 2 pi / 60 / gear_ratio with gear_ratio={opt.gear_ratio}, "
            f"sign right={opt.motor_sign_right:+g} (motor_states[{opt.motor_index_right}]), "
            f"left={opt.motor_sign_left:+g} (motor_states[{opt.motor_index_left}])"
        )
        df = pd.DataFrame(
            {
                "t": a[:, 0],
                "sprocket_right": opt.motor_sign_right * k * a[:, 1],
                "sprocket_left": opt.motor_sign_left * k * a[:, 2],
                "odom_v": a[:, 3],
                "odom_omega": a[:, 4],
            }
        )
        return df, notes
    if msgtype in ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"):
        return pd.DataFrame({"t": a[:, 0], "cmd_v": a[:, 1], "cmd_omega": a[:, 2]}), notes
    raise AssertionError(msgtype)


_STAMPED = {
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/TransformStamped",
    "tf2_msgs/msg/TFMessage",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/NavSatFix",
    "bunker_msgs/msg/BunkerStatus",
    "geometry_msgs/msg/TwistStamped",
    "nav_msgs/msg/Odometry",
}


@dataclass(frozen=True)
class BagContents:
    """What :func:`read_bag` found.

    Attributes:
        recordings: one per stream read (for ``/tf`` one per selected child frame).
        topics: every topic of the bag and its message type.
        skipped: why supported topics were not read (no gear ratio, ambiguous tf child frame, ...).
    """

    recordings: tuple[Recording, ...]
    topics: dict[str, str]
    skipped: tuple[str, ...]


def read_bag(path: Path | str, options: BagOptions | None = None) -> BagContents:
    """Read every supported topic of a bag (or the topics in ``options.topics``) in one pass.

    Args:
        path: ROS 1 ``.bag`` file, ROS 2 bag directory, or the ``.db3``/``.mcap`` file inside one.
        options: topic selection and conversions; defaults to :class:`BagOptions()`.

    Returns:
        The recordings (times in UNIX epoch seconds), the bag's topics and the skipped streams.

    Raises:
        FileNotFoundError: the bag does not exist.
        KeyError: a requested topic or tf child frame is not in the bag (the message lists those present).
        ValueError: the bag cannot be read, contains no messages, a requested topic has an unsupported
            type or no messages, or a message does not match its expected definition.
    """
    opt = options or BagOptions()
    bag, fmt = resolve_bag(path)
    skipped: list[str] = []
    col = _Collector()
    try:
        with _open(bag, fmt) as reader:
            types = {c.topic: c.msgtype for c in reader.connections}
            if not types or reader.message_count == 0:
                raise ValueError(f"{path}: bag contains no messages (topics: {sorted(types) or 'none'})")
            selected = _select_topics(path, types, opt, skipped)
            conns = [c for c in reader.connections if c.topic in selected]
            for conn, t_ns, raw in reader.messages(connections=conns):
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except AnyReaderError as exc:
                    raise ValueError(
                        f"{path}: topic {conn.topic!r}: cannot decode {conn.msgtype} ({exc}); "
                        "the bag's message definition may differ from the registered one"
                    ) from None
                try:
                    _decode(col, conn.topic, conn.msgtype, msg, t_ns * 1e-9, opt)
                except ValueError as exc:
                    raise ValueError(f"{path}: {exc}") from None
    except AnyReaderError as exc:
        raise ValueError(f"{path}: cannot read bag: {exc}") from None

    out: list[Recording] = []
    for topic in sorted(selected):
        msgtype = types[topic]
        if msgtype == "tf2_msgs/msg/TFMessage":
            child = _tf_child(path, topic, col, opt, skipped)
            if child is None:
                continue
            key, stream = (topic, child), f"{topic}:{child}"
        else:
            key, stream = (topic, ""), topic
        rows = col.rows.get(key, [])
        if not rows:
            msg = f"{path}: topic {topic!r} ({msgtype}) has no usable messages"
            if col.rejected.get(key):
                msg += f" ({col.rejected[key]} rejected: NavSatFix status -1, no fix)"
            if opt.topics is not None:
                raise ValueError(msg)
            skipped.append(msg)
            continue
        table, notes = _table(msgtype, rows, opt)
        stamped = msgtype in _STAMPED
        if stamped and col.zero_stamps.get(key):
            notes.append(f"{col.zero_stamps[key]} messages with zero header stamp: bag receive time used")
        if col.rejected.get(key):
            notes.append(f"{col.rejected[key]} NavSatFix messages with status -1 (no fix) dropped")
        if col.frames.get(key):
            pairs = sorted(col.frames[key])
            notes.append(f"odometry: pose of child_frame_id in frame_id, twist in child_frame_id: {pairs}")
        out.append(
            make_recording(
                table,
                path=path,
                format=fmt,
                kind=SUPPORTED_TYPES[msgtype],
                stream=stream,
                msgtype=msgtype,
                clock="header_stamp" if stamped else "bag_receive",
                clock_domain=CLOCK_EPOCH,
                n_rejected=col.rejected.get(key, 0),
                notes=notes,
                time_column="header.stamp" if stamped else "receive time",
                repair_time=opt.repair_time,
            )
        )
    if not out:
        raise ValueError(f"{path}: no readable stream; topics present: {types}; " + "; ".join(skipped))
    return BagContents(recordings=tuple(out), topics=types, skipped=tuple(skipped))


def read_bag_topic(path: Path | str, topic: str, options: BagOptions | None = None) -> Recording:
    """Read one topic of a bag (see :func:`read_bag`); for ``/tf`` set ``options.tf_child_frame``.

    Raises:
        KeyError: the topic is not in the bag.
        ValueError: as :func:`read_bag`, or the topic was skipped (reason given).
    """
    opt = options or BagOptions()
    opt = BagOptions(**{**opt.__dict__, "topics": (topic,)})
    contents = read_bag(path, opt)
    if not contents.recordings:
        raise ValueError(f"{path}: topic {topic!r} not read: {'; '.join(contents.skipped)}")
    return contents.recordings[0]


def _select_topics(path: Path | str, types: dict[str, str], opt: BagOptions, skipped: list[str]) -> set[str]:
    if opt.topics is not None:
        missing = [t for t in opt.topics if t not in types]
        if missing:
            raise KeyError(f"{path}: topic(s) {missing} not in bag; topics present: {sorted(types)}")
        bad = {t: types[t] for t in opt.topics if types[t] not in SUPPORTED_TYPES}
        if bad:
            raise ValueError(
                f"{path}: topic(s) of unsupported type {bad}; supported: {sorted(SUPPORTED_TYPES)}"
            )
        selected = set(opt.topics)
    else:
        selected = {t for t, m in types.items() if m in SUPPORTED_TYPES}
        static = sorted(t for t in selected if t.rstrip("/").endswith("/tf_static") and types[t] == _TF)
        skipped.extend(
            f"{t}: skipped: static transforms, not a trajectory (name it in topics)" for t in static
        )
        selected -= set(static)
    if opt.gear_ratio is None:
        status = sorted(t for t in selected if types[t] == "bunker_msgs/msg/BunkerStatus")
        if status and opt.topics is not None:
            raise ValueError(
                f"{path}: topic(s) {status}: BunkerStatus needs gear_ratio to give sprocket speeds"
            )
        skipped.extend(f"{t}: BunkerStatus skipped: gear_ratio not configured" for t in status)
        selected -= set(status)
    return selected


def _tf_child(
    path: Path | str, topic: str, col: _Collector, opt: BagOptions, skipped: list[str]
) -> str | None:
    children = sorted({k[1] for k in col.rows if k[0] == topic})
    pairs = sorted(col.tf_frames[topic])
    if not opt.tf_child_frame:
        if len(children) == 1:
            return children[0]
        skipped.append(
            f"{topic}: skipped: set tf_child_frame to one of {children} ((parent, child) pairs: {pairs})"
        )
        return None
    child = opt.tf_child_frame.lstrip("/")
    if child not in children:
        parent = f" and parent {opt.tf_parent_frame!r}" if opt.tf_parent_frame else ""
        raise KeyError(
            f"{path}: topic {topic!r}: no transform with child frame {child!r}{parent}; "
            f"(parent, child) pairs present: {pairs}"
        )
    return child
