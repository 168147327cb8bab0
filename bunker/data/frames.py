"""IMU mounting, checks of the frames against physics, and the heading source (docs/pipeline.md).

**Mount.** An IMU measures in its own frame I. Its orientation and position in the body frame B (x forward,
y left, z up, origin RP) are given as a ROS static transform from B to I would give them: roll, pitch,
yaw [deg] with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` and a translation ``r`` [m]; a vector in I maps into B
by ``v_B = R v_I`` (as tf maps child-frame vectors into the parent frame). :func:`apply_mount` turns the
IMU stream into body-frame columns:

* specific force ``f_B = s R f_I`` (``s = imu_accel_sign``: -1 for drivers that report the gravity
  vector, i.e. -9.81 on z at rest, instead of the specific force);
* angular rate ``w_B = R w_I``;
* orientation: the IMU gives ``R_WI``; the body's is ``R_WB = R_WI R^T`` (Z-Y-X angles again).

The lever arm is removed from the specific force on the uniform output grid
(:func:`lever_arm_correction`): ``f_RP = f_P - (dw/dt x r + w x (w x r))`` in body axes.

Where the options give no mount, :func:`resolve_mount` looks the transform from the body frame
(``body_frame``, default ``base_link``) to the IMU messages' ``frame_id`` up in the bag's ``/tf_static``
(or ``/tf``), chaining transforms through intermediate frames (:func:`read_bag_frames`).

**Gravity check** (:func:`check_gravity_frame`): at rest the body-frame specific force is ``+g`` along
+z. The median over the longest still window (not turning: rates below :data:`REST_RATE`; not
accelerating: magnitude within 5 % of g; at rest or in uniform straight motion, which an IMU cannot tell
apart; at least :data:`MIN_REST_S`; else the median over the whole stream) more than
``gravity_tolerance_deg`` from +z, or with a magnitude off by more than
:data:`GRAVITY_MAGNITUDE_TOLERANCE`, is reported with where gravity points in the body frame and the
rotation that would align it.

**Heading check** (:func:`check_heading`): while driving straight (the heading changes by less than
:data:`STRAIGHT_MAX_DEG` over the course window) at more than :data:`COURSE_MIN_SPEED`, the course over
ground (GNSS, else the pose positions) and a heading (pose yaw, IMU orientation yaw) differ by a constant;
its median and its spread (circular standard deviation) are reported, a spread above
``heading_spread_max_deg`` is a warning naming both sources. Reverse driving is recognised from the
sprocket speeds or ``cmd_v`` where present (else the robot is assumed to drive forward). For a GNSS
with a known sigma (``gnss_sigma_h_m``) the chord is at least :data:`COURSE_CHORD_SIGMAS` sqrt(2) sigma
long (the window grows to reach it at the typical speed, up to :data:`MAX_COURSE_WINDOW_S`) and a
verdict needs two chords of straight driving.

**Yaw-rate check** (:func:`check_yaw_rate`): the IMU rate about body z integrated over 2 s windows
against the reference heading's increments, gain 1 within :data:`YAW_RATE_GAIN_TOLERANCE`; -1 is an IMU
upside down (which also tells it from a driver reporting gravity), 0 another axis's rate.

**Heading source** (:func:`select_heading`): ``pose``, ``imu``, ``gnss_course`` (the course while
moving, the IMU yaw rate integrated in between: :func:`fuse_course_and_rate`) or ``auto`` (pose when a
pose stream has a yaw; else the IMU orientation when its gravity and heading checks pass, with a constant
offset against the course removed when above :data:`HEADING_OFFSET_MIN_DEG`; else the GNSS course).
"""

from __future__ import annotations

import math
import warnings
from collections import deque
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from rosbags.highlevel import AnyReader, AnyReaderError
from scipy.spatial.transform import Rotation

from bunker.conventions import G_N
from bunker.data.recording import Recording, unwrap_nan
from bunker.data.rosbag import make_typestore, resolve_bag
from bunker.data.signals import box_mean, derivative, resample

HEADING_SOURCES = ("auto", "imu", "pose", "gnss_course")
"""Allowed values of the ``heading_source`` option."""

REST_RATE = 0.05
"""Angular-rate magnitude (0.5 s mean) below which the IMU counts as still [rad/s]."""

MIN_REST_S = 1.0
"""Shortest still window the gravity check uses; shorter ones fall back to the whole stream [s]."""

GRAVITY_MAGNITUDE_TOLERANCE = 0.05
"""Allowed relative deviation of the at-rest specific-force magnitude from g [-]."""

COURSE_MIN_SPEED = 0.2
"""Lowest speed over the course window for the course over ground to count [m/s]."""

STRAIGHT_MAX_DEG = 10.0
"""Largest heading change over the course window that still counts as driving straight [deg]."""

MIN_STRAIGHT_S = 3.0
"""Least straight driving the heading check needs to give a verdict [s]."""

HEADING_OFFSET_MIN_DEG = 2.0
"""Smallest constant IMU heading offset that is removed when the IMU heading is used [deg]."""

FUSION_WINDOW_S = 10.0
"""Window of the moving circular mean of course - integrated yaw rate (:func:`fuse_course_and_rate`) [s]."""

_ACC = ("imu_ax", "imu_ay", "imu_az")
_GYR = ("imu_gx", "imu_gy", "imu_gz")
_ATT = ("roll", "pitch", "yaw")
_TF_TYPE = "tf2_msgs/msg/TFMessage"
_IMU_TYPE = "sensor_msgs/msg/Imu"


def wrap(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to (-pi, pi] [rad]."""
    return np.angle(np.exp(1j * np.asarray(a, dtype=float)))


def mount_rotation(rpy_deg: tuple[float, float, float] | list[float]) -> Rotation:
    """Rotation ``R = Rz(yaw) Ry(pitch) Rx(roll)`` of roll, pitch, yaw [deg]: IMU-frame vectors -> body."""
    r, p, y = (float(v) for v in rpy_deg)
    return Rotation.from_euler("ZYX", [y, p, r], degrees=True)


def mount_rpy_deg(rot: Rotation) -> tuple[float, float, float]:
    """Roll, pitch, yaw [deg] of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (inverse of :func:`mount_rotation`)."""
    with warnings.catch_warnings():  # at pitch +-90 deg scipy puts the roll into the yaw: still exact
        warnings.filterwarnings("ignore", message="Gimbal lock detected")
        y, p, r = rot.as_euler("ZYX", degrees=True)
    return (float(r) + 0.0, float(p) + 0.0, float(y) + 0.0)


def _vec(v: np.ndarray, digits: int = 2) -> str:
    return "(" + ", ".join(f"{x:+.{digits}f}" for x in v) + ")"


def _axis_name(d: np.ndarray) -> str:
    i = int(np.argmax(np.abs(d)))
    return ("+" if d[i] > 0 else "-") + "xyz"[i]


# ------------------------------------------------------------------------------------------------ mount


@dataclass(frozen=True)
class ImuMount:
    """Where the IMU frame is in the body frame, and where that came from.

    Attributes:
        rpy_deg: roll, pitch, yaw of the IMU frame in the body frame, ``R = Rz Ry Rx`` [deg].
        xyz_m: IMU origin in the body frame (from RP, body axes) [m].
        accel_sign: +1 for a specific force, -1 for a driver reporting the gravity vector [-].
        rotation_source: what gave ``rpy_deg`` (the option, a transform chain, or identity and why).
        offset_source: what gave ``xyz_m``.
        frame_id: the IMU messages' ``header.frame_id`` (None for CSV logs).
        body_frame: the body frame the transform was looked up from.
    """

    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_sign: float = 1.0
    rotation_source: str = "identity"
    offset_source: str = "zero"
    frame_id: str | None = None
    body_frame: str = "base_link"

    @property
    def rotation(self) -> Rotation:
        """IMU frame -> body frame."""
        return mount_rotation(self.rpy_deg)

    @property
    def is_identity(self) -> bool:
        """True when the mount changes nothing (no rotation, no offset, sign +1)."""
        return self.accel_sign == 1.0 and not any(self.rpy_deg) and not any(self.xyz_m)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form for ``preprocess.json``."""
        return {
            "imu_mount_rpy_deg": list(self.rpy_deg),
            "imu_mount_xyz_m": list(self.xyz_m),
            "imu_accel_sign": self.accel_sign,
            "rotation_source": self.rotation_source,
            "offset_source": self.offset_source,
            "imu_frame_id": self.frame_id,
            "body_frame": self.body_frame,
            "convention": "v_body = R v_imu, R = Rz(yaw) Ry(pitch) Rx(roll) (static transform body -> imu)",
        }


def apply_mount(table: pd.DataFrame, mount: ImuMount) -> pd.DataFrame:
    """IMU columns in the IMU frame -> body frame (rotation and sign; the lever arm is separate).

    Args:
        table: any of imu_ax..imu_az [m/s^2], imu_gx..imu_gz [rad/s] (IMU axes) and roll, pitch, yaw
            [rad] (Z-Y-X angles of the IMU frame in the world).
        mount: the IMU frame in the body frame.

    Returns:
        A copy with those columns in body axes (roll, pitch, yaw of the body; yaw unwrapped).
    """
    out = table.copy()
    rot = mount.rotation
    if all(c in out for c in _ACC):
        out[list(_ACC)] = mount.accel_sign * rot.apply(np.array(out[list(_ACC)], dtype=float))
    if all(c in out for c in _GYR):
        out[list(_GYR)] = rot.apply(np.array(out[list(_GYR)], dtype=float))
    if all(c in out for c in _ATT) and any(mount.rpy_deg):
        ypr = np.array(out[["yaw", "pitch", "roll"]], dtype=float)
        ok = np.isfinite(ypr).all(axis=1)
        new = np.full_like(ypr, np.nan)
        if ok.any():
            with warnings.catch_warnings():  # gimbal lock: the angles are still a valid attitude
                warnings.filterwarnings("ignore", message="Gimbal lock detected")
                new[ok] = (Rotation.from_euler("ZYX", ypr[ok]) * rot.inv()).as_euler("ZYX")
        out["yaw"], out["pitch"], out["roll"] = unwrap_nan(new[:, 0]), new[:, 1], new[:, 2]
    return out


def lever_arm_correction(
    df: pd.DataFrame, xyz_m: tuple[float, float, float], dt: float, window: int, polyorder: int
) -> pd.DataFrame:
    """Move the specific force from the IMU origin P to RP: ``f_RP = f_P - (dw/dt x r + w x (w x r))``.

    Args:
        df: uniform table (spacing ``dt``) with imu_ax..imu_az [m/s^2] and imu_gx..imu_gz [rad/s], body axes.
        xyz_m: IMU origin from RP, body axes [m].
        dt: grid spacing [s].
        window: Savitzky-Golay window of the angular-acceleration derivative [samples].
        polyorder: its polynomial order [-].

    Returns:
        A copy with corrected imu_ax..imu_az (unchanged when the offset is zero or a column is missing).
    """
    if not any(xyz_m) or not all(c in df for c in (*_ACC, *_GYR)):
        return df
    r = np.asarray(xyz_m, float)
    w = df[list(_GYR)].to_numpy(float)
    alpha = np.column_stack([derivative(w[:, i], dt, window=window, polyorder=polyorder) for i in range(3)])
    out = df.copy()
    out[list(_ACC)] = df[list(_ACC)].to_numpy(float) - (np.cross(alpha, r) + np.cross(w, np.cross(w, r)))
    return out


# --------------------------------------------------------------------------------------------- tf tree


@dataclass(frozen=True)
class Transform:
    """One transform of a bag's tf tree: ``p_parent = R p_child + translation``.

    Attributes:
        parent: parent frame id.
        child: child frame id.
        translation: child origin in the parent frame [m].
        quat: rotation child -> parent, (x, y, z, w).
        topic: the topic it came from (``/tf_static`` or ``/tf``).
    """

    parent: str
    child: str
    translation: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    topic: str


@dataclass(frozen=True)
class BagFrames:
    """Frame ids of a bag's IMU topics and its transforms.

    Attributes:
        frame_ids: ``header.frame_id`` of the first message of each IMU topic.
        transforms: every static transform, then the first of each pair on ``/tf`` (static first).
    """

    frame_ids: dict[str, str]
    transforms: tuple[Transform, ...]


TF_SCAN_S = 5.0
"""How much of ``/tf`` (bag time from its first message) :func:`read_bag_frames` reads for a mount [s]."""


def read_bag_frames(path: Path | str, imu_topics: list[str] | tuple[str, ...]) -> BagFrames:
    """The IMU topics' frame ids and the bag's transforms (reading those topics only).

    Every ``*/tf_static`` message is read; ``/tf`` (a mount published there is periodic) only for its
    first :data:`TF_SCAN_S`, or until every IMU frame appears in some transform. A pair of frames keeps
    its first transform.

    Raises:
        ValueError: the bag cannot be read (naming it).
    """
    bag, fmt = resolve_bag(path)
    frame_ids: dict[str, str] = {}
    found: dict[tuple[str, str], Transform] = {}

    def take(conn, raw) -> None:
        for ts in reader.deserialize(raw, conn.msgtype).transforms:
            key = (ts.header.frame_id.lstrip("/"), ts.child_frame_id.lstrip("/"))
            if key not in found:
                tr, q = ts.transform.translation, ts.transform.rotation
                found[key] = Transform(
                    key[0],
                    key[1],
                    (float(tr.x), float(tr.y), float(tr.z)),
                    (float(q.x), float(q.y), float(q.z), float(q.w)),
                    conn.topic,
                )

    try:
        with AnyReader([bag], default_typestore=make_typestore(ros1=fmt == "rosbag1")) as reader:
            imu_conns = [c for c in reader.connections if c.topic in imu_topics and c.msgtype == _IMU_TYPE]
            tf_conns = [c for c in reader.connections if c.msgtype == _TF_TYPE]
            static = [c for c in tf_conns if c.topic.rstrip("/").endswith("tf_static")]
            dynamic = [c for c in tf_conns if c not in static]
            for conn in imu_conns:
                for _, _, raw in reader.messages(connections=[conn]):
                    frame_ids[conn.topic] = reader.deserialize(raw, conn.msgtype).header.frame_id.lstrip("/")
                    break
            for conn, _, raw in reader.messages(connections=static) if static else ():
                take(conn, raw)
            t_first = None
            for conn, t_ns, raw in reader.messages(connections=dynamic) if dynamic else ():
                if all(any(f in k for k in found) for f in frame_ids.values()):
                    break
                t_first = t_ns if t_first is None else t_first
                if (t_ns - t_first) * 1e-9 > TF_SCAN_S:
                    break
                take(conn, raw)
    except AnyReaderError as exc:
        raise ValueError(f"{path}: cannot read bag: {exc}") from None
    static_first = sorted(found.values(), key=lambda tr: not tr.topic.rstrip("/").endswith("tf_static"))
    return BagFrames(frame_ids=frame_ids, transforms=tuple(static_first))


def lookup_transform(
    transforms: tuple[Transform, ...] | list[Transform], parent: str, child: str
) -> tuple[Rotation, np.ndarray, list[str]] | None:
    """The transform from ``parent`` to ``child`` through the tree (either direction per edge).

    Returns:
        (rotation child -> parent, child origin in the parent frame [m], the chain of frames with their
        topics), or None when the frames are not connected.
    """
    edges: dict[str, list[tuple[str, Rotation, np.ndarray, str]]] = {}
    for tr in transforms:
        rot = Rotation.from_quat(tr.quat)
        t = np.asarray(tr.translation, float)
        edges.setdefault(tr.parent, []).append((tr.child, rot, t, tr.topic))
        inv = rot.inv()
        edges.setdefault(tr.child, []).append((tr.parent, inv, -inv.apply(t), tr.topic))
    queue = deque([(parent, Rotation.identity(), np.zeros(3), [parent])])
    seen = {parent}
    while queue:
        frame, rot, t, chain = queue.popleft()
        if frame == child:
            return rot, t, chain
        for nxt, r_e, t_e, topic in edges.get(frame, []):
            if nxt not in seen:
                seen.add(nxt)
                queue.append((nxt, rot * r_e, t + rot.apply(t_e), [*chain, f"{nxt} ({topic})"]))
    return None


def resolve_mount(
    *,
    rpy_deg: tuple[float, float, float] | None,
    xyz_m: tuple[float, float, float] | None,
    accel_sign: float,
    body_frame: str,
    frame_id: str | None,
    transforms: tuple[Transform, ...] = (),
) -> ImuMount:
    """The IMU mount from the options, else the recording's transforms, else identity (saying why).

    Args:
        rpy_deg: ``imu_mount_rpy_deg`` option [deg] or None.
        xyz_m: ``imu_mount_xyz_m`` option [m] or None.
        accel_sign: ``imu_accel_sign`` option [-].
        body_frame: frame id of the body (``body_frame`` option).
        frame_id: the IMU messages' frame id, None for sources without one.
        transforms: the recording's transforms (:func:`read_bag_frames`).
    """
    found = None
    why = "no frame id (not a bag)"
    if frame_id is not None:
        if frame_id == body_frame:
            found = (Rotation.identity(), np.zeros(3), [body_frame])
            why = f"IMU frame_id {frame_id!r} is the body frame"
        else:
            found = lookup_transform(transforms, body_frame, frame_id)
            why = f"no transform {body_frame} -> {frame_id} in the recording"
    tf_desc = None
    if found is not None and len(found[2]) > 1:
        tf_desc = "transform " + " -> ".join(found[2])
    rot_src = off_src = why
    rpy, xyz = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if found is not None:
        rpy = tuple(round(v, 9) + 0.0 for v in mount_rpy_deg(found[0]))
        xyz = tuple(float(v) for v in found[1])
        rot_src = off_src = tf_desc or why
    if rpy_deg is not None:
        rpy, rot_src = tuple(float(v) for v in rpy_deg), "option imu_mount_rpy_deg"
        if tf_desc:
            tf_rpy = _vec(np.array(mount_rpy_deg(found[0])), 1)
            rot_src += f" (over the recording's {tf_desc}: rpy {tf_rpy} deg)"
    if xyz_m is not None:
        xyz, off_src = tuple(float(v) for v in xyz_m), "option imu_mount_xyz_m"
        if tf_desc:
            off_src += f" (over the recording's {tf_desc}: {_vec(found[1], 3)} m)"
    return ImuMount(rpy, xyz, float(accel_sign), rot_src, off_src, frame_id, body_frame)


# ---------------------------------------------------------------------------------------- gravity check


@dataclass(frozen=True)
class GravityCheck:
    """The body-frame specific force at rest against ``+g`` on +z.

    Attributes:
        window: ``still`` (the longest still window: rates below REST_RATE, |f| within 5 % of g) or
            ``whole stream`` (no still window of MIN_REST_S).
        t_start: window start [s after the stream's first sample].
        t_end: window end [s after the stream's first sample].
        specific_force: median body-frame specific force over the window [m/s^2] (3,).
        magnitude: its norm [m/s^2].
        angle_deg: angle between it and +z [deg].
        passed: angle within the tolerance and magnitude within GRAVITY_MAGNITUDE_TOLERANCE of g.
        gravity_direction: unit vector along which gravity points in the body frame [-] (3,).
        align_rpy_deg: roll, pitch, yaw [deg] of the smallest rotation taking the measured specific force
            onto +z.
        suggested_mount_rpy_deg: ``imu_mount_rpy_deg`` that would align it (that rotation after the mount
            used; yaw about gravity is not determined).
        tolerance_deg: the angle tolerance used [deg].
    """

    window: str
    t_start: float
    t_end: float
    specific_force: tuple[float, float, float]
    magnitude: float
    angle_deg: float
    passed: bool
    gravity_direction: tuple[float, float, float]
    align_rpy_deg: tuple[float, float, float]
    suggested_mount_rpy_deg: tuple[float, float, float]
    tolerance_deg: float

    def message(self, stream: str, mount: ImuMount) -> str:
        """The warning for a failed check (where gravity points, the aligning rotation, the mount used)."""
        g = np.asarray(self.gravity_direction)
        down = f"{self.angle_deg:.1f} deg from body -z"
        where = (
            f"while still (t = {self.t_start:.1f}..{self.t_end:.1f} s of the stream)"
            if self.window == "still"
            else "over the whole stream (no still window found)"
        )
        s = (
            f"IMU frame is not the body frame: {stream}: {where} the body-frame specific force is "
            f"{_vec(np.asarray(self.specific_force))} m/s^2, |f| = {self.magnitude:.2f} m/s^2 "
            f"(g = {G_N:.2f}): "
            f"gravity points along body {_axis_name(g)} (direction {_vec(g)}, {down}; expected -z within "
            f"{self.tolerance_deg:g} deg)"
        )
        if self.angle_deg > self.tolerance_deg:
            r, a = self.suggested_mount_rpy_deg, self.align_rpy_deg
            s += (
                f"; rotating the IMU frame by roll {a[0]:.1f}, pitch {a[1]:.1f}, "
                f"yaw {a[2]:.1f} deg aligns it: imu_mount_rpy_deg: [{r[0]:.1f}, {r[1]:.1f}, "
                f"{r[2]:.1f}] (yaw about gravity is not determined by it; check the heading)"
            )
            if self.angle_deg > 150.0:
                s += (
                    "; or, if the driver reports the gravity vector instead of the specific force, "
                    f"imu_accel_sign: {-mount.accel_sign:+g}"
                )
        if abs(self.magnitude / G_N - 1.0) > GRAVITY_MAGNITUDE_TOLERANCE:
            s += f"; the magnitude is {self.magnitude / G_N:.3g} g (wrong unit or scale?)"
        return s + f" (mount used: rpy {list(mount.rpy_deg)} deg from {mount.rotation_source})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["times"] = "s after the stream's first sample"
        return d


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]
    if starts.size == 0:
        return 0, 0
    k = int(np.argmax(ends - starts))
    return int(starts[k]), int(ends[k])


def _minimal_to_z(u: np.ndarray) -> Rotation:
    axis = np.cross(u, [0.0, 0.0, 1.0])
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return Rotation.identity()
    return Rotation.from_rotvec(axis / s * math.atan2(s, float(u[2])))


def _align_to_z(u: np.ndarray) -> Rotation:
    """The smallest rotation taking the unit vector u onto +z; near -z a roll by 180 deg first."""
    if u[2] < math.cos(math.radians(170.0)):
        flip = Rotation.from_rotvec([math.pi, 0.0, 0.0])
        return _minimal_to_z(flip.apply(u)) * flip
    return _minimal_to_z(u)


def check_gravity_frame(
    t: np.ndarray, f: np.ndarray, w: np.ndarray | None, mount: ImuMount, tolerance_deg: float
) -> GravityCheck | None:
    """Check that the body-frame specific force at rest is ``+g`` along +z.

    Args:
        t: sample times [s] (n,).
        f: body-frame specific force [m/s^2] (n, 3).
        w: body-frame angular rate [rad/s] (n, 3), or None.
        mount: the mount applied (for the suggested mount).
        tolerance_deg: largest allowed angle from +z [deg].

    Returns:
        The check, or None with no finite sample.
    """
    t = np.asarray(t, float)
    f = np.asarray(f, float)
    ok = np.isfinite(f).all(axis=1)
    if not ok.any():
        return None
    mag = np.linalg.norm(f, axis=1)
    still = ok & (np.abs(box_mean(t, mag, 0.5) / G_N - 1.0) < GRAVITY_MAGNITUDE_TOLERANCE)
    if w is not None:
        still &= box_mean(t, np.linalg.norm(np.asarray(w, float), axis=1), 0.5) < REST_RATE
    a, b = _longest_run(still)
    if b > a and t[b - 1] - t[a] >= MIN_REST_S:
        sel, window = slice(a, b), "still"
        t0, t1 = t[a], t[b - 1]
    else:
        sel, window = ok, "whole stream"
        t0, t1 = t[ok][0], t[ok][-1]
    mean = np.nanmedian(f[sel], axis=0)
    m = float(np.linalg.norm(mean))
    u = mean / m if m > 0 else np.array([0.0, 0.0, 1.0])
    angle = math.degrees(math.acos(float(np.clip(u[2], -1.0, 1.0))))
    align = _align_to_z(u)
    passed = angle <= tolerance_deg and abs(m / G_N - 1.0) <= GRAVITY_MAGNITUDE_TOLERANCE
    t_first = float(t[0])
    return GravityCheck(
        window=window,
        t_start=float(t0) - t_first,
        t_end=float(t1) - t_first,
        specific_force=tuple(float(v) for v in mean),
        magnitude=m,
        angle_deg=angle,
        passed=bool(passed),
        gravity_direction=tuple(float(v) for v in -u),
        align_rpy_deg=mount_rpy_deg(align),
        suggested_mount_rpy_deg=mount_rpy_deg(align * mount.rotation),
        tolerance_deg=float(tolerance_deg),
    )


# ---------------------------------------------------------------------------------------- heading check


def course_over_ground(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    window_s: float,
    forward: np.ndarray | None = None,
    min_chord_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Course of the chord over a centred window on a uniform grid, and where it is valid.

    Args:
        t: uniform times [s] (n,).
        x: positions along the world frame's x axis [m] (n,).
        y: positions along the world frame's y axis [m] (n,).
        window_s: chord length in time [s].
        min_chord_m: shortest chord that counts (against the position noise) [m].
        forward: +1 / -1 per sample for forward / reverse driving (the course is turned by pi where
            reverse), or None (forward assumed).

    Returns:
        (course [rad, wrapped; NaN where invalid], valid: finite and moving faster than
        :data:`COURSE_MIN_SPEED`).
    """
    n = len(t)
    dt = float(t[1] - t[0]) if n > 1 else 1.0
    h = max(1, int(round(window_s / dt / 2)))
    course = np.full(n, np.nan)
    valid = np.zeros(n, bool)
    if n <= 2 * h:
        return course, valid
    dx = x[2 * h :] - x[: -2 * h]
    dy = y[2 * h :] - y[: -2 * h]
    with np.errstate(invalid="ignore"):
        chord = np.hypot(dx, dy)
        moving = (chord / (2 * h * dt) > COURSE_MIN_SPEED) & (chord >= min_chord_m)
    c = np.arctan2(dy, dx)
    if forward is not None:
        c = np.where(np.asarray(forward)[h:-h] < 0, c + math.pi, c)
    course[h:-h] = np.where(moving, wrap(c), np.nan)
    valid[h:-h] = moving & np.isfinite(course[h:-h])
    return course, valid


@dataclass(frozen=True)
class HeadingCheck:
    """A heading against a reference (course over ground or another heading) up to a constant.

    Attributes:
        heading: what was checked (e.g. ``IMU orientation yaw (/imu/data)``).
        reference: what it was checked against (e.g. ``GNSS course (/fix)``).
        n: samples compared [-].
        duration_s: their total duration [s].
        offset_deg: median of heading - reference (wrapped about the circular mean) [deg]; None if
            not checked.
        spread_deg: circular standard deviation of the difference [deg]; None if not checked.
        passed: spread <= threshold; None if not checked (too little straight driving).
        threshold_deg: the spread threshold [deg].
        note: why it was not checked, or empty.
    """

    heading: str
    reference: str
    n: int
    duration_s: float
    offset_deg: float | None
    spread_deg: float | None
    passed: bool | None
    threshold_deg: float
    note: str = ""

    def message(self) -> str:
        """The warning for a failed check."""
        return (
            f"heading check: {self.heading} and {self.reference} disagree: offset median "
            f"{self.offset_deg:.1f} deg, spread {self.spread_deg:.1f} deg > {self.threshold_deg:g} deg "
            f"over {self.duration_s:.1f} s of straight driving"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def check_heading(
    heading: np.ndarray,
    reference: np.ndarray,
    valid: np.ndarray,
    dt: float,
    *,
    names: tuple[str, str],
    threshold_deg: float,
    min_s: float = MIN_STRAIGHT_S,
) -> HeadingCheck:
    """Offset and spread of ``heading - reference`` over the valid samples (uniform grid).

    Args:
        heading: heading [rad] (n,).
        reference: reference heading or course [rad] (n,).
        valid: samples to compare (n,), e.g. straight driving.
        dt: grid spacing [s].
        names: (heading name, reference name) for the report.
        threshold_deg: largest allowed spread [deg].
        min_s: least compared duration for a verdict [s].
    """
    m = np.asarray(valid, bool) & np.isfinite(heading) & np.isfinite(reference)
    n = int(m.sum())
    if n * dt < min_s:
        return HeadingCheck(
            *names, n, n * dt, None, None, None, threshold_deg,
            note=f"not checked: {n * dt:.1f} s of comparable samples (driving straight above "
            f"{COURSE_MIN_SPEED} m/s), {min_s:g} s needed",
        )  # fmt: skip
    d = wrap(np.asarray(heading)[m] - np.asarray(reference)[m])
    z = np.exp(1j * d).mean()
    mean = float(np.angle(z))
    med = mean + float(np.median(wrap(d - mean)))
    spread = math.degrees(math.sqrt(max(0.0, -2.0 * math.log(max(abs(z), 1e-12)))))
    return HeadingCheck(
        *names,
        n,
        n * dt,
        math.degrees(float(wrap(med))),
        spread,
        bool(spread <= threshold_deg),
        threshold_deg,
    )


YAW_RATE_GAIN_TOLERANCE = 0.3
"""Allowed deviation from 1 of the gain of the IMU body z rate on the heading rate [-]."""

MIN_TURN_S = 2.0
"""Least turning (windows turning by more than 0.2 rad) the yaw-rate check needs [s]."""

YAW_RATE_WINDOW_S = 2.0
"""Window of the heading increments the yaw-rate check compares [s]."""


def check_yaw_rate(
    gz: np.ndarray,
    heading: np.ndarray,
    valid: np.ndarray,
    dt: float,
    reference: str,
    window_s: float = YAW_RATE_WINDOW_S,
    min_turn_rad: float = 0.2,
) -> dict[str, Any]:
    """Does the IMU body z rate follow the rate of a reference heading (gain about 1)?

    Over windows of :data:`YAW_RATE_WINDOW_S` inside runs of valid reference samples, the change of the
    unwrapped reference heading is compared with the integral of ``gz``; the gain is the least-squares
    factor of the latter on the former over the windows that turn by more than 0.2 rad (increments,
    not rates: the noise of a GNSS course would dominate its derivative). A gain near -1 means the IMU
    z axis points down (mounted upside down, or a rate sign flipped); near 0, ``gz`` is another axis's
    rate.

    Args:
        gz: IMU angular rate about body z [rad/s] (n,).
        heading: reference heading [rad] (n,).
        valid: where the reference is valid (n,).
        dt: grid spacing [s].
        reference: its name for the report.
        window_s: window of the increments [s].
        min_turn_rad: smallest reference increment that counts as turning (above its noise) [rad].

    Returns:
        ``reference``, ``gain``, ``turning_s`` (time of the windows used), ``passed`` (None when there
        was too little turning) and ``message``.
    """
    k = max(1, int(round(window_s / dt)))
    psi = np.concatenate([[0.0], np.cumsum(np.nan_to_num(np.asarray(gz, float)) * dt)])[:-1]
    dh_all, dpsi_all = [], []
    m = np.asarray(valid, bool) & np.isfinite(heading) & np.isfinite(gz)
    d = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    for a, b in zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0], strict=True):
        if b - a > k:
            h = np.unwrap(np.asarray(heading, float)[a:b])
            dh_all.append(h[k:] - h[:-k])
            dpsi_all.append(psi[a + k : b] - psi[a : b - k])
    dh = np.concatenate(dh_all) if dh_all else np.zeros(0)
    dpsi = np.concatenate(dpsi_all) if dpsi_all else np.zeros(0)
    use = np.abs(dh) > min_turn_rad
    out: dict[str, Any] = {"reference": reference, "turning_s": float(use.sum() * dt)}
    if use.sum() * dt < MIN_TURN_S:
        out.update(gain=None, passed=None, message=f"not checked: {use.sum() * dt:.1f} s of turning")
        return out
    rate, gz = dh[use], dpsi[use]
    gain = float(np.sum(rate * gz) / np.sum(rate**2))
    passed = abs(gain - 1.0) <= YAW_RATE_GAIN_TOLERANCE
    why = (
        "the IMU z axis points down in the body frame (mounted upside down, or its rate sign flipped)"
        if gain < -0.5
        else "the IMU rate about body z is not the yaw rate (another axis's rate, or a scale error)"
    )
    msg = f"yaw-rate check: the IMU rate about body z is {gain:.2f} x the rate of {reference}: {why}"
    out.update(gain=gain, passed=bool(passed), message="" if passed else msg)
    return out


def fuse_course_and_rate(
    t: np.ndarray, course: np.ndarray, valid: np.ndarray, yaw_rate: np.ndarray | None
) -> np.ndarray:
    """Heading from the course over ground while moving, the integrated yaw rate in between.

    The yaw rate (NaN counted as 0) is integrated to ``psi_int``; the offset ``course - psi_int`` at the
    valid samples is smoothed by a moving circular mean over :data:`FUSION_WINDOW_S`, unwrapped and
    interpolated over the whole grid (held before the first and after the last valid sample); the heading
    is ``psi_int + offset``. Without a yaw rate the course itself is interpolated and held.

    Args:
        t: uniform times [s] (n,).
        course: course over ground [rad] (n,).
        valid: where the course is valid (n,).
        yaw_rate: rate about world z [rad/s] (n,), or None.

    Returns:
        Heading [rad, unwrapped] (n,); NaN everywhere when no course sample is valid.
    """
    t = np.asarray(t, float)
    if not np.any(valid):
        return np.full(t.shape, np.nan)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    if yaw_rate is None:
        psi = np.zeros(t.shape)
    else:
        r = np.nan_to_num(np.asarray(yaw_rate, float))
        psi = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * dt)])
    idx = np.nonzero(valid)[0]
    d = course[idx] - psi[idx]
    tv = t[idx]
    c = box_mean(tv, np.cos(d), FUSION_WINDOW_S)
    s = box_mean(tv, np.sin(d), FUSION_WINDOW_S)
    off = np.unwrap(np.arctan2(s, c))
    return psi + np.interp(t, tv, off)


# ------------------------------------------------------------------------------- preprocess integration


def mount_recording(rec: Recording, mount: ImuMount) -> Recording:
    """The IMU recording with body-frame columns (:func:`apply_mount`) and a note saying so."""
    if mount.is_identity:
        return rec
    note = (
        f"IMU frame -> body frame: rpy {list(mount.rpy_deg)} deg ({mount.rotation_source}), accel sign "
        f"{mount.accel_sign:+g}; lever arm {list(mount.xyz_m)} m ({mount.offset_source}) removed on the grid"
    )
    info = replace(rec.info, notes=(*rec.info.notes, note))
    return Recording(table=apply_mount(rec.table, mount), info=info)


def imu_mount_for(rec: Recording, opt: Any) -> ImuMount:
    """The mount of an IMU recording under preprocess options (``imu_mount_*``, ``body_frame``)."""
    frame_id, transforms = None, ()
    if rec.info.format.startswith("rosbag"):
        bf = read_bag_frames(rec.info.path, [rec.info.stream])
        frame_id, transforms = bf.frame_ids.get(rec.info.stream), bf.transforms
    return resolve_mount(
        rpy_deg=opt.imu_mount_rpy_deg,
        xyz_m=opt.imu_mount_xyz_m,
        accel_sign=opt.imu_accel_sign,
        body_frame=opt.body_frame,
        frame_id=frame_id,
        transforms=transforms,
    )


def gravity_check_for(rec: Recording, mount: ImuMount, tolerance_deg: float) -> GravityCheck | None:
    """:func:`check_gravity_frame` on a (mounted) IMU recording; None without accelerations."""
    tab = rec.table
    if not all(c in tab for c in _ACC):
        return None
    w = tab[list(_GYR)].to_numpy(float) if all(c in tab for c in _GYR) else None
    return check_gravity_frame(
        tab["t"].to_numpy(float), tab[list(_ACC)].to_numpy(float), w, mount, tolerance_deg
    )


def _on_grid(
    rec: Recording, shifts: dict[str, float], grid: np.ndarray, names: list[str], max_gap: float, dt: float
):
    tab = rec.table
    names = [n for n in names if n in tab]
    if not names or rec.info.clock_domain not in shifts:
        return {}
    t = tab["t"].to_numpy(float) + shifts[rec.info.clock_domain]
    return resample(t, {n: tab[n].to_numpy(float) for n in names}, grid, max_gap=max_gap, antialias=dt)


COURSE_CHORD_SIGMAS = 8.0
"""A GNSS course chord is at least this many times sqrt(2) sigma_h long (course noise <= 1/8 rad) [-]."""

MAX_COURSE_WINDOW_S = 20.0
"""Longest chord the course window grows to for a noisy GNSS [s]."""


def _gnss_sigma(rec: Recording) -> float:
    """Median horizontal sigma of a GNSS stream's fixes (``gnss_sigma_h_m``) [m]; 0 when unknown."""
    if "gnss_sigma_h_m" not in rec.table:
        return 0.0
    s = rec.table["gnss_sigma_h_m"].to_numpy(float)
    return float(np.nanmedian(s)) if np.isfinite(s).any() else 0.0


def _course_window(t: np.ndarray, x: np.ndarray, y: np.ndarray, window_s: float, sigma: float) -> float:
    """The chord [s]: ``window_s``, longer for a noisy GNSS so that a chord at the typical speed (median
    over 10 s chords faster than COURSE_MIN_SPEED) spans COURSE_CHORD_SIGMAS sqrt(2) sigma."""
    if sigma <= 0 or t.size < 3:
        return window_s
    dt = float(t[1] - t[0])
    k = max(1, int(round(10.0 / dt)))
    if t.size <= k:
        return window_s
    with np.errstate(invalid="ignore"):
        v = np.hypot(x[k:] - x[:-k], y[k:] - y[:-k]) / (k * dt)
    v = v[np.isfinite(v) & (v > COURSE_MIN_SPEED)]
    if v.size == 0:
        return window_s
    need = COURSE_CHORD_SIGMAS * math.sqrt(2.0) * sigma / float(np.median(v))
    return float(max(window_s, min(MAX_COURSE_WINDOW_S, need)))


def _forward_sign(base: pd.DataFrame) -> tuple[np.ndarray | None, str]:
    if "sprocket_right" in base and "sprocket_left" in base:
        s = base["sprocket_right"].to_numpy(float) + base["sprocket_left"].to_numpy(float)
        return np.where(s < 0, -1.0, 1.0), "sprocket speeds"
    if "cmd_v" in base:
        return np.where(base["cmd_v"].to_numpy(float) < 0, -1.0, 1.0), "cmd_v"
    return None, "assumed forward (no sprocket speeds or cmd_v)"


def _world_yaw_rate(base: pd.DataFrame) -> np.ndarray | None:
    if not all(c in base for c in _GYR):
        return None
    gx, gy, gz = (base[c].to_numpy(float) for c in _GYR)
    r = np.nan_to_num(base["roll"].to_numpy(float)) if "roll" in base else 0.0
    p = np.nan_to_num(base["pitch"].to_numpy(float)) if "pitch" in base else 0.0
    return -np.sin(p) * gx + np.cos(p) * np.sin(r) * gy + np.cos(p) * np.cos(r) * gz


def select_heading(
    base: pd.DataFrame,
    roles: dict[str, Recording],
    all_recs: list[Recording],
    shifts: dict[str, float],
    t_grid_ref: np.ndarray,
    opt: Any,
    gravity: GravityCheck | None,
) -> tuple[pd.DataFrame, dict[str, Any], list[str]]:
    """Check the headings against the course over ground and choose the yaw of ``base``.

    Args:
        base: the resampled table (column ``t`` on the output base; pose/IMU/GNSS/motor columns).
        roles: the selected stream per role.
        all_recs: every stream read (a GNSS stream not selected for positions still gives the course).
        shifts: clock shift per clock domain [s].
        t_grid_ref: ``base``'s times on the reference clock [s].
        opt: preprocess options (``heading_source``, ``heading_spread_max_deg``, ``gnss_course_window_s``,
            ``max_gap_s``, ``max_gnss_gap_s``, ``rate_hz``).
        gravity: the IMU's gravity check, or None.

    Returns:
        (base with the chosen ``yaw``, the report for ``preprocess.json``, warnings).

    Raises:
        ValueError: the requested heading source is not available (naming what is).
    """
    dt = 1.0 / opt.rate_hz
    t = base["t"].to_numpy(float)
    warns: list[str] = []
    pose, imu = roles.get("pose"), roles.get("imu")
    gnss = roles.get("gnss") or next((r for r in all_recs if r.info.kind == "gnss"), None)
    name = {
        k: f"{r.info.path}:{r.info.stream}" for k, r in (("pose", pose), ("imu", imu), ("gnss", gnss)) if r
    }
    yaws: dict[str, np.ndarray] = {}
    if pose is not None and "yaw" in pose.table:
        yaws["pose"] = _on_grid(pose, shifts, t_grid_ref, ["yaw"], opt.max_gap_s, dt)["yaw"]
    if imu is not None and "yaw" in imu.table:
        yaws["imu"] = _on_grid(imu, shifts, t_grid_ref, ["yaw"], opt.max_gap_s, dt)["yaw"]
    fwd, fwd_src = _forward_sign(base)
    course, valid, course_name = None, None, None
    window, sigma = opt.gnss_course_window_s, 0.0
    if gnss is not None:
        g = _on_grid(gnss, shifts, t_grid_ref, ["x", "y"], opt.max_gnss_gap_s, dt)
        if g:
            sigma = _gnss_sigma(gnss)
            window = _course_window(t, g["x"], g["y"], window, sigma)
            chord = COURSE_CHORD_SIGMAS * math.sqrt(2.0) * sigma
            course, valid = course_over_ground(t, g["x"], g["y"], window, fwd, min_chord_m=chord)
            course_name = f"GNSS course ({gnss.info.path}:{gnss.info.stream})"
    elif pose is not None and "x" in base and "y" in base:
        p = _on_grid(pose, shifts, t_grid_ref, ["x", "y"], opt.max_gap_s, dt)
        course, valid = course_over_ground(t, p["x"], p["y"], window, fwd)
        course_name = f"pose course ({pose.info.path}:{pose.info.stream})"
    labels = {"pose": "pose yaw", "imu": "IMU orientation yaw"}
    checks: dict[str, HeadingCheck] = {}
    h = max(1, int(round(window / dt / 2)))
    for k, yaw in yaws.items():
        if course is None:
            continue
        straight = np.zeros(t.size, bool)
        if t.size > 2 * h:
            straight[h:-h] = np.abs(yaw[2 * h :] - yaw[: -2 * h]) < math.radians(STRAIGHT_MAX_DEG)
        label = f"{labels[k]} ({name[k]})"
        checks[f"{k}_vs_course"] = check_heading(
            yaw,
            course,
            valid & straight,
            dt,
            names=(label, course_name),
            threshold_deg=opt.heading_spread_max_deg,
            min_s=max(MIN_STRAIGHT_S, 2.0 * window),  # samples within one chord are not independent
        )
    if "pose" in yaws and "imu" in yaws:
        checks["imu_vs_pose"] = check_heading(
            yaws["imu"],
            yaws["pose"],
            np.ones(t.size, bool),
            dt,
            names=(
                f"{labels['imu']} ({name['imu']})",
                f"pose yaw ({name['pose']})",
            ),
            threshold_deg=opt.heading_spread_max_deg,
        )
    warns.extend(c.message() for c in checks.values() if c.passed is False)
    rate_check = None
    if "imu_gz" in base and ("pose" in yaws or course is not None):
        if "pose" in yaws:
            ref, ref_ok, ref_name = yaws["pose"], np.isfinite(yaws["pose"]), f"pose yaw ({name['pose']})"
        else:
            ref, ref_ok, ref_name = course, valid, course_name
        noisy = "pose" not in yaws and sigma > 0  # a GNSS course: increments over its chord, above its noise
        rate_check = check_yaw_rate(
            base["imu_gz"].to_numpy(float),
            ref,
            ref_ok,
            dt,
            ref_name,
            window_s=max(YAW_RATE_WINDOW_S, window) if noisy else YAW_RATE_WINDOW_S,
            min_turn_rad=max(0.2, 3.0 * math.sqrt(2.0) / COURSE_CHORD_SIGMAS) if noisy else 0.2,
        )
        if rate_check.get("passed") is False:
            warns.append(rate_check["message"] + f" (IMU {name['imu']})")
        if gravity is not None and gravity.angle_deg > 150.0 and rate_check["passed"] is not None:
            if rate_check["passed"]:
                hint = "its z axis is up, so the driver reports the gravity vector: set imu_accel_sign: -1"
            else:
                hint = "its z axis points down: the IMU is mounted upside down (imu_mount_rpy_deg)"
            warns.append(
                f"gravity along body +z and a yaw rate of {rate_check['gain']:+.2f} x the heading rate "
                f"({name['imu']}): {hint}"
            )

    imu_checks = [c for k, c in checks.items() if k.startswith("imu")]
    imu_ok = (
        "imu" in yaws
        and (gravity is None or gravity.passed)
        and all(c.passed is not False for c in imu_checks)
    )
    have_course = course is not None and bool(np.any(valid)) and gnss is not None
    requested = opt.heading_source
    if requested == "auto":
        if "pose" in yaws:
            chosen, why = "pose", "a pose stream with a yaw exists"
        elif imu_ok:
            chosen, why = "imu", "the IMU orientation passed the gravity and heading checks"
        elif have_course:
            chosen = "gnss_course"
            why = "no pose; " + (
                "no IMU orientation" if "imu" not in yaws else "the IMU orientation failed a check"
            )
        elif "imu" in yaws:
            chosen, why = "imu", "no pose and no GNSS course: the IMU orientation, although it failed a check"
            warns.append(
                f"heading from the IMU orientation ({name['imu']}) although its frame check failed "
                "(no other heading source)"
            )
        else:
            chosen, why = None, "no heading source (no pose yaw, IMU orientation or GNSS positions)"
    else:
        chosen, why = requested, "heading_source option"
        avail = [k for k in ("pose", "imu") if k in yaws] + (["gnss_course"] if have_course else [])
        missing = requested not in yaws if requested in ("pose", "imu") else not have_course
        if missing:
            raise ValueError(
                f"heading_source = {requested!r}: no such heading in the recordings; "
                f"available: {avail or 'none'}"
            )
    out = base.copy()
    report: dict[str, Any] = {
        "requested": requested,
        "source": chosen,
        "reason": why,
        "stream": None,
        "checks": {k: c.to_dict() for k, c in checks.items()},
        "course_window_s": window,
        "gnss_sigma_h_m": sigma if gnss is not None else None,
        "reverse_driving_from": fwd_src,
        "yaw_rate_check": rate_check,
    }
    if chosen == "pose":
        out["yaw"] = yaws["pose"]
        report["stream"] = name["pose"]
    elif chosen == "imu":
        yaw = yaws["imu"]
        ref = next((c for c in imu_checks if c.passed), None)
        report["stream"] = name["imu"]
        report["offset_removed_deg"] = 0.0
        if ref is not None and abs(ref.offset_deg) > HEADING_OFFSET_MIN_DEG:
            yaw = yaw - math.radians(ref.offset_deg)
            report["offset_removed_deg"] = ref.offset_deg
            report["offset_against"] = ref.reference
        out["yaw"] = yaw
    elif chosen == "gnss_course":
        rate = _world_yaw_rate(base)
        if rate_check is not None and rate_check["passed"] is False:
            rate = None  # the IMU's z rate is not the yaw rate: hold the course instead
        out["yaw"] = fuse_course_and_rate(t, course, valid, rate)
        report["stream"] = name["gnss"]
        report["fusion"] = (
            f"course over {opt.gnss_course_window_s:g} s chords while faster than {COURSE_MIN_SPEED} m/s "
            f"({float(np.mean(valid)):.0%} of the time); "
            + (
                "IMU yaw rate integrated in between"
                if rate is not None
                else "held in between (no IMU rate, or it failed the yaw-rate check)"
            )
            + f", offset smoothed over {FUSION_WINDOW_S:g} s"
        )
    elif "yaw" in out:
        out = out.drop(columns="yaw")
    return out, report, warns


@dataclass(frozen=True)
class ImuFrames:
    """What :func:`mount_selected_imu` did to the selected IMU stream.

    Attributes:
        mount: the mount applied (None without an IMU stream).
        gravity: the gravity check (None without an IMU or without accelerations).
        warnings: the check's warning, if it failed.
    """

    mount: ImuMount | None
    gravity: GravityCheck | None
    warnings: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form for ``preprocess.json``."""
        return {
            "imu_mount": None if self.mount is None else self.mount.to_dict(),
            "gravity_check": None if self.gravity is None else self.gravity.to_dict(),
        }


def mount_selected_imu(
    roles: dict[str, Recording], all_recs: list[Recording], opt: Any
) -> tuple[dict[str, Recording], list[Recording], ImuFrames]:
    """Turn the selected IMU stream into body-frame columns and check it against gravity.

    Args:
        roles: the selected stream per role (``imu`` is replaced).
        all_recs: every stream read (the IMU recording is replaced there too).
        opt: preprocess options (``imu_mount_rpy_deg``, ``imu_mount_xyz_m``, ``imu_accel_sign``,
            ``body_frame``, ``gravity_tolerance_deg``).

    Returns:
        New roles, new list of recordings, and what was done.
    """
    imu = roles.get("imu")
    if imu is None:
        return roles, all_recs, ImuFrames(None, None, ())
    mount = imu_mount_for(imu, opt)
    new = mount_recording(imu, mount)
    roles = {**roles, "imu": new}
    all_recs = [new if r is imu else r for r in all_recs]
    gravity = gravity_check_for(new, mount, opt.gravity_tolerance_deg)
    warns = (
        ()
        if gravity is None or gravity.passed
        else (gravity.message(f"{imu.info.path}:{imu.info.stream}", mount),)
    )
    return roles, all_recs, ImuFrames(mount, gravity, warns)
