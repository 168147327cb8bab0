"""Synthetic inputs for the visualisation tests: a vehicle driving a circle with moving tracks."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pandas as pd
from published_data import published_dir

from bunker.columns import SIGNAL_COLUMNS
from bunker.viz.scene import SceneTrajectory, TerrainSurface

ELEMENT_SIZE = (0.027835, 0.15, 0.012)
GAUGE = 0.55  # lateral distance between the track planes [m] (test value only)
YAW_RATE = 0.3  # [rad/s]
SPEED = 0.8  # [m/s]


def quat_z(a: np.ndarray) -> np.ndarray:
    """(..., 4) xyzw quaternions of rotations by ``a`` about z."""
    a = np.asarray(a, dtype=float)
    return np.stack([0 * a, 0 * a, np.sin(a / 2), np.cos(a / 2)], axis=-1)


def quat_y(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    return np.stack([0 * a, np.sin(a / 2), 0 * a, np.cos(a / 2)], axis=-1)


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product p * q of xyzw quaternions (broadcasting)."""
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz,
        ],
        axis=-1,
    )


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by quaternions q (..., 4)."""
    u, w = q[..., :3], q[..., 3:4]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def make_scene(
    n_t: int = 50,
    n_el: int = 80,
    dt: float = 0.02,
    mesh: Path | None = None,
    terrain: TerrainSurface | None = None,
) -> SceneTrajectory:
    t = np.arange(n_t) * dt
    yaw = YAW_RATE * t
    radius = SPEED / YAW_RATE
    chassis_pos = np.stack([radius * np.sin(yaw), radius * (1 - np.cos(yaw)), np.full(n_t, 0.19)], axis=1)
    chassis_q = quat_z(yaw)
    # Elements on a stadium loop in the chassis x-z plane, circulating at the track speed.
    length, r_end = 0.7, 0.1
    perimeter = 2 * length + 2 * np.pi * r_end
    s = (np.arange(n_el)[None, :] * perimeter / n_el + SPEED * t[:, None]) % perimeter

    def loop(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.where(s < length, -length / 2 + s, 0.0)
        z = np.where(s < length, -r_end, 0.0)
        ang = np.zeros_like(s)
        on_front = (s >= length) & (s < length + np.pi * r_end)
        phi = (s - length) / r_end
        x = np.where(on_front, length / 2 + r_end * np.sin(phi), x)
        z = np.where(on_front, -r_end * np.cos(phi), z)
        ang = np.where(on_front, -phi, ang)
        on_top = (s >= length + np.pi * r_end) & (s < 2 * length + np.pi * r_end)
        x = np.where(on_top, length / 2 - (s - length - np.pi * r_end), x)
        z = np.where(on_top, r_end, z)
        ang = np.where(on_top, -np.pi, ang)
        on_back = s >= 2 * length + np.pi * r_end
        phi = (s - 2 * length - np.pi * r_end) / r_end
        x = np.where(on_back, -length / 2 - r_end * np.sin(phi), x)
        z = np.where(on_back, r_end * np.cos(phi), z)
        ang = np.where(on_back, -np.pi - phi, ang)
        return np.stack([x, np.zeros_like(x), z], axis=-1), ang

    local, ang = loop(s)
    elements_pos, elements_q, rollers_pos, rollers_q = {}, {}, {}, {}
    roller_x = np.linspace(-0.3, 0.3, 8)
    for side, lateral in (("left", 0.0), ("right", -GAUGE)):
        offset = np.array([0.0, lateral, 0.0])
        q_el = quat_mul(chassis_q[:, None, :], quat_y(ang))
        elements_pos[side] = chassis_pos[:, None, :] + rotate(chassis_q[:, None, :], local + offset)
        elements_q[side] = q_el
        r_local = np.stack([roller_x, np.full(8, lateral), np.full(8, -0.05)], axis=1)
        rollers_pos[side] = chassis_pos[:, None, :] + rotate(chassis_q[:, None, :], r_local[None, :, :])
        spin = SPEED / 0.08 * t
        rollers_q[side] = quat_mul(chassis_q[:, None, :], quat_y(np.repeat(spin[:, None], 8, axis=1)))
    xs = np.linspace(-4.0, 4.0, 9)
    ys = np.linspace(-2.0, 6.0, 9)
    heights = 0.01 * np.sin(xs)[None, :] * np.cos(ys)[:, None]
    face_soil = (np.arange(8)[None, :] >= 4).astype(int).repeat(8, axis=0)
    terrain = terrain or TerrainSurface(
        xs,
        ys,
        heights,
        face_soil=face_soil,
        soil_names=("asphalt", "clay"),
        soil_colors=[[90, 90, 90], [150, 110, 70]],
    )
    return SceneTrajectory(
        t=t,
        chassis_pos=chassis_pos,
        chassis_quat_xyzw=chassis_q,
        elements_pos=elements_pos,
        elements_quat_xyzw=elements_q,
        rollers_pos=rollers_pos,
        rollers_quat_xyzw=rollers_q,
        roller_radii=np.array([0.11, 0.06, 0.06, 0.06, 0.06, 0.06, 0.06, 0.09]),
        roller_widths=np.full(8, 0.05),
        element_size=np.array(ELEMENT_SIZE),
        terrain=terrain,
        chassis_mesh_path=mesh,
    )


def make_signals(n_t: int = 50, dt: float = 0.02, noise: float = 0.0) -> pd.DataFrame:
    """A table with every column of SIGNAL_COLUMNS (circle drive; pitch/sinkage small sines)."""
    t = np.arange(n_t) * dt
    yaw = YAW_RATE * t
    radius = SPEED / YAW_RATE
    data = {c: np.zeros(n_t) for c in SIGNAL_COLUMNS}
    data.update(
        t=t,
        x=radius * np.sin(yaw),
        y=radius * (1 - np.cos(yaw)),
        z=np.full(n_t, 0.19),
        yaw=yaw,
        vx=SPEED * np.cos(yaw),
        vy=SPEED * np.sin(yaw),
        speed=np.full(n_t, SPEED),
        v_forward=np.full(n_t, SPEED),
        yaw_rate=np.full(n_t, YAW_RATE),
        pitch=0.02 * np.sin(2 * t),
        pitch_rate=0.04 * np.cos(2 * t),
        imu_ax=0.1 * np.sin(t),
        imu_az=np.full(n_t, 9.81),
        sprocket_left=np.full(n_t, 8.0),
        sprocket_right=np.full(n_t, 9.0),
        sinkage_grouser13_left=0.01 * (1 + np.sin(t)),
        sinkage_grouser13_right=0.012 * (1 + np.sin(t)),
    )
    df = pd.DataFrame(data)[list(SIGNAL_COLUMNS)]
    if noise:
        rng = np.random.default_rng(0)
        for c in ("x", "y", "yaw", "vx", "vy", "speed", "yaw_rate", "pitch", "pitch_rate"):
            df[c] = df[c] + noise * rng.standard_normal(n_t)
    return df


def make_measured(n_t: int = 45, dt: float = 0.022) -> pd.DataFrame:
    """A measured table: a subset of the columns (GPS + IMU), with a gap and long_accel."""
    df = make_signals(n_t, dt, noise=0.01)
    keep = ["t", "x", "y", "yaw", "vx", "vy", "speed", "yaw_rate", "pitch", "pitch_rate", "sprocket_left"]
    df = df[keep].copy()
    df["long_accel"] = 0.1 * np.sin(df["t"].to_numpy())
    df.loc[10:12, "x"] = np.nan
    return df


def write_binary_stl(path: Path, triangles_mm: np.ndarray, header: bytes = b"COLOR= test") -> Path:
    tri = np.asarray(triangles_mm, dtype="<f4").reshape(-1, 3, 3)
    with path.open("wb") as f:
        f.write(header.ljust(80, b" ")[:80])
        f.write(struct.pack("<I", tri.shape[0]))
        for t in tri:
            f.write(struct.pack("<3f", 0.0, 0.0, 0.0))
            f.write(t.astype("<f4").tobytes())
            f.write(b"\x00\x00")
    return path


TETRA_MM = np.array(
    [
        [[0, 0, 0], [1000, 0, 0], [0, 0, 1000]],
        [[0, 0, 0], [0, 1000, 0], [1000, 0, 0]],
        [[0, 0, 0], [0, 0, 1000], [0, 1000, 0]],
        [[1000, 0, 0], [0, 1000, 0], [0, 0, 1000]],
    ],
    dtype=float,
)
"""A tetrahedron (outward winding) with corners at the origin and 1 m along each authors' axis, in mm."""


def real_chassis_stl() -> Path | None:
    """The published chassis.stl if available (found by ``tests/published_data.py``), else None."""
    d = published_dir("chassis.stl")
    return None if d is None else d / "chassis.stl"
