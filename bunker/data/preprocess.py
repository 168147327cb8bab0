"""Measurement recordings -> ``measured.csv`` on the simulator's columns and time base.

:func:`preprocess` reads every source (:func:`bunker.data.detect.detect_source` picks the reader), and

1. **selects one stream per role**: ``pose`` (VICON Pose/PoseStamped/tf/Vicon CSV; Pose2D as a fallback),
   ``gnss`` (positions only when there is no pose stream), ``imu``, ``motors`` (sprocket speeds from
   BunkerStatus), ``cmd`` (cmd_vel, used for the motion onset only) and ``odom`` (``nav_msgs/Odometry``:
   its twist becomes ``odom_v_forward``, ``odom_v_lateral``, ``odom_yaw_rate``; odometry is never the
   pose unless ``pose_source`` names the topic, and a topic named ``*ground_truth*`` (the simulator's
   ``/ground_truth/odom``) is not odometry either). The first stream of a role in source order (topics
   alphabetically within a bag) wins unless ``pose_source``/``imu_source`` name one; the others are
   listed as ignored in ``preprocess.json``. The IMU is turned into the body frame (``imu_mount_*``
   options, else the bag's transforms) and checked against gravity (:mod:`bunker.data.frames`).
2. **aligns clocks**: the reference is the clock of the pose stream (else GNSS, IMU, motors, cmd).
   Streams of other clock domains (relative clocks of CSV files, or bags vs. a Vicon CSV) are shifted by
   ``clock_offsets[file name]`` when given, otherwise by the cross-correlation of the IMU yaw rate
   (``imu_gz``) with the pose yaw rate (:func:`bunker.data.sync.estimate_clock_offset`); a domain that
   can be related neither way is an error. Streams of the ``epoch`` domain are assumed synchronised.
3. **sets the time origin**: ``t = 0`` at the earliest first sample of the selected streams on the
   reference stream's clock, where the time base then starts (the reference's own first sample unless
   another stream starts before it: a bag of :mod:`bunker.data.bag_out` has its command on ``cmd`` at
   the run's t = 0, its first motion-capture frame at 1/120 s; the pose is NaN before it), or, with
   ``sim_onset_time`` set, so that the measured motion onset (:func:`bunker.data.sync.find_onset` on
   the sprocket speeds, command, speed or yaw rate, see ``onset_signal``) falls at ``sim_onset_time``
   (the onset of the simulation input); rows before ``t = 0`` are dropped (``trim_before_zero``).
4. **resamples** to ``rate_hz`` (50 Hz) at ``t = k / rate_hz``: linear interpolation after a box
   anti-alias average for faster sources; gaps up to ``max_gap_s`` (``max_gnss_gap_s`` for GNSS) are
   interpolated, longer ones are NaN; every gap is reported.
5. **chooses the heading** (``heading_source``) after checking the pose/IMU headings against the course
   over ground; failed checks are ``warnings`` in ``preprocess.json`` and on stderr (``strict_frames``:
   an error); the IMU's lever arm is removed from its specific force;
6. **aligns the frame** (with ``initial_pose``): rotates about z and translates positions and yaw so
   that the mean pose over the first ``initial_window_s`` matches ``initial_pose`` (x, y[, yaw]).
7. **derives** vx, vy, speed, v_forward, yaw_rate, pitch_rate, roll_rate, long_accel
   (:mod:`bunker.data.signals`, same definitions as the simulated columns); Savitzky-Golay derivative
   windows are ``savgol_window_s`` but span at least 5 samples of the source (0.5 s for a 10 Hz GNSS).

It writes ``out_dir/measured.csv`` (column ``t`` and the project columns the sources provide, in the
order of :mod:`bunker.columns`) and ``out_dir/preprocess.json`` (sources, rates, gaps, clock offsets,
onset, frame alignment, IMU frames and heading, warnings, derivations, options, and ``gnss_accuracy``:
fix types, sigma and the noise of the position-derived signals,
:func:`bunker.data.gnss_quality.stream_accuracy`). Both are written to
temporary files and renamed at the end, so a failure leaves no partial output.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from bunker.atomic import atomic_dir
from bunker.columns import COLUMNS
from bunker.data.detect import detect_source
from bunker.data.frames import HEADING_SOURCES, lever_arm_correction, mount_selected_imu, select_heading
from bunker.data.gnss_quality import (
    accuracy_summary,
    derivative_noise_gain,
    describe_accuracy,
    stream_accuracy,
)
from bunker.data.imu_csv import FRAMES, read_imu_csv
from bunker.data.nmea import read_nmea
from bunker.data.recording import Recording
from bunker.data.rosbag import BagOptions, read_bag
from bunker.data.signals import (
    DERIVATIVES,
    derivative,
    derive_signals,
    gap_reports,
    resample,
    savgol_samples,
    time_grid,
)
from bunker.data.sync import (
    apply_frame_alignment,
    estimate_clock_offset,
    find_onset,
    frame_alignment,
    initial_pose,
)
from bunker.data.vicon_csv import ROTATIONS, read_vicon_csv
from bunker.limits import MAX_PREPROCESS_RATE_HZ, check_time_base
from bunker.version import provenance
from bunker.yamlio import YamlError, read_yaml

ONSET_SIGNALS = ("auto", "sprocket", "cmd", "speed", "yaw_rate")
"""Signals :func:`preprocess` can find the motion onset on."""

DEFAULT_ONSET_THRESHOLDS = {"sprocket": 0.5, "cmd": 0.01, "speed": 0.05, "yaw_rate": 0.1}
"""Default onset thresholds: sprocket [rad/s], cmd [m/s or rad/s], speed [m/s], yaw_rate [rad/s]."""

ROLES = ("pose", "gnss", "imu", "motors", "cmd", "odom")
_SYNC_DT = 0.005

GROUND_TRUTH_NAMES = ("ground_truth", "groundtruth")
"""An Odometry topic whose name contains one of these is a ground truth, not the drive's odometry."""


@dataclass(frozen=True)
class PreprocessOptions:
    """Options of :func:`preprocess` (all optional; YAML keys have the same names).

    Attributes:
        rate_hz: output rate of the common time base [Hz].
        max_gap_s: longest gap of pose/IMU/motor data that is interpolated [s].
        max_gnss_gap_s: longest GNSS dropout that is interpolated [s].
        derivative: ``savgol`` (Savitzky-Golay) or ``central`` (central differences).
        savgol_window_s: Savitzky-Golay window [s] (rounded to an odd number of samples).
        savgol_polyorder: Savitzky-Golay polynomial order [-].
        pose_source: stream to use as the pose (topic, ``topic:child_frame`` or Vicon object name).
        imu_source: stream to use as the IMU (topic or IMU CSV file name).
        bag_topics: read only these bag topics (each must exist).
        tf_child_frame: child frame of /tf transforms that is the robot.
        tf_parent_frame: required parent frame of those transforms.
        vicon_object: object of a Vicon CSV export to read.
        vicon_rotation: meaning of RX, RY, RZ in Vicon CSV exports: ``euler_xyz`` or ``helical``.
        imu_frame: axes of IMU CSV logs (``FLU`` or ``FRD``); None: the sidecar's, else FLU.
        gear_ratio: motor revolutions per sprocket revolution for BunkerStatus rpm [-]; None skips them.
        motor_sign_right: sign making the right motor rpm positive forward [-].
        motor_sign_left: sign making the left motor rpm positive forward [-].
        motor_index_right: index of the right motor in BunkerStatus.motor_states [-].
        motor_index_left: index of the left motor in BunkerStatus.motor_states [-].
        gnss_origin: ENU origin (latitude [deg], longitude [deg], ellipsoidal height [m]); None: first fix.
        nmea_accept_quality: GGA fix qualities kept (4 RTK fixed, 5 RTK float) [-].
        nmea_strict: reject the whole NMEA file at the first bad sentence instead of counting it.
        pose_offset_body: position of the reference point RP relative to the tracked origin, in the body
            frame (x forward, y left, z up) [m].
        clock_offsets: seconds added to the clock of a source, by file name (or path as given) [s].
        sync_imu: estimate offsets of IMU clock domains by yaw-rate cross-correlation.
        min_sync_correlation: lowest acceptable peak correlation of that estimate [-].
        sim_onset_time: time of the motion onset in the simulation [s]; None puts t = 0 at the
            selected streams' first sample on the reference clock (module docstring, step 3).
        onset_signal: ``auto``, ``sprocket``, ``cmd``, ``speed`` or ``yaw_rate``.
        onset_threshold: threshold in the unit of the onset signal; None: :data:`DEFAULT_ONSET_THRESHOLDS`.
        onset_min_duration_s: how long the onset signal must stay above the threshold [s].
        trim_before_zero: drop rows with t < 0 after the onset alignment.
        initial_pose: simulation initial pose (x [m], y [m]) or (x [m], y [m], yaw [rad]) to align the
            measured frame to; None leaves the frame as measured.
        initial_window_s: averaging window for the measured initial pose [s].
        repair_time: sort streams whose times are not strictly increasing (a clock jumping back,
            repeated Vicon frames) and drop repeated times, reporting counts and the first jumps as
            ``time_repair`` of the stream in ``preprocess.json``; False (default) makes them an error.
        imu_mount_rpy_deg: roll, pitch, yaw of the IMU frame in the body frame, as a ROS static transform
            body -> IMU (``v_body = Rz(yaw) Ry(pitch) Rx(roll) v_imu``) [deg]; None: the recording's
            transform from ``body_frame`` to the IMU's ``frame_id`` (``/tf_static``, ``/tf``), else identity.
        imu_mount_xyz_m: IMU origin in the body frame (from RP, x forward, y left, z up) [m]; the lever
            arm is removed from the specific force; None: from the recording's transform, else zero.
        imu_accel_sign: -1 for IMU drivers that report the gravity vector (-9.81 on z at rest) instead of
            the specific force [-].
        body_frame: frame id of the body in the recording's tf tree (REP-105 ``base_link``).
        gravity_tolerance_deg: largest angle of the at-rest body-frame specific force from +z before
            a warning [deg] (:mod:`bunker.data.frames`).
        heading_source: ``auto``, ``imu``, ``pose`` or ``gnss_course``
            (:func:`bunker.data.frames.select_heading`).
        heading_spread_max_deg: largest spread of a heading against the course over ground (or the pose
            yaw) before a warning [deg].
        gnss_course_window_s: chord length of the course over ground [s].
        strict_frames: make a failed frame check (gravity, heading) an error instead of a warning.
    """

    rate_hz: float = 50.0
    max_gap_s: float = 0.1
    max_gnss_gap_s: float = 0.5
    derivative: str = "savgol"
    savgol_window_s: float = 0.2
    savgol_polyorder: int = 2
    pose_source: str | None = None
    imu_source: str | None = None
    bag_topics: tuple[str, ...] | None = None
    tf_child_frame: str | None = None
    tf_parent_frame: str | None = None
    vicon_object: str | None = None
    vicon_rotation: str = "euler_xyz"
    imu_frame: str | None = None
    gear_ratio: float | None = None
    motor_sign_right: float = 1.0
    motor_sign_left: float = -1.0
    motor_index_right: int = 0
    motor_index_left: int = 1
    gnss_origin: tuple[float, float, float] | None = None
    nmea_accept_quality: tuple[int, ...] = (4, 5)
    nmea_strict: bool = False
    pose_offset_body: tuple[float, float, float] = (0.0, 0.0, 0.0)
    clock_offsets: dict[str, float] = field(default_factory=dict)
    sync_imu: bool = True
    min_sync_correlation: float = 0.5
    sim_onset_time: float | None = None
    onset_signal: str = "auto"
    onset_threshold: float | None = None
    onset_min_duration_s: float = 0.1
    trim_before_zero: bool = True
    initial_pose: tuple[float, ...] | None = None
    initial_window_s: float = 0.2
    repair_time: bool = False
    imu_mount_rpy_deg: tuple[float, float, float] | None = None
    imu_mount_xyz_m: tuple[float, float, float] | None = None
    imu_accel_sign: float = 1.0
    body_frame: str = "base_link"
    gravity_tolerance_deg: float = 5.0
    heading_source: str = "auto"
    heading_spread_max_deg: float = 15.0
    gnss_course_window_s: float = 2.0
    strict_frames: bool = False

    def __post_init__(self) -> None:
        def bad(name: str, allowed: str) -> ValueError:
            return ValueError(f"option {name} = {getattr(self, name)!r} not allowed; {allowed}")

        for name in ("rate_hz", "savgol_window_s", "initial_window_s"):
            if not getattr(self, name) > 0:
                raise bad(name, "must be > 0")
        if not self.rate_hz <= MAX_PREPROCESS_RATE_HZ:  # bound before a grid is allocated
            raise bad("rate_hz", f"must be <= {MAX_PREPROCESS_RATE_HZ:g} Hz (bunker.limits)")
        for name in ("max_gap_s", "max_gnss_gap_s", "onset_min_duration_s"):
            if not getattr(self, name) >= 0:
                raise bad(name, "must be >= 0")
        if self.derivative not in DERIVATIVES:
            raise bad("derivative", f"allowed: {DERIVATIVES}")
        if self.vicon_rotation not in ROTATIONS:
            raise bad("vicon_rotation", f"allowed: {ROTATIONS}")
        if self.imu_frame is not None and self.imu_frame not in FRAMES:
            raise bad("imu_frame", f"allowed: {FRAMES} or null")
        if self.onset_signal not in ONSET_SIGNALS:
            raise bad("onset_signal", f"allowed: {ONSET_SIGNALS}")
        if self.onset_threshold is not None and not self.onset_threshold > 0:
            raise bad("onset_threshold", "must be > 0 or null")
        if self.initial_pose is not None and len(self.initial_pose) not in (2, 3):
            raise bad("initial_pose", "give [x, y] or [x, y, yaw]")
        if len(self.pose_offset_body) != 3:
            raise bad("pose_offset_body", "give [dx, dy, dz]")
        if self.gnss_origin is not None and len(self.gnss_origin) != 3:
            raise bad("gnss_origin", "give [lat_deg, lon_deg, h_m]")
        if self.savgol_polyorder < 1:
            raise bad("savgol_polyorder", "must be >= 1")
        if self.gear_ratio is not None and not self.gear_ratio > 0:
            raise bad("gear_ratio", "must be > 0 or null")
        for name in ("imu_mount_rpy_deg", "imu_mount_xyz_m"):
            v = getattr(self, name)
            if v is not None and (len(v) != 3 or not all(math.isfinite(x) for x in v)):
                raise bad(name, "give 3 finite numbers or null")
        if self.imu_accel_sign not in (1.0, -1.0):
            raise bad("imu_accel_sign", "must be 1 or -1")
        for name in ("gravity_tolerance_deg", "heading_spread_max_deg", "gnss_course_window_s"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise bad(name, "must be a finite number > 0")
        if self.heading_source not in HEADING_SOURCES:
            raise bad("heading_source", f"allowed: {HEADING_SOURCES}")
        if not self.body_frame:
            raise bad("body_frame", "give a frame id")

    def bag_options(self) -> BagOptions:
        """The :class:`BagOptions` these options imply."""
        return BagOptions(
            topics=self.bag_topics,
            tf_child_frame=self.tf_child_frame,
            tf_parent_frame=self.tf_parent_frame,
            gear_ratio=self.gear_ratio,
            motor_sign_right=self.motor_sign_right,
            motor_sign_left=self.motor_sign_left,
            motor_index_right=self.motor_index_right,
            motor_index_left=self.motor_index_left,
            gnss_origin=self.gnss_origin,
            repair_time=self.repair_time,
        )


# option name -> (type, allow None, tuple length or None)
_OPTION_TYPES: dict[str, tuple[type, bool, int | None]] = {
    "rate_hz": (float, False, None),
    "max_gap_s": (float, False, None),
    "max_gnss_gap_s": (float, False, None),
    "derivative": (str, False, None),
    "savgol_window_s": (float, False, None),
    "savgol_polyorder": (int, False, None),
    "pose_source": (str, True, None),
    "imu_source": (str, True, None),
    "bag_topics": (str, True, -1),
    "tf_child_frame": (str, True, None),
    "tf_parent_frame": (str, True, None),
    "vicon_object": (str, True, None),
    "vicon_rotation": (str, False, None),
    "imu_frame": (str, True, None),
    "gear_ratio": (float, True, None),
    "motor_sign_right": (float, False, None),
    "motor_sign_left": (float, False, None),
    "motor_index_right": (int, False, None),
    "motor_index_left": (int, False, None),
    "gnss_origin": (float, True, 3),
    "nmea_accept_quality": (int, False, -1),
    "nmea_strict": (bool, False, None),
    "pose_offset_body": (float, False, 3),
    "clock_offsets": (dict, False, None),
    "sync_imu": (bool, False, None),
    "min_sync_correlation": (float, False, None),
    "sim_onset_time": (float, True, None),
    "onset_signal": (str, False, None),
    "onset_threshold": (float, True, None),
    "onset_min_duration_s": (float, False, None),
    "trim_before_zero": (bool, False, None),
    "initial_pose": (float, True, -1),
    "initial_window_s": (float, False, None),
    "repair_time": (bool, False, None),
    "imu_mount_rpy_deg": (float, True, 3),
    "imu_mount_xyz_m": (float, True, 3),
    "imu_accel_sign": (float, False, None),
    "body_frame": (str, False, None),
    "gravity_tolerance_deg": (float, False, None),
    "heading_source": (str, False, None),
    "heading_spread_max_deg": (float, False, None),
    "gnss_course_window_s": (float, False, None),
    "strict_frames": (bool, False, None),
}
assert set(_OPTION_TYPES) == {f.name for f in fields(PreprocessOptions)}


def _scalar(where: str, key: str, v: Any, typ: type) -> Any:
    if typ is bool:
        if not isinstance(v, bool):
            raise ValueError(f"{where}: option {key} = {v!r} must be true or false")
        return v
    if typ in (int, float):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (typ is int and not isinstance(v, int)):
            raise ValueError(
                f"{where}: option {key} = {v!r} must be {'an integer' if typ is int else 'a number'}"
            )
        return typ(v)
    if not isinstance(v, str):
        raise ValueError(f"{where}: option {key} = {v!r} must be a string")
    return v


def options_from_dict(doc: dict[str, Any], where: str = "options") -> PreprocessOptions:
    """Validate a mapping of options (e.g. parsed YAML) and build :class:`PreprocessOptions`.

    Raises:
        ValueError: unknown key (listing the allowed ones), wrong type or value; the message names
            ``where`` (the file), the key and the value.
    """
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: expected a mapping of options, got {type(doc).__name__}")
    unknown = sorted(set(doc) - set(_OPTION_TYPES))
    if unknown:
        raise ValueError(f"{where}: unknown option(s) {unknown}; allowed: {sorted(_OPTION_TYPES)}")
    kw: dict[str, Any] = {}
    for key, v in doc.items():
        typ, nullable, length = _OPTION_TYPES[key]
        if v is None:
            if not nullable:
                raise ValueError(f"{where}: option {key} must not be null")
            kw[key] = None
        elif typ is dict:
            if not isinstance(v, dict):
                raise ValueError(f"{where}: option {key} must map file names to seconds, got {v!r}")
            kw[key] = {str(k): _scalar(where, f"{key}[{k}]", x, float) for k, x in v.items()}
        elif length is not None:
            if not isinstance(v, (list, tuple)) or (length > 0 and len(v) != length):
                n = f"{length} " if length > 0 else ""
                raise ValueError(f"{where}: option {key} = {v!r} must be a list of {n}values")
            kw[key] = tuple(_scalar(where, key, x, typ) for x in v)
        else:
            kw[key] = _scalar(where, key, v, typ)
    try:
        return PreprocessOptions(**kw)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def load_options(path: Path | str) -> PreprocessOptions:
    """Read :class:`PreprocessOptions` from a YAML file (an empty file gives the defaults).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: invalid YAML, unknown keys or bad values (naming the file and key).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"preprocess config not found: {path}")
    try:
        doc = read_yaml(path) or {}
    except YamlError as exc:
        raise ValueError(str(exc)) from None
    return options_from_dict(doc, where=str(path))


# ---------------------------------------------------------------------------------------------- reading


def read_source(
    path: Path | str, options: PreprocessOptions | None = None
) -> tuple[list[Recording], list[str]]:
    """Read one recording with the reader its format needs.

    Returns:
        The recordings read and notes on streams that were skipped.

    Raises:
        FileNotFoundError, KeyError, ValueError: from detection and the readers (naming the file).
    """
    opt = options or PreprocessOptions()
    det = detect_source(path)
    if det.format.startswith("rosbag"):
        contents = read_bag(path, opt.bag_options())
        return list(contents.recordings), list(contents.skipped)
    if det.format == "vicon_csv":
        rec = read_vicon_csv(
            path, object_name=opt.vicon_object, rotation=opt.vicon_rotation, repair_time=opt.repair_time
        )
        return [rec], []
    if det.format == "nmea":
        rec = read_nmea(
            path,
            origin=opt.gnss_origin,
            accept_quality=opt.nmea_accept_quality,
            strict=opt.nmea_strict,
            repair_time=opt.repair_time,
        )
        return [rec], []
    if det.format == "imu_csv":
        return [read_imu_csv(path, frame=opt.imu_frame, repair_time=opt.repair_time)], []
    raise AssertionError(det.format)


# -------------------------------------------------------------------------------------------- selection


def _select(recs: list[Recording], opt: PreprocessOptions) -> tuple[dict[str, Recording], list[str]]:
    notes: list[str] = []
    roles: dict[str, Recording] = {}

    def pick(role: str, cands: list[Recording], wanted: str | None, option: str) -> None:
        if wanted is not None:
            hits = [r for r in cands if wanted in (r.info.stream, Path(r.info.path).name, r.info.path)]
            if not hits:
                raise KeyError(
                    f"{option} = {wanted!r} matches no {role} stream; {role} streams: "
                    f"{[f'{r.info.path}:{r.info.stream}' for r in cands] or 'none'}"
                )
            cands = hits + [r for r in cands if r not in hits]
        if cands:
            roles[role] = cands[0]
            notes.extend(f"{role}: ignored {r.info.path}:{r.info.stream}" for r in cands[1:])

    full = [r for r in recs if r.info.kind == "pose"]
    planar = [r for r in recs if r.info.kind == "pose2d"]
    odom = [r for r in recs if r.info.kind == "odom"]
    named = [r for r in odom if opt.pose_source in (r.info.stream, r.info.path)]  # odometry as truth
    pick("pose", named + full + planar, opt.pose_source, "pose_source")
    gnss = [r for r in recs if r.info.kind == "gnss"]
    if "pose" in roles and gnss:
        notes.extend(
            f"gnss: {r.info.path}:{r.info.stream} not used for positions (a pose stream exists)" for r in gnss
        )
    else:
        pick("gnss", gnss, None, "")
    pick("imu", [r for r in recs if r.info.kind == "imu"], opt.imu_source, "imu_source")
    pick("motors", [r for r in recs if r.info.kind == "motors"], None, "")
    pick("cmd", [r for r in recs if r.info.kind == "cmd"], None, "")
    truth = [
        r for r in odom if r not in named and any(k in r.info.stream.lower() for k in GROUND_TRUTH_NAMES)
    ]
    notes.extend(
        f"odom: {r.info.path}:{r.info.stream} not used: named as ground truth "
        "(set pose_source to use it as the pose)"
        for r in truth
    )
    pick("odom", [r for r in odom if r not in named and r not in truth], None, "")
    return roles, notes


# ------------------------------------------------------------------------------------------ clock sync


def _offset_for(rec: Recording, offsets: dict[str, float]) -> float | None:
    for key in (rec.info.path, Path(rec.info.path).name, str(Path(rec.info.path))):
        if key in offsets:
            return offsets[key]
    return None


def _pose_yaw_rate(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    t = rec.table["t"].to_numpy(float)
    tg = np.arange(t[0], t[-1], _SYNC_DT)
    yaw = resample(t, {"yaw": rec.table["yaw"].to_numpy(float)}, tg, max_gap=0.5)["yaw"]
    n = savgol_samples(0.1, _SYNC_DT, 2)
    return tg, derivative(yaw, _SYNC_DT, window=n)


def _align_clocks(
    roles: dict[str, Recording], all_recs: list[Recording], opt: PreprocessOptions
) -> tuple[str, dict[str, float], list[dict[str, Any]]]:
    ref_role = next(r for r in ROLES if r in roles)
    ref = roles[ref_role]
    ref_domain = ref.info.clock_domain
    domains = sorted({r.info.clock_domain for r in roles.values()})
    shifts: dict[str, float] = {ref_domain: 0.0}
    report: list[dict[str, Any]] = []
    given_ref = _offset_for(ref, opt.clock_offsets)
    if given_ref is not None:
        shifts[ref_domain] = given_ref
        report.append({"domain": ref_domain, "offset_s": given_ref, "method": "clock_offsets (reference)"})
    for dom in domains:
        if dom == ref_domain:
            continue
        members = [r for r in all_recs if r.info.clock_domain == dom]
        given = {_offset_for(r, opt.clock_offsets) for r in members} - {None}
        files = sorted({r.info.path for r in members})
        if len(given) > 1:
            raise ValueError(
                f"clock_offsets: different offsets {sorted(given)} for files {files} of one clock"
            )
        if given:
            off = float(given.pop())
            shifts[dom] = off
            report.append({"domain": dom, "files": files, "offset_s": off, "method": "clock_offsets"})
            continue
        imus = [r for r in members if r.info.kind == "imu" and "imu_gz" in r.table]
        if roles.get("imu") in imus:
            imus.remove(roles["imu"])
            imus.insert(0, roles["imu"])
        if opt.sync_imu and imus and ref_role == "pose" and "yaw" in ref.table:
            imu = imus[0]
            t_ref, w_ref = _pose_yaw_rate(ref)
            est = estimate_clock_offset(
                t_ref + shifts[ref_domain],
                w_ref,
                imu.table["t"].to_numpy(float),
                imu.table["imu_gz"].to_numpy(float),
                dt=_SYNC_DT,
            )
            if est.correlation < opt.min_sync_correlation:
                raise ValueError(
                    f"clock sync of {imu.info.path}:{imu.info.stream} to {ref.info.path}:{ref.info.stream} "
                    f"by yaw-rate cross-correlation is unreliable (peak correlation {est.correlation:.3f} < "
                    f"min_sync_correlation {opt.min_sync_correlation}); set clock_offsets for {files}"
                )
            shifts[dom] = est.offset
            report.append(
                {
                    "domain": dom,
                    "files": files,
                    "offset_s": est.offset,
                    "method": "cross-correlation of IMU imu_gz with the pose yaw rate",
                    "correlation": est.correlation,
                    "overlap_s": est.overlap,
                }
            )
            continue
        raise ValueError(
            f"cannot relate the clock of {files} ({dom}) to the reference clock of {ref.info.path} "
            f"({ref_domain}); set clock_offsets: {{{Path(files[0]).name!r}: seconds}} in the config"
        )
    return ref_role, shifts, report


# ------------------------------------------------------------------------------------------ resampling


def _shifted(rec: Recording, shifts: dict[str, float]) -> np.ndarray:
    return rec.table["t"].to_numpy(float) + shifts[rec.info.clock_domain]


def _with_body_offset(table: pd.DataFrame, offset: tuple[float, float, float]) -> pd.DataFrame:
    if not any(offset):
        return table
    yaw = table["yaw"].to_numpy(float) if "yaw" in table else np.zeros(len(table))
    pitch = table["pitch"].to_numpy(float) if "pitch" in table else np.zeros(len(table))
    roll = table["roll"].to_numpy(float) if "roll" in table else np.zeros(len(table))
    ok = np.isfinite(yaw) & np.isfinite(pitch) & np.isfinite(roll)
    d = np.zeros((len(table), 3))
    if ok.any():
        rot = Rotation.from_euler("ZYX", np.column_stack([yaw[ok], pitch[ok], roll[ok]]))
        d[ok] = rot.apply(np.asarray(offset, float))
    d[~ok] = np.nan
    out = table.copy()
    for i, c in enumerate(("x", "y", "z")):
        if c in out:
            out[c] = out[c].to_numpy(float) + d[:, i]
    return out


def _base_table(
    roles: dict[str, Recording], shifts: dict[str, float], t_grid_ref: np.ndarray, opt: PreprocessOptions
) -> tuple[pd.DataFrame, dict[str, str], dict[str, float | None]]:
    dt = 1.0 / opt.rate_hz
    cols: dict[str, np.ndarray] = {}
    origin: dict[str, str] = {}
    rates: dict[str, float | None] = {}

    def take(role: str, names: list[str], max_gap: float, table: pd.DataFrame | None = None) -> None:
        rec = roles[role]
        tab = rec.table if table is None else table
        names = [n for n in names if n in tab and n not in cols]
        if not names:
            return
        res = resample(
            _shifted(rec, shifts),
            {n: tab[n].to_numpy(float) for n in names},
            t_grid_ref,
            max_gap=max_gap,
            antialias=dt,
        )
        for n in names:
            cols[n] = res[n]
            origin[n] = f"{role}: {rec.info.path}:{rec.info.stream}"
            rates[n] = rec.info.rate_hz

    if "pose" in roles:
        take(
            "pose",
            ["x", "y", "z", "roll", "pitch", "yaw"],
            opt.max_gap_s,
            _with_body_offset(roles["pose"].table, opt.pose_offset_body),
        )
    if "gnss" in roles:
        take("gnss", ["x", "y", "z"], opt.max_gnss_gap_s)
    if "imu" in roles:
        take(
            "imu",
            ["imu_ax", "imu_ay", "imu_az", "imu_gx", "imu_gy", "imu_gz", "roll", "pitch", "yaw"],
            opt.max_gap_s,
        )
    if "motors" in roles:
        take("motors", ["sprocket_right", "sprocket_left"], opt.max_gap_s)
    if "cmd" in roles:
        take("cmd", ["cmd_v", "cmd_omega"], opt.max_gap_s)
    if "odom" in roles:
        take("odom", ["odom_v_forward", "odom_v_lateral", "odom_yaw_rate"], opt.max_gap_s)
    df = pd.DataFrame({"t": t_grid_ref, **cols})
    return df, origin, rates


MIN_SOURCE_SAMPLES_PER_WINDOW = 5
"""A derivative window spans at least this many samples of the source (e.g. 0.5 s for a 10 Hz GNSS)."""


def _derive(
    df: pd.DataFrame, opt: PreprocessOptions, rates: dict[str, float | None], heading: dict[str, Any]
) -> tuple[pd.DataFrame, dict[str, str]]:
    dt = 1.0 / opt.rate_hz
    window = savgol_samples(opt.savgol_window_s, dt, opt.savgol_polyorder)
    windows = {}
    for col, rate in rates.items():
        w_s = max(opt.savgol_window_s, MIN_SOURCE_SAMPLES_PER_WINDOW / rate) if rate else opt.savgol_window_s
        windows[col] = savgol_samples(w_s, dt, opt.savgol_polyorder)
    return derive_signals(
        df,
        dt,
        method=opt.derivative,
        window=window,
        polyorder=opt.savgol_polyorder,
        windows=windows,
        yaw_rate_from_imu=heading["source"] == "gnss_course",  # the fused heading's rate is the IMU's
    )


def _onset(df: pd.DataFrame, opt: PreprocessOptions) -> dict[str, Any]:
    t = df["t"].to_numpy(float)
    available = {
        "sprocket": [c for c in ("sprocket_right", "sprocket_left") if c in df],
        "cmd": [c for c in ("cmd_v", "cmd_omega") if c in df],
        "speed": ["speed"] if "speed" in df else [],
        "yaw_rate": ["yaw_rate"] if "yaw_rate" in df else [],
    }
    if opt.onset_signal == "auto":
        name = next((k for k in ("sprocket", "cmd", "speed", "yaw_rate") if available[k]), None)
        if name is None:
            raise ValueError("sim_onset_time is set but no source provides a motion signal for the onset")
    else:
        name = opt.onset_signal
        if not available[name]:
            have = [k for k, v in available.items() if v]
            raise ValueError(f"onset_signal {name!r}: no source provides it; available: {have}")
    sig = np.fmax.reduce(np.abs(df[available[name]].to_numpy(float)), axis=1)
    thr = opt.onset_threshold if opt.onset_threshold is not None else DEFAULT_ONSET_THRESHOLDS[name]
    try:
        t_on = find_onset(t, sig, thr, min_duration=opt.onset_min_duration_s)
    except ValueError as exc:
        raise ValueError(f"onset_signal {name!r} ({', '.join(available[name])}): {exc}") from None
    return {"signal": name, "columns": available[name], "threshold": thr, "t_onset_reference_clock": t_on}


def _gnss_accuracy(
    roles: dict[str, Recording],
    recs: list[Recording],
    origin: dict[str, str],
    derivations: dict[str, str],
    keep: list[str],
    opt: PreprocessOptions,
) -> dict[str, Any] | None:
    """``gnss_accuracy`` of preprocess.json: the GNSS stream used (else the first read), the columns its
    positions give and their noise (:func:`bunker.data.gnss_quality.stream_accuracy`); None without GNSS."""
    rec = roles.get("gnss") or next((r for r in recs if r.info.kind == "gnss"), None)
    if rec is None or "gnss_sigma_h_m" not in rec.table:
        return None
    used: list[str] = []
    if rec is roles.get("gnss") and any(origin.get(c, "").startswith("gnss:") for c in ("x", "y")):
        used = [c for c in ("x", "y", "vx", "vy", "speed", "v_forward") if c in keep]
        if "long_accel" in keep and "v_forward" in derivations.get("long_accel", ""):
            used.append("long_accel")
    rate, dt = rec.info.rate_hz, 1.0 / opt.rate_hz
    gain = None
    if rate:  # the window of _derive for a column from this stream
        w = savgol_samples(
            max(opt.savgol_window_s, MIN_SOURCE_SAMPLES_PER_WINDOW / rate), dt, opt.savgol_polyorder
        )
        gain = derivative_noise_gain(
            rate, dt, method=opt.derivative, window=w, polyorder=opt.savgol_polyorder
        )
    out = stream_accuracy(rec.table, rate, used, gain)
    return {"stream": f"{rec.info.path}:{rec.info.stream}", **out}


# ---------------------------------------------------------------------------------------------- writing


def _atomic_write(out_dir: Path, files: dict[str, str]) -> None:
    """Write ``{name: text}`` into ``out_dir`` as one set (:func:`bunker.atomic.atomic_dir`)."""
    with atomic_dir(out_dir) as tmp:
        for name, text in files.items():
            (tmp / name).write_text(text, encoding="utf-8", newline="")


def _true_runs(table: pd.DataFrame, col: str) -> list[tuple[float, float]]:
    """(first, last) sample times of the runs where a boolean column is True."""
    m = table[col].to_numpy(bool)
    t = table["t"].to_numpy(float)
    d = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    return [
        (float(t[a]), float(t[b - 1]))
        for a, b in zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0], strict=True)
    ]


def _jsonable(o: Any) -> Any:
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.floating, float)):
        return None if not math.isfinite(float(o)) else float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, Path):
        return str(o)
    return o


def _align_initial_pose(base: pd.DataFrame, opt: PreprocessOptions) -> tuple[pd.DataFrame, dict | None]:
    """Rotate/translate x, y, yaw so that the initial pose matches ``opt.initial_pose`` (if set)."""
    if opt.initial_pose is None:
        return base, None
    if "x" not in base or "y" not in base:
        raise ValueError("initial_pose is set but no source provides x, y")
    p = opt.initial_pose
    target = (p[0], p[1], p[2] if len(p) == 3 else None)
    x, y = base["x"].to_numpy(float), base["y"].to_numpy(float)
    yaw = base["yaw"].to_numpy(float) if "yaw" in base else None
    init = initial_pose(base["t"].to_numpy(float), x, y, yaw, opt.initial_window_s)
    if target[2] is None:
        init = (init[0], init[1], None)
    fa = frame_alignment(init, target)
    x2, y2, yaw2 = apply_frame_alignment(fa, x, y, yaw)
    out = base.copy()
    out["x"], out["y"] = x2, y2
    if yaw2 is not None:
        out["yaw"] = yaw2
    return out, fa.to_dict() | {"window_s": opt.initial_window_s}


def _stream_report(
    rec: Recording,
    roles: dict[str, Recording],
    shifts: dict[str, float],
    t0_ref: float,
    opt: PreprocessOptions,
) -> dict[str, Any]:
    """A stream's description for preprocess.json, times on the output time base where known."""
    role = next((k for k, v in roles.items() if v is rec), None)
    shift = shifts.get(rec.info.clock_domain)
    d = rec.info.to_dict()
    d["role"] = role or "ignored"
    d["clock_shift_s"] = shift
    if shift is None:
        return d
    k = shift - t0_ref
    max_gap = opt.max_gnss_gap_s if rec.info.kind == "gnss" else opt.max_gap_s
    d["gaps"] = [g.to_dict() for g in gap_reports([(g.start + k, g.end + k) for g in rec.info.gaps], max_gap)]
    d["gap_times"] = "s on the output time base"
    d["t_start"], d["t_end"] = rec.info.t_start + k, rec.info.t_end + k
    if "gnss_sigma_h_m" in rec.table:
        d["accuracy"] = accuracy_summary(rec.table)
    if "rtk_float" in rec.table:
        d["rtk_float_intervals"] = [[a + k, b + k] for a, b in _true_runs(rec.table, "rtk_float")]
    return d


# ------------------------------------------------------------------------------------------- top level


def preprocess(
    sources: list[Path],
    out_dir: Path,
    options: PreprocessOptions | None = None,
    *,
    warn: IO[str] | None = None,
) -> dict[str, Any]:
    """Read, align, merge and resample measurement recordings; write measured.csv and preprocess.json.

    Args:
        sources: recordings (bags, Vicon CSV, NMEA logs, IMU CSV); see the module docstring.
        out_dir: output directory (created if needed).
        options: see :class:`PreprocessOptions`; None uses the defaults.
        warn: stream for the warnings of the frame checks (also in ``preprocess.json``'s ``warnings``);
            None: stderr.

    Returns:
        The content of ``preprocess.json``.

    Raises:
        FileNotFoundError: a source does not exist.
        KeyError: a requested topic, tf frame, object or stream does not exist.
        ValueError: unreadable or inconsistent inputs (naming file, field/topic and value). Nothing is
            written on failure.
    """
    opt = options or PreprocessOptions()
    if not sources:
        raise ValueError("preprocess: no source given")
    out_dir = Path(out_dir)
    all_recs: list[Recording] = []
    skipped: list[str] = []
    detected = []
    for src in sources:
        src = Path(src)
        recs, notes = read_source(src, opt)
        all_recs.extend(recs)
        skipped.extend(notes)
        detected.append(
            {"path": str(src), "format": recs[0].info.format, "streams": [r.info.stream for r in recs]}
        )

    unmatched = [
        k for k in opt.clock_offsets if not any(_offset_for(r, {k: 0.0}) is not None for r in all_recs)
    ]
    if unmatched:
        names = sorted({Path(r.info.path).name for r in all_recs})
        raise KeyError(f"clock_offsets: key(s) {unmatched} match no source; source file names: {names}")
    roles, sel_notes = _select(all_recs, opt)
    if not roles:
        raise ValueError(f"preprocess: no usable stream in {[str(s) for s in sources]}")
    roles, all_recs, imu_frames = mount_selected_imu(roles, all_recs, opt)
    ref_role, shifts, clock_report = _align_clocks(roles, all_recs, opt)
    ref = roles[ref_role]
    dt = 1.0 / opt.rate_hz
    ref_t = _shifted(ref, shifts)
    t_lo, t_hi = float(ref_t[0]), float(ref_t[-1])
    check_time_base(t_hi - t_lo, opt.rate_hz, f"preprocess {[str(s) for s in sources]}")

    onset = None
    if opt.sim_onset_time is None:  # t = t_ref - t0_ref: the selected streams' start on the reference clock
        same = [r for r in roles.values() if r.info.clock_domain == ref.info.clock_domain and len(r.table)]
        t0_ref = t_lo = min([t_lo, *(float(_shifted(r, shifts)[0]) for r in same)])
    else:
        pre_grid = t_lo + time_grid(0.0, t_hi - t_lo, dt)
        pre_base, _, pre_rates = _base_table(roles, shifts, pre_grid, opt)
        pre_base, pre_heading, _ = select_heading(
            pre_base, roles, all_recs, shifts, pre_grid, opt, imu_frames.gravity
        )
        pre, _ = _derive(pre_base, opt, pre_rates, pre_heading)
        onset = _onset(pre, opt)
        onset["sim_onset_time"] = opt.sim_onset_time
        t0_ref = onset["t_onset_reference_clock"] - opt.sim_onset_time
    tau_lo, tau_hi = t_lo - t0_ref, t_hi - t0_ref
    if opt.trim_before_zero:
        tau_lo = max(tau_lo, 0.0)
    if tau_hi < tau_lo:
        raise ValueError(f"preprocess: no data at t >= 0 (recording ends at t = {tau_hi:.3f} s)")
    tau = time_grid(tau_lo, tau_hi, dt)
    if tau.size < 2:
        raise ValueError(f"preprocess: fewer than 2 samples on the time base [{tau_lo:.3f}, {tau_hi:.3f}] s")
    base, origin, rates = _base_table(roles, shifts, tau + t0_ref, opt)
    base["t"] = tau
    if imu_frames.mount is not None:
        window = savgol_samples(opt.savgol_window_s, dt, opt.savgol_polyorder)
        base = lever_arm_correction(base, imu_frames.mount.xyz_m, dt, window, opt.savgol_polyorder)
    base, heading, heading_warnings = select_heading(
        base, roles, all_recs, shifts, tau + t0_ref, opt, imu_frames.gravity
    )
    if heading["stream"] is not None:
        origin["yaw"] = f"heading {heading['source']}: {heading['stream']}"
    frame_warnings = [*imu_frames.warnings, *heading_warnings]
    if opt.strict_frames and frame_warnings:
        raise ValueError("strict_frames: " + "; ".join(frame_warnings))
    for w in frame_warnings:
        print(f"warning: {w}", file=warn if warn is not None else sys.stderr, flush=True)

    base, fa_report = _align_initial_pose(base, opt)

    table, derivations = _derive(base, opt, rates, heading)
    keep = [c for c in COLUMNS if c in table and c != "t" and np.isfinite(table[c].to_numpy(float)).any()]
    measured = table[["t", *keep]]
    empty = [c for c in COLUMNS if c in table and c != "t" and c not in keep]

    streams = [_stream_report(rec, roles, shifts, t0_ref, opt) for rec in all_recs]
    summary: dict[str, Any] = {
        "format": "bunker-preprocess/1",
        "bunker": provenance(),  # version, git commit and dirty flag of the code that wrote it
        "sources": detected,
        "streams": streams,
        "selection": {k: f"{v.info.path}:{v.info.stream}" for k, v in roles.items()},
        "skipped": skipped + sel_notes,
        "clock": {
            "reference": f"{ref.info.path}:{ref.info.stream}",
            "reference_domain": ref.info.clock_domain,
            "offsets": clock_report,
            "t0_reference_clock": t0_ref,
        },
        "onset": onset,
        "time_base": {
            "rate_hz": opt.rate_hz,
            "dt": dt,
            "n": len(measured),
            "t_start": float(tau[0]) if len(tau) else None,
            "t_end": float(tau[-1]) if len(tau) else None,
            "resampling": "linear after a box anti-alias mean of width dt for faster sources",
        },
        "frame_alignment": fa_report,
        "frames": {**imu_frames.to_dict(), "heading": heading},
        "warnings": frame_warnings,
        "columns": [
            {
                "name": c,
                "unit": COLUMNS[c].unit,
                "frame": COLUMNS[c].frame,
                "source": origin.get(c, derivations.get(c, "")),
                "nan_fraction": float(np.mean(~np.isfinite(measured[c].to_numpy(float)))),
            }
            for c in keep
        ],
        "derivations": {c: v for c, v in derivations.items() if c in keep},
        "all_nan_columns_dropped": empty,
        "gnss_accuracy": _gnss_accuracy(roles, all_recs, origin, derivations, keep, opt),
        "options": asdict(opt),
    }
    summary = _jsonable(summary)
    csv_text = measured.to_csv(index=False, float_format="%.10g", na_rep="")
    _atomic_write(
        out_dir, {"measured.csv": csv_text, "preprocess.json": json.dumps(summary, indent=2) + "\n"}
    )
    return summary


def preprocess_cli(args: argparse.Namespace) -> int:
    """``bunker preprocess --source FILE [--source FILE ...] --out DIR [--config YAML]``.

    Args:
        args: namespace with ``source`` (list of str), ``out`` (str) and ``config`` (str or None).

    Returns:
        0 on success (errors propagate as ValueError/FileNotFoundError/KeyError).
    """
    options = load_options(args.config) if getattr(args, "config", None) else None
    summary = preprocess([Path(s) for s in args.source], Path(args.out), options)
    cols = ", ".join(c["name"] for c in summary["columns"])
    print(f"wrote {Path(args.out) / 'measured.csv'} ({summary['time_base']['n']} rows: t, {cols})")
    if summary.get("gnss_accuracy"):
        print(f"GNSS accuracy: {describe_accuracy(summary)} (preprocess.json gnss_accuracy)")
    return 0


__all__ = [
    "DEFAULT_ONSET_THRESHOLDS",
    "ONSET_SIGNALS",
    "PreprocessOptions",
    "load_options",
    "options_from_dict",
    "preprocess",
    "preprocess_cli",
    "read_source",
]
