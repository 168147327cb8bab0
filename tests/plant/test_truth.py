"""Ground truth for estimators (issue 12 item 3): slip, side-slip, ICRs, track-soil forces, sinkage."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.columns import COLUMNS, SIGNAL_COLUMNS
from bunker.reduced import run_reduced
from bunker.sim.inputs import SprocketInput
from bunker.sim.run import ICR_LIMIT, TrackGeometry, ground_truth, run, track_geometry
from bunker.spec import load_setup

G = 9.80665
LAYOUT = ["reduced.belt_path=layout"]
TRUTH = (
    "slip_left",
    "slip_right",
    "sideslip",
    "icr_x",
    "icr_y_left",
    "icr_y_right",
    "icr_y_vehicle",
    *(f"track_force_{s}_{a}" for s in ("left", "right") for a in "xyz"),
    "sinkage_left",
    "sinkage_right",
)
GEO = TrackGeometry(pitch_radius=0.08, track_y=(0.3, -0.28))


def _const(t_end: float, right: float, left: float, t_on: float = 0.2) -> SprocketInput:
    t = np.array([0.0, t_on, t_on, t_end + 1.0])
    return SprocketInput("commanded", "test", t, np.array([0, 0, right, right]), np.array([0, 0, left, left]))


def test_truth_columns_are_documented_signals():
    for c in TRUTH:
        assert c in SIGNAL_COLUMNS and COLUMNS[c].unit in ("-", "rad", "m", "N"), c


def test_closed_forms():
    """Rolling without slip, a pivot turn about the chassis centre, braking, and rest."""
    wz = np.array([0.0, 1.0, 0.0, 0.0, 0.5])
    vb = np.array([[1.0, 0, 0], [0.01, 0, 0], [1.0, 0, 0], [0, 0, 0], [0.4, 0.05, 0]])
    spr_l = np.array([1 / 0.08, -0.3 / 0.08, 0.5 / 0.08, 0.0, 0.3 / 0.08])
    spr_r = np.array([1 / 0.08, 0.3 / 0.08, 0.5 / 0.08, 0.0, 0.6 / 0.08])
    g = ground_truth(vb, wz, spr_l, spr_r, GEO)
    assert all(np.all(np.isfinite(v)) for v in g.values())
    # rolling straight: no slip, no side-slip, the chassis ICR at the limit on the left
    assert g["slip_left"][0] == pytest.approx(0.0) and g["slip_right"][0] == pytest.approx(0.0)
    assert g["sideslip"][0] == 0.0 and g["icr_y_vehicle"][0] == ICR_LIMIT
    # pivot: track ICRs (vx - v_k) / wz either side, the chassis ICR at RP's x offset 0
    assert g["icr_y_left"][1] == pytest.approx(0.01 + 0.3) and g["icr_y_right"][1] == pytest.approx(
        0.01 - 0.3
    )
    assert g["icr_x"][1] == pytest.approx(0.0) and g["icr_y_vehicle"][1] == pytest.approx(0.01)
    # the left track moves at 0.3 m/s backwards, its centre line (y = 0.3) at 0.01 - 0.3 = -0.29 m/s
    assert g["slip_left"][1] == pytest.approx((-0.3 + 0.29) / 0.3)
    # braking: tracks at half the ground speed, slip -0.5
    assert g["slip_left"][2] == pytest.approx(-0.5) and g["slip_right"][2] == pytest.approx(-0.5)
    # rest: all zero
    assert all(g[k][3] == 0.0 for k in g)
    # a turn: ICR coordinates from the definitions
    assert g["icr_x"][4] == pytest.approx(-0.1) and g["icr_y_vehicle"][4] == pytest.approx(0.8)
    assert g["icr_y_left"][4] == pytest.approx((0.4 - 0.3) / 0.5)
    assert g["icr_y_right"][4] == pytest.approx((0.4 - 0.6) / 0.5)
    assert g["sideslip"][4] == pytest.approx(np.arctan2(0.05, 0.4))
    # near-zero yaw rate: the documented limit, never inf or NaN
    tiny = ground_truth(np.array([[0.3, -0.02, 0]]), np.array([1e-9]), np.array([1.0]), np.array([1.0]), GEO)
    assert tiny["icr_y_vehicle"][0] == ICR_LIMIT and tiny["icr_x"][0] == ICR_LIMIT
    assert tiny["icr_y_left"][0] == ICR_LIMIT  # 0.3 - 0.08 > 0


def test_straight_on_rigid_ground_has_no_slip():
    """fig15's linoleum is rigid: driving straight, the tracks roll without slip or side-slip."""
    setup = load_setup("fig15", overrides=LAYOUT)
    s = run_reduced(setup, stop_time=3.0, sprocket_input=_const(3.0, 8.0, 8.0)).signals
    end = s[s.t >= 2.0]
    assert float(end.speed.min()) > 0.6
    assert np.max(np.abs(end.slip_left)) < 0.02 and np.max(np.abs(end.slip_right)) < 0.02
    assert np.max(np.abs(end.sideslip)) < 0.01
    assert np.min(np.abs(end.icr_y_vehicle)) > 20.0  # far away: straight


def test_pivot_and_turn_icrs_are_consistent():
    """Pivot turn: ICRs symmetric about the centre; in a turn the track ICRs' spacing is the track speed
    difference over the yaw rate, and the chassis ICR's y is the forward speed over the yaw rate."""
    setup = load_setup("fig15", overrides=LAYOUT)
    rp = track_geometry(setup.vehicle).pitch_radius
    piv = run_reduced(setup, stop_time=3.0, sprocket_input=_const(3.0, 6.0, -6.0)).signals
    p = piv[piv.t >= 2.0]
    assert float(p.imu_gz.min()) > 0.3  # turning left on the spot
    centre = -0.5 * sum(track_geometry(setup.vehicle).track_y)  # RP's offset from the tracks' middle
    np.testing.assert_allclose(p.icr_y_left - centre, -(p.icr_y_right - centre), rtol=0.05)
    assert np.max(np.abs(p.icr_x)) < 0.05 and np.max(np.abs(p.icr_y_vehicle - centre)) < 0.05
    # the turning rig's speeds (params/rigs/turning.yaml: fig15's steady window)
    turn = run_reduced(setup, stop_time=3.0, sprocket_input=_const(3.0, *RIG_SPEEDS)).signals
    q = turn[turn.t >= 2.0]
    _turn_icrs_consistent(q, rp)  # the layout path's pitch radius is the reduced run's (belt_path = layout)
    # skid steering: the yaw rate is below the no-slip one, so the track ICRs are further apart than the
    # track centre lines (the expansion factor of ICR models is > 1); the outer track drives (slip > 0)
    gauge = _gauge(setup)
    assert np.all(q.icr_y_left - q.icr_y_right > 1.05 * gauge) and np.all(q.slip_right > 0.0)


RIG_SPEEDS = (9.8776, 1.6988)  # right, left [rad/s]


def _turn_icrs_consistent(q, rp: float) -> None:
    """ICRs against the yaw rate and the track speeds r_p w_k, and the chassis ICR against the speed.

    The columns are point values at the output times; the instantaneous body z rate is that of the
    chassis ICR (v_forward / icr_y_vehicle); the IMU's imu_gz, the mean over each output interval
    (docs/model.md §12.3), has its mean over these steady turns (the full model's rate vibrates by ~1 %
    within an interval, the point values and the means differ by that)."""
    wz = q.v_forward / q.icr_y_vehicle
    assert float(q.imu_gz.mean()) == pytest.approx(float(wz.mean()), rel=5e-3)
    spacing = rp * (q.sprocket_right - q.sprocket_left) / wz
    np.testing.assert_allclose(q.icr_y_left - q.icr_y_right, spacing, rtol=1e-6)
    np.testing.assert_allclose(q.icr_y_left, q.icr_y_vehicle - rp * q.sprocket_left / wz, rtol=1e-4)


def test_full_model_turn_icrs_are_consistent():
    """The full model at the turning rig's speeds on linoleum: the same identities from its own signals,
    and skid steering (the track ICRs further apart than the tracks)."""
    setup = load_setup("fig15")
    s = run(setup, sprocket_input=_const(2.5, *RIG_SPEEDS, t_on=0.8), stop_time=2.5).signals
    q = s[s.t >= 2.0]
    assert float(q.imu_gz.min()) > 0.5
    _turn_icrs_consistent(q, track_geometry(setup.vehicle).pitch_radius)
    assert np.all(q.icr_y_left - q.icr_y_right > 1.05 * _gauge(setup)) and np.all(q.slip_right > 0.0)
    assert all(np.all(np.isfinite(s[c])) for c in TRUTH)


def _gauge(setup) -> float:
    y_l, y_r = track_geometry(setup.vehicle).track_y
    return y_l - y_r


def test_forces_balance_the_weight_at_rest_reduced():
    """Reduced model (its forces are the rigid body's m (a - g), split by the roll balance): at rest on
    linoleum they carry the weight, equally on both tracks; on sandy loam the tracks sink."""
    setup = load_setup("fig15", overrides=LAYOUT)
    r = run_reduced(setup, stop_time=1.0, sprocket_input=_const(1.0, 0.0, 0.0))
    end = r.signals.iloc[-1]
    mg = r.info["total_mass_kg"] * G
    assert end.track_force_left_z + end.track_force_right_z == pytest.approx(mg, rel=1e-4)
    assert end.track_force_left_z == pytest.approx(end.track_force_right_z, rel=1e-3)
    assert abs(end.track_force_left_x) < 0.01 * mg and abs(end.track_force_right_y) < 0.01 * mg
    soil = run_reduced(load_setup("fig20", overrides=LAYOUT), stop_time=1.0, sprocket_input=_const(1.0, 0, 0))
    assert soil.signals.sinkage_left.iloc[-1] > 1e-3 and soil.signals.sinkage_right.iloc[-1] > 1e-3


def test_forces_balance_the_weight_at_rest_full():
    """Full model at rest on linoleum for 1 s: the kernel's track-soil forces carry the weight."""
    setup = load_setup("fig15")
    r = run(setup, None, "commanded", stop_time=1.0)
    end = r.signals.iloc[-1]
    mg = r.info["total_mass_kg"] * G
    assert end.track_force_left_z + end.track_force_right_z == pytest.approx(mg, rel=5e-3)
    assert end.track_force_left_z == pytest.approx(end.track_force_right_z, rel=0.01)
    assert abs(end.track_force_left_y) < 0.01 * mg
    assert 0.0 < end.sinkage_left < 1e-4  # rigid floor: the contact law's small penetration only
    assert all(np.all(np.isfinite(r.signals[c])) for c in TRUTH)
