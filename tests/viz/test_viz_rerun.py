"""Rerun recordings: file written atomically, reopens, expected entities, deterministic id."""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader
from vizfixtures import make_measured, make_scene, make_signals

from bunker.viz.rerun_log import APPLICATION_ID, default_blueprint, log_run, recording_id_for, write_rrd
from bunker.viz.scene import TerrainSurface


def _summary(path: Path) -> dict[str, list[tuple[int, bool, str]]]:
    """entity -> [(rows, static, cols)] from the store summary."""
    out: dict[str, list[tuple[int, bool, str]]] = {}
    for line in RrdReader(path).store().summary().splitlines():
        m = re.match(r"(\S+)\s+rows=(\d+)\s+static=(\w+)\s+timelines=\[.*?\]\s+cols=(.*)", line)
        assert m, line
        out.setdefault(m[1], []).append((int(m[2]), m[3] == "True", m[4]))
    return out


def test_write_rrd_full_scene(tmp_path, tiny_stl):
    scene = make_scene(n_t=50, n_el=80, mesh=tiny_stl)
    signals, measured = make_signals(50), make_measured(45)
    out = write_rrd(
        tmp_path / "sub" / "fig15.rrd", "fig15_as_published", signals, scene, measured, layout="fig15"
    )
    assert out.is_file() and out.stat().st_size > 10_000
    assert sorted(p.name for p in out.parent.iterdir()) == ["fig15.rrd"]  # no temp files left

    reader = RrdReader(out)
    (entry,) = reader.recordings()
    assert entry.application_id == APPLICATION_ID
    assert entry.recording_id == recording_id_for("fig15_as_published")
    assert len(reader.blueprints()) == 1

    ents = _summary(out)
    for side in ("left", "right"):
        chunks = ents[f"/world/tracks/{side}/elements"]
        assert any(static and "Mesh3D:vertex_positions" in cols for _, static, cols in chunks)
        assert sum(rows for rows, static, cols in chunks if not static and "InstancePoses3D" in cols) == 50
        chunks = ents[f"/world/tracks/{side}/rollers"]
        assert any("InstancePoses3D:scales" in cols for _, _, cols in chunks)
    assert any("Transform3D:quaternion" in c for _, _, c in ents["/world/chassis"])
    assert any(static and "Mesh3D" in c for _, static, c in ents["/world/chassis/mesh"])
    assert any("Mesh3D:class_ids" in c for _, _, c in ents["/world/terrain"])
    assert any("LineStrips3D" in c for _, _, c in ents["/world/trajectory/sim"])
    assert any("LineStrips3D" in c for _, _, c in ents["/world/trajectory/measured"])
    for name in ("yaw", "vx", "vy", "speed", "yaw_rate", "pitch", "pitch_rate", "sprocket_left"):
        assert f"/signals/{name}/sim" in ents and f"/signals/{name}/measured" in ents
    for name in ("sinkage_grouser13_left", "sprocket_right", "imu_ax"):
        assert f"/signals/{name}/sim" in ents
    rows = sum(r for r, s, c in ents["/signals/yaw/sim"] if not s and "Scalars" in c)
    assert rows == len(signals)
    # NaN gaps of the measurement are dropped, not logged.
    rows = sum(r for r, s, c in ents["/signals/x/measured"] if not s and "Scalars" in c)
    assert rows == len(measured) - 3


def test_step_experiment_derived_series(tmp_path):
    signals = make_signals(30)
    out = write_rrd(tmp_path / "fig21.rrd", "fig21", signals, None, make_measured(30))
    ents = _summary(out)
    for key in ("pitch_nose_up", "pitch_rate_nose_up"):
        assert f"/signals/{key}/sim" in ents and f"/signals/{key}/measured" in ents
    assert "/signals/long_accel/sim" in ents  # from imu_ax
    assert "/signals/long_accel/measured" in ents
    assert not any(e.startswith("/world/tracks") for e in ents)  # no scene given


def test_recording_id_is_deterministic(tmp_path):
    assert recording_id_for("fig15") == recording_id_for("fig15") != recording_id_for("fig16")
    signals = make_signals(10)
    a = write_rrd(tmp_path / "a.rrd", "fig16", signals)
    b = write_rrd(tmp_path / "b.rrd", "fig16", signals)
    ids = [RrdReader(p).recordings()[0].recording_id for p in (a, b)]
    assert ids == [recording_id_for("fig16")] * 2
    c = write_rrd(tmp_path / "c.rrd", "fig16", signals, recording_id="my-run")
    assert RrdReader(c).recordings()[0].recording_id == "my-run"


def test_log_run_uses_only_the_given_stream():
    rec = rr.RecordingStream(APPLICATION_ID, recording_id="mem")
    mem = rec.memory_recording()
    log_run(rec, make_signals(10), make_scene(n_t=10, n_el=5), None, "fig18_pivot", layout="fig18")
    rec.flush()
    assert rr.get_global_data_recording() is None
    assert len(mem.drain_as_bytes()) > 1000
    with pytest.raises(ValueError, match="expected a rerun.RecordingStream"):
        log_run(None, make_signals(10), None, None, "fig18")  # type: ignore[arg-type]


def test_blueprint_layouts():
    assert default_blueprint("fig15", make_signals(10)) is not None
    assert default_blueprint("fig21") is not None


_BAD = [
    ({"signals": make_signals(10).drop(columns=["yaw"])}, r"signals: missing columns \['yaw'\]"),
    ({"signals": make_signals(10).iloc[::-1]}, "'t' must be finite and non-decreasing"),
    ({"signals": [1, 2, 3]}, "expected a pandas DataFrame"),
    ({"measured": make_measured(10).drop(columns=["t"])}, r"measured: missing columns \['t'\]"),
    ({"scene": "scene"}, "expected a SceneTrajectory"),
    ({"experiment": ""}, "non-empty name"),
    ({"experiment": "fig18", "signals": make_signals(10).drop(columns=["sinkage_grouser13_left"])}, "sink"),
]


@pytest.mark.parametrize(("kwargs", "message"), _BAD)
def test_bad_inputs_write_nothing(tmp_path, kwargs, message):
    args = {"experiment": "fig15", "signals": make_signals(10), "scene": None, "measured": None, **kwargs}
    with pytest.raises(ValueError, match=message):
        write_rrd(tmp_path / "out.rrd", **args)
    assert list(tmp_path.iterdir()) == []


def test_corrupt_mesh_writes_nothing(tmp_path):
    bad = tmp_path / "mesh" / "chassis.stl"
    bad.parent.mkdir()
    bad.write_bytes(b"garbage" * 20)
    scene = make_scene(n_t=5, n_el=4, mesh=bad)
    with pytest.raises(ValueError, match="not a valid STL"):
        write_rrd(tmp_path / "out" / "x.rrd", "fig15", make_signals(5), scene)
    assert not (tmp_path / "out").exists()


def test_timing_full_run(tmp_path):
    """39 s at 50 Hz with 2 x 80 elements: printed, not asserted."""
    n_t = 39 * 50 + 1
    t0 = time.perf_counter()
    flat = TerrainSurface.flat((-5.0, 5.0), (-3.0, 7.0), soil="linoleum")
    scene = make_scene(n_t=n_t, n_el=80, terrain=flat)
    signals = make_signals(n_t)
    t1 = time.perf_counter()
    out = write_rrd(tmp_path / "full.rrd", "fig15", signals, scene, make_measured(1800))
    t2 = time.perf_counter()
    print(
        f"\n[timing] scene build {t1 - t0:.2f} s; write_rrd {t2 - t1:.2f} s for T={n_t}, 2x80 elements, "
        f"{out.stat().st_size / 1e6:.1f} MB"
    )
    assert np.isfinite(t2 - t1)
