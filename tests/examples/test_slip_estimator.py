"""The slip/ICR estimator example (issue 12, item 5): an EKF on the plant's noisy readings.

The example is run as a user runs it (``python examples/slip_estimator.py ...`` in a fresh process) on
6 s of the reduced model; the ICR model's Jacobians are checked against finite differences, and the
output is checked to depend on the seed only.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
sys.path.insert(0, str(EXAMPLES))
import slip_estimator  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
GNSS_SIGMA = 0.007  # params/sensors/gnss.yaml, RTK fixed, per horizontal axis [m]


def test_icr_model_jacobians_match_finite_differences():
    """d(vx, vy, wz)/ds and d(vx, vy, wz)/du of the ICR model against central differences, at an
    asymmetric state with the ICRs off the centre lines; and the no-slip case: ICRs at +-b/2 give
    wz = (v_r - v_l) / b and vx = (v_r + v_l) / 2."""
    s = np.array([1.0, -2.0, 0.7, 0.34, -0.46, -0.05])
    u = (0.35, 0.62)
    J, Ju = slip_estimator.kinematics_jacobians(s, *u)
    h = 1e-6
    for j in range(6):
        d = np.zeros(6)
        d[j] = h
        num = (
            np.array(slip_estimator.icr_kinematics(s + d, *u)) - slip_estimator.icr_kinematics(s - d, *u)
        ) / (2 * h)
        np.testing.assert_allclose(J[:, j], num, atol=1e-8, err_msg=f"state {slip_estimator.STATE[j]}")
    for j in range(2):
        du = np.zeros(2)
        du[j] = h
        num = (
            np.array(slip_estimator.icr_kinematics(s, *(np.add(u, du))))
            - slip_estimator.icr_kinematics(s, *(np.subtract(u, du)))
        ) / (2 * h)
        np.testing.assert_allclose(Ju[:, j], num, atol=1e-8)
    vx, vy, wz = slip_estimator.icr_kinematics(np.array([0, 0, 0, 0.287, -0.287, 0.0]), 0.4, 0.6)
    assert wz == pytest.approx(0.2 / 0.574) and vx == pytest.approx(0.5) and vy == 0.0


def test_slip_estimator_converges_on_the_reduced_plant(tmp_path):
    """6 s on sandy loam (pure pursuit on the 2 m circle): the slip is worth estimating (the no-slip
    prior's ICR of the outer track is > 10 cm off the truth over the second half), and over the second
    half the EKF's ICRs are within 6 cm RMS, at most 0.65 (inner) and 0.5 (outer track) of the prior's
    error (measured 4.1 vs 7.7 cm and 4.8 vs 15.1 cm), its slip ratios within 0.025 RMS and at most 0.6
    of the prior's (measured 0.019 vs 0.036, 0.016 vs 0.052), its position within two GNSS sigmas
    (measured 6.4 mm) and its yaw within 0.03 rad (1.2e-2). The outer track's ICR error is inside the
    filter's 3-sigma band at 90 % of the second half's samples. The figure is a PNG."""
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "slip_estimator.py"), "--duration", "6", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    err = json.loads((out / "summary.json").read_text())["errors"]
    late = {q: v["rms_second_half"] for q, v in err.items()}
    prior = {q: v["prior_rms_second_half"] for q, v in err.items()}
    assert prior["icr_y_right"] > 0.10
    assert late["icr_y_left"] < min(0.06, 0.65 * prior["icr_y_left"])
    assert late["icr_y_right"] < min(0.06, 0.5 * prior["icr_y_right"])
    for side in ("left", "right"):
        assert late[f"slip_{side}"] < min(0.025, 0.6 * prior[f"slip_{side}"]), side
    assert late["position"] < 2 * GNSS_SIGMA
    assert late["yaw"] < 0.03
    sig = pd.read_csv(out / "signals.csv")
    est = pd.read_csv(out / "estimates.csv")
    assert len(sig) == len(est) == 301
    np.testing.assert_allclose(est.t, sig.t)
    m = (sig.t >= 3.0).to_numpy()
    inside = np.abs(est.icr_y_right - sig.icr_y_right)[m] < 3 * est.sigma_icr_y_right[m]
    assert inside.mean() > 0.9
    assert "RMS error" in proc.stdout and "icr_y_right" in proc.stdout
    assert (out / "slip_estimator_reduced.png").read_bytes()[:8] == PNG


def test_slip_estimator_same_seed_same_output():
    """Two runs with seed 3 give identical estimates; seed 4 draws other noise and another prior."""
    setup, path = slip_estimator.circle_setup("fig20", 2.0, 0.25)
    controller = slip_estimator.PurePursuit(path, lookahead=0.8, speed=0.5)
    opts = slip_estimator.parser().parse_args(["--out", "unused"])
    runs = [slip_estimator.estimate(setup, controller, "reduced", 0.6, 0.1, seed, opts) for seed in (3, 3, 4)]
    pd.testing.assert_frame_equal(runs[0].estimates, runs[1].estimates, check_exact=True)
    pd.testing.assert_frame_equal(runs[0].signals, runs[1].signals, check_exact=True)
    assert not np.allclose(runs[0].estimates.icr_y_right, runs[2].estimates.icr_y_right)
    assert not np.allclose(runs[0].prior, runs[2].prior)


def test_slip_estimator_names_a_bad_option(tmp_path):
    """A non-positive noise figure is refused by name, with no traceback."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "slip_estimator.py"), "--q-icr", "0", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert "--q-icr 0.0 must be a positive number" in proc.stderr


def test_slip_estimator_with_motion_capture_separates_yaw_and_icr_x(tmp_path):
    """With the motion-capture pose (``--mocap``) the yaw is known to 1e-3 rad and xc, which GNSS alone
    confuses with the yaw in a steady turn, converges: its second-half RMS error below half the no-slip
    prior's (measured 1.9 vs 5.3 cm after 6 s; GNSS only 6.0 cm)."""
    summary = slip_estimator.main(["--duration", "6", "--mocap", "--out", str(tmp_path / "m")])
    err = summary["errors"]
    assert summary["mocap"] is True
    assert err["yaw"]["rms_second_half"] < 1e-3
    assert err["position"]["rms_second_half"] < 2e-3
    assert err["icr_x"]["rms_second_half"] < 0.5 * err["icr_x"]["prior_rms_second_half"]
    assert err["icr_y_right"]["rms_second_half"] < 0.5 * err["icr_y_right"]["prior_rms_second_half"]


def test_filter_refuses_a_collapsed_icr_spread():
    """With the two track ICRs on top of each other the ICR model has no yaw rate: predict() says so
    (with the time and the spread) instead of dividing by zero."""
    noise = slip_estimator.Noise(1e-3, 1e-3, 0.005, 0.002, 0.05)
    ekf = slip_estimator.IcrEkf(np.array([0, 0, 0, 0.1, 0.095, 0.0]), np.eye(6) * 0.01, noise)
    with pytest.raises(FloatingPointError, match=r"spread yl - yr = 0.005 m has collapsed"):
        ekf.predict(0.01)
