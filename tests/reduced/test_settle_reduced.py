"""Settled start of the reduced model (bunker.sim.settle, docs/model.md §11.1), and why the reduced model
at rest read imu_az 8.84-9.06 m/s^2 on sandy loam."""

from __future__ import annotations

import numpy as np
import pytest

from bunker.reduced import run_reduced
from bunker.sim import settle
from bunker.spec import load_setup

G = 9.80665
LAYOUT = ["reduced.belt_path=layout"]  # the belt path of the initial layout: no full-model settling run


def _at_rest(signals, window: float = 0.5) -> tuple[float, float]:
    """Largest RP speed (3D, the vertical from z) and largest | |specific force| - g | over the window."""
    t = signals.t.to_numpy()
    vz = np.gradient(signals.z.to_numpy(), t)
    w = t <= window + 1e-9
    v = np.sqrt(signals.vx.to_numpy() ** 2 + signals.vy.to_numpy() ** 2 + vz**2)[w]
    f = np.linalg.norm(signals[["imu_ax", "imu_ay", "imu_az"]].to_numpy(), axis=1)[w]
    return float(v.max()), float(np.abs(f - G).max())


def test_fig15_starts_at_rest():
    """The issue's acceptance for the reduced model (its settled belt path, the default)."""
    setup = load_setup("fig15")
    res = run_reduced(setup, None, "commanded", 1.0)
    v, da = _at_rest(res.signals)
    assert v < 1e-3 and da < 0.05
    first, exp = res.signals.iloc[0], setup.experiment
    assert (first.x, first.y) == pytest.approx((exp.start_rp[0], exp.start_rp[1]), abs=1e-9)
    assert first.yaw == pytest.approx(exp.yaw, abs=1e-12) and first.t == 0.0
    block = res.info["settled_start"]
    assert res.info["initial_state"] == block["initial_state"] == "settled"
    assert block["pre_roll_s"] == setup.reduced.start_settle_time
    assert block["roller_loads_N"] is None  # the rigid-track body has no rollers
    fz = block["track_force_z_N"]["left"] + block["track_force_z_N"]["right"]
    assert fz == pytest.approx(res.info["total_mass_kg"] * G, rel=1e-4)
    assert first.z == pytest.approx(block["chassis_height_m"], abs=1e-9)
    assert block["residual"]["speed_m_s"] < 1e-3


def test_sandy_loam_rest_reads_g():
    """The oddity: at rest on sandy loam the reduced model read imu_az = 9.06 m/s^2 (track forces 1642 N
    against the 1777 N weight). Cause: with the run's Newton tolerance (3e-2 m/s) the body at rest does
    not converge to the equilibrium but to a 2-step limit cycle (vz +-3.5 mm/s every 10 ms step); the
    acceleration of the last step, sampled every 0.02 s, is always the same phase of it. The mean over
    both phases is g. The settled start's pre-roll (Newton tolerance 1e-5) reaches the equilibrium,
    and from there the run reads g. The integrating IMU (docs/model.md §12.3, the mean over the output
    interval) reads g even on the limit cycle: its 0.02 s mean spans both phases."""
    layout = load_setup("fig18", overrides=[*LAYOUT, "experiment.initial_state=layout"])
    old = run_reduced(layout, None, "commanded", 3.0).signals
    late = old[old.t >= 2.0]
    assert late.imu_az.mean() == pytest.approx(G, abs=0.02)  # a point sample read one phase: 9.06
    fine = load_setup(
        "fig18", overrides=[*LAYOUT, "experiment.initial_state=layout", "experiment.output_interval_s=0.01"]
    )
    both = run_reduced(fine, None, "commanded", 3.0).signals
    late = both[both.t >= 2.0]
    vz = np.diff(late.z.to_numpy()) / 0.01
    assert np.all(vz[:-1] * vz[1:] < 0) and np.abs(vz).min() > 1e-3  # alternating every step
    assert np.abs(late.imu_az - G).min() > 0.2  # a 0.01 s mean covers one phase: off g at every row
    assert late.imu_az.mean() == pytest.approx(G, abs=0.02)  # both phases: g
    settled = run_reduced(load_setup("fig18"), None, "commanded", 1.0)  # the default, settled belt path
    v, da = _at_rest(settled.signals)
    # at rest to 3 mm/s: the pre-roll ends at 0.4 mm/s (the soil's creep), then the run's loose Newton
    # tolerance lets the velocity wander by a few mm/s again (docs/model.md §11.1)
    assert da < 0.05 and v < 5e-3
    assert 3e-3 < settled.info["settled_start"]["sinkage_m"]["left"] < 8e-3  # the full model: 4.75 mm


def test_cache_hit_and_invalidation(monkeypatch, tmp_path):
    """Computed once, then read from memory or the file (counted, not timed); a changed parameter
    computes again; a corrupt file is recomputed with a warning."""
    monkeypatch.setenv("BUNKER_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(settle, "_MEMO", {})
    calls = []
    real = settle._pre_roll_reduced
    monkeypatch.setattr(settle, "_pre_roll_reduced", lambda s, f: calls.append(s) or real(s, f))
    setup = load_setup("fig15", overrides=LAYOUT)
    a = run_reduced(setup, None, "commanded", 0.2)
    assert len(calls) == 1 and a.info["settled_start"]["cache"] == "computed"
    b = run_reduced(setup, None, "commanded", 0.2)
    assert len(calls) == 1 and b.info["settled_start"]["cache"] == "memory"
    assert b.signals.equals(a.signals)
    settle._MEMO.clear()
    c = run_reduced(setup, None, "commanded", 0.2)
    assert len(calls) == 1 and c.info["settled_start"]["cache"] == "file"
    assert c.signals.equals(a.signals)
    files = sorted((tmp_path / "settled").glob("reduced_*.npz"))
    assert len(files) == 1
    # another setting of the pre-roll: another key, computed again
    other = load_setup("fig15", overrides=[*LAYOUT, "reduced.settled_start.time_s=1.5"])
    d = run_reduced(other, None, "commanded", 0.2)
    assert len(calls) == 2 and d.info["settled_start"]["pre_roll_s"] == 1.5
    assert len(list((tmp_path / "settled").glob("reduced_*.npz"))) == 2
    # a truncated file: a warning, then the state is computed and written again
    files[0].write_bytes(files[0].read_bytes()[:100])
    settle._MEMO.clear()
    with pytest.warns(UserWarning, match=r"cache file .*reduced_.*\.npz unreadable"):
        e = run_reduced(setup, None, "commanded", 0.2)
    assert len(calls) == 3 and e.info["settled_start"]["cache"] == "computed"
    assert e.signals.equals(a.signals)
    settle._MEMO.clear()
    assert run_reduced(setup, None, "commanded", 0.2).info["settled_start"]["cache"] == "file"


def test_layout_start_is_the_old_start():
    """``initial_state: layout``: the run starts from the layout pose at rest (its first row), with no
    pre-roll, and moves at once (the start transient the settled start removes)."""
    setup = load_setup("fig18", overrides=[*LAYOUT, "experiment.initial_state=layout"])
    res = run_reduced(setup, None, "commanded", 0.5)
    assert res.info["initial_state"] == "layout" and res.info["settled_start"] == {"initial_state": "layout"}
    assert res.signals.z.iloc[0] == pytest.approx(setup.experiment.start_rp[2], abs=1e-12)
    assert res.signals.speed.max() > 5e-3  # it sinks into the sandy loam
    settled = run_reduced(load_setup("fig18", overrides=LAYOUT), None, "commanded", 0.5)
    assert settled.signals.z.iloc[0] < res.signals.z.iloc[0] - 5e-3  # it starts sunk in


def test_a_corrupt_belt_path_file_is_recomputed_with_a_warning(monkeypatch, tmp_path):
    from bunker.reduced import belt as bt

    setup = load_setup("fig15")
    calls = []
    monkeypatch.setattr(bt, "settle", lambda s, t: calls.append(t) or bt.layout_path(s.vehicle))
    f = tmp_path / "belt.npz"
    f.write_bytes(b"PK\x03\x04 not a zip archive")
    with pytest.warns(UserWarning, match=r"belt path: cache file .*belt.npz unreadable"):
        path = bt.belt_path(setup, f)
    assert calls == [setup.reduced.settle_time] and path.source == str(f)
    assert bt.belt_path(setup, f).source == str(f) and len(calls) == 1  # written again, read back
