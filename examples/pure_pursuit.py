"""Pure pursuit on a polyline path: the geometry and the control law, with no simulator in it.

A path is a polyline of world points (x, y) [m], open or closed. The controller finds the point of
the path nearest the vehicle, then the *goal point*: the first point of the path ahead of it whose
distance from the vehicle is the lookahead distance ``L``. The arc through the vehicle's reference
point, tangent to its heading, that ends at the goal has the curvature

    kappa = 2 g_y / L^2

with (g_x, g_y) the goal in the body frame (x forward, y left; ``bunker.columns``). The command is
the cruise speed ``v`` and the yaw rate ``omega = v kappa`` [rad/s]. On a circle of radius R the
vehicle that is on the path and tangent to it gets exactly kappa = 1/R for any L < 2R; off the path the
goal lies on the path ahead, so the arc steers back onto it. A larger L turns in more gently (less
overshoot, slower convergence, more corner cutting); the usual choice is one to two vehicle lengths
(the Bunker Pro is 1.06 m long). When the goal is behind the vehicle (g_x < 0) the law turns at its
largest curvature 2 / L towards it.

Copy this file: it needs numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Path:
    """A polyline path in the world plane.

    Attributes:
        points: vertices (n, 2) [m], world x, y; travelled from the first to the last.
        closed: the last vertex joins the first (a loop; arc length wraps at ``length``).
    """

    points: np.ndarray
    closed: bool = False
    _s: np.ndarray = field(init=False, repr=False, compare=False)
    _d: np.ndarray = field(init=False, repr=False, compare=False)
    _dd: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        p = np.asarray(self.points, float)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise ValueError(f"Path: points must be a finite (n >= 2, 2) array, got shape {p.shape}")
        if self.closed:
            p = np.vstack([p, p[:1]])
        seg = np.hypot(*np.diff(p, axis=0).T)
        if np.any(seg <= 0):
            raise ValueError(f"Path: repeated vertex at index {int(np.argmin(seg))}")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "_s", np.concatenate([[0.0], np.cumsum(seg)]))
        d = np.diff(p, axis=0)
        object.__setattr__(self, "_d", d)  # segment vectors (n - 1, 2) [m]
        object.__setattr__(self, "_dd", d[:, 0] ** 2 + d[:, 1] ** 2)  # their squared lengths [m^2]

    @staticmethod
    def circle(center: tuple[float, float], radius: float, start_angle: float, n: int = 720) -> Path:
        """A closed counter-clockwise circle, starting at polar angle ``start_angle`` [rad] about ``center``.

        Args:
            center: (x, y) [m]; radius: [m] (> 0); n: vertices (chord sag R (1 - cos(pi / n))).
        """
        if not radius > 0:
            raise ValueError(f"Path.circle: radius = {radius!r} m must be positive")
        a = start_angle + np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        xy = np.stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)], 1)
        return Path(xy, closed=True)

    @property
    def length(self) -> float:
        """Arc length [m] (of the loop, for a closed path)."""
        return float(self._s[-1])

    def _nearest(self, p: np.ndarray) -> tuple[int, float, float]:
        """Segment index, position on it (0-1) and signed distance of the path point nearest ``p``."""
        a, d, dd = self.points[:-1], self._d, self._dd
        fx, fy = p[0] - a[:, 0], p[1] - a[:, 1]
        u = np.clip((fx * d[:, 0] + fy * d[:, 1]) / dd, 0.0, 1.0)
        rx, ry = fx - u * d[:, 0], fy - u * d[:, 1]
        dist2 = rx * rx + ry * ry
        i = int(np.argmin(dist2))
        cross = d[i, 0] * fy[i] - d[i, 1] * fx[i]
        return i, float(u[i]), math.copysign(math.sqrt(float(dist2[i])), cross)

    def project(self, p: np.ndarray) -> tuple[float, float]:
        """The nearest point of the path to ``p`` (over the whole path: a path that comes back near
        itself within the cross-track error needs a search window instead).

        Args:
            p: (2,) world point [m].

        Returns:
            (s, e): its arc length [m] and the signed cross-track error [m], positive when ``p`` is
            left of the path (seen in the direction of travel).
        """
        i, u, e = self._nearest(np.asarray(p, float))
        return float(self._s[i] + u * (self._s[i + 1] - self._s[i])), e

    def cross_track(self, xy: np.ndarray, chunk: int = 256) -> np.ndarray:
        """Signed cross-track error of each point of ``xy`` (m, 2) [m] (positive left of the path).

        Vectorised over ``chunk`` points at a time (a chunk x segments distance matrix).
        """
        xy = np.asarray(xy, float).reshape(-1, 2)
        a, d = self.points[:-1], np.diff(self.points, axis=0)
        L2 = d[:, 0] ** 2 + d[:, 1] ** 2
        out = np.empty(xy.shape[0])
        for k in range(0, xy.shape[0], chunk):
            fx = xy[k : k + chunk, 0:1] - a[:, 0]  # (c, n): each point against each segment
            fy = xy[k : k + chunk, 1:2] - a[:, 1]
            u = np.clip((fx * d[:, 0] + fy * d[:, 1]) / L2, 0.0, 1.0)
            rx, ry = fx - u * d[:, 0], fy - u * d[:, 1]
            dist2 = rx * rx + ry * ry
            i = np.argmin(dist2, axis=1)
            c = np.arange(i.shape[0])
            cross = d[i, 0] * ry[c, i] - d[i, 1] * rx[c, i]
            out[k : k + chunk] = np.copysign(np.sqrt(dist2[c, i]), cross)
        return out

    def goal(self, p: np.ndarray, lookahead: float) -> tuple[np.ndarray, float]:
        """The goal point: the first point ahead of the nearest one that is ``lookahead`` from ``p``.

        Each segment from the nearest one on (once round a closed path) is intersected with the circle
        of radius ``lookahead`` about ``p``; the goal is the first exit point. On an open path whose
        end is nearer than ``lookahead``, the end. The segments within ``2 lookahead + |e|`` of arc
        length are searched first (where the goal of a path that does not fold back on itself is), the
        rest only when none of them has it: the same point as searching all at once.

        Args:
            p: (2,) world point [m]; lookahead: [m].

        Returns:
            (goal, e): the goal (2,) [m] and the signed cross-track error of ``p`` [m] (as ``project``).
        """
        p = np.asarray(p, float)
        i0, u0, e = self._nearest(p)
        n = self.points.shape[0] - 1
        idx = (np.arange(n) + i0) % n if self.closed else np.arange(i0, n)
        ahead = (self._s[idx] - self._s[i0]) % self.length if self.closed else self._s[idx] - self._s[i0]
        m = int(np.searchsorted(ahead, 2.0 * lookahead + abs(e), side="right"))
        for part, u_first in ((idx[:m], u0), (idx[m:], 0.0)):
            hit = self._first_exit(p, part, lookahead, u_first)
            if hit is not None:
                return hit, e
        return self.points[-1].copy(), e

    def _first_exit(self, p: np.ndarray, idx: np.ndarray, lookahead: float, u_first: float):
        """The first point where the segments ``idx`` (in order) leave the circle of radius ``lookahead``
        about ``p``, the first segment from its fraction ``u_first`` on; None if none does."""
        if idx.size == 0:
            return None
        a = self.points[idx]
        d = self.points[idx + 1] - a
        f = a - p
        A = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
        B = 2.0 * (f[:, 0] * d[:, 0] + f[:, 1] * d[:, 1])
        C = f[:, 0] * f[:, 0] + f[:, 1] * f[:, 1] - lookahead**2
        disc = B * B - 4 * A * C
        u = (-B + np.sqrt(np.maximum(disc, 0.0))) / (2 * A)  # the larger root: leaving the circle
        lo = np.zeros(idx.shape[0])
        lo[0] = u_first
        ok = np.flatnonzero((disc >= 0) & (u >= lo) & (u <= 1.0))
        if ok.size == 0:
            return None
        k = int(ok[0])
        return a[k] + u[k] * d[k]


@dataclass(frozen=True)
class PurePursuit:
    """Pure pursuit at constant cruise speed.

    Attributes:
        path: the path to follow.
        lookahead: goal distance L [m] (> 0).
        speed: cruise speed v [m/s].
    """

    path: Path
    lookahead: float
    speed: float

    def __post_init__(self):
        if not (self.lookahead > 0 and math.isfinite(self.lookahead)):
            raise ValueError(f"PurePursuit: lookahead = {self.lookahead!r} m must be positive")
        if not math.isfinite(self.speed):
            raise ValueError(f"PurePursuit: speed = {self.speed!r} m/s must be finite")

    def command(self, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        """The command for the vehicle at (x, y) [m] with heading ``yaw`` [rad] (world frame).

        Returns:
            (v, omega, e): speed [m/s], yaw rate [rad/s] and the signed cross-track error [m].
        """
        p = np.array([x, y])
        goal, e = self.path.goal(p, self.lookahead)
        g = goal - p
        c, sn = math.cos(yaw), math.sin(yaw)
        gx, gy = c * g[0] + sn * g[1], -sn * g[0] + c * g[1]
        if gx < 0:
            kappa = math.copysign(2.0 / self.lookahead, gy if gy != 0 else 1.0)
        else:
            kappa = 2.0 * gy / (gx * gx + gy * gy)
        return float(self.speed), float(self.speed * kappa), e
