"""Frames, units and the single conversion from the authors' model frames.

Project convention (every spec, signal and API):

* SI units; angles in radians unless a name ends in ``_deg``.
* World frame W: right-handed, **z up**, gravity ``(0, 0, -9.80665)`` m/s^2.
* Chassis frame C: **x forward**, **y left**, **z up**; origin at the attachment point of the **left**
  track suspension (the authors' chassis ``frame_a``). The right track plane is at ``y = -gauge``.
* Track element frame E: x along the track (direction of increasing element index), y = chassis y
  (lateral, left), z = inner normal (towards the rollers). On the lower run E is parallel to C.
* Rotations about the lateral axis: a positive sprocket speed about +y_C drives the vehicle forward.
* Yaw is the rotation about world +z (counter-clockwise seen from above is positive).

The authors' Modelica model uses a **y-up** world (horizontal plane x-z) and a chassis frame with x
forward, y up, z to the right. Parameter files transcribe their numbers verbatim in that frame (so
that every number can be checked against the authors' code); :func:`from_authors` converts them once, in
:mod:`bunker.spec`, and nothing downstream sees the authors' frame. The mapping keeps x and sends the
authors' -z to y and y to z: ``(x, y, z)_project = (x_a, -z_a, y_a)``. It is a proper rotation
(determinant +1), so it maps rotation matrices by conjugation and angular velocities like vectors.
"""

from __future__ import annotations

import numpy as np

G_N = 9.80665
"""Standard gravity [m/s^2] (Modelica.Constants.g_n, as in the authors' model)."""

GRAVITY_W = np.array([0.0, 0.0, -G_N])
"""Gravity vector in the project world frame [m/s^2]."""

M_AUTHORS = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Rotation taking authors' (y-up) components to project (z-up) components: v_p = M v_a."""


def from_authors(v: np.ndarray | list[float]) -> np.ndarray:
    """Convert a vector (or an array of vectors, last axis 3) from the authors' frame to the project frame."""
    a = np.asarray(v, dtype=float)
    if a.shape[-1] != 3:
        raise ValueError(f"from_authors expects 3-vectors, got shape {a.shape}")
    return a @ M_AUTHORS.T


def track_plane_point(x_fwd: float, y_up: float, lateral: float = 0.0) -> np.ndarray:
    """A point given in the authors' 2-D track-plane coordinates (x forward, y up) -> project C frame.

    Args:
        x_fwd: forward coordinate [m].
        y_up: upward coordinate [m].
        lateral: project y coordinate (left positive) of the track plane [m].
    """
    return np.array([x_fwd, lateral, y_up], dtype=float)


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float | np.ndarray) -> np.ndarray:
    """Rotation about y by a [rad]: (3, 3), or (..., 3, 3) for an array of angles."""
    c, s = np.cos(a), np.sin(a)
    if np.ndim(a) == 0:
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    out = np.zeros((*np.shape(a), 3, 3))
    out[..., 0, 0] = c
    out[..., 0, 2] = s
    out[..., 1, 1] = 1.0
    out[..., 2, 0] = -s
    out[..., 2, 2] = c
    return out


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_from_authors(b: float) -> float:
    """Authors' initial attitude angle b (rotation about their world +y) -> project yaw about +z [rad].

    The authors' +y is the project +z, so the angle is unchanged (CCW seen from above positive).
    """
    return float(b)


def element_rotation(yaw: float, theta_authors: float) -> np.ndarray:
    """World rotation of a track element from the chassis yaw and the authors' in-plane angle thZ.

    The authors write world_R_element = R_y(b) R_z(thZ) with their z = chassis right; in the
    project frame this is R_z(yaw) R_y(-thZ) (right -> left flips the sense of rotation).
    """
    return rot_z(yaw) @ rot_y(-theta_authors)


def cardan_xyz(R: np.ndarray) -> np.ndarray:
    """x-y-z Cardan (Tait-Bryan) angles (a1, a2, a3) with R = R_x(a1) R_y(a2) R_z(a3), principal values."""
    a2 = np.arcsin(np.clip(R[0, 2], -1.0, 1.0))
    a1 = np.arctan2(-R[1, 2], R[2, 2])
    a3 = np.arctan2(-R[0, 1], R[0, 0])
    return np.array([a1, a2, a3])


def yaw_pitch_roll(R: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X (yaw, pitch, roll) of a body rotation R = R_z(yaw) R_y(pitch) R_x(roll) [rad].

    Pitch is positive nose **down** in this right-handed z-up convention (rotation about +y_left).
    """
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(R[2, 1], R[2, 2]))
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    return yaw, pitch, roll
