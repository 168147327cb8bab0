"""Whole-vehicle runs: settling, straight driving, every experiment, bad inputs, reproducibility."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bunker.cli import main
from bunker.columns import SIGNAL_COLUMNS
from bunker.sim.run import run
from bunker.spec import list_experiments, load_setup

LAYOUT_START = ["experiment.initial_state=layout"]
"""The start from the initial layout (docs/model.md §11), for tests that check something else than the
start: no pre-roll to pay (bunker.sim.settle)."""


@pytest.fixture(scope="module")
def settled():
    """fig15 from its layout with its commanded input (zero until 4.6 s): the vehicle drops 1.5 mm and
    settles (the settled start's pre-roll, docs/model.md §11.1)."""
    return run(load_setup("fig15", overrides=LAYOUT_START), None, "commanded", stop_time=1.6)


def test_settles_without_drift(settled):
    df = settled.signals
    assert settled.info["initial_state"] == "layout"
    assert settled.info["settled_start"] == {"initial_state": "layout"}
    # the layout start: released above the floor, the vehicle rocks (the spike the settled start removes)
    assert df[df.t <= 0.5].speed.max() > 0.05
    assert list(df.columns) == list(SIGNAL_COLUMNS)
    late = df[df.t >= 1.0]
    assert np.ptp(late.x) < 1e-3 and np.ptp(late.y) < 1e-3  # m
    assert np.ptp(late.yaw) < 1e-4  # rad
    assert late.speed.max() < 5e-3  # m/s
    # at rest the IMU reads g up, resolved in the (slightly pitched) body frame: f = R^T (0, 0, g)
    last = late.iloc[-1]
    g = 9.80665
    assert last.imu_ax == pytest.approx(-g * np.sin(last.pitch), abs=0.02)
    assert last.imu_az == pytest.approx(g * np.cos(last.pitch) * np.cos(last.roll), abs=0.02)
    assert abs(last.imu_ay) < 0.02
    # on the rigid floor the soil sinks micrometres (docs/model.md §9.2) and the chassis settles by a few mm
    assert 0 < late.sinkage_grouser13_left.iloc[-1] < 1e-4
    drop = df.z.iloc[0] - late.z.iloc[-1]
    assert 1.5e-3 < drop < 8e-3
    assert settled.info["total_mass_kg"] == pytest.approx(181.1826, abs=1e-4)


def test_straight_run_reaches_track_speed():
    over = [
        "experiment.inputs.commanded.V_m_s=[[0, 0], [0.8, 0], [1.3, 0.5], [3, 0.5]]",
        "experiment.inputs.commanded.omega_rad_s=[[0, 0], [3, 0]]",
    ]
    res = run(load_setup("fig15", overrides=over), None, "commanded", stop_time=2.6)
    df = res.signals
    late = df[df.t >= 2.2]
    omega = 0.5 / 0.0866  # firmware mapping, rad/s
    v_nominal = omega * 0.086  # sprocket pitch radius (element centre line), docs/model.md §10.1
    v = late.v_forward.mean()
    assert 0.9 * v_nominal < v < 1.02 * v_nominal  # small slip on the rigid floor
    assert late.sprocket_right.mean() == pytest.approx(omega, rel=0.02)
    assert abs(late.yaw_rate).max() < 0.02
    assert np.isfinite(df.to_numpy()).all()


@pytest.mark.parametrize("name", list_experiments())
def test_every_experiment_runs_briefly(name, data_dir):
    # fig15 from its settled start (one pre-roll for the session's fig15 runs), the others from the layout
    res = run(load_setup(name, overrides=[] if name == "fig15" else LAYOUT_START), data_dir, "auto", 0.12)
    df = res.signals
    assert len(df) == 7 and np.isfinite(df.to_numpy()).all()
    assert res.info["input_source"] == ("commanded" if name == "fig21" else "recorded")


def test_cli_writes_outputs_and_is_reproducible(tmp_path, data_dir):
    out1, out2 = tmp_path / "a", tmp_path / "b"
    args = ["simulate", "fig18", "--stop-time", "0.06", "--data-dir", str(data_dir), "--quiet"]
    args += ["--set", LAYOUT_START[0]]
    assert main([*args, "--out", str(out1)]) == 0
    assert main([*args, "--out", str(out2)]) == 0
    assert (out1 / "signals.csv").read_text() == (out2 / "signals.csv").read_text()
    info = json.loads((out1 / "run.json").read_text())
    for key in (
        "experiment",
        "variant",
        "input_source",
        "wall_time_s",
        "real_time_factor",
        "steps",
        "newton_iterations",
        "jacobians",
        "versions",
        "total_mass_kg",
    ):
        assert key in info
    assert info["input_source"] == "recorded" and info["versions"]["exudyn"].startswith("1.13")


def test_bad_inputs_leave_no_output(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", "fig99", "--out", str(out)]) == 2
    assert "unknown experiment 'fig99'" in capsys.readouterr().err
    assert (
        main(["simulate", "fig15", "--set", "vehicle.track.bushing.stifening_factor=3", "--out", str(out)])
        == 2
    )
    assert "stifening_factor" in capsys.readouterr().err
    assert main(["simulate", "fig15", "--set", "solver.step_size_s=-1", "--out", str(out)]) == 2
    assert "step_size_s must be > 0" in capsys.readouterr().err
    corrupt = tmp_path / "data"
    corrupt.mkdir()
    (corrupt / "Fig_15_speeds.mat").write_bytes(b"\x00garbage")
    assert (
        main(["simulate", "fig15", "--data-dir", str(corrupt), "--stop-time", "0.05", "--out", str(out)]) == 2
    )
    assert "Fig_15_speeds.mat: SHA-256" in capsys.readouterr().err  # a published name: its checksum first
    assert not out.exists()


def test_failed_run_keeps_previous_outputs(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "signals.csv").write_text("previous\n")
    # a step size this large with no step reduction allowed makes Newton fail
    bad = [
        "--set",
        "solver.step_size_s=0.01",
        "--set",
        "solver.adaptive_step=false",
        "--set",
        "solver.newton.max_iterations=2",
        "--set",
        "solver.newton.max_modified_iterations=2",
    ]
    assert (
        main(["simulate", "fig15", "--input", "commanded", "--stop-time", "0.05", *bad, "--out", str(out)])
        == 2
    )
    assert "solver" in capsys.readouterr().err
    assert (out / "signals.csv").read_text() == "previous\n"


def test_one_runner_for_both_models():
    """run(setup, model=...) is the one entry: the reduced model gives what run_reduced gives."""
    from bunker.errors import ArgumentError
    from bunker.reduced import run_reduced

    setup = load_setup("fig15", overrides=["reduced.belt_path=layout"])
    one = run(setup, None, "commanded", stop_time=0.4, model="reduced")
    other = run_reduced(setup, None, "commanded", 0.4)
    assert one.info["model"] == "reduced" and one.signals.equals(other.signals)
    # and continues from a state like run_reduced does
    more = run(setup, None, "commanded", stop_time=0.2, model="reduced", initial_state=one.state)
    assert more.signals.t.iloc[0] == pytest.approx(0.4) and more.signals.t.iloc[-1] == pytest.approx(0.6)
    with pytest.raises(ArgumentError, match="model 'rigid' unknown; valid: full, reduced"):
        run(setup, model="rigid")
    with pytest.raises(ArgumentError, match="belt_file apply to model='reduced' only"):
        run(setup, belt_file="belt.npz")
    with pytest.raises(ArgumentError, match="stop time must be a positive number"):
        run(setup, stop_time=-1.0, model="reduced")


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_sinkage_sensor_is_checked_against_the_track(model):
    from bunker.spec import SpecError

    setup = load_setup("fig15", overrides=["experiment.sinkage_sensor_element=80"])
    with pytest.raises(
        SpecError, match=r"fig15.yaml: sinkage_sensor_element = 80 is not an element of the 80"
    ):
        run(setup, None, "commanded", stop_time=0.1, model=model)


def test_sinkage_sensor_picks_the_element():
    """The sinkage columns come from the element the experiment file names; nothing else changes."""
    base = ["reduced.belt_path=layout"]  # fig18: sandy loam, the loaded elements sink about 9 mm
    a = run(load_setup("fig18", overrides=base), None, "commanded", stop_time=0.4, model="reduced").signals
    other = [*base, "experiment.sinkage_sensor_element=40"]  # on the upper run: never in contact
    b = run(load_setup("fig18", overrides=other), None, "commanded", stop_time=0.4, model="reduced").signals
    sink = ["sinkage_grouser13_left", "sinkage_grouser13_right"]
    assert (a[sink].iloc[-1] > 5e-3).all() and (b[sink] == 0).all().all()
    # the reduced model's per-track sinkage is the sensor element's (its documented approximation)
    tracks = ["sinkage_left", "sinkage_right"]
    np.testing.assert_array_equal(a[tracks].to_numpy(), a[sink].to_numpy())
    assert a.drop(columns=sink + tracks).equals(b.drop(columns=sink + tracks))
