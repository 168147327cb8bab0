"""Test rigs on the whole vehicle: drawbar pull, static sinkage and steady turning, beside closed-form theory.

A rig is an experiment (STYLE.md): its numbers (settle time, windows, default slips and speeds) live in
``params/rigs/<rig>.yaml`` (:func:`load_rig`, :mod:`bunker.sim.rig_spec`); the vehicle, solver and
sprocket-speed input form come from the rig's ``base_experiment`` (``fig21``: both sprockets commanded in
rad/s), whose terrain, start pose, stop time and inputs the rig replaces through ordinary ``--set``-style
overrides. Every run starts with the vehicle at rest ``initial_clearance_m`` above the ground (the
experiments' 1.5 mm: measured at the grouser tips, or at the rubber when the grousers are off) and settles
for ``settle_s`` before anything moves (:func:`rig_setup`; the set-up, contact probe and run shared by the
rigs are in :mod:`bunker.sim.rig_setup`). This module simulates and computes; it writes no files and
prints nothing (see :mod:`bunker.cli.rigs`).

Frames and units: project world frame W (z up), chassis C (x forward, y left, z up), SI units. Speeds of the
sprockets in rad/s relative to the chassis, positive forward. r = sprocket contact radius + track
thickness / 2 (the element centre line, 0.086 m); B = track gauge (0.574 m); both from the vehicle spec.

Rigs:

* :func:`run_drawbar`: the chassis is held by an ``ObjectJointGeneric`` between the ground and a hitch
  point of the chassis (x, y of the vehicle's CoM, ``hitch_height_m`` above the ground: at ground level the
  pull makes no load transfer, as Wong's formula assumes). The joint prescribes the hitch's forward position
  x(t) = integral of v(t) (index-3 position constraint with its rate), holds the lateral position and the
  yaw, and leaves heave, pitch and roll free. Both sprockets turn at omega; v = (1 - i) omega r, with both
  ramped together so the slip is i during the ramp. The drawbar pull DP is the joint's reaction along the
  initial chassis x (the force the vehicle exerts on the hitch), averaged over ``window_s`` after
  ``transient_s``. Each slip is its own run. Theory: Wong's tractive effort
  (:func:`bunker.forces.closed_form.wong_tractive_effort`).
* :func:`run_sinkage`: the vehicle at rest; per-point soil sinkage dZ and pressure P from the contact
  kernel, averaged over ``window_s`` after ``settle_s``. Theory: Bekker's plate sinkage
  (:func:`bunker.forces.closed_form.bekker_sinkage`).
* :func:`run_turning`: fixed sprocket speeds (ramped from rest); window means of the yaw rate, forward and
  lateral velocity of the reference point RP. Theory: no-slip skid-steer kinematics
  (:func:`bunker.forces.closed_form.kinematic_turn`).

Contact measures (drawbar and sinkage; documented choices):

* an element is *in contact* when any of its contact points carries pressure P > 0;
* contact length L of a track = horizontal extent along chassis x of its elements in contact (centre of the
  first to centre of the last, plus one element length); with grousers the elements between grousers may
  carry no load, the extent still spans them. L is the mean of both tracks, A = 2 b L (b = track width);
* element sinkage = soil sinkage of its deepest point (the grouser tip when it carries a grouser), the
  track-averaged sinkage is its mean over the elements in contact of both tracks;
* mean pressure = W / (n_contact l_e b): the weight over the nominal footprint of the elements in contact
  (the bearing area of the loaded points, sum of A_f and A_g of the points with P > 0, is reported too).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.conventions import G_N
from bunker.forces.closed_form import (
    bekker_sinkage,
    bekker_stiffness,
    kinematic_turn,
    mohr_coulomb_thrust_limit,
    wong_tractive_effort,
)
from bunker.sim.rig_setup import (
    ContactProbe,
    Progress,
    RigResult,
    lowest_point_height,
    pitch_radius,
    ramp,
    rig_setup,
    simulate_rig,
    soil_dict,
    terrain_under,
    window,
)
from bunker.sim.rig_spec import RIGS, RigError, RigSpec, check_slips, load_rig
from bunker.spec import Setup

__all__ = [
    "RIGS",
    "Progress",
    "RigError",
    "RigResult",
    "RigSpec",
    "check_slips",
    "load_rig",
    "lowest_point_height",
    "pitch_radius",
    "rig_setup",
    "run_drawbar",
    "run_sinkage",
    "run_turning",
]


# ---------------------------------------------------------------------------------------------------------
# Drawbar pull
# ---------------------------------------------------------------------------------------------------------


def _add_hitch(model, setup: Setup, rig: RigSpec, ground_z: float, v: float, t_start: float, t_ramp: float):
    """The drawbar constraint: ground <-> chassis hitch, x(t) prescribed, lateral and yaw held."""
    import exudyn as exu
    from exudyn.itemInterface import MarkerBodyRigid, ObjectGround, ObjectJointGeneric

    from bunker.model.build import mass_properties

    mbs = model.mbs
    mass, com = mass_properties(model)
    hitch = np.array([com[0], com[1], ground_z + rig.hitch_height])
    ground = mbs.AddObject(ObjectGround())
    m0 = mbs.AddMarker(
        MarkerBodyRigid(bodyNumber=ground, localPosition=list(hitch), visualization={"show": False})
    )
    local = model.R0.T @ (hitch - model.origin0)
    m1 = mbs.AddMarker(
        MarkerBodyRigid(bodyNumber=model.chassis, localPosition=list(local), visualization={"show": False})
    )

    def x_of(t: float) -> tuple[float, float]:
        if t <= t_start:
            return 0.0, 0.0
        s = t - t_start
        if s <= t_ramp:
            return 0.5 * v * s * s / t_ramp, v * s / t_ramp
        return 0.5 * v * t_ramp + v * (s - t_ramp), v

    def offset(mbs_, t, item, p):
        return [x_of(t)[0], 0.0, 0.0, 0.0, 0.0, 0.0]

    def offset_t(mbs_, t, item, p):
        return [x_of(t)[1], 0.0, 0.0, 0.0, 0.0, 0.0]

    joint = mbs.AddObject(
        ObjectJointGeneric(
            name="drawbar_hitch",
            markerNumbers=[m0, m1],
            constrainedAxes=[1, 1, 0, 0, 0, 1],  # x (prescribed), y, yaw held; heave, roll, pitch free
            rotationMarker0=model.R0.tolist(),  # joint axes = initial chassis axes
            offsetUserFunction=offset,
            offsetUserFunction_t=offset_t,
        )
    )
    return {"joint": joint, "mass": float(mass), "hitch": hitch, "x_of": x_of, "ovt": exu.OutputVariableType}


def run_drawbar(
    rig: RigSpec,
    terrain: str | None = None,
    grousers: bool = True,
    slips=None,
    overrides=(),
    data_dir: Path | None = None,
    progress: Progress | None = None,
) -> RigResult:
    """Drawbar pull per weight at prescribed slips beside Wong's uniform-pressure tractive effort.

    Args:
        rig: ``load_rig("drawbar")``.
        terrain: terrain name (None: the rig's).
        grousers: with (True) or without the grousers.
        slips: slips i [-] (None: the rig's).
        overrides: ``section.key=value`` strings for the setup (vehicle, terrain, solver, experiment).
        data_dir: published-data directory (unused by the commanded inputs; passed through).
        progress: progress(label, t, t_end, wall).

    Returns:
        RigResult: summary {"slip", "dp_over_w", "wong_over_w", "grousers", ...}, series (all runs), table
        (one row per slip).
    """
    slips = check_slips(rig.slips if slips is None else slips)
    omega = rig.sprocket_speed
    t0, t1 = rig.settle_s, rig.settle_s + rig.ramp_s
    w0 = t1 + rig.transient_s
    t_end = w0 + rig.window_s
    wall0 = time.perf_counter()
    speeds = (ramp(t0, t1, omega, t_end), ramp(t0, t1, omega, t_end))
    setup, sinfo = rig_setup(rig, terrain, grousers, t_end, speeds, overrides)
    r = pitch_radius(setup)
    # the footprint's path at the smallest slip must be level and of one soil
    travel = (1.0 - min(slips)) * omega * r * (t_end - t0)
    terrain_under(setup, rig.start_xy, rig.yaw, (-0.7, 0.7 + travel), "drawbar", rig.max_relief)
    rows, series = [], []
    for i in slips:
        v = (1.0 - i) * omega * r
        run_wall = time.perf_counter()
        probe_box: dict = {}

        def add(model, v=v):
            return _add_hitch(model, setup, rig, sinfo["ground_z_m"], v, t0, rig.ramp_s)

        def extra(model, h, probe_box=probe_box):
            probe = ContactProbe(model, setup)
            probe_box["probe"] = probe
            ovt = h["ovt"]

            def sample(mbs, t):
                F = np.asarray(mbs.GetObjectOutput(h["joint"], ovt.ForceLocal))
                return {
                    "dp_n": float(F[0]),
                    "lateral_force_n": float(F[1]),
                    "v_hitch": h["x_of"](t)[1],
                    **probe.stats(mbs),
                }

            probe_box["h"] = h
            return sample

        _model, res = simulate_rig(setup, data_dir, add, extra, progress, label=f"slip {i:g}")
        h = probe_box["h"]
        weight = h["mass"] * G_N
        s = res.signals
        df = res.extra.copy()
        for c in ("v_forward", "sprocket_right", "sprocket_left", "pitch", "z"):
            df[c] = np.interp(df.t, s.t, s[c])
        df["dp_over_w"] = df.dp_n / weight
        df.insert(0, "slip", i)
        series.append(df)
        w = window(df, w0, t_end)
        L = float(w.contact_length_m.mean())
        soil = sinfo["soil"]
        A = 2.0 * setup.vehicle.track.width * L
        omega_meas = float(0.5 * (w.sprocket_right.mean() + w.sprocket_left.mean()))
        wong = wong_tractive_effort(i, weight, A, L, soil.c, soil.tanphi, soil.K, soil.mu)
        rows.append(
            {
                "slip": i,
                "slip_measured": 1.0 - v / (omega_meas * r),
                "v_hitch_m_s": v,
                "sprocket_speed_rad_s": omega_meas,
                "dp_n": float(w.dp_n.mean()),
                "dp_over_w": float(w.dp_n.mean() / weight),
                "dp_std_over_w": float(w.dp_n.std() / weight),
                "wong_over_w": wong / weight,
                "soil_limit_over_w": mohr_coulomb_thrust_limit(A, weight, soil.c, soil.tanphi) / weight,
                "contact_length_m": L,
                "contact_area_m2": A,
                "n_contact": float(w.n_contact.mean()),
                "mean_sinkage_m": float(w.mean_sinkage_m.mean()),
                "pitch_rad": float(w.pitch.mean()),
                "weight_n": weight,
                "wall_time_s": time.perf_counter() - run_wall,
                "real_time_factor": res.info["real_time_factor"],
            }
        )
    table = pd.DataFrame(rows)
    soil = sinfo["soil"]
    summary = {
        "rig": "drawbar",
        "terrain": setup.terrain.name,
        "soil": soil_dict(soil),
        "grousers": bool(grousers),
        "slip": table.slip.tolist(),
        "dp_over_w": table.dp_over_w.tolist(),
        "wong_over_w": table.wong_over_w.tolist(),
        "dp_std_over_w": table.dp_std_over_w.tolist(),
        "slip_measured": table.slip_measured.tolist(),
        "soil_limit_over_w": table.soil_limit_over_w.tolist(),
        "contact_length_m": table.contact_length_m.tolist(),
        "weight_n": float(table.weight_n.iloc[0]),
        "sprocket_speed_rad_s": omega,
        "pitch_radius_m": r,
        "contact_transit_s": float(table.contact_length_m.mean() / (omega * r)),
        "window_s": [w0, t_end],
        "hitch": "ObjectJointGeneric: hitch x prescribed (x = integral of v), lateral and yaw held; heave, "
        f"pitch, roll free; hitch at the vehicle CoM (x, y), {rig.hitch_height:g} m above the ground",
        "definitions": {
            "slip": "commanded slip i = 1 - v / (omega r); v the prescribed hitch speed, r the pitch radius",
            "slip_measured": "1 - v / (omega_measured r), omega_measured the window mean of both sprockets",
            "dp_over_w": "window mean of the hitch reaction along the initial chassis x over W = m g_n",
            "wong_over_w": "(A c + W tan phi)(1 - K/(i L)(1 - exp(-i L/K))) / W, A = 2 b L, the limit capped "
            "at mu W as the model's shear law min(mu P, c + P tan phi); L the window-mean contact length",
            "contact_length_m": "per track the chassis-x extent of the elements with P > 0 plus one element "
            "length; mean of both tracks",
        },
        "rig_parameters": rig.as_dict(),
        "wall_time_s": time.perf_counter() - wall0,
    }
    info = {"overrides": sinfo["overrides"], "parameter_files": [str(p) for p in setup.files]}
    return RigResult("drawbar", summary, pd.concat(series, ignore_index=True), table, info)


# ---------------------------------------------------------------------------------------------------------
# Static sinkage
# ---------------------------------------------------------------------------------------------------------


def run_sinkage(
    rig: RigSpec,
    terrain: str | None = None,
    grousers: bool = True,
    overrides=(),
    data_dir: Path | None = None,
    progress: Progress | None = None,
) -> RigResult:
    """Sinkage of the vehicle at rest beside Bekker's z0 for the model's mean pressure.

    Returns:
        RigResult: summary {"mean_sinkage_m", "bekker_sinkage_m", "mean_pressure_pa", ...}, series (time
        series of the contact statistics), table (per element, window means).
    """
    t_end = rig.settle_s + rig.window_s
    wall0 = time.perf_counter()
    zero = [(0.0, 0.0), (t_end + 1.0, 0.0)]
    setup, sinfo = rig_setup(rig, terrain, grousers, t_end, (zero, zero), overrides)
    w0 = rig.settle_s
    acc = {"P": [], "dZ": [], "t": []}
    box: dict = {}

    def extra(model, _h):
        probe = ContactProbe(model, setup)
        box["probe"] = probe

        def sample(mbs, t):
            if t >= w0 - 1e-9:
                acc["t"].append(t)
                acc["P"].append(np.array(model.kernel.P_c))
                acc["dZ"].append(np.array(model.kernel.dZ_c))
                box["x"] = probe.element_x(mbs)
            return probe.stats(mbs)

        return sample

    model, res = simulate_rig(setup, data_dir, None, extra, progress, label="sinkage")
    from bunker.model.build import mass_properties

    mass = mass_properties(model)[0]
    weight = mass * G_N
    df = res.extra.copy()
    for c in ("z", "pitch", "roll"):
        df[c] = np.interp(df.t, res.signals.t, res.signals[c])
    w = window(df, w0, t_end)
    probe = box["probe"]
    tr = setup.vehicle.track
    P = np.mean(acc["P"], axis=0)
    dZ = np.mean(acc["dZ"], axis=0)
    loaded = np.mean([p > 0 for p in acc["P"]], axis=0)  # fraction of the window each point is loaded
    act = (np.array(acc["P"]) > 0).any(axis=2).mean(axis=0)  # per element
    has = probe.has
    deep = np.where(has[:, None], dZ, dZ * np.array([1.0, 1.0, 0.0, 0.0])).max(axis=1)
    ne = tr.n
    table = pd.DataFrame(
        {
            "side": np.repeat(["left", "right"], ne),
            "element": np.tile(np.arange(1, ne + 1), 2),
            "x_chassis_m": box["x"],
            "has_grouser": has,
            "contact_fraction": act,
            "sinkage_m": deep,
            "base_sinkage_m": dZ[:, :2].mean(axis=1),
            "grouser_sinkage_m": np.where(has, dZ[:, 2:].mean(axis=1), np.nan),
            "base_pressure_pa": P[:, :2].mean(axis=1),
            "grouser_pressure_pa": np.where(has, P[:, 2:].mean(axis=1), np.nan),
            "loaded_points": loaded.sum(axis=1),
        }
    )
    n_contact = float(w.n_contact.mean())
    area = n_contact * tr.element_length * tr.width
    Ps = np.array(acc["P"])
    dZs = np.array(acc["dZ"])

    def loaded_mean(cols):
        on = Ps[:, :, cols] > 0
        return float(dZs[:, :, cols][on].mean()) if on.any() else None

    p_mean = weight / area
    soil = sinfo["soil"]
    z_b = bekker_sinkage(p_mean, soil.kc, soil.kphi, soil.n, tr.width)
    bearing = float(w.bearing_area_m2.mean())
    z_bear = bekker_sinkage(weight / bearing, soil.kc, soil.kphi, soil.n, tr.width)
    summary = {
        "rig": "sinkage",
        "terrain": setup.terrain.name,
        "soil": soil_dict(soil),
        "grousers": bool(grousers),
        "mean_sinkage_m": float(w.mean_sinkage_m.mean()),
        "bekker_sinkage_m": z_b,
        "mean_pressure_pa": p_mean,
        "max_sinkage_m": float(w.max_sinkage_m.mean()),
        "mean_base_sinkage_m": loaded_mean([0, 1]),
        "mean_grouser_tip_sinkage_m": loaded_mean([2, 3]),
        "n_elements_in_contact": n_contact,
        "contact_area_m2": area,
        "contact_length_m": float(w.contact_length_m.mean()),
        "bearing_area_m2": bearing,
        "bearing_pressure_pa": weight / bearing,
        "bekker_sinkage_bearing_area_m": z_bear,
        "supported_load_n": float(w.supported_load_n.mean()),
        "weight_n": weight,
        "mass_kg": mass,
        "k_eq_pa_m_n": bekker_stiffness(soil.kc, soil.kphi, tr.width),
        "definitions": {
            "mean_sinkage_m": "mean over the elements in contact (any point with P > 0) of the soil sinkage "
            "of their deepest point (grouser tip if the element carries one), window mean",
            "mean_pressure_pa": "weight / (elements in contact x element length x track width)",
            "bekker_sinkage_m": "(p / (kc/b + kphi))^(1/n) with p = mean_pressure_pa, b = track width",
            "bekker_sinkage_bearing_area_m": "the same for p = weight / bearing area (loaded points' areas)",
            "mean_base_sinkage_m / mean_grouser_tip_sinkage_m": "mean soil sinkage of the loaded base "
            "(rubber) points / grouser-tip points over the window (None: no such point loaded)",
        },
        "window_s": [w0, t_end],
        "rig_parameters": rig.as_dict(),
        "wall_time_s": time.perf_counter() - wall0,
        "real_time_factor": res.info["real_time_factor"],
    }
    info = {"overrides": sinfo["overrides"], "parameter_files": [str(p) for p in setup.files]}
    return RigResult("sinkage", summary, df, table, info)


# ---------------------------------------------------------------------------------------------------------
# Steady turning
# ---------------------------------------------------------------------------------------------------------


def _circle_fit(x: np.ndarray, y: np.ndarray) -> float:
    """Radius of the least-squares circle through points (Kasa fit) [m]; nan if degenerate."""
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx * cx + cy * cy
    return float(math.sqrt(r2)) if r2 > 0 else math.nan


def run_turning(
    rig: RigSpec,
    terrain: str | None = None,
    sprocket_speeds: tuple[float, float] | None = None,
    overrides=(),
    data_dir: Path | None = None,
    progress: Progress | None = None,
) -> RigResult:
    """Steady turning at fixed sprocket speeds beside the no-slip kinematics.

    Args:
        sprocket_speeds: (right, left) [rad/s], positive forward (None: the rig's).

    Returns:
        RigResult: summary {"yaw_rate", "no_slip_yaw_rate", "radius_m", "side_slip_m_s", ...}, series
        (signals with the lateral velocity).
    """
    wr, wl = rig.sprocket_speeds if sprocket_speeds is None else sprocket_speeds
    for name, v in (("right", wr), ("left", wl)):
        if not (isinstance(v, int | float) and math.isfinite(v) and abs(v) <= 100.0):
            raise RigError(
                f"sprocket speed {name} = {v!r}: must be a finite number with |speed| <= 100 rad/s"
            )
    t0, t1 = rig.settle_s, rig.settle_s + rig.ramp_s
    w0 = t1 + rig.transient_s
    t_end = w0 + rig.window_s
    wall0 = time.perf_counter()
    speeds = (ramp(t0, t1, wr, t_end), ramp(t0, t1, wl, t_end))
    setup, sinfo = rig_setup(rig, terrain, True, t_end, speeds, overrides, check_level=False)
    _model, res = simulate_rig(setup, data_dir, None, None, progress, label="turning")
    s = res.signals.copy()
    s["v_lateral"] = -np.sin(s.yaw) * s.vx + np.cos(s.yaw) * s.vy
    w = window(s, w0, t_end)
    r = pitch_radius(setup)
    gauge = setup.vehicle.chassis.track_gauge
    v_kin, w_kin, r_kin = kinematic_turn(wr, wl, r, gauge)
    yaw_rate = float(w.yaw_rate.mean())
    v_fwd = float(w.v_forward.mean())
    v_lat = float(w.v_lateral.mean())
    radius = v_fwd / yaw_rate if abs(yaw_rate) > 1e-9 else math.inf
    wr_m, wl_m = float(w.sprocket_right.mean()), float(w.sprocket_left.mean())

    def track_slip(omega, sign):
        vt = omega * r
        return 1.0 - (v_fwd + sign * yaw_rate * gauge / 2.0) / vt if abs(vt) > 1e-9 else math.nan

    def finite(x):
        return x if math.isfinite(x) else None

    summary = {
        "rig": "turning",
        "terrain": setup.terrain.name,
        "sprocket_speeds_rad_s": [wr, wl],
        "yaw_rate": yaw_rate,
        "no_slip_yaw_rate": w_kin,
        "yaw_rate_ratio": yaw_rate / w_kin if w_kin else None,
        "radius_m": finite(radius),
        "no_slip_radius_m": finite(r_kin),
        "radius_circle_fit_m": _circle_fit(w.x.to_numpy(), w.y.to_numpy())
        if abs(yaw_rate) * rig.window_s > 0.5
        else None,
        "side_slip_m_s": v_lat,
        "side_slip_angle_rad": math.atan2(v_lat, v_fwd) if abs(v_fwd) > 1e-6 else None,
        "forward_speed_m_s": v_fwd,
        "no_slip_speed_m_s": v_kin,
        "sprocket_speeds_measured_rad_s": [wr_m, wl_m],
        "track_slip_right": finite(track_slip(wr_m, 1.0)),
        "track_slip_left": finite(track_slip(wl_m, -1.0)),
        "yaw_rate_std": float(w.yaw_rate.std()),
        "pitch_radius_m": r,
        "track_gauge_m": gauge,
        "definitions": {
            "yaw_rate": "window mean of the chassis yaw rate [rad/s]",
            "radius_m": "window-mean forward speed of RP / window-mean yaw rate [m]",
            "side_slip_m_s": "window mean of the RP velocity along the chassis y (left) axis [m/s]",
            "track_slip_right/left": "1 - (V +- yaw_rate B/2) / (omega_measured r)",
        },
        "window_s": [w0, t_end],
        "rig_parameters": rig.as_dict(),
        "wall_time_s": time.perf_counter() - wall0,
        "real_time_factor": res.info["real_time_factor"],
    }
    cols = [
        "t",
        "x",
        "y",
        "z",
        "yaw",
        "yaw_rate",
        "v_forward",
        "v_lateral",
        "pitch",
        "roll",
        "sprocket_ref_right",
        "sprocket_ref_left",
        "sprocket_right",
        "sprocket_left",
    ]
    info = {"overrides": sinfo["overrides"], "parameter_files": [str(p) for p in setup.files]}
    return RigResult("turning", summary, s[cols], None, info)
