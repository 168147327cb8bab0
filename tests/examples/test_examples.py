"""The examples a user copies (issue 12, item 5): each runs from the command line on a short horizon.

The path follower is run as a user runs it (``python examples/path_follower.py ...`` in a fresh
process); the pure pursuit law is also checked on its own against a kinematic vehicle, where it must
converge exactly.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
sys.path.insert(0, str(EXAMPLES))
from pure_pursuit import Path as PolyPath  # noqa: E402
from pure_pursuit import PurePursuit  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def _follower(tmp_path: Path, model: str, duration: float | None, *extra: str) -> tuple[dict, str, Path]:
    out = tmp_path / model
    horizon = [] if duration is None else ["--duration", str(duration)]
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "path_follower.py"), "--model", model, *horizon]
        + ["--out", str(out), *extra],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads((out / "summary.json").read_text()), proc.stdout, out


def _unicycle(controller: PurePursuit, pose, duration: float, dt: float = 0.05):
    """A kinematic vehicle (no slip, no lag; each command's arc integrated exactly) under the controller:
    the cross-track errors at the control steps."""
    x, y, yaw = pose
    errors = []
    for _ in range(int(round(duration / dt))):
        v, omega, e = controller.command(x, y, yaw)
        errors.append(e)
        y1 = yaw + omega * dt
        if abs(omega) > 1e-12:
            rho = v / omega
            x, y = x + rho * (math.sin(y1) - math.sin(yaw)), y - rho * (math.cos(y1) - math.cos(yaw))
        else:
            x, y = x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw)
        yaw = y1
    return np.array(errors)


def test_pure_pursuit_on_the_path_commands_the_circle_and_converges_from_either_side():
    """On the circle and tangent to it pure pursuit commands omega = v / R (to the polyline's chord
    error); started 0.25 m outside or inside, a kinematic vehicle ends within 2 mm of the circle, the
    sign of the error being left of the path positive (inside a CCW circle)."""
    path = PolyPath.circle((1.0, -0.5), 2.0, start_angle=0.0)
    pp = PurePursuit(path, lookahead=0.8, speed=0.5)
    v, omega, e = pp.command(3.0, -0.5, math.pi / 2)
    assert v == 0.5 and omega == pytest.approx(0.25, rel=1e-4) and abs(e) < 1e-9
    for offset in (0.25, -0.25):
        err = _unicycle(pp, (3.0 + offset, -0.5, math.pi / 2), 20.0)
        assert err[0] == pytest.approx(-offset, abs=1e-4)  # the polyline chord
        assert np.abs(err[-40:]).max() < 2e-3, offset


def test_pure_pursuit_lane_change_on_an_open_path_and_bad_paths_are_named():
    """A 1 m lane change (two straights joined by a ramp): the kinematic vehicle ends on the second lane
    within 1 cm; at the end of an open path the goal is the last vertex. Degenerate paths raise."""
    path = PolyPath(np.array([[0.0, 0.0], [3.0, 0.0], [6.0, 1.0], [12.0, 1.0]]))
    pp = PurePursuit(path, lookahead=1.0, speed=0.5)
    err = _unicycle(pp, (0.0, 0.0, 0.0), 20.0)
    assert abs(err[-1]) < 0.01
    goal, _ = path.goal(np.array([11.8, 1.0]), 1.0)
    np.testing.assert_allclose(goal, [12.0, 1.0])
    with pytest.raises(ValueError, match="repeated vertex"):
        PolyPath(np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]))
    with pytest.raises(ValueError, match="lookahead"):
        PurePursuit(path, lookahead=0.0, speed=0.5)


def test_path_follower_reduced_converges_on_sandy_loam(tmp_path):
    """6 s on the reduced model: the follower starts 25 cm outside the 2 m circle and is within 3 cm at
    the end (it measured 1.4 cm); it never gets further than it started; the second half stays within
    5 cm. The figure (--figure) is a PNG; the outputs have the plant's signals at 50 Hz and one command
    per 0.1 s."""
    summary, stdout, out = _follower(tmp_path, "reduced", 6.0, "--figure")
    ct = summary["cross_track"]
    assert summary["terrain"] == "sandy_loam"
    assert ct["max_m"] <= 0.25 + 1e-3
    assert ct["final_m"] < 0.03
    assert ct["max_second_half_m"] < 0.05
    assert ct["rms_m"] < 0.2
    assert "cross-track error: RMS" in stdout and "x real time" in stdout
    assert (out / "path_follower_reduced.png").read_bytes()[:8] == PNG
    sig = pd.read_csv(out / "signals.csv")
    cmd = pd.read_csv(out / "commands.csv")
    assert len(sig) == 301 and len(cmd) == 60
    assert sig.t.iloc[-1] == pytest.approx(6.0)
    assert float(sig.v_forward.iloc[-1]) == pytest.approx(0.5, abs=0.05)  # it drives at the cruise speed


def test_path_follower_default_is_two_laps_without_a_figure(tmp_path):
    """No --duration: two laps of the 2 m circle at 0.5 m/s (50.27 s, 503 control steps); it stays on the
    circle (second half within 1 cm: it measured 0.6 cm); no figure unless asked; the summary has the
    end-to-end times the benchmark reads."""
    summary, stdout, out = _follower(tmp_path, "reduced", None)
    assert summary["duration_s"] == pytest.approx(4 * math.pi * 2.0 / 0.5, abs=1e-5)
    assert summary["cross_track"]["max_second_half_m"] < 0.01
    assert len(pd.read_csv(out / "commands.csv")) == 503
    assert not list(out.glob("*.png")) and "no figure" in stdout
    for key in ("imports_wall_s", "reset_wall_s", "loop_wall_s", "end_to_end_wall_s", "end_to_end_cpu_s"):
        assert 0 < summary[key] < 600, key
    assert summary["end_to_end_cpu_s"] > summary["loop_cpu_s"]


def test_path_follower_full_model_turns_towards_the_path(tmp_path):
    """1 s on the full model (about 10-20 s of wall time): the vehicle starts to close the 25 cm gap (the
    reduced model reached 20.3 cm at 1 s, the full one 20.5 cm when measured) and the error falls over
    every control step of the second half second. The figure goes where --figure says."""
    fig = tmp_path / "elsewhere" / "f.png"
    summary, _, out = _follower(tmp_path, "full", 1.0, "--figure", str(fig))
    assert 0.17 < summary["cross_track"]["final_m"] < 0.23
    cmd = pd.read_csv(out / "commands.csv")
    late = np.abs(cmd.cross_track.to_numpy()[5:])
    assert np.all(np.diff(late) < 0), late
    assert fig.read_bytes()[:8] == PNG and not (out / "path_follower_full.png").exists()


def test_path_follower_says_when_the_circle_does_not_fit(tmp_path):
    """A 4 m circle does not fit in the 7.2 m wide sandy loam field: the error names the area's file."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "path_follower.py"), "--radius", "4", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode != 0
    assert "does not fit" in proc.stderr and "sandy_loam.yaml" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_path_follower_names_a_bad_control_period(tmp_path):
    """A period that is not a multiple of the 0.02 s output interval: the plant's error, no traceback."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "path_follower.py"), "--dt", "0.03", "--duration", "0.3"]
        + ["--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert "dt = 0.03 s is not a multiple of the output interval 0.02 s" in proc.stderr
