"""A slip and ICR estimator on the plant's noisy readings: an EKF on IMU + GNSS + encoders (issue 12).

    python examples/slip_estimator.py --model reduced --duration 20 --out DIR
    python examples/slip_estimator.py --model full --duration 4 --out DIR       # ~7x slower than real time

The manoeuvre is the path follower's (``examples/path_follower.py``): pure pursuit on a 2 m circle on
fig20's sandy loam, the vehicle starting at rest 25 cm outside it, one command (0.5 m/s and pure
pursuit's yaw rate) per 0.1 s. The controller steers on the ground truth, so the estimator is not in the
loop and can be judged on its own. On sandy loam the tracks slip: in the steady turn the inner (left)
track's ICR sits ~0.34 m left of RP and the outer (right) one ~0.46 m right, not on the track centre
lines at +-0.287 m, and the vehicle turns at ~0.25 rad/s where the sprocket speeds ask for ~0.34.

The filter (numpy only; copy the class :class:`IcrEkf`) is the ICR kinematic model of a skid-steered
vehicle (Martinez et al. 2005, Mandow et al. 2007) with the ICR coordinates as random-walk states.

State (world frame ENU, body frame FLU, docs/model.md §1, §12.1)::

    s = [x, y, psi, yl, yr, xc]

x, y: RP's world position [m]; psi: yaw [rad] (unwrapped); yl, yr: body y of the left and right
track's ICR (the ``icr_y_left``, ``icr_y_right`` columns) [m]; xc: body x of the ICRs (``icr_x``) [m].

Input: the encoders' sprocket speeds w_l, w_r [rad/s] (50 Hz, the latest message held), as track
speeds v_l = r_p w_l, v_r = r_p w_r with the pitch radius r_p (``bunker.sim.run.track_geometry``,
0.0868 m). A track's ground contact is at rest at its ICR, so v_k = vx - wz y_k, which gives::

    wz = (v_r - v_l) / (yl - yr)                 body yaw rate [rad/s]
    vx = (v_r yl - v_l yr) / (yl - yr)           RP's forward speed [m/s]
    vy = -wz xc                                  RP's lateral speed [m/s]

Prediction, to every reading's time (encoder message, IMU output at 100 Hz with T = 0.01 s, GNSS
epoch, motion-capture frame) over the step dt since the last one (Euler)::

    x   += dt (vx cos psi - vy sin psi)
    y   += dt (vx sin psi + vy cos psi)
    psi += dt wz
    yl, yr, xc: unchanged (random walks)
    P = F P F^T + G Se G^T dt^2 + Q dt,    F = I + dt df/ds,  G = df/d(v_l, v_r)

Se = (r_p sigma_enc)^2 I, sigma_enc = ``speed_std_rad_s`` of ``params/sensors/encoders.yaml``
(0.01 rad/s); Q = diag(q_pos^2, q_pos^2, q_yaw^2, q_icr^2, q_icr^2, q_icr^2), the densities of the
model's error (``--q-pos`` 0.005 m/sqrt(s), ``--q-yaw`` 0.002 rad/sqrt(s), ``--q-icr`` 0.05 m/sqrt(s):
the ICRs wander by a few cm within a steady turn on the reduced model).

Updates:

* gyro, every IMU output: z = ``imu_gz`` (the mean body-z rate over the output period) against
  h = wz(s, u); R = N_g^2 / T + H_u Se H_u^T with N_g = ``gyroscope.noise_density`` of
  ``params/sensors/imu.yaml`` (1.75e-4 rad/s/sqrt(Hz): 1.75e-3 rad/s per output) and H_u = dwz/du (the
  encoders' noise enters through h). This is what makes the ICR spread yl - yr observable in a turn.
* GNSS, every epoch with a fix (``fix`` > 0; 5 Hz): z = the antenna's ENU (``x``, ``y``) against
  h = (x, y) + R(psi) r_A (r_A = ``antenna_offset_m`` of ``params/sensors/gnss.yaml``, horizontal
  part); R = ``std_h_m``^2 I as the receiver reports it (7 mm + 1 ppm RTK fixed). Positions fix the
  forward and lateral speed, hence (with wz) the ICRs' mean y and xc; and the heading.
* motion capture (``--mocap``), every frame not occluded (120 Hz): z = (``x``, ``y``, ``yaw``) of the
  tracked body against h = ((x, y) + R(psi) r_B, psi) (r_B = ``body_offset_m``), the yaw innovation
  wrapped to (-pi, pi]; R = diag(sigma_p^2, sigma_p^2, sigma_a^2) with ``position_std_m`` (0.3 mm) and
  ``attitude_std_rad`` (5e-4 rad) of ``params/sensors/mocap.yaml``. The paper's motion capture is
  indoors; on the simulated field it shows what a heading sensor adds: yaw and xc separate.

The standard EKF update (Joseph form): K = P H^T (H P H^T + R)^-1, s += K (z - h), P = (I - K H) P
(I - K H)^T + K R K^T. When the vehicle drives straight (wz -> 0) the ICRs are not observable and their
variance grows by q_icr^2 per second until it turns again. In a steady turn GNSS sees the course,
yaw + atan2(vy, vx) with vy = -wz xc, so yaw and xc are observable only together (an error of yaw is
taken for one of xc): xc converges slowly (the truth is ~ -0.05 m on sandy loam; second-half RMS
error 6.0 cm after 6 s, no better than the prior's 0, and 2.6 cm after 20 s, seed 0) and the yaw
error stays a few tenths of the prior's sigma; both separate faster when the yaw rate changes (an
S-curve) or with a heading sensor (``--mocap``: 1.9 cm and 2e-4 rad after 6 s). yl and yr converge
within a second of turning (second-half RMS 4.1 and 4.8 cm after 6 s, the prior's 7.7 and 15.1 cm;
the truth itself wanders by ~ +-5 cm at 50 Hz in the steady turn). The full model's ICRs vibrate more
(+-10 cm at ~10 Hz): after 3 s, second-half RMS 9.3 and 10.4 cm against the prior's 12.5 and 20.4 cm.

Prior: the pose drawn about the true start pose with the standard deviations ``--sigma0-pos`` (0.05 m)
and ``--sigma0-yaw`` (0.05 rad) (the user placing the robot); the ICRs on the no-slip geometry: yl, yr
on the track centre lines (+-0.287 m), xc = 0, each with ``--sigma0-icr`` (0.2 m).

The slip ratios follow from the estimate as the ``slip_left``/``slip_right`` columns define them:
(v_k - v_g) / max(|v_k|, |v_g|), with the ground speed of the track centre line v_g = vx - wz y_k
(y_k: its body y, +-0.287 m).

Printed and written to ``DIR``: the RMS error against the ground truth columns (over the whole run and
its second half; the ICR coordinates only where the true |yaw rate| > 0.05 rad/s, as they go to
infinity on a straight line) of slip_left, slip_right, icr_y_left, icr_y_right, icr_x, yaw and
position, beside the prior's (no slip: ICRs on the centre lines, slip 0). Files: ``signals.csv`` (the
plant's ground truth), ``estimates.csv`` (the filter at the signals' times: state, standard deviations,
slip ratios, vx, vy, wz), ``summary.json`` and the figure ``slip_estimator_<model>.png`` (``--figure``
elsewhere): estimate (with 2-sigma band) against the truth.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path as FilePath

import numpy as np
import pandas as pd

sys.path.insert(0, str(FilePath(__file__).resolve().parent))  # the path follower beside this file
from path_follower import circle_setup  # noqa: E402
from pure_pursuit import PurePursuit  # noqa: E402

from bunker.atomic import atomic_dir, atomic_path  # noqa: E402
from bunker.errors import BunkerError  # noqa: E402
from bunker.plant import Observation, Plant  # noqa: E402
from bunker.sim.run import track_geometry  # noqa: E402
from bunker.spec import Setup  # noqa: E402

STATE = ("x", "y", "yaw", "icr_y_left", "icr_y_right", "icr_x")
"""The filter's state, named as the ground-truth columns it estimates."""

YAW_RATE_MIN = 0.05
"""True |yaw rate| above which the ICR errors are counted [rad/s] (the ICRs go to infinity straight)."""


@dataclass(frozen=True)
class Noise:
    """The filter's noise figures.

    Attributes:
        gyro_std: standard deviation of one gyro output [rad/s] (N_g / sqrt(T)).
        track_speed_std: standard deviation of one track speed from an encoder, r_p sigma_enc [m/s].
        q_pos, q_yaw, q_icr: process noise densities of position [m/sqrt(s)], yaw [rad/sqrt(s)] and the
            ICR coordinates [m/sqrt(s)].
    """

    gyro_std: float
    track_speed_std: float
    q_pos: float
    q_yaw: float
    q_icr: float


def icr_kinematics(s: np.ndarray, v_left: float, v_right: float) -> tuple[float, float, float]:
    """Body velocities of the ICR model: (vx [m/s], vy [m/s], wz [rad/s]) of the state ``s`` and track
    speeds ``v_left``, ``v_right`` [m/s] (see the module text)."""
    yl, yr, xc = s[3], s[4], s[5]
    d = yl - yr
    wz = (v_right - v_left) / d
    vx = (v_right * yl - v_left * yr) / d
    return vx, -wz * xc, wz


def kinematics_jacobians(s: np.ndarray, v_left: float, v_right: float) -> tuple[np.ndarray, np.ndarray]:
    """d(vx, vy, wz)/ds (3, 6) and d(vx, vy, wz)/d(v_left, v_right) (3, 2) of :func:`icr_kinematics`."""
    yl, yr, xc = s[3], s[4], s[5]
    d = yl - yr
    vx, _vy, wz = icr_kinematics(s, v_left, v_right)
    J = np.zeros((3, 6))
    J[0, 3], J[0, 4] = (v_right - vx) / d, (vx - v_left) / d
    J[2, 3], J[2, 4] = -wz / d, wz / d
    J[1, 3], J[1, 4], J[1, 5] = -xc * J[2, 3], -xc * J[2, 4], -wz
    Ju = np.array([[-yr / d, yl / d], [0.0, 0.0], [-1.0 / d, 1.0 / d]])
    Ju[1] = -xc * Ju[2]
    return J, Ju


class IcrEkf:
    """The EKF of the module text: predict with the encoders through the ICR model, update with the
    gyro and GNSS.

    Args:
        s0: initial state (6,) in :data:`STATE` order [m, m, rad, m, m, m].
        P0: its covariance (6, 6).
        noise: the noise figures.
        antenna: the GNSS antenna from RP, chassis axes, horizontal part [m] (2,).
    """

    def __init__(self, s0: np.ndarray, P0: np.ndarray, noise: Noise, antenna=(0.0, 0.0)):
        self.s = np.asarray(s0, float).copy()
        self.P = np.asarray(P0, float).copy()
        self.noise = noise
        self.antenna = np.asarray(antenna, float)
        self.u = (0.0, 0.0)  # track speeds (left, right) [m/s], the latest encoder message
        self.t = 0.0  # the time the estimate is at [s]

    def velocities(self) -> tuple[float, float, float]:
        """(vx, vy, wz) of the current state and input [m/s, m/s, rad/s]."""
        return icr_kinematics(self.s, *self.u)

    def predict(self, dt: float) -> None:
        """Propagate over ``dt`` [s] with the held input.

        Raises:
            FloatingPointError: the ICRs' spread yl - yr has collapsed (below 1 cm: the filter diverged;
                a smaller ``--q-icr`` or a tighter prior keeps it apart).
        """
        if dt <= 0.0:
            return
        s, n = self.s, self.noise
        if not s[3] - s[4] > 0.01:
            raise FloatingPointError(
                f"IcrEkf: at t = {self.t:.3f} s the ICRs' spread yl - yr = {s[3] - s[4]:.4g} m has "
                "collapsed (below 0.01 m)"
            )
        vx, vy, wz = icr_kinematics(s, *self.u)
        J, Ju = kinematics_jacobians(s, *self.u)
        c, sn = math.cos(s[2]), math.sin(s[2])
        # d(xdot, ydot, psidot)/d(vx, vy, wz), and d/dpsi of the rotation
        M = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
        F = np.eye(6)
        F[:3, :] += dt * (M @ J)
        F[0, 2] += dt * (-vx * sn - vy * c)
        F[1, 2] += dt * (vx * c - vy * sn)
        G = dt * (M @ Ju)
        Gfull = np.zeros((6, 2))
        Gfull[:3] = G
        s[0] += dt * (vx * c - vy * sn)
        s[1] += dt * (vx * sn + vy * c)
        s[2] += dt * wz
        Q = np.diag([n.q_pos**2, n.q_pos**2, n.q_yaw**2, n.q_icr**2, n.q_icr**2, n.q_icr**2]) * dt
        self.P = F @ self.P @ F.T + n.track_speed_std**2 * (Gfull @ Gfull.T) + Q

    def _update(self, r: np.ndarray, H: np.ndarray, R: np.ndarray) -> None:
        P = self.P
        S = H @ P @ H.T + R
        K = np.linalg.solve(S, H @ P).T
        self.s = self.s + K @ r
        A = np.eye(6) - K @ H
        self.P = A @ P @ A.T + K @ R @ K.T

    def update_gyro(self, gz: float) -> None:
        """Update with one gyro output ``gz`` [rad/s] (body z)."""
        J, Ju = kinematics_jacobians(self.s, *self.u)
        _vx, _vy, wz = icr_kinematics(self.s, *self.u)
        hu = Ju[2]
        R = np.array([[self.noise.gyro_std**2 + self.noise.track_speed_std**2 * float(hu @ hu)]])
        self._update(np.array([gz - wz]), J[2:3], R)

    def update_gnss(self, xy: np.ndarray, std_h: float) -> None:
        """Update with one GNSS position: the antenna's world ``xy`` [m] (2,), its reported sigma [m]."""
        c, sn = math.cos(self.s[2]), math.sin(self.s[2])
        ax, ay = self.antenna
        h = self.s[:2] + np.array([c * ax - sn * ay, sn * ax + c * ay])
        H = np.zeros((2, 6))
        H[0, 0] = H[1, 1] = 1.0
        H[0, 2], H[1, 2] = -sn * ax - c * ay, c * ax - sn * ay
        self._update(np.asarray(xy, float) - h, H, np.eye(2) * std_h**2)

    def update_pose(self, xy: np.ndarray, yaw: float, offset, std_pos: float, std_yaw: float) -> None:
        """Update with one motion-capture frame: the tracked body's world ``xy`` [m] (2,) at ``offset``
        from RP (chassis axes, horizontal part) [m] (2,), its wrapped ``yaw`` [rad]; sigmas [m], [rad]."""
        c, sn = math.cos(self.s[2]), math.sin(self.s[2])
        bx, by = offset
        h = self.s[:2] + np.array([c * bx - sn * by, sn * bx + c * by])
        H = np.zeros((3, 6))
        H[0, 0] = H[1, 1] = H[2, 2] = 1.0
        H[0, 2], H[1, 2] = -sn * bx - c * by, c * bx - sn * by
        r = np.empty(3)
        r[:2] = np.asarray(xy, float) - h
        r[2] = math.remainder(yaw - self.s[2], 2 * math.pi)  # the tracker's yaw is wrapped
        self._update(r, H, np.diag([std_pos**2, std_pos**2, std_yaw**2]))

    def step(self, obs: Observation, pitch_radius: float, mocap=None) -> list[tuple[float, np.ndarray]]:
        """Process one observation's readings in time order (encoders, then IMU, then GNSS at a tie).

        Args:
            obs: the plant's observation (its readings due in the step).
            pitch_radius: r_p [m/rad].
            mocap: None (GNSS only), or the motion-capture spec (``setup.sensors.mocap``: its body
                offset and sigmas) to update with its frames too (after the GNSS at a tie).

        Returns:
            (t, row) after every IMU output: row = state, standard deviations, vx, vy, wz, the held
            track speeds v_l, v_r.
        """
        events = []
        enc = obs.encoders
        jl, jr = enc.channels.index("sprocket_left"), enc.channels.index("sprocket_right")
        for t, v in zip(enc.t, enc.values, strict=True):
            events.append((t, 0, (pitch_radius * v[jl], pitch_radius * v[jr])))
        jg = obs.imu.channels.index("imu_gz")
        for t, v in zip(obs.imu.t, obs.imu.values, strict=True):
            events.append((t, 1, v[jg]))
        g = obs.gnss
        jx, jy, jf, js = (g.channels.index(c) for c in ("x", "y", "fix", "std_h_m"))
        for t, v in zip(g.t, g.values, strict=True):
            if v[jf] > 0 and np.isfinite(v[jx]) and np.isfinite(v[jy]):
                events.append((t, 2, (v[jx], v[jy], v[js])))
        if mocap is not None:
            m = obs.mocap
            cols = [m.channels.index(c) for c in ("x", "y", "yaw")]
            for t, v in zip(m.t, m.values[:, cols], strict=True):
                if np.all(np.isfinite(v)):  # an occluded frame is a NaN row
                    events.append((t, 3, v))
        out = []
        for t, kind, val in sorted(events, key=lambda e: (e[0], e[1])):
            self.predict(t - self.t)
            self.t = t
            if kind == 0:
                self.u = val
            elif kind == 1:
                self.update_gyro(val)
                row = [self.s, np.sqrt(np.diag(self.P)), self.velocities(), self.u]
                out.append((t, np.concatenate(row)))
            elif kind == 2:
                self.update_gnss(np.array(val[:2]), val[2])
            else:
                off = mocap.body_offset[:2]
                self.update_pose(val[:2], val[2], off, mocap.position_std, mocap.attitude_std)
        return out


def slip_ratios(vx: np.ndarray, wz: np.ndarray, v_track: np.ndarray, y_track: float) -> np.ndarray:
    """Slip ratio of a track as the ``slip_*`` columns define it (0 below 1 mm/s).

    Args:
        vx: RP's forward speed [m/s]; wz: yaw rate [rad/s]; v_track: the track's speed r_p w [m/s];
        y_track: body y of its centre line [m].
    """
    vg = vx - wz * y_track
    den = np.maximum(np.abs(v_track), np.abs(vg))
    return np.where(den < 1e-3, 0.0, (v_track - vg) / np.maximum(den, 1e-3))


@dataclass(frozen=True)
class Estimate:
    """One run of plant and filter.

    Attributes:
        signals: the plant's ground truth at the output interval (``signals.csv`` columns).
        estimates: the filter at the signals' times (t, :data:`STATE`, their ``sigma_*``, vx, vy, wz
            [m/s, m/s, rad/s], the encoders' track speeds v_left, v_right [m/s], slip_left, slip_right).
        prior: the prior state (6,) (the ICR part is the no-slip guess).
    """

    signals: pd.DataFrame
    estimates: pd.DataFrame
    prior: np.ndarray


def estimate(
    setup: Setup,
    controller: PurePursuit,
    model: str,
    duration: float,
    dt: float,
    seed: int,
    a,
) -> Estimate:
    """Run the plant under the controller for ``duration`` [s] (one command per ``dt`` [s]) and the
    filter on its readings (the noise streams of ``seed``); ``a``: the noise and prior options
    (``--q-*``, ``--sigma0-*``)."""
    plant = Plant(setup, model=model, seed=seed, noise=True)
    obs = plant.reset()
    geometry = track_geometry(plant.setup.vehicle)
    sensors = plant.setup.sensors
    noise = Noise(
        gyro_std=sensors.imu.gyro_noise_density * math.sqrt(sensors.imu.rate_hz),
        track_speed_std=geometry.pitch_radius * sensors.encoders.speed_std,
        q_pos=a.q_pos,
        q_yaw=a.q_yaw,
        q_icr=a.q_icr,
    )
    rng = np.random.default_rng([seed, 1])  # the prior's draw, apart from the plant's streams
    tr = obs.truth
    sig0 = np.array([a.sigma0_pos, a.sigma0_pos, a.sigma0_yaw, a.sigma0_icr, a.sigma0_icr, a.sigma0_icr])
    s0 = np.array([tr["x"], tr["y"], tr["yaw"], *geometry.track_y, 0.0])
    s0[:3] += sig0[:3] * rng.standard_normal(3)
    ekf = IcrEkf(s0, np.diag(sig0**2), noise, antenna=sensors.gnss.antenna_offset[:2])
    rows = [(0.0, np.concatenate([s0, sig0, np.zeros(5)]))]
    for _ in range(int(round(duration / dt))):
        tr = obs.truth
        v, omega, _e = controller.command(tr["x"], tr["y"], tr["yaw"])
        obs = plant.step(dt, v=v, omega=omega)
        rows += ekf.step(obs, geometry.pitch_radius, sensors.mocap if a.mocap else None)
    signals = plant.signals()
    t = np.array([r[0] for r in rows])
    est = pd.DataFrame(
        np.array([r[1] for r in rows]),
        columns=[*STATE, *(f"sigma_{c}" for c in STATE), "vx", "vy", "wz", "v_left", "v_right"],
    )
    est.insert(0, "t", t)
    # the filter at the signals' times (the output grid is on the IMU's)
    idx = np.clip(np.searchsorted(t, signals["t"].to_numpy() - 1e-9), 0, len(t) - 1)
    est = est.iloc[idx].reset_index(drop=True)
    for side, y_k in (("left", geometry.track_y[0]), ("right", geometry.track_y[1])):
        v_k = est[f"v_{side}"].to_numpy()  # as the encoders read it
        est[f"slip_{side}"] = slip_ratios(est["vx"].to_numpy(), est["wz"].to_numpy(), v_k, y_k)
    return Estimate(signals, est, s0)


def errors(run: Estimate, track_y: tuple[float, float]) -> dict:
    """RMS errors of the estimate and of the prior against the truth, over the run and its second half.

    Returns:
        quantity -> {"rms", "rms_second_half", "prior_rms_second_half"} (slip: -, ICR and position: m,
        yaw: rad); the ICR coordinates only where the true |yaw_rate| > :data:`YAW_RATE_MIN`.
    """
    s, e = run.signals, run.estimates
    t = s["t"].to_numpy()
    late = t >= 0.5 * t[-1]
    turning = np.abs(s["yaw_rate"].to_numpy()) > YAW_RATE_MIN
    prior = {
        "icr_y_left": track_y[0],
        "icr_y_right": track_y[1],
        "icr_x": 0.0,
        "slip_left": 0.0,
        "slip_right": 0.0,
    }
    out = {}

    def rms(x, m):
        return float(np.sqrt(np.mean(x[m] ** 2))) if np.any(m) else float("nan")

    for q in ("slip_left", "slip_right", "icr_y_left", "icr_y_right", "icr_x", "yaw", "position"):
        if q == "position":
            d = np.hypot(e["x"] - s["x"], e["y"] - s["y"]).to_numpy()
            d0 = np.full_like(d, np.nan)
        else:
            d = (e[q] - s[q]).to_numpy()
            d0 = prior[q] - s[q].to_numpy() if q in prior else np.full_like(d, np.nan)
        m = turning if q.startswith("icr") else np.ones_like(late)
        out[q] = {
            "rms": rms(d, m),
            "rms_second_half": rms(d, m & late),
            "prior_rms_second_half": rms(d0, m & late) if q in prior else None,
        }
    return out


def plot(run: Estimate, title: str, file: FilePath) -> None:
    """The figure: estimate (2-sigma band) against the truth of the ICRs, slip ratios, yaw and position."""
    from matplotlib.figure import Figure

    s, e = run.signals, run.estimates
    t = s["t"]
    fig = Figure(figsize=(13, 7), layout="constrained")
    ax = fig.subplots(2, 3).ravel()
    for k, q in enumerate(("icr_y_left", "icr_y_right", "icr_x")):
        a = ax[k]
        a.plot(t, s[q].clip(-2, 2), "k", lw=0.8, label="truth")
        a.plot(t, e[q], "C0", lw=1.2, label="EKF")
        a.fill_between(t, e[q] - 2 * e[f"sigma_{q}"], e[q] + 2 * e[f"sigma_{q}"], color="C0", alpha=0.2)
        a.set(xlabel="t [s]", ylabel=f"{q} [m]", ylim=(-1.0, 1.0))
    for side, c in (("left", "C0"), ("right", "C3")):
        ax[3].plot(t, s[f"slip_{side}"], color=c, lw=0.6, alpha=0.6, label=f"truth {side}")
        ax[3].plot(t, e[f"slip_{side}"], color=c, lw=1.4, label=f"EKF {side}")
    ax[3].set(xlabel="t [s]", ylabel="slip ratio [-]", ylim=(-0.5, 0.5))
    ax[4].plot(t, np.degrees(e["yaw"] - s["yaw"]), "C0", label="EKF - truth")
    ax[4].fill_between(
        t, -2 * np.degrees(e["sigma_yaw"]), 2 * np.degrees(e["sigma_yaw"]), color="C0", alpha=0.2
    )
    ax[4].set(xlabel="t [s]", ylabel="yaw error [deg]")
    ax[5].plot(t, 100 * (e["x"] - s["x"]), "C0", label="x")
    ax[5].plot(t, 100 * (e["y"] - s["y"]), "C1", label="y")
    ax[5].set(xlabel="t [s]", ylabel="position error [cm]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(title)
    with atomic_path(file) as tmp:
        fig.savefig(tmp, dpi=100)


def parser() -> argparse.ArgumentParser:
    """The command line (its defaults are the filter's noise figures and prior)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("reduced", "full"), default="reduced")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated time [s]")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--figure", default=None, help="figure file (default OUT/slip_estimator_<model>.png)")
    ap.add_argument("--experiment", default="fig20", help="vehicle, terrain, solver of this experiment")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and the prior's draw")
    ap.add_argument("--radius", type=float, default=2.0, help="circle radius [m]")
    ap.add_argument("--offset", type=float, default=0.25, help="start outside the circle [m]")
    ap.add_argument("--speed", type=float, default=0.5, help="cruise speed [m/s]")
    ap.add_argument("--dt", type=float, default=0.1, help="control period [s]")
    ap.add_argument("--mocap", action="store_true", help="update with the motion-capture pose too")
    ap.add_argument("--q-pos", type=float, default=0.005, help="position process noise [m/sqrt(s)]")
    ap.add_argument("--q-yaw", type=float, default=0.002, help="yaw process noise [rad/sqrt(s)]")
    ap.add_argument("--q-icr", type=float, default=0.05, help="ICR random walk [m/sqrt(s)]")
    ap.add_argument("--sigma0-pos", type=float, default=0.05, help="prior position sigma [m]")
    ap.add_argument("--sigma0-yaw", type=float, default=0.05, help="prior yaw sigma [rad]")
    ap.add_argument("--sigma0-icr", type=float, default=0.2, help="prior ICR sigma [m]")
    return ap


def main(argv: list[str] | None = None) -> dict:
    ap = parser()
    a = ap.parse_args(argv)
    out = FilePath(a.out)
    figure = FilePath(a.figure) if a.figure else out / f"slip_estimator_{a.model}.png"
    if not (a.duration > 0 and math.isfinite(a.duration)):
        ap.error(f"--duration {a.duration} must be a positive number of seconds")
    for name in ("q_pos", "q_yaw", "q_icr", "sigma0_pos", "sigma0_yaw", "sigma0_icr"):
        x = getattr(a, name)
        if not (x > 0 and math.isfinite(x)):
            ap.error(f"--{name.replace('_', '-')} {x} must be a positive number")
    try:
        setup, path = circle_setup(a.experiment, a.radius, a.offset)
        controller = PurePursuit(path, lookahead=0.8, speed=a.speed)
    except (ValueError, BunkerError) as exc:
        ap.error(str(exc))
    try:
        run = estimate(setup, controller, a.model, a.duration, a.dt, a.seed, a)
    except (BunkerError, FloatingPointError) as exc:  # a bad period, a solver failure, a diverged filter
        sys.exit(f"slip_estimator.py: {exc}")
    geometry = track_geometry(setup.vehicle)
    err = errors(run, geometry.track_y)
    sensors = "IMU + GNSS + mocap + encoders" if a.mocap else "IMU + GNSS + encoders"
    title = (
        f"{a.model} model, {setup.terrain.name}: EKF on {sensors}, pure pursuit on a {a.radius} m circle "
        f"at {a.speed} m/s, seed {a.seed}"
    )
    plot(run, title, figure)
    summary = {
        "model": a.model,
        "experiment": a.experiment,
        "terrain": setup.terrain.name,
        "duration_s": a.duration,
        "seed": a.seed,
        "mocap": a.mocap,
        "noise": {k: getattr(a, k) for k in ("q_pos", "q_yaw", "q_icr")},
        "prior_sigma": {k: getattr(a, k) for k in ("sigma0_pos", "sigma0_yaw", "sigma0_icr")},
        "errors": err,
    }
    with atomic_dir(out) as tmp:
        run.signals.to_csv(tmp / "signals.csv", index=False)
        run.estimates.to_csv(tmp / "estimates.csv", index=False)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(title)
    print(f"{'RMS error':<12} {'whole run':>10} {'2nd half':>10} {'prior 2nd half':>15}")
    for q, v in err.items():
        unit = {"yaw": "rad", "position": "m"}.get(q, "-" if q.startswith("slip") else "m")
        p = "" if v["prior_rms_second_half"] is None else f"{v['prior_rms_second_half']:.4f}"
        print(f"{q:<12} {v['rms']:>10.4f} {v['rms_second_half']:>10.4f} {p:>15}  [{unit}]")
    print(f"wrote {out}/signals.csv, estimates.csv, summary.json and {figure}")
    return summary


if __name__ == "__main__":
    main()
