"""Issue 15's benchmark helpers: the ceiling bench_rtf.py prints and newton_trace.py's summaries."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", REPO / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


bench_rtf = _load("bench_rtf")
trace = _load("newton_trace")


def _report(**split):
    base = {"force_laws": 1.0, "exudyn_residual": 1.0, "jacobian": 2.0, "factorisation": 4.0}
    base.update(split)
    return {
        "window_s": 2.0,
        "solve_wall_s": 10.0,
        "solve_cpu_s": 5.0,
        "jacobians": 1000,
        "time_split_s": base,
    }


def test_ceiling_from_the_split():
    c = bench_rtf.ceiling(_report())
    assert c["lu_ms_per_factorisation"] == pytest.approx(4.0)  # 4 s over 1000 factorisations
    assert c["rtf_bound_lu"] == pytest.approx(2.0)  # 4 s of LU per 2 s simulated
    assert c["rtf_bound_lu_cpu"] == pytest.approx(1.0)  # the solve ran at 0.5 CPU per wall second
    assert c["rtf_bound_lu_jacobian"] == pytest.approx((4.0 + 2.0 + 1.0) / 2.0)
    assert c["rtf_bound_lu_jacobian_cpu"] == pytest.approx(0.5 * 3.5)


def test_no_ceiling_without_exudyn_timers():
    assert bench_rtf.ceiling(_report(factorisation=None, jacobian=None, exudyn_residual=None)) is None


def test_summary_of_steps():
    h = 2e-3
    steps = [(h * (k + 1), h, 1, 1, 0.01 * k) for k in range(500)]  # 0-1 s: one iteration, 10 ms CPU each
    steps += [(1.0 + h * (k + 1), h, 3, 1, 5.0 + 0.02 * k) for k in range(250)]  # 1-1.5 s: three iterations
    steps += [(1.5 + 1e-3 * (k + 1), 1e-3, 2, 2, 10.0 + 0.02 * k) for k in range(10)]  # reduced steps
    s = trace.summarise(steps, h)
    assert s["steps"] == 760
    assert s["iterations_histogram"] == {1: 500, 2: 10, 3: 250}
    assert s["reduced_steps"] == 10 and s["smallest_step_s"] == pytest.approx(1e-3)
    first, second = s["per_second"]
    assert first["newton_per_step"] == pytest.approx(1.0) and first["steps"] == 500
    assert first["cpu_rtf"] == pytest.approx(4.99)  # 499 steps of 10 ms after the first
    assert second["steps"] == 260 and second["reduced_steps"] == 10
    assert second["jacobians_per_step"] == pytest.approx((250 + 20) / 260, abs=1e-3)


def test_contraction_by_group():
    groups = {g: 0.0 for g in trace.GROUPS}
    rows = []
    for t in (0.1, 0.2):
        for it, (e, r) in enumerate([(8.0, 6.0), (4.0, 0.6), (2.0, 0.06)], start=1):
            norm = float(np.hypot(e, r))
            rows.append({"t": t, "it": it, "norm": norm, **groups, "element_rot": e, "roller_pos": r})
    c = trace.contraction(rows)
    assert c["iterations_traced"] == 6
    assert c["median_contraction"]["element_rot"] == pytest.approx(0.5)  # converges slowly
    assert c["median_contraction"]["roller_pos"] == pytest.approx(0.1)
    assert c["median_contraction"]["chassis"] is None  # no residual there at all
    assert c["first_residual_share"]["element_rot"] == pytest.approx(0.8)


def test_ruiz_equilibrates_a_badly_scaled_matrix():
    rng = np.random.default_rng(1)
    A = np.eye(6) + 0.1 * rng.standard_normal((6, 6))
    d = np.array([1e-6, 1.0, 1e3, 1.0, 1e6, 1.0])
    J = d[:, None] * A  # rows scaled over 12 orders of magnitude
    S, dr, dc = trace.ruiz(J)
    assert np.allclose(S, dr[:, None] * J * dc[None, :])
    assert np.linalg.cond(S) < 10.0 < 1e6 < np.linalg.cond(J)
