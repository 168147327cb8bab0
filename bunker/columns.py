"""The project's column dictionary: one name, unit and frame per signal.

Simulated signals (``signals.csv``), measured tables (``measured.csv``) and metrics all use these
names. Frames: ``W`` = world (right-handed, z up), ``B`` = body/IMU frame of the chassis (x forward,
y left, z up; REP-103), ``-`` = scalar. Angles follow the Z-Y-X (yaw, pitch, roll) convention in the
FLU body frame: yaw CCW positive seen from above (unwrapped), **pitch positive nose down** (rotation
about +y left; the paper's Fig 21 plots nose-up positive, i.e. ``-pitch``), roll positive right side
down. Positions are those of the reference point RP (docs/model.md §12.1).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Column:
    """One signal: name, SI unit, frame and meaning."""

    name: str
    unit: str
    frame: str
    description: str


_IMU_MEAN = (
    "simulated: the noise-free integrating IMU, the mean over the output interval ending at the row "
    "(docs/model.md §12.3)"
)

_COLUMNS = [
    Column("t", "s", "-", "time since the start of the simulation (or of the aligned recording)"),
    Column("x", "m", "W", "RP position, world x"),
    Column("y", "m", "W", "RP position, world y (authors' -z)"),
    Column("z", "m", "W", "RP position, world z (up)"),
    Column("roll", "rad", "W", "roll angle (Z-Y-X Euler), positive right side down"),
    Column("pitch", "rad", "W", "pitch angle (Z-Y-X Euler), positive nose down"),
    Column("yaw", "rad", "W", "yaw angle about world z, CCW positive, unwrapped"),
    Column("vx", "m/s", "W", "RP velocity, world x"),
    Column("vy", "m/s", "W", "RP velocity, world y"),
    Column("speed", "m/s", "W", "horizontal speed of RP, sqrt(vx^2 + vy^2)"),
    Column("v_forward", "m/s", "B", "RP velocity along the chassis x axis (signed)"),
    Column("yaw_rate", "rad/s", "W", "rate of the unwrapped yaw (chassis angular velocity about world z)"),
    Column("pitch_rate", "rad/s", "B", "chassis angular velocity about body y (positive nose down)"),
    Column("roll_rate", "rad/s", "B", "chassis angular velocity about body x"),
    Column("imu_ax", "m/s^2", "B", "IMU specific force along body x (forward), at RP: " + _IMU_MEAN),
    Column("imu_ay", "m/s^2", "B", "IMU specific force along body y (left), at RP: " + _IMU_MEAN),
    Column(
        "imu_az", "m/s^2", "B", "IMU specific force along body z (up), at RP; +9.81 at rest: " + _IMU_MEAN
    ),
    Column("imu_gx", "rad/s", "B", "IMU angular velocity about body x: " + _IMU_MEAN),
    Column("imu_gy", "rad/s", "B", "IMU angular velocity about body y: " + _IMU_MEAN),
    Column("imu_gz", "rad/s", "B", "IMU angular velocity about body z: " + _IMU_MEAN),
    Column(
        "sprocket_ref_right", "rad/s", "-", "right sprocket speed reference (motor input), positive forward"
    ),
    Column(
        "sprocket_ref_left", "rad/s", "-", "left sprocket speed reference (motor input), positive forward"
    ),
    Column("sprocket_right", "rad/s", "-", "right sprocket speed relative to the chassis, positive forward"),
    Column("sprocket_left", "rad/s", "-", "left sprocket speed relative to the chassis, positive forward"),
    Column(
        "sinkage_grouser13_left",
        "m",
        "-",
        "soil sinkage at the grouser points of element 13, left track (mean of patches)",
    ),
    Column(
        "sinkage_grouser13_right",
        "m",
        "-",
        "soil sinkage at the grouser points of element 13, right track (mean of patches)",
    ),
    # ground truth for estimators (issue 12): every run, batch or stepped, full or reduced model
    Column(
        "slip_left",
        "-",
        "B",
        "left track longitudinal slip ratio (v_k - v_g) / max(|v_k|, |v_g|): v_k = pitch radius x sprocket "
        "speed, v_g = ground speed of the track centre line along body x; positive driving, 0 below 1 mm/s",
    ),
    Column("slip_right", "-", "B", "right track longitudinal slip ratio (as slip_left)"),
    Column(
        "sideslip", "rad", "B", "chassis side-slip angle atan2(vy, vx) of RP's body velocity; 0 below 1 mm/s"
    ),
    Column(
        "icr_x",
        "m",
        "B",
        "x of the instantaneous centres of rotation (common to tracks and chassis), body frame from RP: "
        "-vy / wz; +-100 m (sign of -vy) when |wz| < 1e-6 rad/s, clipped to +-100 m",
    ),
    Column(
        "icr_y_left",
        "m",
        "B",
        "y of the left track's ICR (its ground contact at rest), body frame from RP: (vx - v_k) / wz; "
        "limits as icr_x",
    ),
    Column("icr_y_right", "m", "B", "y of the right track's ICR: (vx - v_k) / wz; limits as icr_x"),
    Column("icr_y_vehicle", "m", "B", "y of the chassis ICR: vx / wz; limits as icr_x"),
    *(
        Column(
            f"track_force_{side}_{axis}",
            "N",
            "B",
            f"total track-soil force on the {side} track along body {axis} (reduced model: an approximation, "
            "see bunker.reduced.run.track_soil_approximation)",
        )
        for side in ("left", "right")
        for axis in "xyz"
    ),
    Column(
        "sinkage_left",
        "m",
        "-",
        "mean sinkage of the left track's loaded elements (reduced model: the sensor element's, see "
        "bunker.reduced.run.track_soil_approximation)",
    ),
    Column("sinkage_right", "m", "-", "mean sinkage of the right track's loaded elements (as sinkage_left)"),
    Column("long_accel", "m/s^2", "B", "longitudinal acceleration (measured: derived; simulated: imu_ax)"),
    # measured only: a wheel/track controller's odometry (nav_msgs/Odometry twist), never the truth
    Column(
        "odom_v_forward",
        "m/s",
        "B",
        "measured only: forward velocity reported by the drive's odometry (Odometry twist.linear.x in its "
        "child frame); compare with the model's r (sprocket_right + sprocket_left) / 2",
    ),
    Column("odom_v_lateral", "m/s", "B", "measured only: lateral velocity of the odometry (twist.linear.y)"),
    Column(
        "odom_yaw_rate",
        "rad/s",
        "B",
        "measured only: yaw rate reported by the drive's odometry (Odometry twist.angular.z)",
    ),
]

COLUMNS: dict[str, Column] = {c.name: c for c in _COLUMNS}
"""All known columns by name."""

MEASURED_ONLY: tuple[str, ...] = ("long_accel", "odom_v_forward", "odom_v_lateral", "odom_yaw_rate")
"""Columns of ``measured.csv`` that ``signals.csv`` does not have."""

SIGNAL_COLUMNS: tuple[str, ...] = tuple(c.name for c in _COLUMNS if c.name not in MEASURED_ONLY)
"""Columns of ``signals.csv`` in order (the public interface of ``bunker simulate``)."""


def unit(name: str) -> str:
    """SI unit of a column; raises KeyError naming the valid columns."""
    try:
        return COLUMNS[name].unit
    except KeyError:
        raise KeyError(f"unknown column {name!r}; known columns: {', '.join(COLUMNS)}") from None
